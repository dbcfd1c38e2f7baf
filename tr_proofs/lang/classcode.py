"""The methods ``dataclasses`` writes for the syntax trees' classes, compiled
once per Python, not once per process.

``@dataclass(frozen=True)`` makes a class's ``__init__``, ``__repr__``,
``__eq__``, ``__hash__``, ``__setattr__`` and ``__delattr__`` by writing
their source text and running it with ``exec``.  For the hundred classes of
:mod:`.ast` and :mod:`.formula` compiling those six hundred texts is most of
their import time, about a tenth of a second in every ``tr-prove`` process.

:class:`ClassCode` gives a module a ``dataclass`` decorator that is
``dataclasses.dataclass`` itself, except that while it runs, the ``exec`` that
``dataclasses`` calls finds the code object compiled from exactly that text in
a table kept on disk (:mod:`tr_proofs.diskcache`, one file per module), and
compiles only a text it has not seen.  The classes are the classes
``dataclasses`` makes: a text is the key of its code, and a code object is
what ``exec`` would compile from it (``compile(text, "<string>", "exec")``
with no inherited ``__future__`` flags, as ``dataclasses`` itself has none).
The table's key names this Python (its version, its bytecode's magic number
and its optimisation level), so another Python misses it; a text that is
missing (a changed class) is compiled and the table rewritten with the texts
the module used, which also drops those no class asks for any more.

While the decorator runs, ``dataclasses.exec`` is this module's function
(behind a lock, and restored after); a ``dataclasses`` that stopped calling
``exec`` by that name would only make every class compile its methods again.
"""

from __future__ import annotations

import builtins
import dataclasses
import hashlib
import importlib.util
import marshal
import os
import sys
import threading

from ..diskcache import cache_dir, read_table, write_checked

#: bump when the payload's layout changes
FORMAT = b"tr-proofs-classcode 1"

_lock = threading.RLock()
_ABSENT = object()


class ClassCode:
    """The compiled dataclass methods of one module's classes.

    Make one at the top of the module, decorate its classes with
    :meth:`dataclass`, and call :meth:`save` at its end."""

    def __init__(self, module: str):
        self.module = module
        self.key = _key(module)
        self.path = os.path.join(cache_dir(), f"classcode-{self.key}.bin")
        self.table = _load(self.path, self.key)
        self.used: dict[str, object] = {}
        self.compiled = 0  # texts compiled in this process (0 when the table had them all)

    def dataclass(self, cls=None, /, **options):
        """``dataclasses.dataclass(cls, **options)``, its methods' code looked up."""
        if cls is None:
            return lambda c: self.dataclass(c, **options)
        with _lock:
            before = vars(dataclasses).get("exec", _ABSENT)
            dataclasses.exec = self._exec  # type: ignore[attr-defined]
            try:
                return dataclasses.dataclass(cls, **options)
            finally:
                if before is _ABSENT:
                    del dataclasses.exec  # type: ignore[attr-defined]
                else:
                    dataclasses.exec = before  # type: ignore[attr-defined]

    def _exec(self, source, globals=None, locals=None):
        if not isinstance(source, str):
            return builtins.exec(source, globals, locals)
        code = self.table.get(source)
        if code is None:
            code = compile(source, "<string>", "exec", dont_inherit=True)
            self.compiled += 1
        self.used[source] = code
        return builtins.exec(code, globals, locals)

    def save(self) -> None:
        """Write the table when this import compiled a text or left one unused."""
        if self.compiled == 0 and len(self.used) == len(self.table):
            return
        try:
            payload = marshal.dumps(self.used)
        except ValueError:
            return
        write_checked(self.path, FORMAT, self.key, payload)


def _key(module: str) -> str:
    h = hashlib.sha256()
    for part in (FORMAT.decode(), module, sys.version, importlib.util.MAGIC_NUMBER.hex(), str(sys.flags.optimize)):
        h.update(part.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()


def _load(path: str, key: str) -> dict:
    table = read_table(path, FORMAT, key)
    return {k: v for k, v in table.items() if isinstance(k, str) and type(v) is _CODE}


_CODE = type(compile("", "<string>", "exec"))
