"""parse(print(x)) == x, up to source spans: generated programs, theories and
formulas, every corpus file, and the paper's Example 1 as printed."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings

import strategies as S
from conftest import PAPER, corpus_files
from tr_proofs.lang.printer import print_condition, print_formula, print_module, print_term
from tr_proofs.syntax.parser import parse_formula, parse_module_file, parse_program, parse_term, parse_theory_text

DATA = Path(__file__).resolve().parent.parent / "data"
EXAMPLE1 = DATA / "example1_verbatim.qlg"

QUICK = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])


def reparse_program(items):
    text = print_module(items)
    return text, parse_program(text, "<printed>").items


def assert_round_trip(items, reparsed, text):
    if reparsed != items:
        for i, (a, b) in enumerate(zip(items, reparsed)):
            assert a == b, f"item {i} changed when printed as\n{text}"
        assert len(items) == len(reparsed), f"{len(items)} items became {len(reparsed)} when printed as\n{text}"


@given(S.programs())
@QUICK
def test_generated_programs_round_trip(items):
    text, reparsed = reparse_program(items)
    assert_round_trip(items, reparsed, text)


@given(S.theories())
@QUICK
def test_generated_theories_round_trip(items):
    text = print_module(items)
    assert_round_trip(items, parse_theory_text(text, "<printed>").items, text)


@given(S.formulas(primed=True, entails=True))
@settings(max_examples=100, deadline=None)
def test_generated_formulas_round_trip(f):
    text = print_formula(f)
    assert parse_formula(text) == f, text


@given(S.formulas(primed=True, entails=True))
@settings(max_examples=60, deadline=None)
def test_unicode_formulas_round_trip(f):
    text = print_formula(f, unicode=True)
    assert parse_formula(text) == f, text


@given(S.formulas(primed=True, resolved=True))
@settings(max_examples=60, deadline=None)
def test_resolved_formulas_print_as_source(f):
    # after resolution env reads are EnvRefs; they print as plain names again
    reparsed = parse_formula(print_formula(f))
    assert print_formula(reparsed) == print_formula(f)


@given(S.terms(max_leaves=8))
@settings(max_examples=150, deadline=None)
def test_generated_terms_round_trip(t):
    text = print_term(t)
    assert parse_term(text) == t, text


@given(S.expressions())
@settings(max_examples=200, deadline=None)
def test_operator_expressions_round_trip(t):
    # nested operators of every precedence level: associativity and brackets
    text = print_term(t)
    assert parse_term(text) == t, text


@given(S.conditions())
@QUICK
def test_generated_conditions_round_trip(c):
    text = print_condition(c)
    (rule,) = parse_program(f"r <= {text}").items
    assert rule.body == c, text


@pytest.mark.parametrize("path", corpus_files(), ids=lambda p: p.name)
def test_corpus_file_round_trips(path):
    module = parse_module_file(str(path))
    text, reparsed = reparse_program(module.items)
    assert_round_trip(module.items, reparsed, text)


def test_corpus_is_present():
    if not corpus_files():
        pytest.skip("the QuLog example corpus is not on this machine; set TR_PROOFS_CORPUS")
    assert len(corpus_files()) >= 26


def test_example1_fixture_is_the_papers_text():
    if PAPER is None:
        pytest.skip("the paper's text is not on this machine")
    lines = PAPER.read_text(encoding="utf-8").splitlines(keepends=True)
    assert EXAMPLE1.read_text(encoding="utf-8") == "".join(lines[109:128])


def test_example1_verbatim_round_trips():
    module = parse_module_file(str(EXAMPLE1))
    text, reparsed = reparse_program(module.items)
    assert_round_trip(module.items, reparsed, text)
    assert "def thing ::= bottle | drop | ..." in text
    assert "see(Th, _, Dir) ~> move(Fs), turn(Dir, Ts)" in text


def test_printing_is_stable():
    # printing the reparsed text gives the same text again
    module = parse_module_file(str(EXAMPLE1))
    text = print_module(module.items)
    assert print_module(parse_program(text).items) == text
