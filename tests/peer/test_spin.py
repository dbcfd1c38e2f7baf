"""tr-prove's verdicts held against SPIN's on generated propositional theories
(tests/peer/propositional.py, translated by tests/peer/promela.py).

A proof where SPIN finds an accepting cycle, or a refutation where SPIN's
exhaustive search finds none, is a disagreement and fails.  A case whose SPIN
run fails (its LTL translation can be slow) is skipped with the reason.  Few
cases here (about 20 s); bench/bench_deciding.py runs 200 and prints the
table."""

from __future__ import annotations

import random

import pytest

import promela
from propositional import SHAPES, PropTheory, Rule, generate, property_of, show
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.solver import SolverSettings
from tr_proofs.syntax.parser import parse_formula, parse_theory_text
from tr_proofs.verify import verify_property

WHY = promela.available()
needs_spin = pytest.mark.skipif(WHY is not None, reason=f"the SPIN peer check needs spin and gcc: {WHY}")


def tr_prove(t: PropTheory, prop) -> str:
    theory = theory_from_modules("<generated>", [parse_theory_text(t.text(), "<generated>")])
    f = resolve_property(theory, parse_formula(show(prop), "<property>"))
    return verify_property(theory, f, bound=10, settings=SolverSettings(timeout=20), vacuity=False).status


def held_against_spin(t: PropTheory, prop) -> str:
    ours = tr_prove(t, prop)
    theirs = promela.check(t, prop, timeout=10)
    if theirs.verdict == "failed":
        pytest.skip(f"SPIN failed on {show(prop)}: {theirs.detail}")
    assert (ours, theirs.verdict) not in (("proved", "violated"), ("refuted", "holds")), \
        f"tr-prove {ours}, SPIN {theirs.verdict} on {show(prop)} of\n{t.text()}"
    return ours


@needs_spin
# seeds 1000..1004 and 1011 (one of each shape; on 1005 SPIN's LTL translation
# takes longer than the test's budget)
@pytest.mark.parametrize("seed", [1000, 1001, 1002, 1003, 1004, 1011])
def test_generated_verdicts_agree_with_spin(seed):
    rng = random.Random(seed)
    t = generate(rng)
    held_against_spin(t, property_of(rng, t, SHAPES[seed % len(SHAPES)]))


def _recurrence(physics: bool) -> PropTheory:
    """a0 is done exactly when p0 is seen, p0 exactly when e0 holds (e0 is not
    actuated: the frame keeps it from ε to ε′); with the
    physics assumption G F e0 it recurs, without it e0 may stay false."""
    t = PropTheory(["p0"], ["a0", "a1"], ["e0"], [],
                   {"main": [Rule([("p0", True)], ("a0",)), Rule([], ("a1",))]})
    t.sensors = [("s0", ("env", "e0", False), ("bel", "p0")), ("s1", ("not", ("env", "e0", False)), ("not", ("bel", "p0")))]
    if physics:
        t.physics = [("h0", ("G", ("F", ("env", "e0", False))))]
    return t


def test_verify_proves_a_recurrence_that_only_the_physics_fairness_gives():
    # before issue 11 this was unknown: no physics assumption of a progress
    # shape delivers it, k-induction does not apply to G F
    assert tr_prove(_recurrence(True), ("G", ("F", ("do", "a0")))) == "proved"
    assert tr_prove(_recurrence(False), ("G", ("F", ("do", "a0")))) == "refuted"


@needs_spin
def test_the_recurrence_agrees_with_spin():
    assert held_against_spin(_recurrence(True), ("G", ("F", ("do", "a0")))) == "proved"
    assert held_against_spin(_recurrence(False), ("G", ("F", ("do", "a0")))) == "refuted"
