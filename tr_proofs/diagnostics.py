"""Source positions and the diagnostics every layer reports through.

One exception root, :class:`TrProofsError`.  Bad input is an :class:`InputError`
carrying one or more :class:`Diagnostic` objects; the command line prints them as

    FILE:LINE:COL: error: message
        the source line
        ^~~~

and exits with status 2.  Nothing below the command line prints or exits.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Sequence


@dataclass(frozen=True, eq=False)
class Source:
    """A file's text, kept so that any span can show its line."""

    path: str
    text: str

    def line(self, number: int) -> str:
        lines = self.text.splitlines()
        if 1 <= number <= len(lines):
            return lines[number - 1]
        return ""


@dataclass(frozen=True)
class Span:
    """A region of a source file: 1-based lines and columns, end exclusive."""

    source: Source = field(compare=False, repr=False)
    line: int
    column: int
    end_line: int
    end_column: int

    @property
    def path(self) -> str:
        return self.source.path

    def __str__(self) -> str:
        return f"{self.source.path}:{self.line}:{self.column}"

    @staticmethod
    def point(source: Source, line: int, column: int) -> "Span":
        return Span(source, line, column, line, column + 1)

    def merge(self, other: "Span | None") -> "Span":
        if other is None or other.source is not self.source:
            return self
        start = min((self.line, self.column), (other.line, other.column))
        end = max((self.end_line, self.end_column), (other.end_line, other.end_column))
        return Span(self.source, start[0], start[1], end[0], end[1])


@dataclass(frozen=True)
class Diagnostic:
    severity: str  # "error" | "warning" | "note"
    message: str
    span: Span | None = None
    hint: str | None = None

    def render(self) -> str:
        where = f"{self.span}: " if self.span is not None else ""
        out = [f"{where}{self.severity}: {self.message}"]
        if self.span is not None:
            text = self.span.source.line(self.span.line)
            if text or self.span.column == 1:
                shown = text.expandtabs(1)
                col = max(self.span.column, 1)
                width = 1
                if self.span.end_line == self.span.line:
                    width = max(1, self.span.end_column - self.span.column)
                width = max(1, min(width, len(shown) - col + 1))
                out.append("    " + shown)
                out.append("    " + " " * (col - 1) + "^" + "~" * (width - 1))
        if self.hint:
            out.append(f"    hint: {self.hint}")
        return "\n".join(out)

    def to_json(self) -> dict:
        data: dict = {"severity": self.severity, "message": self.message}
        if self.span is not None:
            data.update(file=self.span.path, line=self.span.line, column=self.span.column)
        if self.hint:
            data["hint"] = self.hint
        return data


class TrProofsError(Exception):
    """Root of every error tr-proofs raises on purpose."""


class InputError(TrProofsError):
    """Bad input: a file that does not parse, type or mode check.  Exit status 2."""

    def __init__(self, diagnostics: Diagnostic | Sequence[Diagnostic]):
        if isinstance(diagnostics, Diagnostic):
            diagnostics = [diagnostics]
        self.diagnostics: list[Diagnostic] = list(diagnostics)
        super().__init__("\n".join(d.render() for d in self.diagnostics))

    def __reduce__(self):
        return (type(self), (self.diagnostics,), self.__dict__)

    @staticmethod
    def at(span: Span | None, message: str, hint: str | None = None) -> "InputError":
        return InputError(Diagnostic("error", message, span, hint))


class UnsupportedError(TrProofsError):
    """A construct that this version cannot handle, named with its line."""

    def __init__(self, construct: str, span: Span | None, detail: str = ""):
        self.construct = construct
        self.span = span
        self.detail = detail
        where = f" at line {span.line}" if span is not None else ""
        extra = f": {detail}" if detail else ""
        self.message = f"not supported yet: {construct}{where}{extra}"
        super().__init__(self.message)

    def __reduce__(self):
        # picklable, so that it crosses from a worker process intact
        return (type(self), (self.construct, self.span, self.detail), self.__dict__)

    def diagnostic(self) -> Diagnostic:
        return Diagnostic("error", self.message, self.span)


class InternalError(TrProofsError):
    """A broken invariant inside tr-proofs (a bug), never a verdict."""


class SoundnessError(InternalError):
    """A broken invariant of the kernel (a bug, never a verdict): a theorem
    forged or changed, a premise from another kernel theory, a result that
    did not re-check.  A misapplied rule is a :class:`RuleError`."""


class RuleError(TrProofsError):
    """A kernel rule applied where it does not apply (a premise of the wrong
    shape, a goal it does not give, an assumption the theory lacks): what a
    proof step can get wrong.  ``rule`` names the rule; the message says why."""

    def __init__(self, rule: str | None, message: str):
        self.rule = rule
        self.message = message
        super().__init__(message)

    def __reduce__(self):
        return (type(self), (self.rule, self.message), self.__dict__)


class RuntimeEvalError(TrProofsError):
    """A TeleoR program failed while running: no fireable rule, a non-ground action."""

    def __init__(self, message: str, span: Span | None = None, detail: str = ""):
        self.span = span
        self.detail = detail
        self.evaluating = None  # the call whose rules were being evaluated, if known
        super().__init__(message)

    def diagnostic(self) -> Diagnostic:
        return Diagnostic("error", str(self) + (("\n" + self.detail) if self.detail else ""), self.span)


@dataclass
class DiagnosticSink:
    """Collects errors and warnings during one analysis, so several are reported at once."""

    items: list[Diagnostic] = field(default_factory=list)

    def error(self, span: Span | None, message: str, hint: str | None = None) -> None:
        self.items.append(Diagnostic("error", message, span, hint))

    def warning(self, span: Span | None, message: str, hint: str | None = None) -> None:
        self.items.append(Diagnostic("warning", message, span, hint))

    def extend(self, diagnostics: Iterable[Diagnostic]) -> None:
        self.items.extend(diagnostics)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.items if d.severity == "warning"]

    def raise_if_errors(self) -> None:
        if self.errors:
            raise InputError(sorted(self.errors, key=_position))


def _position(d: Diagnostic) -> tuple:
    if d.span is None:
        return ("", 0, 0)
    return (d.span.path, d.span.line, d.span.column)
