"""Parsed files kept on disk: a file whose text has not changed is not parsed again.

Parsing a theory or a proof script costs a process most of a tenth of a
second: loading the parser's tables (:mod:`.tables`), building the lexers of
the states it reaches, the parse and the tree transformation.  The syntax
tree is a pure function of the file's text, its path (spans name it), the
start symbol, the grammar and the code that builds the tree, so
:func:`cached` keeps the tree it built, pickled, in the user's cache
directory (:func:`tr_proofs.diskcache.cache_dir`) and gives it back when all
of those are the same again.

A kept tree is used only when it is exactly what parsing would give:

* the entry's key is the SHA-256 of the text, the path, the start symbol and
  the *code fingerprint* (:func:`code_fingerprint`): the bytes of every
  grammar file and of every module whose code decides the tree (the parser,
  the syntax trees' classes, the proof-script transformer, the diagnostics'
  spans), lark's version and Python's; a changed file or changed code simply
  misses;
* the file's header (format, key, checksum of the payload) and owner are
  re-checked before the payload is unpickled
  (:func:`~tr_proofs.diskcache.read_checked`), so a truncated, corrupt, stale
  or foreign entry is rebuilt, never used; so is a payload that passes the
  checks and still does not load, or loads as something other than the kind
  of tree asked for.

Only a parse that succeeds is kept: a file with a syntax error is parsed
every time, so its diagnostic is lark's, as before.  A tree is only syntax:
every verdict is still the kernel's, checked again in each process (the
proof cache, :mod:`tr_proofs.cache`, is the only store of verdicts, and it
is not this).  ``TR_PROOFS_NO_CACHE`` turns off that proof cache, not this
one, as it does not turn off the parser's tables.

Entries are named by the path and the fingerprint, so a file edited and parsed
again replaces its entry; at most :data:`MAX_ENTRIES` are kept (the least
recently used are removed when a new one is written).  When the directory
cannot be made or written the tree is simply built again next time.
"""

from __future__ import annotations

import functools
import hashlib
import os
import pickle
import sys
from typing import Callable, TypeVar

from ..diskcache import cache_dir, prune, read_pickled, write_checked
from ..lang import ast as A
from .sources import read_module_source

#: bump when the payload's layout changes
FORMAT = b"tr-proofs-ast 1"

#: the most entries kept; past it the least recently used are removed
MAX_ENTRIES = 256

#: the package's files whose bytes decide a syntax tree, relative to the
#: package directory: a directory stands for its ``.py`` and ``.lark`` files
FINGERPRINTED = ("__init__.py", "syntax", "lang", "diagnostics.py", os.path.join("proof", "__init__.py"),
                 os.path.join("proof", "script.py"), os.path.join("proof", "script_syntax.py"),
                 os.path.join("proof", "script_tree.py"))

_PACKAGE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

T = TypeVar("T")


def fingerprinted_files() -> list[str]:
    """The absolute paths of the files :func:`code_fingerprint` reads, sorted."""
    out = []
    for name in FINGERPRINTED:
        path = os.path.join(_PACKAGE, name)
        if os.path.isdir(path):
            out.extend(os.path.join(path, f) for f in os.listdir(path) if f.endswith((".py", ".lark")))
        else:
            out.append(path)
    return sorted(out)


@functools.lru_cache(maxsize=None)
def code_fingerprint() -> str:
    """The SHA-256 of the code that builds syntax trees (see the module's
    docstring), read once per process."""
    h = hashlib.sha256()
    for part in (FORMAT.decode(), sys.version):
        h.update(part.encode("utf-8"))
        h.update(b"\0")
    h.update(_lark_identity())
    for path in fingerprinted_files():
        h.update(os.path.relpath(path, _PACKAGE).encode("utf-8"))
        h.update(b"\0")
        with open(path, "rb") as fh:
            h.update(hashlib.sha256(fh.read()).digest())
    return h.hexdigest()


def _lark_identity() -> bytes:
    """lark's version, without importing lark (a process whose trees are all
    kept never does): the bytes of its ``__init__.py``, which states it."""
    import importlib.util

    spec = importlib.util.find_spec("lark")
    origin = getattr(spec, "origin", None)
    if not origin:
        return b"lark: not found"
    with open(origin, "rb") as fh:
        return b"lark\0" + fh.read()


def entry_key(text: str, path: str, start: str) -> str:
    """The SHA-256 naming the tree of ``text`` (at ``path``) from ``start``."""
    h = hashlib.sha256()
    for part in (code_fingerprint(), start, path, text):
        h.update(part.encode("utf-8", errors="surrogatepass"))
        h.update(b"\0")
    return h.hexdigest()


def entry_path(text: str, path: str, start: str) -> str:
    """Where the entry of the file ``path`` parsed from ``start`` is kept: one
    entry per file (by its absolute path), so an edited file replaces its
    entry; a text with no file (a name such as ``<builtins>``) has one per text."""
    h = hashlib.sha256()
    named = path if path.startswith("<") else os.path.abspath(path)
    for part in (code_fingerprint(), start, path, named, text if path.startswith("<") else ""):
        h.update(part.encode("utf-8", errors="surrogatepass"))
        h.update(b"\0")
    return os.path.join(cache_dir(), f"ast-{h.hexdigest()}.bin")


def cached(text: str, path: str, start: str, kind: type, build: Callable[[], T]) -> T:
    """``build()``, the tree of ``text`` at ``path`` parsed from ``start``,
    or the same tree read back from the cache when a valid entry is there.
    ``kind`` is the class of the tree: an entry that loads as anything else
    is rebuilt."""
    key = entry_key(text, path, start)
    where = entry_path(text, path, start)
    tree = _read(where, key, kind)
    if tree is not None:
        return tree
    tree = build()
    _save(where, key, tree)
    return tree


def _read(where: str, key: str, kind: type):
    tree = read_pickled(where, FORMAT, key)
    if type(tree) is not kind:
        return None
    try:
        os.utime(where)  # recently used: kept when older entries are removed
    except OSError:
        pass
    return tree


def _save(where: str, key: str, tree) -> None:
    try:
        payload = pickle.dumps(tree, protocol=pickle.HIGHEST_PROTOCOL)
    except Exception:  # something in the tree does not pickle: no entry, the tree built serves
        return
    write_checked(where, FORMAT, key, payload)
    prune(os.path.dirname(where), "ast-", MAX_ENTRIES)


def parse_module_file(path: str) -> A.Module:
    """The tree of the ``.tr`` theory or ``.qlg`` program at ``path``: read
    back when the file is unchanged, else parsed (importing the parser, and
    lark, only then) and kept."""
    source, start = read_module_source(path)

    def build() -> A.Module:
        from .parser import module_of

        return module_of(source, start)

    return cached(source.text, path, start, A.Module, build)
