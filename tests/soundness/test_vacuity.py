"""Inconsistent assumptions are found, and reported wherever a proof is.

A theory whose assumptions admit no trace proves everything.  The vacuity
obligation looks for a consistent lasso; when there is none it asks whether a
trace prefix is already impossible, under everything each assumption requires
of a prefix: the per-state constraints and windows, and the safety part of
the physics and LTL system assumptions (``G lit`` on the environment sequence,
``F false`` that no word satisfies).  ``verify`` and ``check`` report the
obligation: the summary line and the JSON say that every theorem is vacuous,
and the exit status is 1.
"""

from __future__ import annotations

import json

import pytest
import z3
from hypothesis import given, settings
from hypothesis import strategies as st

from tr_proofs.cli import main
from tr_proofs.encode.ltl import encode_prefix
from tr_proofs.lang import ast as A
from tr_proofs.lang import formula as L
from tr_proofs.logic.ltl import Lasso, holds
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import load_theory

PROGRAM = """\
percept q()
durative go()
env lit : bool
tel t()
t() {
    q() ~> go()
    true ~> ()
}
task t()
"""

CONTRADICTING_SENSORS = """\
assume (on) sensor: lit |- bel q()
assume (off) sensor: lit |- not bel q()
"""

INCONSISTENT = {
    "a physics G lit with sensors that contradict each other when lit":
        (PROGRAM + "assume (g) physics: G lit\n" + CONTRADICTING_SENSORS, {"(g)", "(on)", "(off)"}),
    "an eventuality no trace meets": (PROGRAM + "assume (never) system: G(true => F false)\n", {"(never)"}),
    "a physics eventuality no trace meets, after a step": (PROGRAM + "assume (late) physics: X X F(lit & not lit)\n", {"(late)"}),
    "a system G lit in the next state with contradicting sensors":
        (PROGRAM + "assume (n) system: X G lit\n" + CONTRADICTING_SENSORS, {"(n)", "(on)", "(off)"}),
    "lit until something impossible, in physics": (PROGRAM + "assume (u) physics: lit U false\n", {"(u)"}),
    # lit is not actuated, so the frame makes ε′ agree with ε: lit at any
    # later position is lit sensed at a later state, which no state can be
    "lit eventually, with contradicting sensors":
        (PROGRAM + "assume (e) physics: F lit\n" + CONTRADICTING_SENSORS, {"(e)", "(on)", "(off)", "(frame)"}),
}

CONSISTENT = {
    "lit eventually, and seen": PROGRAM + "assume (e) physics: F lit\nassume (on) sensor: lit |- bel q()\n",
    "lit unless false, which G not lit meets": PROGRAM + "assume (w) physics: (not lit) W false\n" + CONTRADICTING_SENSORS,
    "eventually lit and always eventually not lit": PROGRAM + "assume (s) system: F lit & G F not lit\n",
}


