"""tr-prove: the command line.  Parse arguments, call the library, print, exit.

Each command lives in its own module under :mod:`tr_proofs.commands` with two
functions, ``add_arguments(parser)`` and ``run(args, out) -> int``; this module
only dispatches, so start-up imports nothing heavy (z3 and sympy load when a
command needs them).

Exit status: 0 everything asked holds; 1 something was refuted, failed or left
unknown (or the program failed while running); 2 bad input or usage; 130
interrupted by SIGINT (Ctrl-C), 143 by SIGTERM.
"""

from __future__ import annotations

import argparse
import atexit
import codecs
import importlib
import json
import os
import signal
import sys
import threading
from typing import Optional, Sequence

from .diagnostics import Diagnostic, InputError, RuntimeEvalError, TrProofsError, UnsupportedError

COMMANDS = {
    "check": ("replay a proof script, with a status per step", "check"),
    "explain": ("render a checked proof as a derivation a student can follow", "explain"),
    "goals": ("show the open goal and the hypotheses at a line of a proof script", "goals"),
    "lsp": ("the language server for editors (stdio): diagnostics, hover, go to definition", "lsp"),
    "lint": ("parse, type and mode check a program or theory and summarise it", "lint"),
    "simulate": ("run a program on a sequence of percept batches", "simulate"),
    "verify": ("prove or refute one LTL property of a theory", "verify"),
    "obligations": ("generate and discharge the per-rule proof obligations", "obligations"),
    "monitor": ("check a theory's assumptions against a logged run", "monitor"),
    "modular": ("prove a procedure's calling rules regress for every list parameter, from their callees' contracts", "modular"),
}

EXIT_OK, EXIT_FAILED, EXIT_USAGE = 0, 1, 2

#: the commands that run Z3 (and so need Z3's own Ctrl-C handling replaced)
SOLVING = {"check", "explain", "goals", "verify", "obligations", "modular"}

#: how long after a signal the run may take to stop on its own before it is ended
STOP_WITHIN = 1.5


