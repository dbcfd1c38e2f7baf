"""Counterexample lassos in TeleoR terms: a timeline, JSON, a percept file.

A lasso is replayed through the simulator (so the firings, actions and control
actions shown are the runtime's, not the solver's) and shown with the
environment before (ε) and after (ε′) each step and the loop marked.  Its
percept batches saved with ``% loop from batch N`` replay in
``tr-prove simulate`` to the same firings.
"""

from __future__ import annotations

from typing import Optional

from ..lang import ast as A
from ..lang.printer import print_term
from ..logic.semantics import LassoTrace


#: the end of the row of the step that violates the property
VIOLATION_MARK = "<- violated here"


def replay(theory, task: A.Term, trace: LassoTrace):
    from ..runtime.simulate import simulate

    times = [s.time for s in trace.states]
    return simulate(theory, task, [s.percepts for s in trace.states], allow_incomplete=True,
                    times=None if any(t is None for t in times) else times)


def replay_until_stop(theory, task: A.Term, trace: LassoTrace):
    """The steps of the replay, and the error the run stops with (a
    counterexample to ``G ¬raises(C)``), or None when it does not stop."""
    from ..runtime.simulate import SimulationError

    try:
        return replay(theory, task, trace), None
    except SimulationError as exc:
        return list(exc.steps), exc


def _env_text(env: dict) -> list[str]:
    return [f"{k} = {print_term(v)}" for k, v in env.items()] or ["-"]


def counterexample_json(theory, task: A.Term, trace: LassoTrace, rigid: Optional[dict] = None,
                        violation=None) -> dict:
    """The lasso as JSON; with ``violation`` (a
    :class:`~tr_proofs.report.violation.ViolationPoint`) also ``violation_step``
    (the 1-based step that violates the property, or null) and ``violation``
    (the sentence saying so)."""
    steps = []
    replayed, stop = replay_until_stop(theory, task, trace)
    for st, step in zip(trace.states, replayed):
        data = step.to_json()
        data["env"] = {k: print_term(v) for k, v in st.env.items()}
        data["env_after"] = {k: print_term(v) for k, v in st.post.items()}
        steps.append(data)
    out = {"steps": steps, "loop_start": trace.loop_start + 1}
    if trace.loop_time is not None:  # a run of the clock: when it comes back to the loop
        out["loop_time"] = _time_text(trace.loop_time)
    if stop is not None:
        st = trace.states[stop.step - 1]
        out["stops"] = {"step": stop.step, "percepts": [print_term(t) for t in st.percepts], "error": str(stop.cause)}
    if rigid:
        out["rigid"] = {k: print_term(v) for k, v in rigid.items()}
    if violation is not None:
        out["violation_step"] = violation.step
        out["violation"] = violation.text
    return out


def format_counterexample(theory, task: A.Term, trace: LassoTrace, rigid: Optional[dict] = None,
                          violation=None) -> str:
    """A table: step, ε, percepts, the firing chain, the actions, control, ε′;
    the loop start is marked with ↺ and the last step says where it goes back.
    With ``violation`` (a :class:`~tr_proofs.report.violation.ViolationPoint`)
    its step's row ends with ``<- violated here`` and its sentence follows the table."""
    headers = ("step", "env (ε)", "percepts", "firings", "actions", "control", "env after (ε′)")
    rows = [[[h] for h in headers]]
    steps, stop = replay_until_stop(theory, task, trace)
    n = len(trace.states)
    for i, (st, step) in enumerate(zip(trace.states, steps)):
        mark = f"{i + 1}" + (f" @{_time_text(st.time)}" if st.time is not None else "") + (" ↺" if i == trace.loop_start else "")
        rows.append([
            [mark],
            _env_text(st.env),
            [print_term(t) for t in step.percepts] or ["[]"],
            [step.evaluation.chain],
            [", ".join(print_term(t) for t in step.actions) if step.actions else "()"],
            [str(c) for c in step.sent] or ["-"],
            _env_text(st.post),
        ])
    widths = [max(len(line) for row in rows for line in row[c]) for c in range(len(headers))]
    lines: list[str] = []
    for r, row in enumerate(rows):
        height = max(len(cell) for cell in row)
        for k in range(height):
            parts = [(cell[k] if k < len(cell) else "").ljust(widths[c]) for c, cell in enumerate(row)]
            line = "  ".join(parts).rstrip()
            if k == 0 and violation is not None and violation.step == r:
                line += "  " + VIOLATION_MARK
            lines.append(line)
        if r == 0:
            lines.append("  ".join("-" * w for w in widths))
    if stop is not None:
        shown = ", ".join(print_term(t) for t in trace.states[stop.step - 1].percepts) or "[]"
        lines.append(f"at step {stop.step}, on the percepts {shown}, the run stops: {stop.cause}")
    else:
        again = "" if trace.loop_time is None else (
            f" at time {_time_text(trace.loop_time)}, and repeats forever shifted by "
            f"{_time_text(trace.loop_time - trace.states[trace.loop_start].time)} each lap")
        lines.append(f"after step {n} the trace goes back to step {trace.loop_start + 1} (marked ↺)"
                     + (again or " and repeats forever"))
    if rigid:
        lines.append("with " + ", ".join(f"{k} = {print_term(v)}" for k, v in rigid.items()))
    if violation is not None and violation.text:
        lines.append(("violated here: " if violation.step is not None else "") + violation.text)
    return "\n".join(lines)


def percepts_file_text(trace: LassoTrace, header: str = "") -> str:
    from ..runtime.percepts import format_percepts

    times = [s.time for s in trace.states]
    clocked = trace.loop_time is not None and all(t is not None for t in times)
    return format_percepts([s.percepts for s in trace.states], loop_start=trace.loop_start + 1, header=header or None,
                           times=times if clocked else None, loop_time=trace.loop_time if clocked else None)


def _time_text(t) -> str:
    from ..runtime.evaluate import time_text

    return time_text(t)
