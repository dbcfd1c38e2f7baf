"""Files in the user's cache directory that only ever save work.

Three things a process would otherwise rebuild at every start are kept
there: the parser (:mod:`tr_proofs.syntax.tables`), its lexers' compiled
regular expressions (:mod:`tr_proofs.syntax.patterns`) and the code
``dataclasses`` generates for the syntax trees' classes
(:mod:`tr_proofs.lang.classcode`).  All use the file layout of this module:

* the directory is ``$TR_PROOFS_CACHE_DIR``, else ``$XDG_CACHE_HOME/tr-proofs``,
  else ``~/.cache/tr-proofs`` (read from the environment at each call);
* a file opens with three lines, its format, its key and the SHA-256 of the
  payload after them (:func:`checksum`), all re-checked before the payload
  is used, so a truncated, corrupt or foreign file (also one renamed under
  another key) is never used: :func:`read_checked` gives ``None`` and the
  caller rebuilds;
* a file must belong to this user (its payload is a pickle or marshalled
  code), else it is ignored;
* a file is written to a temporary file and renamed into place, so a parallel
  process reads the old file or the new one, never half of one; a directory
  that cannot be made or written (a read-only home, a full disk) only means
  the work is done again next time: caching is never a reason to fail.
"""

from __future__ import annotations

import hashlib
import marshal
import os
from typing import Optional


def cache_dir() -> str:
    """Where the files are kept."""
    explicit = os.environ.get("TR_PROOFS_CACHE_DIR")
    if explicit:
        return explicit
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "tr-proofs")


def checksum(payload: bytes) -> bytes:
    """The checksum line of a file whose payload is ``payload``."""
    return hashlib.sha256(payload).hexdigest().encode("ascii")


def read_checked(path: str, fmt: bytes, key: str) -> Optional[bytes]:
    """The payload of the file at ``path`` when its format is ``fmt``, its key
    ``key``, its checksum right and its owner this user; else ``None``."""
    try:
        with open(path, "rb") as fh:
            getuid = getattr(os, "getuid", None)  # POSIX only
            if getuid is not None and os.fstat(fh.fileno()).st_uid != getuid():
                return None
            data = fh.read()
    except OSError:
        return None
    parts = data.split(b"\n", 3)
    if len(parts) != 4:
        return None
    payload = parts[3]
    if parts[:3] != [fmt, key.encode("ascii"), checksum(payload)]:
        return None
    return payload


def read_pickled(path: str, fmt: bytes, key: str):
    """The unpickled payload of the file at ``path`` (checked as by
    :func:`read_checked`), or ``None`` when there is none or it does not load
    (a payload that passed its checksum yet does not unpickle: rebuilt)."""
    payload = read_checked(path, fmt, key)
    if payload is None:
        return None
    import pickle  # only the caches that hold pickles load it

    try:
        return pickle.loads(payload)
    except Exception:
        return None


def read_table(path: str, fmt: bytes, key: str) -> dict:
    """The marshalled dict of the file at ``path`` (checked as by
    :func:`read_checked`), or an empty one when there is none or the payload
    is not a marshalled dict."""
    payload = read_checked(path, fmt, key)
    if payload is None:
        return {}
    try:
        table = marshal.loads(payload)
    except (ValueError, EOFError, TypeError):
        return {}
    return table if isinstance(table, dict) else {}


def write_checked(path: str, fmt: bytes, key: str, payload: bytes) -> None:
    """Write ``payload`` under its header to ``path``, atomically, or not at all."""
    import tempfile  # only a process that builds something writes

    data = b"\n".join([fmt, key.encode("ascii"), checksum(payload), payload])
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
        pass  # an unwritable cache: the caller keeps what it built
    finally:
        if tmp is not None and os.path.lexists(tmp):
            try:
                os.unlink(tmp)
            except OSError:
                pass


def prune(directory: str, prefix: str, keep: int) -> None:
    """Remove the least recently used (by modification time) of the files
    ``PREFIX*.bin`` in ``directory`` past the ``keep`` newest."""
    try:
        names = [n for n in os.listdir(directory) if n.startswith(prefix) and n.endswith(".bin")]
    except OSError:
        return
    if len(names) <= keep:
        return
    dated = []
    for name in names:
        full = os.path.join(directory, name)
        try:
            dated.append((os.stat(full).st_mtime_ns, full))
        except OSError:
            continue
    dated.sort()
    for _, full in dated[: len(dated) - keep]:
        try:
            os.unlink(full)
        except OSError:
            pass
