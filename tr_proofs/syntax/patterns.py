"""The contextual lexer's regular expressions, compiled once per Python, not
once per process.

lark's contextual lexer has a lexer per parser state, and the first time a
state is reached its lexer compiles one regular expression, the alternation
of every terminal the state accepts (and one more per keyword set a name
pattern must not swallow).  Python's ``re`` parses and compiles a pattern in
Python code: for the fifty-odd patterns a theory reaches that is a few
hundredths of a second in every process, more than the parse itself.

:class:`CompiledPatterns` stands in for the ``re`` module in those lexers
(lark takes the module to use as a parameter: ``regex`` or ``re``).  Its
``compile(pattern, flags)`` gives the object ``re.compile(pattern, flags)``
gives, but from the compiled form kept in a table on disk
(:mod:`tr_proofs.diskcache`, one file per grammar): the flags, the code and
the group names that ``re``'s compiler hands to ``_sre.compile``.  A pattern
missing from the table is compiled by ``re`` and added to it only when the
same compiler steps made again here give a pattern object equal to ``re``'s
own (same flags, same code, same groups); the table is written after the
parse that missed (:meth:`CompiledPatterns.flush`).  The key names this
Python (its version and ``_sre``'s magic number), so another Python, whose
``re`` may compile differently, misses it; any failure to use an entry falls
back to ``re.compile``.
"""

from __future__ import annotations

import hashlib
import marshal
import os
import re
import sys
import threading
from array import array
from typing import Optional

from ..diskcache import cache_dir, read_table, write_checked

try:  # CPython's regular-expression engine; without it every pattern is compiled by re
    import _sre
except ImportError:  # pragma: no cover - other Pythons
    _sre = None

#: bump when the payload's layout changes
FORMAT = b"tr-proofs-patterns 1"


class CompiledPatterns:
    """The ``re`` module as lark's lexers use it, its patterns' compiled form
    read from the table at ``path``."""

    def __init__(self, path: str, key: str):
        self.path, self.key = path, key
        self.table = _load(path, key)
        self.added: dict[tuple[str, int], tuple] = {}
        self.compiled = 0  # patterns re compiled in this process (0 when the table had them all)
        self._made: dict[tuple[str, int], re.Pattern] = {}
        self._matches: dict[tuple[str, str, int], Optional[re.Match]] = {}
        self._lock = threading.Lock()

    def compile(self, pattern, flags=0):
        key = (pattern, flags)
        made = self._made.get(key)
        if made is not None:
            return made
        flags = int(flags)
        entry = self.table.get(key) if isinstance(pattern, str) else None
        if entry is not None:
            made = _from_entry(pattern, entry)
        if made is None:
            made = re.compile(pattern, flags)
            self.compiled += 1
            entry = _entry_of(pattern, flags, made) if isinstance(pattern, str) else None
            if entry is not None:
                with self._lock:
                    self.added[(pattern, flags)] = entry  # flags as an int: marshal keeps no RegexFlag
        self._made[key] = made
        return made

    def match(self, pattern, string, flags=0):
        # lark asks, for every state's lexer, whether each keyword is also a
        # name (the same few hundred questions again and again): answered once
        key = (pattern, string, flags)
        try:
            return self._matches[key]
        except KeyError:
            found = self._matches[key] = self.compile(pattern, flags).match(string)
            return found

    def __getattr__(self, name):
        return getattr(re, name)  # error, escape, the flags: the module's own

    def flush(self) -> None:
        """Write the table when a pattern was added to it."""
        with self._lock:
            if not self.added:
                return
            table = dict(self.table)
            table.update(self.added)
            self.table, self.added = table, {}
        try:
            payload = marshal.dumps(table)
        except ValueError:
            return
        write_checked(self.path, FORMAT, self.key, payload)


def patterns_for(table_key: str) -> CompiledPatterns:
    """The compiled patterns of the grammar whose parser table has ``table_key``."""
    h = hashlib.sha256()
    magic = getattr(_sre, "MAGIC", None)
    for part in (FORMAT.decode(), table_key, sys.version, repr(magic), repr(getattr(_sre, "CODESIZE", None))):
        h.update(part.encode("utf-8"))
        h.update(b"\0")
    key = h.hexdigest()
    return CompiledPatterns(os.path.join(cache_dir(), f"patterns-{key}.bin"), key)


def _entry_of(pattern: str, flags: int, expected: re.Pattern) -> Optional[tuple]:
    """What ``re``'s compiler passes to ``_sre.compile`` for ``pattern``, made
    again here and kept only if it gives back ``expected``."""
    if _sre is None:
        return None
    try:
        from re import _compiler, _parser

        parsed = _parser.parse(pattern, flags)
        code = _compiler._code(parsed, flags)
        groupindex = dict(parsed.state.groupdict)
        indexgroup = [None] * parsed.state.groups
        for name, i in groupindex.items():
            indexgroup[i] = name
        entry = (flags | parsed.state.flags, array("I", code).tobytes(), parsed.state.groups - 1, groupindex,
                 tuple(indexgroup))
    except Exception:  # another re than the one this was written for: no entry, re compiles
        return None
    again = _from_entry(pattern, entry)
    if again is None or again != expected or again.groups != expected.groups or again.groupindex != expected.groupindex:
        return None
    return entry


def _from_entry(pattern: str, entry: tuple) -> Optional[re.Pattern]:
    try:
        final_flags, code, groups, groupindex, indexgroup = entry
        return _sre.compile(pattern, final_flags, array("I", code).tolist(), groups, groupindex, indexgroup)
    except Exception:  # a malformed entry: re compiles the pattern
        return None


def _load(path: str, key: str) -> dict:
    if _sre is None:
        return {}
    return {key: entry for key, entry in read_table(path, FORMAT, key).items()
            if isinstance(key, tuple) and len(key) == 2 and isinstance(key[0], str) and isinstance(key[1], int)
            and isinstance(entry, tuple) and len(entry) == 5}