class Interrupted(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived: the run stops and exits 128 + the signal."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum

    @property
    def status(self) -> int:
        return 128 + self.signum


def _interrupt_solver() -> None:
    z3 = sys.modules.get("z3")
    if z3 is not None:
        try:
            z3.main_ctx().interrupt()
        except Exception:  # the context may be gone at exit; nothing to interrupt then
            pass


def _stop_children() -> None:
    import multiprocessing

    children = multiprocessing.active_children()
    for child in children:
        child.terminate()
    for child in children:
        child.join(0.3)
        if child.is_alive():
            child.kill()


class SignalGuard:
    """SIGINT and SIGTERM during one run.  Z3 runs in C and Python runs a
    signal handler only between bytecodes, so a watcher thread reads the
    signal from Python's wakeup fd at once and interrupts Z3's context; the
    handler then raises :class:`Interrupted` in the main thread, whose
    ``finally`` blocks stop the process pool.  Z3's own SIGINT handling (which
    cancels one query and lets the run go on) is switched off.  Should the run
    not end within :data:`STOP_WITHIN` seconds, the watcher ends it: children
    first, then the process, with 130 (SIGINT) or 143 (SIGTERM)."""

    SIGNALS = (signal.SIGINT, signal.SIGTERM)

    def __init__(self, out: "Output", solving: bool):
        self.out = out
        self.solving = solving
        self.signum: Optional[int] = None
        self.finished = threading.Event()
        self.active = False

    def __enter__(self) -> "SignalGuard":
        if threading.current_thread() is not threading.main_thread():
            return self
        if self.solving:
            import z3  # the command imports it anyway; its Ctrl-C handler must be off before any query

            z3.set_param("ctrl_c", False)
        self.read_fd, self.write_fd = os.pipe()
        os.set_blocking(self.write_fd, False)
        self.old_handlers = {s: signal.getsignal(s) for s in self.SIGNALS}
        self.old_wakeup = signal.set_wakeup_fd(self.write_fd, warn_on_full_buffer=False)
        for s in self.SIGNALS:
            signal.signal(s, self._handler)
        self.active = True
        # the obligations pool forks its workers with this thread running (obligations/run.py)
        threading.Thread(target=self._watch, name="tr-prove-signals", daemon=True).start()
        return self

    def __exit__(self, *exc) -> None:
        self.finished.set()
        if not self.active:
            return
        for s, h in self.old_handlers.items():
            signal.signal(s, h if h is not None else signal.SIG_DFL)
        signal.set_wakeup_fd(self.old_wakeup)
        os.close(self.write_fd)

    def _handler(self, signum, frame) -> None:
        if self.signum is None:
            self.signum = signum
        _interrupt_solver()
        raise Interrupted(self.signum)

    def _watch(self) -> None:
        try:
            while True:
                data = os.read(self.read_fd, 64)
                if not data:
                    return
                caught = [b for b in data if b in self.SIGNALS]
                if caught and not self.finished.is_set():
                    if self.signum is None:
                        self.signum = caught[0]
                    _interrupt_solver()
                    if not self.finished.wait(STOP_WITHIN):
                        self._end_now()
        finally:
            os.close(self.read_fd)

    def _end_now(self) -> None:
        _stop_children()
        signum = self.signum or signal.SIGINT
        _report_interrupt(self.out, signum)
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        except Exception:
            pass
        os._exit(128 + signum)


def _report_interrupt(out: "Output", signum: int) -> None:
    name = signal.Signals(signum).name
    try:
        out.stderr.write(f"tr-prove: interrupted by {name}\n")
        if out.json_mode and not out.json_done:
            out.json({"error": "interrupted", "signal": name, "diagnostics": []})
        out.stdout.flush()
        out.stderr.flush()
    except (OSError, ValueError):
        pass


class UsageError(SystemExit):
    """Bad usage of the command line (exit 2), with argparse's message."""

    def __init__(self, message: str):
        super().__init__(EXIT_USAGE)
        self.message = message


class _Parser(argparse.ArgumentParser):
    """argparse that exits with status 2 and a one-line message on bad usage."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.print_usage(sys.stderr)
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        raise UsageError(f"{self.prog}: {message}")


class OutputUnwritable(Exception):
    """Standard output cannot be written (a full disk, a closed or broken
    stream): the environment's fault, not a bug, and not a verdict."""


#: ASCII for the notation's symbols, on a standard output that cannot show them
_ASCII = {"¬": "not ", "∧": "&", "∨": "or", "⇒": "=>", "⇔": "<=>", "∀": "forall ", "∃": "exists ", "⊢": "|-",
          "⊨": "|=", "′": "'", "≥": ">=", "≤": "=<", "≠": "\\=", "↺": "(loop)", "—": "--", "…": "...", "ε": "e",
          "β": "b", "τ": "t", "∎": "QED", "→": "->", "×": "x"}


def _ascii_fallback(exc: UnicodeError):
    if not isinstance(exc, UnicodeEncodeError):
        raise exc
    bad = exc.object[exc.start:exc.end]
    return "".join(_ASCII.get(c, "?") for c in bad), exc.end


codecs.register_error("tr-prove-ascii", _ascii_fallback)


def _can_encode(stream, text: str) -> bool:
    encoding = getattr(stream, "encoding", None) or "utf-8"
    try:
        text.encode(encoding)
        return True
    except (UnicodeEncodeError, LookupError):
        return False


class _Stream:
    """A text stream as commands use it (``write``, ``flush``, ``isatty``):
    a character the stream's encoding lacks is written in ASCII notation,
    and a failed write is :class:`OutputUnwritable`."""

    def __init__(self, stream):
        self.stream = stream
        self.encoding = getattr(stream, "encoding", None) or "utf-8"

    def write(self, text: str) -> int:
        if not _can_encode(self.stream, text):
            text = text.encode(self.encoding, errors="tr-prove-ascii").decode(self.encoding)
        try:
            return self.stream.write(text)
        except BrokenPipeError:
            raise
        except (OSError, ValueError) as exc:
            raise OutputUnwritable(getattr(exc, "strerror", None) or str(exc)) from None

    def flush(self) -> None:
        try:
            self.stream.flush()
        except BrokenPipeError:
            raise
        except (OSError, ValueError) as exc:
            raise OutputUnwritable(getattr(exc, "strerror", None) or str(exc)) from None

    def isatty(self) -> bool:
        try:
            return self.stream.isatty()
        except (OSError, ValueError):
            return False

    def fileno(self) -> int:
        return self.stream.fileno()


class Output:
    """Where a command writes: stdout for results (or one JSON document), stderr
    for diagnostics.  Passed explicitly; no module-level state."""

    def __init__(self, json_mode: bool, stdout=None, stderr=None):
        self.json_mode = json_mode
        self.json_done = False  # the one JSON document is written (an interrupt adds none)
        self.stdout = _Stream(stdout or sys.stdout)
        self.stderr = _Stream(stderr or sys.stderr or _Discard())

    def print(self, text: str = "") -> None:
        if not self.json_mode:
            self.stdout.write(text + "\n")

    def json(self, data) -> None:
        text = json.dumps(data, indent=2, ensure_ascii=False)
        if not _can_encode(self.stdout.stream, text):
            text = json.dumps(data, indent=2, ensure_ascii=True)  # the same document in \\u escapes
        self.stdout.write(text + "\n")
        self.json_done = True

    def write_json_text(self, text: str) -> None:
        """A piece of a JSON document written as it is made (``simulate --json``);
        on a stream that cannot encode it, with ``\\u`` escapes, as :meth:`json`."""
        if not _can_encode(self.stdout.stream, text):
            text = "".join(c if ord(c) < 128 else json.dumps(c)[1:-1] for c in text)
        self.stdout.write(text)

    def diagnostic(self, d: Diagnostic) -> None:
        self.stderr.write(d.render() + "\n")

    @property
    def is_terminal(self) -> bool:
        return hasattr(self.stdout, "isatty") and self.stdout.isatty() and not self.json_mode


class _Discard:
    """Where diagnostics go when standard error is closed."""

    encoding = "utf-8"

    def write(self, text: str) -> int:
        return len(text)

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False


def build_parser(only: Optional[str] = None) -> argparse.ArgumentParser:
    """The command line's parser.  With ``only``, only that command's module
    is imported to add its arguments; every other command keeps its name and
    help line, all that ``--help`` and a wrong command's error show."""
    parser = _Parser(
        prog="tr-prove",
        description="tr-proofs: a proof assistant for TeleoR robot programs. "
        "`tr-prove FILE.trp` is `tr-prove check FILE.trp`.",
    )
    from . import __version__

    parser.add_argument("--version", action="version", version=f"tr-proofs {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name, (help_text, module) in COMMANDS.items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        p.add_argument("--json", action="store_true", help="print one JSON document on stdout and nothing else there")
        mod = _command_module(module) if only is None or name == only else None
        if mod is not None:
            mod.add_arguments(p)
    return parser


def _command_module(name: str):
    try:
        return importlib.import_module(f".commands.{name}", __package__)
    except ModuleNotFoundError as exc:
        if exc.name and exc.name.endswith(f"commands.{name}"):
            return None
        raise


def main(argv: Optional[Sequence[str]] = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv and argv[0].endswith(".trp") and not argv[0].startswith("-"):
        argv = ["check"] + argv
    if sys.stdout is None:
        # started with standard output closed (`>&-`): nowhere to put a result
        if sys.stderr is not None:
            sys.stderr.write("tr-prove: error: standard output is closed; there is nowhere to write the result\n")
        return EXIT_USAGE
    from .cache import replay_command  # an unchanged `check` run, before anything heavy is loaded

    replayed = replay_command(argv, Output("--json" in argv))
    if replayed is not None:
        return replayed
    # the command is the first word that is not an option (the top level has no option with a value)
    parser = build_parser(only=next((a for a in argv if not a.startswith("-")), ""))
    wants_json = "--json" in argv
    try:
        args = parser.parse_args(argv)
    except UsageError as exc:
        if wants_json:
            Output(True).json({"error": "usage", "diagnostics": [{"severity": "error", "message": exc.message}]})
        return EXIT_USAGE
    except SystemExit as exc:
        return int(exc.code or 0) if not isinstance(exc.code, str) else EXIT_USAGE
    if not args.command:
        parser.print_help()
        return EXIT_USAGE
    out = Output(getattr(args, "json", False))
    mod = _command_module(COMMANDS[args.command][1])
    if mod is None:
        sys.stderr.write(f"tr-prove: error: the {args.command} command is not available in this version\n")
        return EXIT_USAGE
    guard = SignalGuard(out, args.command in SOLVING)
    try:
        with guard:
            status = _run(mod, args, out, guard)
            out.stdout.flush()
            return status
    except OutputUnwritable as exc:
        _quiet_stdout()
        out.stderr.write(f"tr-prove: error: cannot write the result to standard output: {exc}\n")
        return EXIT_USAGE
    except BrokenPipeError:
        _quiet_stdout()
        return EXIT_FAILED
    except Interrupted as exc:
        _report_interrupt(out, exc.signum)
        return exc.status
    except KeyboardInterrupt:
        _report_interrupt(out, guard.signum or signal.SIGINT)
        return 128 + (guard.signum or signal.SIGINT)


def _quiet_stdout() -> None:
    """After a failed write, send what is still buffered to /dev/null, so that
    the interpreter's last flush at exit does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _run(mod, args, out: "Output", guard: SignalGuard) -> int:
    try:
        return int(mod.run(args, out))
    except InputError as exc:
        _report(out, exc.diagnostics, "input")
        return EXIT_USAGE
    except UnsupportedError as exc:
        _report(out, [exc.diagnostic()], "unsupported")
        return EXIT_USAGE
    except RuntimeEvalError as exc:
        _report(out, [exc.diagnostic()], "runtime")
        return EXIT_FAILED
    except (BrokenPipeError, OutputUnwritable, Interrupted):
        raise
    except Exception as exc:
        # After SIGINT or SIGTERM, whatever the run raised is the interrupt's:
        # the handler's Interrupted may come back wrapped (ctypes turns one
        # raised while it converts a foreign call's argument into an
        # ArgumentError) or as what it broke (Z3's "canceled").
        if guard.signum is not None:
            raise Interrupted(guard.signum) from exc
        if isinstance(exc, TrProofsError):
            _report(out, [Diagnostic("error", f"internal error: {exc}")], "internal")
            return EXIT_FAILED
        import os
        import traceback

        if os.environ.get("TR_PROOFS_DEBUG"):
            traceback.print_exc()
        where = traceback.extract_tb(exc.__traceback__)[-1] if exc.__traceback__ else None
        at = f" (at {os.path.basename(where.filename)}:{where.lineno})" if where else ""
        _report(out, [Diagnostic("error", f"internal error: {type(exc).__name__}: {exc}{at}; "
                                 "this is a bug in tr-proofs: set TR_PROOFS_DEBUG=1 for the traceback")], "internal")
        return EXIT_FAILED


def _report(out: Output, diagnostics: list[Diagnostic], kind: str) -> None:
    for d in diagnostics:
        out.diagnostic(d)
    if out.json_mode:
        out.json({"error": kind, "diagnostics": [d.to_json() for d in diagnostics]})


def console(argv: Optional[Sequence[str]] = None) -> None:
    """The ``tr-prove`` process (the console script and ``python -m
    tr_proofs.cli``): :func:`main`, then out of the interpreter at once.

    An ordinary exit tears the interpreter down object by object: every Z3
    term of the run (a ctypes call each), Z3's context, the syntax trees;
    some tens of milliseconds of every run (about 15% of the CPU time of the
    paper's proof checked cold), none of which changes anything printed or
    written: every output file is closed by then (tr_proofs/files.py).  So
    the exit handlers run (the class-code table's save, lang/classcode.py,
    and any a tool such as coverage registered), the standard streams are
    flushed, and the process ends with :func:`os._exit`.  Whenever that is
    not plainly safe, the ordinary exit: a thread that is not a daemon still
    running (the interpreter would wait for it), a stream that fails to
    flush (the interpreter reports it), a profiler or tracer on (``python -m
    cProfile -m tr_proofs.cli``: it reports after the run), no
    ``atexit._run_exitfuncs``.  ``main`` called in a process (the tests, an
    editor) exits nothing."""
    status = main(argv)
    run_exit_handlers = getattr(atexit, "_run_exitfuncs", None)
    if (run_exit_handlers is None or sys.getprofile() is not None or sys.gettrace() is not None
            or any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread())):
        raise SystemExit(status)
    if not _flushed():
        raise SystemExit(status)
    run_exit_handlers()  # they may write too
    if not _flushed():
        raise SystemExit(status)
    os._exit(status)


def _flushed() -> bool:
    """Whether standard output and error flushed without an error."""
    try:
        for stream in (sys.stdout, sys.stderr):
            if stream is not None:
                stream.flush()
    except (OSError, ValueError):
        return False
    return True


if __name__ == "__main__":
    console()
