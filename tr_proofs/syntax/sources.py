"""Reading source files, without the parser.

:func:`read_source` is the single place where tr-proofs reads a theory, a
program, a percept file or a proof script.  It lives apart from
:mod:`.parser` (which re-exports it) so that the cache of parsed files
(:mod:`.astcache`) can read a file and give back its known tree without
importing lark or the grammar.
"""

from __future__ import annotations

from ..diagnostics import Diagnostic, InputError, Source, Span

#: the grammar's start symbols (teleor.lark)
START_SYMBOLS = ("program", "theory", "formula_top", "term_top")


def _decode(path: str, data: bytes) -> Source:
    try:
        return Source(path, data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        line_start = before.rfind(b"\n") + 1
        col = len(data[line_start : exc.start].decode("utf-8", errors="replace")) + 1
        text = data.decode("utf-8", errors="replace")
        src = Source(path, text)
        raise InputError(Diagnostic("error", f"invalid UTF-8 (byte 0x{data[exc.start]:02x})", Span.point(src, line, col))) from None


#: The largest source file read (theories, programs, percept files, proof
#: scripts): a file past it is refused rather than read into memory.
MAX_SOURCE_BYTES = 16 * 1024 * 1024

#: The file names each kind of source file has.
SOURCE_SUFFIXES = {".tr": "a theory", ".qlg": "a program", ".trp": "a proof script", ".percepts": "a percept file"}


def read_source(path: str, kinds: tuple[str, ...] = ()) -> Source:
    """Read a file for parsing: the single place where tr-proofs reads a
    source file.  Only a regular file is read (a FIFO, a device, a directory is
    refused without blocking), at most :data:`MAX_SOURCE_BYTES`; a missing or
    unreadable file, a name without one of the suffixes ``kinds``, a byte order
    mark or invalid UTF-8 is an :class:`InputError` (exit 2), never a
    traceback.  Line ends ``\\r\\n`` and a lone ``\\r`` are read as ``\\n``."""
    import os
    import stat

    if os.path.isdir(path):
        raise InputError(Diagnostic("error", f"{path}: is a directory, not a file"))
    if kinds and not path.endswith(kinds):
        wanted = " or ".join(f"{SOURCE_SUFFIXES.get(k, 'a file')} ({k})" for k in kinds)
        raise InputError(Diagnostic("error", f"{path}: not a source file name: expected {wanted}",
                                    hint="name the file with its kind's suffix"))
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0) | getattr(os, "O_CLOEXEC", 0)
    try:
        fd = os.open(path, flags)
    except FileNotFoundError:
        raise InputError(Diagnostic("error", f"{path}: no such file")) from None
    except IsADirectoryError:
        raise InputError(Diagnostic("error", f"{path}: is a directory, not a file")) from None
    except OSError as exc:
        raise InputError(Diagnostic("error", f"{path}: cannot read: {exc.strerror}")) from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise InputError(Diagnostic("error", f"{path}: is a directory, not a file"))
        if not stat.S_ISREG(info.st_mode):
            kind = ("a FIFO" if stat.S_ISFIFO(info.st_mode) else "a device" if stat.S_ISCHR(info.st_mode) or stat.S_ISBLK(info.st_mode)
                    else "a socket" if stat.S_ISSOCK(info.st_mode) else "a special file")
            raise InputError(Diagnostic("error", f"{path}: is {kind}, not a regular file; only regular files are read"))
        if info.st_size > MAX_SOURCE_BYTES:
            raise InputError(_too_big(path))
        chunks, total = [], 0
        while True:
            try:
                chunk = os.read(fd, 1 << 20)
            except BlockingIOError:
                continue
            if not chunk:
                break
            total += len(chunk)
            if total > MAX_SOURCE_BYTES:
                raise InputError(_too_big(path))
            chunks.append(chunk)
    except OSError as exc:
        raise InputError(Diagnostic("error", f"{path}: cannot read: {exc.strerror}")) from None
    finally:
        os.close(fd)
    data = b"".join(chunks)
    if data.startswith(b"\xef\xbb\xbf"):
        src = Source(path, data[3:].decode("utf-8", errors="replace"))
        raise InputError(Diagnostic("error", "the file starts with a byte order mark (U+FEFF)", Span.point(src, 1, 1),
                                    "save it as UTF-8 without a BOM"))
    source = _decode(path, data)
    if "\r" in source.text:
        source = Source(path, source.text.replace("\r\n", "\n").replace("\r", "\n"))
    return source


def _too_big(path: str) -> Diagnostic:
    return Diagnostic("error", f"{path}: larger than {MAX_SOURCE_BYTES // (1024 * 1024)} MiB, the largest source file read")


def read_module_source(path: str) -> tuple[Source, str]:
    """A ``.qlg`` program or a ``.tr`` theory (which may also hold program
    items), read, and the start symbol it is parsed from; an empty file is an
    :class:`InputError`."""
    source = read_source(path, (".tr", ".qlg"))
    if not source.text.strip():
        raise InputError(Diagnostic("error", "the file is empty", Span.point(source, 1, 1)))
    return source, "theory" if path.endswith(".tr") else "program"