def _write(tmp_path, text: str, name: str = "theory.tr"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _run(capsys, *args: str) -> tuple[int, str, str]:
    code = main([*map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    return code, out, err


@pytest.mark.parametrize("name", list(INCONSISTENT))
def test_inconsistent_assumptions_are_a_refuted_vacuity_with_their_labels(capsys, tmp_path, name):
    text, labels = INCONSISTENT[name]
    code, out, _ = _run(capsys, "obligations", _write(tmp_path, text), "--bound", "4", "--json")
    doc = json.loads(out)
    vac = next(o for o in doc["obligations"] if o["kind"] == "vacuity")
    assert vac["status"] == "refuted", vac
    assert set(vac["assumptions_used"]) == labels
    assert not any(o["status"] == "proved" for o in doc["obligations"])
    assert code == 1


@pytest.mark.parametrize("name", list(CONSISTENT))
def test_consistent_assumptions_are_not_called_inconsistent(capsys, tmp_path, name):
    # each has a consistent lasso: the prefix check must not rule it out
    code, out, _ = _run(capsys, "obligations", _write(tmp_path, CONSISTENT[name]), "--bound", "4", "--json")
    vac = next(o for o in json.loads(out)["obligations"] if o["kind"] == "vacuity")
    assert vac["status"] == "proved", vac


def test_the_consistent_theories_have_a_lasso_by_the_reference_semantics(tmp_path):
    theory = load_theory(str(_write(tmp_path, CONSISTENT["lit eventually, and seen"])))
    false, true = A.Atom("false"), A.Atom("true")
    dark, bright = TraceState({"lit": false}, (), {"lit": false}), TraceState({"lit": true}, (A.Atom("q"),), {"lit": true})
    assert not TraceSemantics(theory, theory.task, LassoTrace((dark, bright), 1)).violations()
    # and in the inconsistent one, a lit state violates a sensor, a change of lit the frame
    theory = load_theory(str(_write(tmp_path, INCONSISTENT["lit eventually, with contradicting sensors"][0], "other.tr")))
    for lasso in (LassoTrace((dark, bright), 1), LassoTrace((dark, TraceState({"lit": false}, (), {"lit": true})), 1)):
        assert TraceSemantics(theory, theory.task, lasso).violations()


def test_verify_says_a_property_of_inconsistent_assumptions_is_vacuous(capsys, tmp_path):
    text, labels = INCONSISTENT["a physics G lit with sensors that contradict each other when lit"]
    path = _write(tmp_path, text + "assume (gs) system: G(not bel q())\n")
    code, out, _ = _run(capsys, "verify", path, "--ltl", "G(not do go())", "--bound", "4", "--json")
    doc = json.loads(out)
    assert doc["status"] == "proved"  # the kernel did prove it ...
    assert doc["vacuous_theory"] is True  # ... of a theory without a trace
    assert doc["vacuity"]["status"] == "refuted"
    assert set(doc["vacuity"]["assumptions_used"]) <= labels | {"(gs)"}
    assert code == 1
    code, out, _ = _run(capsys, "verify", path, "--ltl", "G(not do go())", "--bound", "4")
    status = next(line for line in out.splitlines() if "status:" in line)
    assert "vacuously" in status and "admit no trace" in status
    assert "every theorem of this theory is vacuous" in out
    assert code == 1


def test_verify_of_a_consistent_theory_is_not_vacuous(capsys, tmp_path):
    path = _write(tmp_path, CONSISTENT["lit eventually, and seen"])
    code, out, _ = _run(capsys, "verify", path, "--ltl", "G(lit => bel q())", "--bound", "4", "--json")
    doc = json.loads(out)
    assert (code, doc["status"], doc["vacuous_theory"]) == (0, "proved", False), doc
    assert doc["vacuity"]["status"] == "proved"


SCRIPT = """\
theory "theory.tr"

theorem anything: G(do go() & not do go())
proof
  fix i
  show (do go() & not do go()) at i by (gl), (on), (off)
qed
"""


def test_check_of_a_vacuous_theory_fails_and_says_why_in_its_summary(capsys, tmp_path):
    _write(tmp_path, PROGRAM + "assume (gl) system: G lit\n" + CONTRADICTING_SENSORS)
    script = tmp_path / "anything.trp"
    script.write_text(SCRIPT)
    code, out, _ = _run(capsys, "check", script, "--json")
    doc = json.loads(out)
    assert [t["status"] for t in doc["theorems"]] == ["proved"]
    assert doc["vacuous_theory"] is True and doc["status"] == "failed"
    assert set(doc["vacuity"]["assumptions_used"]) == {"(gl)", "(on)", "(off)"}
    assert code == 1
    code, out, _ = _run(capsys, "check", script)
    summary = next(line for line in out.splitlines() if "theorems proved" in line)
    assert "all vacuously" in summary and "(gl)" in summary
    assert code == 1


# ------------------------------------------- the prefix encoding against the LTL oracle

ATOMS = (L.Prop("p"), L.Prop("q"))


def _formulas():
    leaves = st.sampled_from(ATOMS + (L.BoolConst(True), L.BoolConst(False)))
    unary = (L.Not, L.Next, L.Eventually, L.Always)
    binary = (L.And, L.Or, L.Implies, L.Iff, L.Until, L.Unless)
    return st.recursive(leaves, lambda sub: st.one_of(
        st.builds(lambda op, a: op(a), st.sampled_from(unary), sub),
        st.builds(lambda op, a, b: op(a, b), st.sampled_from(binary), sub, sub)), max_leaves=6)


def _propositional(f: L.Formula, atom) -> z3.BoolRef:
    if isinstance(f, L.BoolConst):
        return z3.BoolVal(f.value)
    if isinstance(f, L.Prop):
        return atom(f.name)
    if isinstance(f, L.Not):
        return z3.Not(_propositional(f.arg, atom))
    a, b = _propositional(f.left, atom), _propositional(f.right, atom)
    return {L.And: z3.And, L.Or: z3.Or, L.Implies: z3.Implies, L.Iff: lambda x, y: x == y}[type(f)](a, b)


@settings(max_examples=300, deadline=None, derandomize=True, database=None)
@given(_formulas(), st.integers(1, 4), st.data())
def test_every_lasso_that_satisfies_a_formula_satisfies_its_prefix_encoding(f, length, data):
    loop = data.draw(st.integers(0, length - 1))
    values = [{a.name: data.draw(st.booleans()) for a in ATOMS} for _ in range(length)]
    lasso = Lasso(length, loop)
    n = data.draw(st.integers(1, 6))
    if not holds(f, lasso, lambda a, i: values[i][a.name]):
        return
    at = lambda p: p if p < length else loop + (p - loop) % (length - loop)  # noqa: E731
    fresh = iter(range(10 ** 6))

    def beyond(h):  # some position after the prefix: any valuation of the atoms
        k = next(fresh)
        return _propositional(h, lambda name: z3.Bool(f"{name}#later{k}"))

    for later in (beyond, None):
        s = z3.Solver()
        s.add(encode_prefix(f, n, lambda a, p: z3.BoolVal(values[at(p)][a.name]), later))
        assert s.check() == z3.sat, f"{f} holds on {lasso} {values}, but its prefix of {n} positions is called impossible"


# An iff is possible after the prefix also where neither side is: here
# X(F lit <=> F(lit & not lit)) is X G not lit, which a trace that never sees
# lit meets.  The property test above draws any valuation for a position after
# the prefix, where both sides of such an iff are possible separately, so only
# a theory whose later states cannot meet one side tells the two cases apart.
@pytest.mark.parametrize("k", [1, 2, 3])
def test_an_iff_of_two_unmet_eventualities_leaves_the_prefix_possible(tmp_path, k):
    from tr_proofs.kernel.rules import Failure, inconsistent_prefix
    from tr_proofs.kernel.theory import KernelTheory

    theory = load_theory(str(_write(tmp_path, PROGRAM + "assume (s) system: X(F lit <=> F (lit & not lit))\n")))
    result = inconsistent_prefix(KernelTheory.load(theory), k)
    assert isinstance(result, Failure), f"a prefix of {k} states called impossible: {result}"
