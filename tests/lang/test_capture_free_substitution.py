"""substitute_condition_capture_free (lang/formula.py): a bound variable that
a replacement term uses is renamed, never captured."""

from __future__ import annotations

import pytest

from tr_proofs.diagnostics import UnsupportedError
from tr_proofs.lang import ast as A
from tr_proofs.lang.formula import substitute_condition_capture_free as subst
from tr_proofs.lang.printer import print_condition
from tr_proofs.syntax.parser import parse_formula, parse_term


def cond(text: str) -> A.Condition:
    return parse_formula(f"bel ({text})").query


def show(text: str, **values: str) -> str:
    return print_condition(subst(cond(text), {k: parse_term(v) for k, v in values.items()}))


def test_a_forall_variable_used_by_the_replacement_is_renamed():
    # ast.substitute_condition gives forall W (on(W, W) => W = b2) here
    assert show("forall W (on(W, X) => W = b2)", X="W") == "forall W1 (on(W1, W) => W1 = b2)"
    assert print_condition(A.substitute_condition(cond("forall W (on(W, X) => W = b2)"), {"X": A.Var("W")})) \
        == "forall W (on(W, W) => W = b2)"


def test_an_exists_variable_used_inside_a_structure_is_renamed_and_fresh():
    # W1 is taken by the condition itself, so the fresh name is W2
    assert show("(exists W on(W, X)) & W1 = b1", X="f(W)") == "(exists W2 on(W2, f(W))) & W1 = b1"


def test_without_a_clash_nothing_is_renamed_and_bound_names_are_not_replaced():
    assert show("forall W (on(W, X) => W = b2)", X="b3") == "forall W (on(W, b3) => W = b2)"
    assert show("exists X on(X, Y)", X="b1", Y="b2") == "(exists X on(X, b2))"


def test_nested_binders_of_one_name_are_both_renamed_consistently():
    out = show("forall W (on(W, X) => not exists W on(X, W))", X="W")
    assert out == "forall W1 (on(W1, W) => not exists W1 on(W, W1))"


def test_a_condition_it_cannot_substitute_into_is_refused():
    n_of = A.NOf(parse_term("2"), ("X",), cond("on(X, Y)"))
    with pytest.raises(UnsupportedError):
        subst(n_of, {"Y": parse_term("b1")})
