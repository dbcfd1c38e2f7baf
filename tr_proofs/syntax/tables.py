"""LALR tables built once per grammar, not once per process.

Building teleor.lark's tables takes lark most of a second; loading them back
takes a few hundredths.  :func:`lalr_parser` keeps each grammar's tables in the
user's cache directory (``$XDG_CACHE_HOME/tr-proofs``, else
``~/.cache/tr-proofs``; ``$TR_PROOFS_CACHE_DIR`` overrides both), one file per
grammar, named by its key.

A cached table is used only when it is exactly what building would give:

* the key is the SHA-256 of the grammar text, the Lark options, lark's version,
  Python's version and this file's format number, so a changed grammar, a
  different lark or Python simply miss (a new key, a new file);
* the file opens with its format, its key and the SHA-256 of its payload, all
  re-checked before lark unpickles the payload, so a truncated, corrupt or
  foreign file (also one renamed under another key) is rebuilt, never used;
* the file must belong to this user (it is a pickle), else it is ignored.

A table is written to a temporary file and renamed into place, so a parallel
process reads the old file or the new one, never half of one.  When the
directory cannot be made or written (a read-only home, a full disk), the
tables are built in memory as before: caching is never a reason to fail.
"""

from __future__ import annotations

import hashlib
import io
import os
import sys
import tempfile
from typing import Optional

from lark import Lark, __version__ as LARK_VERSION

#: bump when the file layout below changes
FORMAT = b"tr-proofs-lalr 1"


def cache_dir() -> str:
    """Where the tables are kept (read from the environment at each call)."""
    explicit = os.environ.get("TR_PROOFS_CACHE_DIR")
    if explicit:
        return explicit
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "tr-proofs")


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
    """``Lark(grammar, parser="lalr", **options)``, its tables read from the
    cache when a valid file is there, else built and (if possible) saved."""
    options = dict(options, parser="lalr")
    key = table_key(grammar, options)
    path = os.path.join(cache_dir(), f"lalr-{key}.bin")
    cached = _read(path, key)
    if cached is not None:
        return cached
    parser = Lark(grammar, cache=False, **options)
    _save(path, key, parser)
    return parser


def _read(path: str, key: str) -> Optional[Lark]:
    try:
        with open(path, "rb") as fh:
            getuid = getattr(os, "getuid", None)  # POSIX only
            if getuid is not None and os.fstat(fh.fileno()).st_uid != getuid():
                return None
            data = fh.read()
    except OSError:
        return None
    header, payload = _split(data)
    if header != [FORMAT, key.encode("ascii"), hashlib.sha256(payload).hexdigest().encode("ascii")]:
        return None
    try:
        return Lark.load(io.BytesIO(payload))
    except Exception:  # a payload that passed its checksum yet does not load: rebuild
        return None


def _split(data: bytes) -> tuple[list[bytes], bytes]:
    parts = data.split(b"\n", 3)
    if len(parts) != 4:
        return [], b""
    return parts[:3], parts[3]


def _save(path: str, key: str, parser: Lark) -> None:
    buffer = io.BytesIO()
    parser.save(buffer)
    payload = buffer.getvalue()
    data = b"\n".join([FORMAT, key.encode("ascii"), hashlib.sha256(payload).hexdigest().encode("ascii"), payload])
    directory = os.path.dirname(path)
    tmp = None
    try:
        os.makedirs(directory, mode=0o700, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=directory)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.replace(tmp, path)
        tmp = None
    except OSError:
        pass  # an unwritable cache: this process keeps the tables it built
    finally:
        if tmp is not None and os.path.lexists(tmp):
            try:
                os.unlink(tmp)
            except OSError:
                pass
