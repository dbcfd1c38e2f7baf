"""Writing output files: a file is either complete or absent, and writing it
never harms what was there.

* An output that is one of the run's inputs is refused (``explain -o`` onto
  its own script would replace the proof with its derivation).
* A device or a FIFO is written through, never replaced by a regular file.
* A symlink is followed: its target is replaced and the link kept.  A file
  with several hard links is rewritten in place, so every link sees the new
  text.  Otherwise the text goes to a temporary file in the same directory and
  is renamed over the old one, which keeps the old file's mode; a new file
  gets the mode the umask gives (0666 less the umask), never 0600.
* An output directory (``--smt2``, ``--save-counterexamples``) is checked, and
  made if missing, before any work (:func:`prepare_output_dir`); files in it are
  created exclusively (:func:`create_new`), so parallel workers never overwrite
  each other's files.
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from typing import Iterable

from .diagnostics import Diagnostic, InputError


class OutputError(InputError):
    """An output that cannot be written where the user asked: exit 2."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:
        return False


def check_output(path: str, inputs: Iterable[str] = (), option: str = "--output") -> None:
    """Refuse, before any work, an output that is one of ``inputs`` or that
    cannot be written (a directory, a missing directory)."""
    for source in inputs:
        if source and _same_file(path, source):
            raise OutputError(Diagnostic("error", f"{option} {path}: is an input of this run ({source}); it would be overwritten",
                                         hint="write the output to another file"))
    if os.path.isdir(path):
        raise OutputError(Diagnostic("error", f"{option} {path}: is a directory"))
    parent = os.path.dirname(os.path.abspath(os.path.realpath(path)))
    if not os.path.isdir(parent):
        raise OutputError(Diagnostic("error", f"{option} {path}: the directory {parent} does not exist"))
    if not os.path.exists(path) and not os.access(parent, os.W_OK | os.X_OK):
        raise OutputError(Diagnostic("error", f"{option} {path}: cannot write in {parent}"))


def write_atomic(path: str, text: str) -> None:
    """Write ``text`` to ``path`` as the module docstring says: through a
    device or FIFO, into a symlink's target, in place for a hard-linked file,
    and otherwise by a temporary file and a rename that keeps the mode.  A
    write that fails (a full disk, a read-only place) is an :class:`OutputError`."""
    try:
        _write(path, text)
    except OSError as exc:
        raise OutputError(Diagnostic("error", f"{path}: cannot write: {exc.strerror or exc}")) from None


def _write(path: str, text: str) -> None:
    data = text.encode("utf-8")
    target = os.path.realpath(path)
    try:
        info = os.stat(target)
    except FileNotFoundError:
        info = None
    if info is not None and not stat.S_ISREG(info.st_mode):
        if stat.S_ISDIR(info.st_mode):
            raise OutputError(Diagnostic("error", f"{path}: is a directory"))
        _write_through(target, data)
        return
    if info is not None and info.st_nlink > 1:
        _write_through(target, data, truncate=True)
        return
    directory = os.path.dirname(target)
    if not os.path.isdir(directory):
        raise OutputError(Diagnostic("error", f"{path}: the directory {directory} does not exist"))
    fd, tmp = tempfile.mkstemp(prefix=".tmp-", dir=directory)
    try:
        os.fchmod(fd, stat.S_IMODE(info.st_mode) if info is not None else 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
        os.replace(tmp, target)
    except BaseException:
        if os.path.lexists(tmp):
            os.unlink(tmp)
        raise


def _write_through(path: str, data: bytes, truncate: bool = False) -> None:
    flags = os.O_WRONLY | (os.O_TRUNC if truncate else 0)
    fd = os.open(path, flags)
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
        fh.flush()


def prepare_output_dir(path: str, option: str) -> str:
    """Check, before any work, that ``path`` is a directory that files can be
    written in, making it (and its parents) if missing; anything else is an
    :class:`OutputError` naming ``option``."""
    if os.path.exists(path) and not os.path.isdir(path):
        raise OutputError(Diagnostic("error", f"{option} {path}: not a directory"))
    try:
        os.makedirs(path, exist_ok=True)
    except OSError as exc:
        raise OutputError(Diagnostic("error", f"{option} {path}: cannot make the directory: {exc.strerror}")) from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".probe-", dir=path)
    except OSError as exc:
        raise OutputError(Diagnostic("error", f"{option} {path}: cannot write in the directory: {exc.strerror}")) from None
    os.close(fd)
    os.unlink(probe)
    return path


def create_new(directory: str, stem: str, suffix: str, text: str) -> str:
    """Write ``text`` to a new file ``STEM-N.SUFFIX`` in ``directory``, N the
    first number whose file does not exist yet; the file is created
    exclusively (O_EXCL), so two processes never pick the same one."""
    data = text.encode("utf-8")
    mode = 0o666
    n = 1
    while True:
        path = os.path.join(directory, f"{stem}-{n}{suffix}")
        try:
            fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, mode)
        except FileExistsError:
            n += 1
            continue
        except OSError as exc:
            if exc.errno == errno.ENAMETOOLONG and len(stem) > 16:
                stem = stem[: len(stem) // 2]
                continue
            raise
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(data)
        except OSError as exc:
            os.unlink(path)
            raise OutputError(Diagnostic("error", f"{path}: cannot write: {exc.strerror or exc}")) from None
        return path
