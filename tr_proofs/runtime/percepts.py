"""Percept files (``.percepts``): a sequence of percept batches.

DESIGN.md (Files): one batch per line, a QuLog list of ground percept facts,
``[see(bottle, near, centre)]``, ``[]`` for none; ``%`` starts a comment; blank
lines are skipped.  A saved lasso counterexample marks its loop with the
comment line ``% loop from batch N`` (batches count from 1): the batches from N
on repeat for ever.

    % the paper's walk-through of Example 1
    [see(bottle, near, centre)]
    [see(bottle, far, right)]
    % loop from batch 3
    [see(bottle, close, centre)]

A batch may carry its time, ``time T: [...]`` with T a number (``2``, ``0.5``,
``3/2``): either every batch of the file has one or none does, and they
strictly increase.  Times are the runtime's clock (``min_time`` and timed
sequences need one); a step where only time advanced (a timeout) repeats the
percepts of the step before.  A lasso with times says when the run comes back
to the loop's first batch, ``% loop from batch N again at time T`` (T after the
last batch's time); the loop then repeats shifted in time by T minus the
time of batch N each lap.

    time 0: [see(bottle, far, centre)]
    time 4: [see(bottle, far, centre)]

Each batch is the percept handler's comprehensive view at one step: it
replaces the percept facts of the step before.  Errors are
:class:`~tr_proofs.diagnostics.InputError` diagnostics at FILE:LINE:COL.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Iterable, Optional, Sequence

from ..diagnostics import Diagnostic, InputError, Source, Span
from ..lang import ast as A
from ..program.model import Program
from ..lang.printer import print_term
from ..syntax.sources import read_source
from .evaluate import time_text
from .store import check_percept_fact
from .terms import is_ground

_LOOP = re.compile(r"^%\s*loop\s+from\s+batch\s+(\d+)(?:\s*,?\s*again\s+at\s+time\s+(\S+))?\s*$")
_LOOPISH = re.compile(r"^%\s*loop\s+from\b")
_TIME = re.compile(r"^(\s*time\b\s*)([^:\[]*?)(\s*:)")


@dataclass(frozen=True)
class PerceptTrace:
    """The batches of a percept file, in order, and the 1-based batch at
    which the loop of a lasso starts (None for a finite run)."""

    path: str
    batches: tuple[tuple[A.Term, ...], ...]
    loop_start: Optional[int] = None
    lines: tuple[int, ...] = ()
    times: Optional[tuple[Fraction, ...]] = None  # one per batch, strictly increasing; None: no clock
    loop_time: Optional[Fraction] = None  # with times and a loop: when the run comes back to the loop's first batch
    source: Optional[Source] = field(default=None, compare=False, repr=False)

    def batch_span(self, index: int) -> Optional[Span]:
        """Where batch ``index`` (1-based) is written, for a located message."""
        if self.source is None or not 1 <= index <= len(self.lines):
            return None
        return Span.point(self.source, self.lines[index - 1], 1)

    def __len__(self) -> int:
        return len(self.batches)

    @property
    def is_lasso(self) -> bool:
        return self.loop_start is not None


#: the most digits of a loop marker's batch number (more is no real file)
MAX_LOOP_DIGITS = 18


def read_percepts(path: str, program: Optional[Program] = None) -> PerceptTrace:
    """Read a percept file; with ``program``, check every fact against its
    percept declarations."""
    source = read_source(path)
    return _parse(source, program)


def parse_percepts(text: str, path: str = "<percepts>", program: Optional[Program] = None) -> PerceptTrace:
    return _parse(Source(path, text), program)


def _parse(source: Source, program: Optional[Program]) -> PerceptTrace:
    batches: list[tuple[A.Term, ...]] = []
    lines: list[int] = []
    loop: Optional[tuple[int, Span]] = None
    problems: list[Diagnostic] = []
    times: list[tuple[Optional[Fraction], Span]] = []
    for number, line in enumerate(source.text.splitlines(), start=1):
        stripped = line.strip()
        if not stripped:
            continue
        if stripped.startswith("%"):
            column = line.index("%") + 1
            span = Span(source, number, column, number, len(line) + 1)
            match = _LOOP.match(stripped)
            if match:
                if loop is not None:
                    problems.append(Diagnostic("error", "a second loop marker (a percept file has at most one)", span,
                                               f"the first is at line {loop[1].line}"))
                elif len(match.group(1)) > MAX_LOOP_DIGITS:
                    problems.append(Diagnostic("error", f"a loop marker of {len(match.group(1))} digits: "
                                               f"no percept file has that many batches", span,
                                               "write it as `% loop from batch N`, N counting batches from 1"))
                else:
                    loop = (int(match.group(1)), span)
                    if match.group(2) is not None:
                        again = _read_time(match.group(2))
                        if again is None:
                            problems.append(Diagnostic("error", f"the loop's time is a number, not {match.group(2)}", span,
                                                       "write it as `% loop from batch N again at time T`"))
                        loop = (loop[0], span, again)
            elif _LOOPISH.match(stripped):
                problems.append(Diagnostic("error", "malformed loop marker", span, "write it as `% loop from batch N`, N counting batches from 1"))
            continue
        stamp = None
        timed = _TIME.match(line)
        if timed is not None:
            text = timed.group(2)
            start = len(timed.group(1)) + 1
            span = Span(source, number, start, number, start + max(len(text), 1))
            stamp = _read_time(text)
            if stamp is None:
                problems.append(Diagnostic("error", f"a batch's time is a number, not {text.strip() or 'nothing'}", span,
                                           "write it as `time T: [...]`, T like 2, 0.5 or 3/2"))
                stamp = Fraction(0)
            # the batch keeps its columns: the prefix becomes blanks
            line = " " * timed.end() + line[timed.end():]
        times.append((stamp, span if timed is not None else Span.point(source, number, 1)))
        try:
            batch = _parse_batch(source, number, line)
        except InputError as exc:
            problems.extend(exc.diagnostics)
            continue
        checked: list[A.Term] = []
        for fact in batch:
            if program is not None:
                fact, problem = check_percept_fact(program, fact)
                if problem is not None:
                    problems.append(problem)
                    continue
            elif not is_ground(fact):
                problems.append(Diagnostic("error", f"{print_term(fact)} is not ground: a percept fact has no variables", fact.span))
                continue
            checked.append(fact)
        batches.append(tuple(checked))
        lines.append(number)
    loop_start = None
    if loop is not None:
        n, span = loop[0], loop[1]
        if not 1 <= n <= len(batches):
            problems.append(Diagnostic("error", f"the loop starts at batch {n}, but the file has {len(batches)} batch{'es' if len(batches) != 1 else ''}", span))
        else:
            loop_start = n
    stamps = None
    loop_time = None
    if any(t is not None for t, _ in times):
        untimed = [span for t, span in times if t is None]
        if untimed:
            problems.append(Diagnostic("error", "this batch has no time, but others do", untimed[0],
                                       "give every batch a time (`time T: [...]`) or none"))
        else:
            for (before, _), (t, span) in zip(times, times[1:]):
                if not t > before:
                    problems.append(Diagnostic("error", f"time {time_text(t)} is not after the batch before's time {time_text(before)}",
                                               span, "the times of a percept file strictly increase"))
        stamps = tuple(t for t, _ in times)
        if loop is not None:
            again = loop[2] if len(loop) > 2 else None
            if again is None:
                problems.append(Diagnostic("error", "the loop of a percept file with times needs the time the run comes back", loop[1],
                                           "write it as `% loop from batch N again at time T`, T after the last batch's time"))
            elif not untimed and not again > stamps[-1]:
                problems.append(Diagnostic("error", f"the loop comes back at time {time_text(again)}, not after the last batch's time "
                                           f"{time_text(stamps[-1])}", loop[1]))
            else:
                loop_time = again
    elif loop is not None and len(loop) > 2:
        problems.append(Diagnostic("error", "the loop marker gives a time, but the batches have none", loop[1],
                                   "give every batch a time (`time T: [...]`) or drop `again at time T`"))
    if problems:
        raise InputError(sorted(problems, key=lambda d: (d.span.line, d.span.column) if d.span else (0, 0)))
    return PerceptTrace(source.path, tuple(batches), loop_start, tuple(lines), stamps, loop_time, source)


def _read_time(text: str) -> Optional[Fraction]:
    """``2``, ``0.5``, ``-1``, ``3/2`` as an exact number, or None."""
    match = re.fullmatch(r"\s*([-+]?\d+(?:\.\d+)?)(?:\s*/\s*(\d+))?\s*", text)
    if match is None or (match.group(2) is not None and ("." in match.group(1) or int(match.group(2)) == 0)):
        return None
    value = Fraction(match.group(1))
    return value / int(match.group(2)) if match.group(2) is not None else value



def _parse_batch(source: Source, number: int, line: str) -> tuple[A.Term, ...]:
    # Parse the line where it stands, so spans (and the caret) point into the file.
    from ..syntax.parser import parse_source

    padded = Source(source.path, "\n" * (number - 1) + line)
    term = parse_source(padded, "term_top")
    # Re-home the spans on the real file so messages show the right source line.
    term = _fold_rationals(_rehome(term, source))
    if not isinstance(term, A.ListTerm) or term.tail is not None:
        raise InputError.at(
            term.span or Span.point(source, number, 1),
            "a percept batch is a list of percept facts",
            "write one batch per line, like [see(bottle, near, centre)], or [] for none",
        )
    return term.items


def _fold_rationals(term: A.Term) -> A.Term:
    """A saved counterexample writes an exact rational as ``13/42`` (``-13/42``),
    which parses as a division: read a quotient of integer literals, and a
    negated number, as the number they denote, so that what is saved replays."""
    import dataclasses

    def number(t):
        if isinstance(t, A.Num):
            return t
        if isinstance(t, A.UnOp) and t.op == "-":
            inner = number(t.arg)
            if inner is not None:
                return dataclasses.replace(A.Num.of(-inner.value, inner.is_int), span=t.span)
        if isinstance(t, A.BinOp) and t.op == "/":
            a, b = number(t.left), number(t.right)
            if a is not None and b is not None and a.is_int and b.is_int and b.value != 0:
                return dataclasses.replace(A.Num.of(Fraction(a.value) / b.value, False), span=t.span)
        return None

    def walk(t):
        n = number(t)
        if n is not None:
            return n
        if isinstance(t, A.Compound):
            return dataclasses.replace(t, args=tuple(walk(a) for a in t.args))
        if isinstance(t, A.ListTerm):
            return dataclasses.replace(t, items=tuple(walk(a) for a in t.items))
        return t

    return walk(term)


def _rehome(term: A.Term, source: Source) -> A.Term:
    """The same term with spans on ``source`` (the parse used a padded copy)."""
    import dataclasses

    def span_of(node):
        s = node.span
        return None if s is None else Span(source, s.line, s.column, s.end_line, s.end_column)

    def walk(t):
        if not dataclasses.is_dataclass(t) or not isinstance(t, A.Node):
            return t
        changes = {}
        for f in dataclasses.fields(t):
            if f.name == "span":
                continue
            value = getattr(t, f.name)
            if isinstance(value, A.Node):
                changes[f.name] = walk(value)
            elif isinstance(value, tuple):
                changes[f.name] = tuple(walk(v) if isinstance(v, A.Node) else v for v in value)
        return dataclasses.replace(t, span=span_of(t), **changes)

    return walk(term)


def format_percepts(batches: Iterable[Sequence[A.Term]], loop_start: Optional[int] = None, header: Optional[str] = None,
                    times: Optional[Sequence] = None, loop_time=None) -> str:
    """The text of a percept file: one batch per line, the loop marker on the
    line before the batch where the loop starts; with ``times``, each batch
    after its time.  ``read`` gives back the same batches, loop start and
    times."""
    batches = [tuple(b) for b in batches]
    if times is not None:
        times = [Fraction(t) for t in times]
        if len(times) != len(batches) or any(not b > a for a, b in zip(times, times[1:])):
            raise ValueError("times: one per batch, strictly increasing")
        if (loop_start is None) != (loop_time is None) or (loop_time is not None and not Fraction(loop_time) > times[-1]):
            raise ValueError("a lasso with times needs the time it comes back to the loop, after the last batch's")
    if loop_start is not None and not 1 <= loop_start <= len(batches):
        raise ValueError(f"loop start {loop_start} is not a batch number (1..{len(batches)})")
    out: list[str] = []
    if header:
        for line in header.splitlines():
            comment = ("% " + line) if line else "%"
            if _LOOPISH.match(comment):
                raise ValueError(f"a header line would read as a loop marker: {line!r}")
            out.append(comment)
    for i, batch in enumerate(batches, start=1):
        if loop_start == i:
            out.append(f"% loop from batch {i}" + ("" if times is None else f" again at time {time_text(Fraction(loop_time))}"))
        stamp = "" if times is None else f"time {time_text(times[i - 1])}: "
        out.append(stamp + "[" + ", ".join(print_term(f) for f in batch) + "]")
    return "\n".join(out) + "\n"


def write_percepts(path: str, batches: Iterable[Sequence[A.Term]], loop_start: Optional[int] = None, header: Optional[str] = None,
                   times: Optional[Sequence] = None, loop_time=None) -> None:
    text = format_percepts(batches, loop_start, header, times, loop_time)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
