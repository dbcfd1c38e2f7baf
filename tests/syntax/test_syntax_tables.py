"""The LALR tables kept on disk (syntax/tables.py): a valid file is read
instead of building; a stale, corrupt or foreign file is rebuilt, never used;
an unwritable cache directory only costs the build."""

from __future__ import annotations

import os

import pytest
from lark import Lark

from tr_proofs import diskcache
from tr_proofs.syntax import parser as P
from tr_proofs.syntax import tables

GRAMMAR = """
start: item+
item: NAME "=" NUMBER ";"
%import common.CNAME -> NAME
%import common.NUMBER
%import common.WS
%ignore WS
"""

#: the same language, with "=" spelled ":" -- a table built for it must not parse GRAMMAR's input
OTHER = GRAMMAR.replace('"="', '":"')

OPTIONS = dict(lexer="contextual", propagate_positions=True, maybe_placeholders=False)


class Counting(Lark):
    """Lark, counting how often tables are built (``Lark.load`` does not call __init__)."""

    built = 0

    def __init__(self, *args, **kwargs):
        type(self).built += 1
        super().__init__(*args, **kwargs)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(tmp_path / "tr-proofs"))
    monkeypatch.setattr(tables, "Lark", Counting)
    Counting.built = 0
    return tmp_path / "tr-proofs"


def builds(grammar: str = GRAMMAR) -> int:
    before = Counting.built
    parser = tables.lalr_parser(grammar, **OPTIONS)
    parser.parse("a = 1; b = 2;" if grammar == GRAMMAR else "a : 1;")
    return Counting.built - before


def test_tables_are_built_once_then_read_from_the_cache(cache):
    assert builds() == 1
    assert os.listdir(cache) == [os.path.basename(tables.table_path(GRAMMAR, dict(OPTIONS, parser="lalr")))]
    assert builds() == 0
    assert builds() == 0


def test_a_changed_grammar_misses_the_cache(cache):
    assert builds() == 1
    assert builds(OTHER) == 1
    assert len(os.listdir(cache)) == 2


def test_a_stale_table_under_the_new_key_is_rebuilt_never_used(cache):
    """The file of the old grammar copied to the new grammar's name (its
    checksum is right, its key is not): the new grammar's input still parses."""
    builds(OTHER)
    old = tables.table_path(OTHER, dict(OPTIONS, parser="lalr"))
    new = tables.table_path(GRAMMAR, dict(OPTIONS, parser="lalr"))
    os.replace(old, new)
    assert builds() == 1
    assert builds() == 0  # and the rebuilt table replaced the stale one


@pytest.mark.parametrize("damage", ["truncate", "flip", "garbage", "empty", "valid-checksum-bad-pickle"])
def test_a_corrupt_table_is_rebuilt_never_used(cache, damage):
    builds()
    path = tables.table_path(GRAMMAR, dict(OPTIONS, parser="lalr"))
    data = open(path, "rb").read()
    if damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "flip":
        data = data[:-100] + bytes([data[-100] ^ 0xFF]) + data[-99:]
    elif damage == "garbage":
        data = b"\x80\x04 not a table at all"
    elif damage == "empty":
        data = b""
    else:
        payload = b"\x80\x04\x95 this is not a pickle of lark's tables"
        key = tables.table_key(GRAMMAR, dict(OPTIONS, parser="lalr"))
        data = b"\n".join([tables.FORMAT, key.encode(), diskcache.checksum(payload), payload])
    with open(path, "wb") as fh:
        fh.write(data)
    assert builds() == 1
    assert builds() == 0


def test_an_unwritable_cache_directory_only_costs_the_build(tmp_path, monkeypatch):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(blocker / "tr-proofs"))
    monkeypatch.setattr(tables, "Lark", Counting)
    Counting.built = 0
    assert builds() == 1
    assert builds() == 1


def test_the_cache_directory_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv("TR_PROOFS_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert tables.cache_dir() == str(tmp_path / "tr-proofs")
    monkeypatch.delenv("XDG_CACHE_HOME")
    assert tables.cache_dir() == os.path.join(os.path.expanduser("~"), ".cache", "tr-proofs")


def test_teleor_tables_read_back_parse_exactly_as_built(cache, bottle_theory_path):
    """The real grammar: a parser read from the cache gives the same tree,
    terminals and parse table as the one just built."""
    text = P.grammar_text()
    opts = dict(OPTIONS, start=list(P.START_SYMBOLS))
    built = tables.lalr_parser(text, **opts)
    read = tables.lalr_parser(text, **opts)
    assert Counting.built == 1
    source = bottle_theory_path.read_text()
    assert read.parse(source, start="theory") == built.parse(source, start="theory")
    assert [t.name for t in read.terminals] == [t.name for t in built.terminals]
    table = lambda p: p.parser.parser.parser.parse_table  # noqa: E731
    assert table(read).states == table(built).states
    assert table(read).start_states == table(built).start_states
