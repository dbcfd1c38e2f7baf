"""Tracked solvers assert ``Implies(label, c)`` through Z3's C API
(tr_proofs/solver.py): the assertions must be the very terms the Python API
makes, a true constraint dropped unless asked to keep it, and anything that
is not a plain Boolean term of the solver's context handled as before."""

from __future__ import annotations

import z3

from tr_proofs.solver import SolverSettings, Tracked


def _reference(pairs):
    s = z3.Solver()
    lits = {}
    for label, c in pairs:
        lit = lits.setdefault(label, z3.Bool(f"label {label}"))
        s.add(z3.Implies(lit, c))
    return [a.sexpr() for a in s.assertions()]


def test_tracked_assertions_are_the_python_apis():
    x, p = z3.Real("x"), z3.Bool("p")
    pairs = [("(1)", x > 0), ("(2)", z3.Or(p, x < 3)), ("(1)", z3.Not(p)),
             ("(3)", z3.ForAll([x], z3.Implies(x > 1, x > 0)))]
    t = Tracked(SolverSettings())
    for label, c in pairs:
        t.track(label, c)
    assert [a.sexpr() for a in t.solver.assertions()] == _reference(pairs)
    assert list(t.literals) == ["(1)", "(2)", "(3)"]


def test_a_true_constraint_is_dropped_unless_kept():
    t = Tracked(SolverSettings())
    t.track("(1)", z3.BoolVal(True))
    assert len(t.solver.assertions()) == 0 and not t.literals
    t.track("(2)", z3.BoolVal(True), drop_true=False)
    assert [a.sexpr() for a in t.solver.assertions()] == _reference([("(2)", z3.BoolVal(True))])


def test_a_python_bool_is_coerced_as_before():
    t = Tracked(SolverSettings())
    t.track("(1)", False)
    assert [a.sexpr() for a in t.solver.assertions()] == _reference([("(1)", z3.BoolVal(False))])


def test_the_core_names_the_labels_of_fast_tracked_constraints():
    x = z3.Int("x")
    t = Tracked(SolverSettings())
    t.add(x >= 0)
    t.track("(low)", x < 2)
    t.track("(high)", x > 5)
    t.track("(free)", x != 7)
    v = t.check(list(t.literals.values()), 0.0)
    assert v.status == "unsat" and set(v.labels_used) <= {"(low)", "(high)", "(free)"}
    assert t.minimise(v.labels_used) == ["(low)", "(high)"]
