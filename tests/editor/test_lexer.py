"""The Pygments lexers (tr_proofs/editor/lexer.py): every corpus and project
file lexes with no error token, the keywords are the grammar's, and the
entry points pyproject.toml declares find the lexers by alias."""

from __future__ import annotations

import importlib.metadata
import tomllib
from pathlib import Path

import pytest
from pygments.token import Error, Keyword, Name, Operator

from tr_proofs.editor.lexer import TeleoRLexer, TrProofLexer, grammar_literals

REPO = Path(__file__).resolve().parents[2]
CORPUS = Path("/work/shared/corpus/qulog-examples")

FILES = sorted(CORPUS.glob("*.qlg")) + sorted((REPO / "theories").glob("*.tr")) + sorted((REPO / "proofs").glob("*.trp")) \
    + sorted((REPO / "tests" / "data").glob("*.[tq]*"))


def lexer_for(path: Path):
    return TrProofLexer() if path.suffix == ".trp" else TeleoRLexer()


def test_there_are_files_to_lex():
    assert any(p.suffix == ".trp" for p in FILES) and any(p.suffix == ".tr" for p in FILES)
    if CORPUS.is_dir():
        assert any(p.suffix == ".qlg" for p in FILES)


@pytest.mark.parametrize("path", FILES, ids=lambda p: p.name)
def test_every_file_lexes_without_an_error_token(path):
    text = path.read_text(encoding="utf-8")
    tokens = list(lexer_for(path).get_tokens_unprocessed(text))
    errors = [(text.count("\n", 0, i) + 1, v) for i, tok, v in tokens if tok is Error]
    assert errors == []
    assert "".join(v for _, _, v in tokens) == text


def test_a_character_outside_the_language_is_an_error_token():
    tokens = [(tok, v) for _, tok, v in TeleoRLexer().get_tokens_unprocessed("tel f() `x")]
    assert (Error, "`") in tokens


def test_the_literals_are_the_ones_lark_compiles():
    from lark.load_grammar import load_grammar

    from tr_proofs.syntax.parser import grammar_text

    text = grammar_text() + "\n" + grammar_text("proof.lark")
    grammar, _ = load_grammar(text, "<grammar>", None, False)
    terminals, _, _ = grammar.compile(["program", "theory", "proof_script"], set())
    compiled = {t.pattern.value for t in terminals if t.pattern.type == "str"}
    assert grammar_literals(("teleor.lark", "proof.lark")) == compiled


def _kind(lexer, word):
    [(tok, value)] = [(t, v) for _, t, v in lexer.get_tokens_unprocessed(word) if v.strip()]
    assert value == word
    return tok


@pytest.mark.parametrize("extra,lexer", [("", TeleoRLexer()), ("proof.lark", TrProofLexer())], ids=["tr", "trp"])
def test_every_reserved_word_is_highlighted_as_a_keyword(extra, lexer):
    from tr_proofs.syntax.parser import reserved_words

    for word in reserved_words(extra):
        assert _kind(lexer, word) in Keyword or _kind(lexer, word) in Operator.Word, word


def test_a_proof_keyword_is_a_name_in_a_program():
    assert _kind(TrProofLexer(), "obtain") in Keyword
    assert _kind(TeleoRLexer(), "obtain") is Name
    assert _kind(TeleoRLexer(), "tel_percept") in Keyword


def test_a_new_grammar_keyword_is_picked_up(monkeypatch, tmp_path):
    import tr_proofs.editor.lexer as lexer_module

    real = lexer_module.grammar_literals
    monkeypatch.setattr(lexer_module, "grammar_literals", lambda names: real(names) | {"frobnicate"})
    lexer_module._rules.cache_clear()
    try:
        assert _kind(TeleoRLexer(), "frobnicate") in Keyword
    finally:
        monkeypatch.undo()
        lexer_module._rules.cache_clear()
    assert _kind(TeleoRLexer(), "frobnicate") is Name


def declared_entry_points():
    data = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    return data["project"]["entry-points"]["pygments.lexers"]


def test_the_entry_points_are_declared_and_found_by_alias(monkeypatch):
    import pygments.lexers
    import pygments.plugin

    declared = declared_entry_points()
    points = [importlib.metadata.EntryPoint(name, value, "pygments.lexers") for name, value in declared.items()]
    assert {p.load() for p in points} == {TeleoRLexer, TrProofLexer}
    # as an installed package would offer them (pip install -e . writes these into its metadata)
    monkeypatch.setattr(pygments.plugin, "iter_entry_points",
                        lambda group: points if group == "pygments.lexers" else [])
    monkeypatch.setattr(pygments.lexers, "find_plugin_lexers",
                        lambda: (p.load() for p in points))
    assert isinstance(pygments.lexers.get_lexer_by_name("tr"), TeleoRLexer)
    assert isinstance(pygments.lexers.get_lexer_by_name("qlg"), TeleoRLexer)
    assert isinstance(pygments.lexers.get_lexer_by_name("trp"), TrProofLexer)
    assert isinstance(pygments.lexers.get_lexer_for_filename("x.trp"), TrProofLexer)


def test_highlighting_a_script_to_html():
    from pygments import highlight
    from pygments.formatters import HtmlFormatter

    html = highlight((REPO / "proofs" / "turn_regression.trp").read_text(encoding="utf-8"), TrProofLexer(), HtmlFormatter())
    assert '<span class="k">theorem</span>' in html and '<span class="err">' not in html
