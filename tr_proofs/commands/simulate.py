"""``tr-prove simulate THEORY --percepts FILE [--task CALL] [--json]``.

Runs the task (``--task`` or the theory's ``task``) on the percept batches of
FILE, one step per batch, and prints a timeline: per step the percepts, the
firing chain with rule numbers (``get_close_to(bottle)#3 >
approach_until(near, bottle, 4.5, 0.5)#3``), the action tuple and the control
actions sent to the robot.  ``--json`` prints one document with ``steps``.

Exit status: 0 the run completed; 1 the program failed while running (no
fireable rule, a non-ground action, ...); 2 bad input or a construct the
simulator does not support.
"""

from __future__ import annotations

import json
import signal

from ..diagnostics import Diagnostic, InputError, InternalError, UnsupportedError

EXIT_OK, EXIT_FAILED = 0, 1


def print_term(term) -> str:
    """The printer's ``print_term``, imported on first use: ``tr-prove --help``
    imports this module for its arguments and should not load the AST."""
    from ..lang.printer import print_term as printed

    return printed(term)


def add_arguments(parser) -> None:
    parser.add_argument("theory", metavar="THEORY", help="a theory (.tr) or program (.qlg) file")
    parser.add_argument("--percepts", required=True, metavar="FILE", help="the percept batches, one QuLog list per line")
    parser.add_argument("--task", metavar="CALL", help="the task call, e.g. 'get_close_to(bottle)' (default: the theory's task)")


def run(args, out) -> int:
    from ..logic.theory import load_theory
    from ..runtime.evaluate import check_task
    from ..runtime.percepts import read_percepts
    from ..runtime.simulate import SimulationError, iter_simulate
    from ..runtime.solve import Solver
    from ..syntax.parser import parse_term

    theory = load_theory(args.theory)
    program = theory.program
    if args.task is not None:
        task = parse_term(args.task, "--task")
    elif theory.task is not None:
        task = theory.task
    else:
        raise InputError.at(None, f"{args.theory} has no task", "add a `task CALL` line to the theory, or give --task CALL")
    solver = Solver(program)
    task = check_task(program, task, solver)
    trace = read_percepts(args.percepts, program)

    # two runs of the (deterministic) program, neither holding its steps: the
    # first finds the column widths and any construct the simulator refuses
    # (before anything is printed, as one document under --json), the second
    # prints each step as it is computed
    def run_steps():
        return iter_simulate(program, task, trace.batches, solver=Solver(program), keep_steps=False, times=trace.times,
                             locate=trace.batch_span)

    widths = [len(h) for h in _HEADERS]
    refused = False
    try:
        for step in run_steps():
            for i, cell in enumerate(_cells(step)):
                widths[i] = max([widths[i]] + [len(line) for line in cell])
    except SimulationError:
        pass
    except UnsupportedError:
        if out.json_mode:
            raise
        refused = True
    if out.json_mode:
        return _stream_json(out, theory, task, trace, run_steps)

    _print_heading(out, theory.path, trace, task)
    failure = None
    first = True
    try:
        for step in run_steps():
            if first:
                out.print()
                out.print(_format_row([[h] for h in _HEADERS], widths))
                out.print("  ".join("-" * w for w in widths))
                first = False
            out.print(_format_row(_cells(step), widths))
    except SimulationError as exc:
        failure = exc
    if refused:
        raise InternalError("the second run of the program did not stop where the first did")
    if failure is not None:
        _report_failure(out, failure)
        return EXIT_FAILED
    return EXIT_OK


