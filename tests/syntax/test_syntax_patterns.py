"""The lexers' regular expressions kept on disk (syntax/patterns.py): a
pattern read back is the pattern ``re.compile`` makes, a warm table compiles
nothing, the lexers tokenise exactly as with ``re`` itself (trees and errors),
and a corrupt table is ignored."""

from __future__ import annotations

import os
import re

import pytest
from lark.exceptions import UnexpectedInput

from tr_proofs import diskcache
from tr_proofs.syntax import parser as P
from tr_proofs.syntax import patterns, tables

OPTIONS = dict(lexer="contextual", start=list(P.START_SYMBOLS), propagate_positions=True, maybe_placeholders=False)

#: inputs that stop the lexer or the parser at different places
BAD = ["env x : num.\nrel r(X) <= X > > 1.\n", "task go(.\n", "def t ::= a | b\n£", "percept p(num), q(\n"]


@pytest.fixture(scope="module")
def tables_dir(tmp_path_factory):
    """One cache directory for the module: the parser is built once."""
    return tmp_path_factory.mktemp("tr-proofs")


@pytest.fixture
def cache(tables_dir, monkeypatch):
    """The module's cache directory, with no pattern table yet."""
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(tables_dir))
    for name in os.listdir(tables_dir):
        if name.startswith("patterns-"):
            os.unlink(tables_dir / name)
    return tables_dir


def with_plain_re(parser):
    """The same parser read again from its table, its lexers on ``re`` itself."""
    text = P.grammar_text()
    key = tables.table_key(text, dict(OPTIONS, parser="lalr"))
    fresh = tables._read(tables.table_path(text, dict(OPTIONS, parser="lalr")), key)
    lexer = fresh.parser.lexer
    assert all(x.re is re for x in list(lexer.lexers.values()) + [lexer.root_lexer])
    return fresh


def outcome(parser, text: str):
    try:
        return ("tree", P.run_parser(parser, text, "theory"))
    except UnexpectedInput as exc:
        return ("error", type(exc).__name__, exc.line, exc.column, sorted(getattr(exc, "expected", None) or []),
                sorted(getattr(exc, "allowed", None) or []), str(getattr(exc, "token", "")))


def test_patterns_read_back_are_re_s_own_and_a_warm_table_compiles_none(cache, bottle_theory_path):
    parser = tables.lalr_parser(P.grammar_text(), **OPTIONS)
    cold = tables.lexer_patterns(parser)
    assert cold is not None and cold.compiled == 0
    P.run_parser(parser, bottle_theory_path.read_text(), "theory")
    assert cold.compiled > 20 and not cold.added  # compiled, then written by run_parser
    warm = patterns.CompiledPatterns(cold.path, cold.key)
    assert set(warm.table) == set(cold._made)
    for (pattern, flags), made in cold._made.items():
        read = warm.compile(pattern, flags)
        assert read is not made and read == made == re.compile(pattern, flags)
        assert (read.groups, read.groupindex, read.flags) == (made.groups, made.groupindex, made.flags)
    assert warm.compiled == 0


def test_lexers_on_the_table_tokenise_as_re_does(cache, bottle_theory_path):
    parser = tables.lalr_parser(P.grammar_text(), **OPTIONS)
    plain = with_plain_re(parser)
    for text in [bottle_theory_path.read_text(), *BAD]:
        assert outcome(parser, text) == outcome(plain, text)
    again = tables.lalr_parser(P.grammar_text(), **OPTIONS)  # a second process: every pattern from the table
    for text in [bottle_theory_path.read_text(), *BAD]:
        assert outcome(again, text) == outcome(plain, text)
    assert tables.lexer_patterns(again).compiled == 0


@pytest.mark.parametrize("damage", ["truncate", "garbage", "bad-entry"])
def test_a_corrupt_table_is_ignored(cache, damage, bottle_theory_path):
    parser = tables.lalr_parser(P.grammar_text(), **OPTIONS)
    P.run_parser(parser, bottle_theory_path.read_text(), "theory")
    table = tables.lexer_patterns(parser)
    data = open(table.path, "rb").read()
    if damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "garbage":
        data = data[:-40] + bytes(40)
    else:  # a well-formed file whose entries do not make a pattern
        import marshal

        payload = marshal.dumps({key: (0, b"\x01\x02", 0, {}, ()) for key in table.table})
        data = b"\n".join([patterns.FORMAT, table.key.encode(), diskcache.checksum(payload), payload])
    with open(table.path, "wb") as fh:
        fh.write(data)
    again = patterns.CompiledPatterns(table.path, table.key)
    for (pattern, flags), made in table._made.items():
        assert again.compile(pattern, flags) == made
    assert again.compiled == len(table._made)
    assert os.path.exists(table.path)


def test_flags_given_as_re_flags_are_kept_too(cache):
    table = patterns.patterns_for("a-table-key")
    made = table.compile("(?P<A>ab+)|(?P<B>c)", re.IGNORECASE)
    table.flush()
    warm = patterns.patterns_for("a-table-key")
    assert warm.compile("(?P<A>ab+)|(?P<B>c)", re.IGNORECASE) == made == re.compile("(?P<A>ab+)|(?P<B>c)", re.I)
    assert warm.compiled == 0 and warm.match("(?P<A>ab+)|(?P<B>c)", "ABBx", re.I).group(0) == "ABB"
