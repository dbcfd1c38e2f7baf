"""Constants of an open enumeration that only a formula, the task or a proof
script names (issue 9, H).

The paper's theory declares ``thing ::= bottle | drop | ...``: at run time any
atom is a thing, so ``see(cup, close, left)`` is a percept the robot can get.
The encoding knew only the declared values, and read ``cup`` as no value at
all: ``G(not bel see(cup, close, left))`` was proved, and with the task
``get_close_to(cup)`` every rule that looks for the cup was dead, so their
regressions were "proved (vacuous)".  A constant read at an open type now
joins its values wherever it is read; one that was not gathered is refused.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tr_proofs.cli import main
from tr_proofs.diagnostics import UnsupportedError
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula

from conftest import THEORIES

BOTTLE = THEORIES / "bottle_robot.tr"


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    return code, out.out, out.err


def verify_json(capsys, *args) -> tuple[int, dict]:
    code, out, _ = run(capsys, "verify", BOTTLE, *args, "--json")
    return code, json.loads(out)


def counterexample_percepts(doc: dict) -> list[str]:
    return [p for step in doc["counterexample"]["steps"] for p in step["percepts"]]


# ------------------------------------------------------------------ verify --ltl


def test_a_property_about_an_unnamed_thing_is_refuted_by_a_trace_that_sees_it(capsys):
    code, doc = verify_json(capsys, "--ltl", "G(not bel see(cup, close, left))")
    assert doc["status"] == "refuted", doc["status"]
    assert code == 1
    assert "see(cup, close, left)" in counterexample_percepts(doc)


def test_the_runtime_accepts_the_unnamed_thing_in_a_percept(tmp_path, capsys):
    # the differential side: the simulator takes see(cup, close, left) as a thing
    batches = tmp_path / "cup.percepts"
    batches.write_text("[see(cup, close, left), see(bottle, far, centre)]\n", encoding="utf-8")
    code, out, _ = run(capsys, "simulate", BOTTLE, "--percepts", batches, "--json")
    assert code == 0
    step = json.loads(out)["steps"][0]
    assert "see(cup, close, left)" in step["percepts"]


def test_a_constant_compared_inside_a_query_joins_the_open_enumeration(capsys):
    code, doc = verify_json(capsys, "--ltl", "G(not bel (see(T, close, left) & T = cup))")
    assert doc["status"] == "refuted"
    assert "see(cup, close, left)" in counterexample_percepts(doc)


def test_a_declared_value_of_another_type_is_a_thing_too(capsys):
    # left is a dir, and (open enumerations take any atom) a thing as well
    code, doc = verify_json(capsys, "--ltl", "G(not bel (see(T, close, left) & T = left))")
    assert doc["status"] == "refuted"
    assert "see(left, close, left)" in counterexample_percepts(doc)


# ------------------------------------------------------------------ --task


def test_a_task_about_an_unnamed_thing_can_find_it(capsys):
    code, doc = verify_json(capsys, "--task", "get_close_to(cup)", "--ltl", "G(not active(get_close_to(cup), 1))")
    assert doc["status"] == "refuted"
    assert any(p.startswith("see(cup, close, ") for p in counterexample_percepts(doc))


def test_obligations_for_a_task_about_an_unnamed_thing_are_not_vacuous(capsys):
    code, out, _ = run(capsys, "obligations", BOTTLE, "--task", "get_close_to(cup)", "--json")
    obligations = {o["id"]: o for o in json.loads(out)["obligations"]}
    # rules 2 and 3 chase the cup when it is near or far: they can fire ...
    for rule in (1, 2, 3):
        assert obligations[f"live_rule:get_close_to(cup)#{rule}"]["status"] == "proved"
    # ... and, as with the bottle under the paper's theory alone, they do not regress
    for rule in (2, 3):
        regression = obligations[f"regression:get_close_to(cup)#{rule}"]
        assert regression["status"] == "refuted" and not regression["vacuous"], regression


# ------------------------------------------------------------------ proof scripts


def test_a_proof_script_about_an_unnamed_thing_does_not_prove_it(tmp_path, capsys):
    script = tmp_path / "cup.trp"
    script.write_text(f"""\
theory "{BOTTLE}"

theorem warmup: G(do get_close_to(bottle))
proof
  fix i
  show do get_close_to(bottle) at i by (Action)
qed

define cup_close = bel see(cup, close, left)

theorem no_cup: G(not cup_close)
proof
  fix i
  show not cup_close at i by (Action)
qed

theorem no_mug: G(not bel see(mug, near, right))
proof
  fix i
  have blind: not bel see(mug, near, right) at i by (Action)
  show not bel see(mug, near, right) at i from blind
qed
""", encoding="utf-8")
    code, out, _ = run(capsys, "check", script, "--json")
    doc = json.loads(out)
    status = {t["name"]: t["status"] for t in doc["theorems"]}
    assert status["warmup"] == "proved"
    assert status["no_cup"] == "failed" and status["no_mug"] == "failed", status
    assert code == 1


# ------------------------------------------------------------------ the safety net


def test_a_constant_the_encoding_did_not_gather_is_not_encoded():
    theory = load_theory(str(BOTTLE))
    enc = TheoryEncoding(theory)  # built without the formula below
    f = resolve_property(theory, parse_formula("bel see(cup, close, left)"))
    with pytest.raises(UnsupportedError, match="the constant cup of the open enumeration thing"):
        enc.state_formula(f, 0, {})


def test_the_gathered_constants_are_distinct_named_values():
    theory = load_theory(str(BOTTLE))
    f = resolve_property(theory, parse_formula("G(not bel see(cup, close, left) | bel see(mug, far, centre))"))
    info = TheoryEncoding(theory, formulas=[f]).sorts.info("thing")
    names = [v.name for v in info.values[: info.named]]
    assert names[:2] == ["bottle", "drop"] and set(names[2:]) == {"cup", "mug"}
    assert info.open and len(info.values) > info.named  # still room for values nothing names


# ------------------------------------------------------------------ comparisons


OBJECT = """\
def thing ::= bottle | drop | ...
percept see(thing)
durative go(num)

tel watch()
watch() {
    see(T) ~> go(1)
    true ~> go(0)
}

env obj : thing
assume (s) sensor: obj = cup |- bel see(cup)
task watch()
"""


def test_an_environment_variable_of_an_open_type_can_be_an_unnamed_value(tmp_path, capsys):
    theory = tmp_path / "object.tr"
    theory.write_text(OBJECT, encoding="utf-8")
    code, out, _ = run(capsys, "verify", theory, "--ltl", "G(not (obj = cup))", "--json")
    doc = json.loads(out)
    assert doc["status"] == "refuted" and code == 1
    first = doc["counterexample"]["steps"][0]
    assert "see(cup)" in first["percepts"], first
    # comparing it by order is still an error, and so is a name nothing declares
    code, _, err = run(capsys, "verify", theory, "--ltl", "G(obj < cup)")
    assert code == 2 and "< compares numbers" in err
    code, _, err = run(capsys, "verify", theory, "--ltl", "G(speed = cup)")
    assert code == 2 and "undeclared environment variable or value speed" in err
