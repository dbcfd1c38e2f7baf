"""`tr-prove modular --contracts`: the callees' contracts proved in the
theory, and the calling rules of the task's chain reported unconditional
only when every contract is a kernel theorem (the toy theories of
tests/kernel/test_ranked_contract.py); bad --measure specs (exit 2)."""

from __future__ import annotations

import json

import pytest

from tr_proofs.cli import main
from kernel.test_ranked_contract import CYCLE, ONCE


def run(capsys, tmp_path, text, *args):
    path = tmp_path / "toy.tr"
    path.write_text(text)
    code = main(["modular", str(path), "--procedure", "p", "--max-length", "0", *args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def test_a_proved_contract_makes_the_calling_rule_unconditional(capsys, tmp_path):
    code, out, _ = run(capsys, tmp_path, ONCE, "--contracts", "--json")
    assert code == 0
    doc = json.loads(out)
    assert doc["unconditional"] is True and doc["task"] == "p(1)"
    (row,) = doc["instances"]
    assert row["call"] == "p(1)" and row["rule"] == 2 and row["unconditional"] is True
    assert row["contracts"] == ["G(do q(1) W bel done(1) => F bel done(1))"]
    assert {"(Action)", "(once)", "(pa)", "(pb)"} <= set(row["assumptions_used"])
    proved = {c["call"]: c for c in doc["contracts"]}
    assert proved["q(1)"]["status"] == "proved" and proved["q(1)"]["by"] == "ranked contract of q(1)"
    code, out, _ = run(capsys, tmp_path, ONCE, "--contracts")
    assert code == 0 and "rule 2 of p(1): proved, unconditional" in out and "unconditional: yes" in out


def test_a_false_contract_leaves_the_rule_conditional(capsys, tmp_path):
    code, out, _ = run(capsys, tmp_path, CYCLE, "--contracts", "--json")
    assert code == 1
    doc = json.loads(out)
    assert doc["unconditional"] is False
    (row,) = doc["instances"]
    assert row["unconditional"] is False and "the contract of q(1) is not proved" in row["reason"]
    assert "(rank)" in row["reason"]


@pytest.mark.parametrize("spec, message", [
    ("q(B) bel done(B)", "write PROC(X, ..): FORMULA"),
    ("r(B): bel done(B)", "r is not a procedure"),
    ("q(B, C): bel done(B)", "q takes 1 parameters"),
    ("q(B): for Y: colour. bel done(Y)", "colour is not a type"),
    ("q(B): F bel done(B)", "is temporal; a measure counts state formulas"),
    ("q(B): bel nosuch(B)", "undefined percept or relation nosuch/1"),
])
def test_bad_measures(capsys, tmp_path, spec, message):
    code, _out, err = run(capsys, tmp_path, ONCE, "--contracts", "--measure", spec)
    assert code == 2 and message in err


def test_measure_without_contracts_is_refused(capsys, tmp_path):
    code, _out, err = run(capsys, tmp_path, ONCE, "--measure", "q(B): bel done(B)")
    assert code == 2 and "--measure and --task are for --contracts" in err


def test_the_task_must_be_a_call_of_the_procedure(capsys, tmp_path):
    code, _out, err = run(capsys, tmp_path, ONCE, "--contracts", "--task", "q(1)")
    assert code == 2 and "the task q(1) is not a call of p" in err
    code, out, _ = run(capsys, tmp_path, ONCE, "--contracts", "--task", "p(1)", "--json")
    assert code == 0 and json.loads(out)["task"] == "p(1)"


def test_a_theory_without_traces_is_not_called_unconditional(capsys, tmp_path):
    # every contract and regression is then a theorem, vacuously
    clash = ONCE.replace("task p(1)", "assume (clash) system: G(d1 = true & d1 = false)\ntask p(1)")
    code, out, _ = run(capsys, tmp_path, clash, "--contracts", "--json")
    doc = json.loads(out)
    assert code == 1 and doc["unconditional"] is False
    assert all(row["unconditional"] for row in doc["instances"])
    assert doc["vacuity"]["status"] == "refuted" and "(clash)" in doc["vacuity"]["labels"]
    code, out, _ = run(capsys, tmp_path, ONCE, "--contracts")
    assert "the theory has a consistent trace: yes" in out
