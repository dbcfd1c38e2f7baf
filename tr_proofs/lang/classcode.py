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

The other modules on the way of a command (the encoder, the checker, the
runtime, the program model: some seventy classes) use :func:`dataclass`
instead of ``dataclasses.dataclass``: the same decorator, with one table for
all of them (:class:`SharedClassCode`), keyed by module within it, read at
the first class and written when the process exits if a text was compiled or
a module used fewer texts than the table held for it (a changed class).
"""

from __future__ import annotations

import atexit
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
        return _decorate(self, self.table, self.used, cls, options)

    def save(self) -> None:
        """Write the table when this import compiled a text or left one unused."""
        if self.compiled == 0 and len(self.used) == len(self.table):
            return
        try:
            payload = marshal.dumps(self.used)
        except ValueError:
            return
        write_checked(self.path, FORMAT, self.key, payload)


class SharedClassCode:
    """The compiled dataclass methods of every module that decorates its
    classes with :func:`dataclass`: one file, ``{module: {text: code}}``."""

    def __init__(self, name: str = "tr_proofs: the modules using classcode.dataclass"):
        self.key = _key(name)
        self.path = os.path.join(cache_dir(), f"classcode-{self.key}.bin")
        self.table = {m: _codes(t) for m, t in read_table(self.path, FORMAT, self.key).items()
                      if isinstance(m, str) and isinstance(t, dict)}
        self.used: dict[str, dict[str, object]] = {}
        self.compiled = 0

    def dataclass(self, cls, options: dict):
        module = cls.__module__
        return _decorate(self, self.table.get(module, {}), self.used.setdefault(module, {}), cls, options)

    def stale(self) -> bool:
        """Whether the file should be written: a text was compiled, or a
        module used fewer texts than the table holds for it."""
        return self.compiled > 0 or any(len(texts) != len(self.table.get(m, {})) for m, texts in self.used.items())

    def save(self) -> None:
        """Write the table (the texts of the modules used in this process, the
        table's own for the others) when :meth:`stale`."""
        if not self.stale():
            return
        merged = dict(self.table)
        merged.update(self.used)
        try:
            payload = marshal.dumps(merged)
        except ValueError:
            return
        write_checked(self.path, FORMAT, self.key, payload)


_shared: "SharedClassCode | None" = None


def dataclass(cls=None, /, **options):
    """``dataclasses.dataclass(cls, **options)``, its methods' code looked up
    in the shared table (:class:`SharedClassCode`), which is written at exit."""
    global _shared
    if cls is None:
        return lambda c: dataclass(c, **options)
    with _lock:
        if _shared is None:
            _shared = SharedClassCode()
            atexit.register(_shared.save)
    return _shared.dataclass(cls, options)


def _decorate(owner, table: dict, used: dict, cls, options: dict):
    """``dataclasses.dataclass(cls, **options)`` while ``dataclasses``' ``exec``
    takes each text's code from ``table`` (compiling a missing one, counted in
    ``owner.compiled``) and records it in ``used``."""

    def lookup(source, globals=None, locals=None):
        if not isinstance(source, str):
            return builtins.exec(source, globals, locals)
        code = table.get(source)
        if code is None:
            code = compile(source, "<string>", "exec", dont_inherit=True)
            owner.compiled += 1
        used[source] = code
        return builtins.exec(code, globals, locals)

    with _lock:
        before = vars(dataclasses).get("exec", _ABSENT)
        dataclasses.exec = lookup  # type: ignore[attr-defined]
        try:
            return dataclasses.dataclass(cls, **options)
        finally:
            if before is _ABSENT:
                del dataclasses.exec  # type: ignore[attr-defined]
            else:
                dataclasses.exec = before  # type: ignore[attr-defined]


def _key(module: str) -> str:
    h = hashlib.sha256()
    for part in (FORMAT.decode(), module, sys.version, importlib.util.MAGIC_NUMBER.hex(), str(sys.flags.optimize)):
        h.update(part.encode("utf-8"))
        h.update(b"\0")
    return h.hexdigest()


def _load(path: str, key: str) -> dict:
    return _codes(read_table(path, FORMAT, key))


def _codes(table: dict) -> dict:
    """The entries of ``table`` that are a text and its code."""
    return {k: v for k, v in table.items() if isinstance(k, str) and type(v) is _CODE}


_CODE = type(compile("", "<string>", "exec"))
