"""The kernel's kept solvers (kernel/oracle.py ``kept_solvers``): a theorem's
labels are a function of the question asked, never of what the process
decided before it.

A kept solver decides each query on exactly its own constraints, but the
unsat core it names can depend on the goals it decided earlier (the
adversarial review of session 5 found two minimal cores, (2) and (3), of one
query, a fresh solver naming one and a kept solver the other).  So solvers
are kept only inside one question (an obligation, a property, a theorem of a
script), and the labels cannot depend on --jobs, on the pool's order or on
the proof cache."""

from __future__ import annotations

from pathlib import Path

import z3

from tr_proofs.kernel import oracle
from tr_proofs.kernel.oracle import SolverQuery, SolverSettings, discharge, kept_solvers
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula
from tr_proofs.verify import verify_property

SETTINGS = SolverSettings(timeout=30)
x0, x1, x2, x3 = z3.Reals("x0 x1 x2 x3")
LABELLED = [("(0)", x2 <= x3), ("(1)", x0 >= 2), ("(2)", x1 >= 0), ("(3)", x2 >= -1), ("(4)", x3 < x1 - 1)]
# x2 > x1 and x2 < -1 contradict (2) alone and (3) alone: two minimal cores
CLAIM = z3.And(x2 > x1, x2 < -1)
EARLIER = (z3.And(x2 > x1, x1 < 0), z3.And(x1 > x2, x3 < -1))
TWO_STAGE = Path(__file__).resolve().parents[1] / "data" / "two_stage.tr"


def _query(goal) -> SolverQuery:
    q = SolverQuery("a claim over x0..x3")
    for label, c in LABELLED:
        q.add(label, c)
    q.goal.append(goal)
    return q


def _after_earlier():
    for earlier in EARLIER:
        assert discharge(_query(earlier), SETTINGS).unsat
    return discharge(_query(CLAIM), SETTINGS)


def test_outside_a_scope_every_query_has_a_fresh_solver():
    assert oracle._SHARED is None
    alone = discharge(_query(CLAIM), SETTINGS)
    assert alone.unsat
    assert _after_earlier().labels_used == alone.labels_used


def test_a_scope_keeps_solvers_and_gives_the_same_labels_for_the_same_questions():
    with kept_solvers():
        first = _after_earlier()
        kept = len(oracle._SHARED)
    with kept_solvers():
        again = _after_earlier()
    assert kept >= 1  # the background was kept: the scope is a real cache
    assert first.unsat and again.unsat
    assert again.labels_used == first.labels_used
    assert oracle._SHARED is None  # closed with its scope


def test_a_scope_inside_another_is_the_same_scope():
    with kept_solvers():
        outer = oracle._SHARED
        with kept_solvers():
            assert oracle._SHARED is outer
        assert oracle._SHARED is outer


def test_the_labels_of_a_property_do_not_depend_on_the_properties_verified_before_it():
    # the case the review saw: F bel done2() named (a0) besides its labels
    # when two other properties had been verified first in the process
    theory = load_theory(str(TWO_STAGE))
    prop = resolve_property(theory, parse_formula("F bel done2()", "<property>"))
    alone = verify_property(theory, prop, bound=3, settings=SETTINGS, vacuity=False)
    for other in ("G(active(main(), 2) => F not active(main(), 2))", "F bel done1()"):
        verify_property(theory, resolve_property(theory, parse_formula(other, "<property>")), bound=3,
                        settings=SETTINGS, vacuity=False)
    after = verify_property(theory, prop, bound=3, settings=SETTINGS, vacuity=False)
    assert alone.status == after.status
    assert alone.theorem is not None and after.theorem is not None
    assert sorted(after.theorem.labels) == sorted(alone.theorem.labels), (alone.theorem.labels, after.theorem.labels)
