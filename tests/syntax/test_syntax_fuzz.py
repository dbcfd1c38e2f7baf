"""Mutated real programs: the front end either reads them or says where it
stopped (an InputError whose diagnostics have a line and a column), never
anything else."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import corpus_files
from tr_proofs.diagnostics import InputError
from tr_proofs.syntax.parser import parse_formula, parse_program, parse_theory_text

DATA = Path(__file__).resolve().parent.parent / "data"
SAMPLES = [p for p in corpus_files()] + [DATA / "example1_verbatim.qlg", DATA / "syntax_tour.tr"]
TEXTS = {p.name: p.read_text(encoding="utf-8") for p in SAMPLES}

# Pieces a slip of the keyboard inserts: brackets, operators, arrows, keywords.
INSERTS = ["(", ")", "[", "]", "{", "}", "|", "||", "&", "~>", "∼>", "->", "<=", "::", ",", ";", ":", ".",
           "=", "'", '"', "%", "/*", "-", "#", "not ", "exists ", "forall ", "G", "X", "U ", " ", "\n", "?-",
           "commit_while", "min_time", "++", "~+>", ">>>", "<<<", ",..", "0.5", "1e9", "∧", "⊢", "\x00"]


@st.composite
def mutations(draw):
    """(sample name, mutated text): one to three edits of a corpus file near
    one place (so that the edits interact)."""
    name = draw(st.sampled_from(sorted(TEXTS)))
    text = TEXTS[name]
    centre = draw(st.integers(0, max(0, len(text) - 1)))
    for _ in range(draw(st.integers(1, 3))):
        pos = min(len(text), max(0, centre + draw(st.integers(-40, 40))))
        kind = draw(st.sampled_from(["delete", "duplicate", "swap", "insert", "insert"]))
        width = draw(st.integers(1, 12))
        if kind == "delete":
            text = text[:pos] + text[pos + width:]
        elif kind == "duplicate":
            text = text[:pos] + text[pos:pos + width] + text[pos:]
        elif kind == "swap" and pos + 1 < len(text):
            text = text[:pos] + text[pos + 1] + text[pos] + text[pos + 2:]
        else:
            text = text[:pos] + draw(st.sampled_from(INSERTS)) + text[pos:]
    return name, text


def read(name: str, text: str):
    if name.endswith(".tr"):
        return parse_theory_text(text, name)
    return parse_program(text, name)


def assert_reads_or_points(name: str, text: str):
    try:
        read(name, text)
    except InputError as exc:
        assert exc.diagnostics, "an InputError without a diagnostic"
        lines = text.splitlines() or [""]
        for d in exc.diagnostics:
            assert d.span is not None, f"no position in: {d.message}"
            assert 1 <= d.span.line <= len(lines) + 1, d.render()
            assert d.span.column >= 1, d.render()
            rendered = d.render()
            assert rendered.startswith(f"{name}:{d.span.line}:{d.span.column}: error: "), rendered
            assert "__ANON" not in rendered and "Token(" not in rendered, rendered


@pytest.mark.slow
@pytest.mark.skipif(not corpus_files(), reason="the QuLog example corpus is not on this machine")
@given(mutations())
@settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
def test_mutated_corpus_text_reads_or_is_pointed_at(sample):
    name, text = sample
    assert_reads_or_points(name, text)


@pytest.mark.slow
@given(st.sampled_from(sorted(TEXTS)), st.integers(0, 10**6))
@settings(max_examples=40, deadline=None)
def test_truncated_files_are_pointed_at(name, cut):
    text = TEXTS[name]
    assert_reads_or_points(name, text[: cut % (len(text) + 1)])


@pytest.mark.slow
@given(st.text(alphabet="abXG(){}[]|&~>-:;,.=' \"\n%0123456789∼⊢", max_size=60))
@settings(max_examples=150, deadline=None)
def test_random_text_reads_or_is_pointed_at(text):
    assert_reads_or_points("noise.qlg", text)
    assert_reads_or_points("noise.tr", text)
    try:
        parse_formula(text, "noise")
    except InputError as exc:
        assert all(d.span is not None for d in exc.diagnostics)
