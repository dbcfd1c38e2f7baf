"""LALR tables built once per grammar, not once per process.

Building teleor.lark's tables takes lark most of a second; loading them back
takes a few hundredths.  :func:`lalr_parser` keeps each grammar's parser in the
user's cache directory (:func:`tr_proofs.diskcache.cache_dir`), one file per
grammar, named by its key.

A cached parser is used only when it is exactly what building would give:

* the key is the SHA-256 of the grammar text, the Lark options, lark's version,
  Python's version and this file's format number, so a changed grammar, a
  different lark or Python simply miss (a new key, a new file);
* the file's header (format, key, checksum of the payload) and owner are
  re-checked before the payload is unpickled (:func:`~tr_proofs.diskcache.read_checked`),
  so a truncated, corrupt or foreign file (also one renamed under another key)
  is rebuilt, never used; so is a payload that passes the checks and still
  does not load.

The payload is the pickled state of the constructed parser, the attributes
``Lark.load`` would restore (its parse table, rules, terminals, tree-building
callbacks and the contextual lexer's per-state lexers, before any of them has
compiled a regular expression: :mod:`.patterns` compiles those): unpickling it
is several times faster than ``Lark.load``, which rebuilds all of those from
lark's own serialised form.  Two kinds of object are pickled by name, not by
value, so that loading gives back the very objects lark compares by identity:
modules (the lexer keeps the ``re`` module it uses) and the module-level
instances of lark's own classes (``action is Shift`` in the LALR parser).

When the directory cannot be made or written (a read-only home, a full disk),
the parser is built in memory as before: caching is never a reason to fail.
"""

from __future__ import annotations

import hashlib
import importlib
import io
import os
import pickle
import re
import sys
import types
from typing import Optional

from lark import Lark, __version__ as LARK_VERSION

from ..diskcache import cache_dir, read_pickled, write_checked
from .patterns import CompiledPatterns, patterns_for

#: bump when the payload's layout changes
FORMAT = b"tr-proofs-lalr 3"

#: the attributes of a Lark instance that are kept: those ``Lark.load`` restores
#: (not the grammar's text and trees, which only building uses)
KEPT = frozenset({"options", "rules", "source_path", "lexer_conf", "terminals", "_callbacks", "_parse_tree_builder",
                  "_terminals_dict", "parser"})

__all__ = ["FORMAT", "cache_dir", "lalr_parser", "lexer_patterns", "table_key", "table_path"]


def table_key(grammar: str, options: dict) -> str:
    """The SHA-256 naming the tables of ``grammar`` built with ``options``."""
    h = hashlib.sha256()
    for part in (FORMAT.decode(), grammar, repr(sorted(options.items())), LARK_VERSION, repr(sys.version_info[:2])):
        h.update(part.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()


def table_path(grammar: str, options: dict) -> str:
    return os.path.join(cache_dir(), f"lalr-{table_key(grammar, options)}.bin")


def lalr_parser(grammar: str, **options) -> Lark:
    """``Lark(grammar, parser="lalr", **options)``, read from the cache when
    a valid file is there, else built and (if possible) saved."""
    options = dict(options, parser="lalr")
    key = table_key(grammar, options)
    path = os.path.join(cache_dir(), f"lalr-{key}.bin")
    parser = _read(path, key)
    if parser is None:
        parser = Lark(grammar, cache=False, **options)
        _save(path, key, parser)
    _use_patterns(parser, patterns_for(key))
    return parser


def lexer_patterns(parser: Lark) -> Optional[CompiledPatterns]:
    """The compiled patterns of ``parser``'s lexers (patterns.py), if it has them;
    its parse's caller flushes them after a parse."""
    return vars(parser).get("_tr_patterns")


def _use_patterns(parser: Lark, patterns: CompiledPatterns) -> None:
    """Give every per-state lexer of the contextual lexer ``patterns`` for its
    ``re`` (lark's own lexers keep the module they compile with as ``.re``)."""
    lexer = getattr(parser.parser, "lexer", None)
    lexers = list(getattr(lexer, "lexers", {}).values()) + [getattr(lexer, "root_lexer", None)]
    lexers = [x for x in lexers if x is not None and getattr(x, "re", None) is re]
    if not lexers:
        return
    for x in lexers:
        x.re = patterns
    parser._tr_patterns = patterns


def _read(path: str, key: str) -> Optional[Lark]:
    state = read_pickled(path, FORMAT, key)  # None also when the payload does not load: rebuild
    if not isinstance(state, dict) or set(state) != KEPT:
        return None
    parser = Lark.__new__(Lark)
    parser.__dict__.update(state)
    return parser


def _save(path: str, key: str, parser: Lark) -> None:
    _share_actions(parser)
    buffer = io.BytesIO()
    state = {name: value for name, value in vars(parser).items() if name in KEPT}
    if len(state) != len(KEPT):
        return  # another lark's Lark: no cache, the built parser serves
    try:
        _Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(state)
    except Exception:  # something in this lark's objects does not pickle: no cache, the built parser serves
        return
    write_checked(path, FORMAT, key, buffer.getvalue())


def _share_actions(parser: Lark) -> None:
    """Make equal actions of the parse table one tuple: of its 24,000 entries
    (state, token) -> (action, argument), 1,400 actions are distinct, and a
    tuple pickled once is read back once (half the table's loading time)."""
    table = getattr(getattr(getattr(parser, "parser", None), "parser", None), "_parse_table", None)
    states = getattr(table, "states", None)
    if not isinstance(states, dict):
        return
    shared: dict = {}
    for actions in states.values():
        for token, action in actions.items():
            target = action[1] if type(action[1]) is int else id(action[1])  # a state, or the rule (by identity)
            actions[token] = shared.setdefault((action[0], target), action)


def _lark_singletons() -> dict[int, tuple[str, str]]:
    """id -> (module, name) of every module-level instance of a lark class
    (and every bare ``object()`` sentinel) in the lark modules loaded now."""
    named: dict[int, tuple[str, str]] = {}
    for module_name, module in list(sys.modules.items()):
        if module is None or not (module_name == "lark" or module_name.startswith("lark.")):
            continue
        for attr, value in list(vars(module).items()):
            kind = type(value)
            if kind is object or (kind.__module__.startswith("lark") and not isinstance(value, (type, types.FunctionType))):
                named.setdefault(id(value), (module_name, attr))
    return named


class _Pickler(pickle.Pickler):
    """Pickles modules and lark's module-level instances by name (as
    ``import_module(name)`` and ``getattr(module, name)``, each written once
    and referred to after that, so loading stays inside the C unpickler)."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._named = _lark_singletons()

    def reducer_override(self, obj):
        if isinstance(obj, types.ModuleType):
            return importlib.import_module, (obj.__name__,)
        where = self._named.get(id(obj))
        if where is not None:
            return getattr, (sys.modules[where[0]], where[1])
        return NotImplemented
