"""What ``tr-prove monitor --html`` shows of a run, kept while the monitor
streams it: the steps around each violation and around the start of each
eventuality still pending at the end, never the whole log.

The monitor calls :meth:`Timeline.step` once per step (before it checks the
step), :meth:`Timeline.mark` for each violation it finds, and
:meth:`Timeline.open` with the start steps of the eventualities each
progression has open after the step.  What is kept between steps is bounded
whatever the log's length:

* a ring buffer of the last ``around`` + 1 steps (the ones before a mark);
* the steps within ``around`` of the first ``max_marks`` violations (later
  ones are counted, not shown);
* for each eventuality open now (a progression has finitely many residuals,
  so finitely many open at once), the steps within ``around`` of its start;
  dropped when it is fulfilled, shown when it is still open at the end
  (with the last ``around`` steps of the log, where its band ends).

A kept step is a reference to what the monitor decoded (the log's step and
its evaluated state), printed only when the page is written.

>>> t = Timeline(around=1)
>>> for n in range(1, 8):
...     t.step(n, float(n), n)
...     if n == 4:
...         t.mark("(1)", 4)
>>> sorted(t.kept)
[3, 4, 5]
>>> t.elided(sorted(t.kept))
[(1, 2), (6, 7)]
"""

from __future__ import annotations

from collections import deque
from typing import Any, Optional


class Timeline:
    def __init__(self, around: int = 10, max_marks: int = 100):
        self.around = around
        self.max_marks = max_marks
        self.ring: deque = deque(maxlen=around + 1)
        self.kept: dict[int, Any] = {}
        self.marks: dict[int, list[str]] = {}
        self.shown_marks = 0
        self.unshown_marks = 0
        self.keep_until = -1
        self.first: Optional[int] = None
        self.last: Optional[int] = None
        self.times: dict[int, float] = {}
        self.tentative: dict[tuple, tuple] = {}  # (label, start) -> (steps kept, keep until)
        self.open_starts: dict[str, set] = {}
        self.pending: list[dict] = []

    def step(self, number: int, time: float, item: Any) -> None:
        """A step of the log (``item`` is what the page prints it from)."""
        if self.first is None:
            self.first = number
        self.last = number
        self.ring.append((number, time, item))
        if number <= self.keep_until:
            self._keep(number, time, item)
        for steps, until in self.tentative.values():
            if number <= until:
                steps[number] = (time, item)

    def _keep(self, number: int, time: float, item: Any) -> None:
        self.kept[number] = item
        self.times[number] = time

    def mark(self, label: str, number: int) -> None:
        """A violation of ``label`` at step ``number`` (this step or the one
        before: a recent one, in the ring buffer)."""
        if self.shown_marks >= self.max_marks:
            self.unshown_marks += 1
            return
        self.shown_marks += 1
        labels = self.marks.setdefault(number, [])
        if label not in labels:
            labels.append(label)
        for k, time, item in self.ring:
            if k >= number - self.around:
                self._keep(k, time, item)
        self.keep_until = max(self.keep_until, number + self.around)

    def open(self, label: str, starts: set) -> None:
        """The start steps of ``label``'s eventualities open after this step."""
        before = self.open_starts.get(label, set())
        if starts == before:
            return
        for s in starts - before:
            steps = {k: (time, item) for k, time, item in self.ring if k >= s - self.around}
            self.tentative[(label, s)] = (steps, s + self.around)
        for s in before - starts:
            self.tentative.pop((label, s), None)
        self.open_starts[label] = set(starts)

    def finish(self, assumptions) -> None:
        """At the end of the log: keep the steps around the start of each
        pending eventuality of ``assumptions`` (the monitor's reports)."""
        for r in assumptions:
            for p in r.pending:
                found = self.tentative.get((r.label, p["since_step"]))
                if found is not None:
                    for k, (time, item) in found[0].items():
                        self._keep(k, time, item)
                self.pending.append({"label": r.label, "open": p["open"], "since_step": p["since_step"],
                                     "since_time": p["since_time"], "seconds": p["seconds"]})
        self.tentative.clear()
        if self.pending:  # the band of a pending eventuality runs to the end: show where it ends
            for k, time, item in list(self.ring)[1:]:
                self._keep(k, time, item)

    def elided(self, shown: list[int]) -> list[tuple[int, int]]:
        """The ranges of steps (first, last) of the log not in ``shown``
        (sorted step numbers)."""
        if self.first is None:
            return []
        out = []
        previous = self.first - 1
        for k in shown + [self.last + 1]:
            if k > previous + 1:
                out.append((previous + 1, k - 1))
            previous = k
        return out