def _stream_json(out, theory, task, trace, run_steps) -> int:
    """The ``--json`` document, written a step at a time, the same text as
    ``json.dumps(doc, indent=2)`` of the whole."""
    from ..runtime.simulate import SimulationError

    def field(key, value, last=False) -> str:
        return "  " + json.dumps(key) + ": " + _indented(value, "  ") + ("" if last else ",")

    head = {"theory": theory.path, "task": print_term(task), "percepts_file": trace.path, "loop_start": trace.loop_start}
    failure = interrupt = None
    count = 0
    try:
        out.write_json_text("{\n" + "\n".join(field(k, v) for k, v in head.items()) + "\n  \"steps\": [")
        for step in run_steps():
            text = ("," if count else "") + "\n    " + _indented(step.to_json(), "    ")
            out.write_json_text(text)
            count += 1
    except SimulationError as exc:
        failure = exc
    except KeyboardInterrupt as exc:
        # SIGINT or SIGTERM midway: the document is closed, still one
        # document, with the steps printed so far and what stopped it
        interrupt = exc
    if interrupt is not None:
        signum = getattr(interrupt, "signum", signal.SIGINT)
        tail = {"status": "interrupted", "error": "interrupted", "signal": signal.Signals(signum).name}
    else:
        tail = {"status": "failed" if failure else "ok"}
    if failure is not None:
        tail["error"] = {"step": failure.step, **failure.diagnostic().to_json()}
    items = list(tail.items())
    out.write_json_text(("\n  ]," if count else "],") + "\n" + "\n".join(field(k, v, last=n == len(items) - 1)
                                                                        for n, (k, v) in enumerate(items)) + "\n}\n")
    out.json_done = True
    if interrupt is not None:
        raise interrupt
    if failure is not None:
        _report_failure(out, failure)
        return EXIT_FAILED
    return EXIT_OK


def _indented(value, prefix: str) -> str:
    return json.dumps(value, indent=2, ensure_ascii=False).replace("\n", "\n" + prefix)


def _report_failure(out, failure) -> None:
    """The error at FILE:LINE:COL with its source line, then the details (the
    belief store, the calling chain) indented below it."""
    out.diagnostic(Diagnostic("error", str(failure), failure.span))
    for line in (failure.detail or "").splitlines():
        out.stderr.write("    " + line + "\n")


# ------------------------------------------------------------------- the table

_HEADERS = ("step", "percepts", "firings", "actions", "control")


def _cells(step) -> list[list[str]]:
    percepts = [print_term(t) for t in step.percepts] or ["[]"]
    chain = [_chain(step.evaluation)]
    actions = [", ".join(print_term(t) for t in step.actions) if step.actions else "()"]
    control = [str(c) for c in step.sent] or ["-"]
    index = str(step.index) if step.time is None else f"{step.index} @{_time_text(step.time)}"  # a trace with times
    return [[index], percepts, chain, actions, control]


def _time_text(t) -> str:
    from ..runtime.evaluate import time_text

    return time_text(t)


def _chain(evaluation) -> str:
    """The firing chain; a rule kept active by its while condition says so:
    ``approach(bottle, 1.5, 0.5)#2 (commit_while)``."""
    parts = [str(f) + (f" ({f.held})" if f.held else "") for f in evaluation.firings]
    if evaluation.stuck_call is not None:
        parts.append(f"{print_term(evaluation.stuck_call)}#none")
    return " > ".join(parts)


def _format_row(row, widths) -> str:
    """One row of the timeline; a cell with several items (percepts, control
    actions) takes one line per item."""
    lines: list[str] = []
    for k in range(max(len(cell) for cell in row)):
        parts = []
        for i, cell in enumerate(row):
            text = cell[k] if k < len(cell) else ""
            parts.append(text.rjust(widths[i]) if i == 0 else text.ljust(widths[i]))
        lines.append("  ".join(parts).rstrip())
    return "\n".join(lines)


def format_table(steps) -> str:
    """The timeline as a text table."""
    rows = [[[h] for h in _HEADERS]] + [_cells(s) for s in steps]
    widths = [max(len(line) for row in rows for line in row[i]) for i in range(len(_HEADERS))]
    lines = [_format_row(rows[0], widths), "  ".join("-" * w for w in widths)]
    return "\n".join(lines + [_format_row(row, widths) for row in rows[1:]])


def _print_heading(out, theory_path: str, trace, task) -> None:
    loop = f", loop from batch {trace.loop_start}" if trace.loop_start is not None else ""
    n = len(trace.batches)
    out.print(f"task {print_term(task)}   ({theory_path}; {n} batch{'es' if n != 1 else ''} from {trace.path}{loop})")
