"""Numeric percept arguments compared only with constants get exact representatives."""

from __future__ import annotations

from fractions import Fraction

from hypothesis import given, settings, strategies as st

from tr_proofs.encode.intervals import numeric_regions, representatives
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.syntax.parser import parse_theory_text

from conftest import CORPUS


def load(text: str):
    return theory_from_modules("<intervals>", [parse_theory_text(text, "<intervals>")])


COMPARED = """
def dir ::= left | right
percept seen(num, dir)
durative go(num)
tel main()
main() {
    seen(D, left) & D =< 0.5 ~> go(1)
    seen(_, right) ~> go(2)
    true ~> ()
}
env e : bool
task main()
"""


def test_a_value_only_compared_with_constants_gets_one_representative_per_region():
    theory = load(COMPARED)
    regions = numeric_regions(theory.program)
    assert [r.value for r in regions[("seen", 0)]] == [Fraction(0), Fraction(1, 2), Fraction(1)]
    enc = TheoryEncoding(theory)
    assert enc.restrictions == []  # exact: nothing bounded


def test_a_value_that_flows_into_an_action_keeps_the_bounded_slots():
    theory = load(COMPARED.replace("~> go(1)", "~> go(D)"))
    assert ("seen", 0) not in numeric_regions(theory.program)
    assert any("fact slots" in r for r in TheoryEncoding(theory).restrictions)


def test_a_value_compared_with_a_variable_or_another_fact_keeps_the_slots():
    theory = load(COMPARED.replace("seen(D, left) & D =< 0.5", "seen(D, left) & seen(E, right) & D < E"))
    assert ("seen", 0) not in numeric_regions(theory.program)


def test_a_value_a_formula_quantifies_keeps_the_slots():
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.syntax.parser import parse_formula

    theory = load(COMPARED)
    f = resolve_property(theory, parse_formula("G(forall V: num. bel seen(V, left) => V < 3)"))
    assert ("seen", 0) not in numeric_regions(theory.program, [f])


@settings(max_examples=200, deadline=None)
@given(st.lists(st.fractions(min_value=-20, max_value=20, max_denominator=8), max_size=4, unique=True),
       st.fractions(min_value=-40, max_value=40, max_denominator=16), st.sampled_from(["num", "int", "nat"]))
def test_every_value_has_a_representative_that_compares_alike(cs, v, type_name):
    if type_name != "num":
        v = Fraction(v.numerator // v.denominator)
    if type_name == "nat":
        v = abs(v)
    reps = representatives(sorted(cs), type_name)
    sig = tuple((v > c) - (v < c) for c in sorted(cs))
    assert any(tuple((r.value > c) - (r.value < c) for c in sorted(cs)) == sig for r in reps)
    assert all(r.value.denominator == 1 for r in reps) or type_name == "num"


def test_the_corpus_introduction_is_encoded_exactly():
    if CORPUS is None:
        import pytest

        pytest.skip("no corpus")
    from tr_proofs.logic.theory import load_theory
    from tr_proofs.syntax.parser import parse_term

    theory = load_theory(str(CORPUS / "introduction__tr_eg.qlg"))
    enc = TheoryEncoding(theory, parse_term("get_hold_of_object()"))
    assert enc.restrictions == []
