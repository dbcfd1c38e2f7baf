"""merge (encode/parametric.py) joins solutions with equal bindings only where
the runtime's first solution stays what Evaluator._first_solution reads from
the list: solutions without percept facts are in Prolog order, so only
neighbours are joined there."""

from __future__ import annotations

import os

import z3

from tr_proofs.encode.parametric import ListEvaluator, merge, percept_stores, symbolic_calls
from tr_proofs.encode.sorts import Sorts
from tr_proofs.encode.symbolic import Sol
from tr_proofs.lang import ast as A
from tr_proofs.logic.theory import load_theory
from tr_proofs.runtime.solve import Solver
from tr_proofs.runtime.store import BeliefStore

DATA = os.path.join(os.path.dirname(__file__), "..", "soundness", "data")
a, b, c = z3.Bools("a b c")


def _tags(sols):
    return [s.bindings["X"].name for s in sols]


def test_solutions_without_facts_keep_their_prolog_order():
    sols = [Sol(a, {"X": A.Atom("ta")}), Sol(b, {"X": A.Atom("tb")}), Sol(c, {"X": A.Atom("ta")})]
    assert _tags(merge(sols)) == ["ta", "tb", "ta"]


def test_neighbours_with_equal_bindings_are_one_solution():
    sols = [Sol(a, {"X": A.Atom("ta")}), Sol(b, {"X": A.Atom("ta")}), Sol(c, {"X": A.Atom("tb")})]
    out = merge(sols)
    assert _tags(out) == ["ta", "tb"]
    assert z3.is_true(z3.simplify(out[0].constraint == z3.Or(a, b)))


def test_solutions_with_facts_are_joined_and_keep_both_facts():
    f1, f2, f3 = ("on", (A.Atom("x"),)), ("on", (A.Atom("y"),)), ("on", (A.Atom("z"),))
    sols = [Sol(a, {"X": A.Atom("ta")}, (f1,)), Sol(b, {"X": A.Atom("tb")}, (f2,)), Sol(c, {"X": A.Atom("ta")}, (f3,))]
    out = merge(sols)
    assert _tags(out) == ["ta", "tb"]
    assert out[0].support == (f1, f3)


def test_once_over_a_relation_has_the_runtimes_first_solution_for_every_list():
    # r gives ta, tb, ta for a list headed by b2: the runtime's first is tb
    theory = load_theory(os.path.join(DATA, "adv_s4_once_order.tr"))
    program = theory.program
    sorts = Sorts(program)
    ev = ListEvaluator(program, sorts)
    (ps,) = percept_stores(program, sorts, 1)
    guard = program.procedures["p"].definition.rules[1].guard
    solver = Solver(program)
    for sc in symbolic_calls(program, sorts, "p", 2):
        held = z3.Or([s.constraint for s in ev.solve(guard, ps, sc.params, keep=frozenset({"L"}))] or [z3.BoolVal(False)])
        for values in _assignments(sc, sorts):
            lst = A.ListTerm(tuple(values))
            expect = solver.first(guard, BeliefStore(program, []), {"L": lst}) is not None
            pairs = [(x, sorts.const(v, t)) for (x, t), v in zip(sc.constants, values)]
            got = z3.is_true(z3.simplify(z3.substitute(held, *pairs) if pairs else held))
            assert got == expect, (lst, got, expect)


def _assignments(sc, sorts):
    import itertools

    domains = [sorts.info(t).values for _x, t in sc.constants]
    return itertools.product(*domains)
