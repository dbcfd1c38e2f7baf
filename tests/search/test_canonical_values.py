"""A canonical counterexample's values come from the preference order (0,
then the theory's numbers and their negations, smallest magnitude first),
not from Z3's model, wherever such a value fits: a model's value depends on
what the process asked before."""

from __future__ import annotations

import gc
from fractions import Fraction

import z3

from tests.conftest import THEORIES
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import ast as A
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.search.canonical import canonical_lasso, theory_numbers
from tr_proofs.solver import SolverSettings
from tr_proofs.syntax.parser import parse_formula


def test_the_numbers_tried_are_signed_and_by_magnitude():
    theory = load_theory(str(THEORIES / "bottle_approach.tr"))
    numbers = theory_numbers(theory)
    assert numbers[0] == 0
    assert all(-x in numbers for x in numbers)
    assert [abs(x) for x in numbers] == sorted(abs(x) for x in numbers)
    assert all(numbers[i] > 0 for i in range(1, len(numbers), 2))
    assert theory_numbers(theory, limit=2) == [Fraction(0), Fraction(1, 2), Fraction(-1, 2)]


def test_a_value_below_zero_is_the_least_negated_theory_number_whatever_ran_before():
    # G(fwd_spd >= 0) fails where fwd_spd < 0: no positive number fits, and
    # -1/2 (the negation of the theory's 0.5) is the first that does
    theory = load_theory(str(THEORIES / "bottle_approach.tr"))
    prop = resolve_property(theory, parse_formula("G(fwd_spd >= 0)", "--ltl"))
    enc = KernelTheory.load(theory, theory.task, formulas=[prop]).encoding()
    seen = []
    for churn in (0, 20_000):
        junk = [z3.Int(f"junk{i}") + 1 for i in range(churn)]
        del junk
        gc.collect()
        found = canonical_lasso(enc, prop, 2, settings=SolverSettings(), numbers=theory_numbers(theory))
        assert found is not None
        seen.append(found.trace.states[0].env["fwd_spd"])
    assert seen == [A.Num(Fraction(-1, 2), False, "")] * 2, seen
