"""``tr-prove obligations THEORY [--task CALL] [--bound K] [--jobs N]``.

Generates the proof obligations of every rule of every call instance reachable
from the task (regression, completeness, ground actions, live rules, the goal,
the vacuity of the assumptions; progress with ``--progress``), discharges what
it can, and prints a table grouped by call and rule with a summary line.

Exit status: 0 everything proved (a dead rule is a warning, not a failure);
1 something refuted or unknown; 2 bad input.
"""

from __future__ import annotations

import hashlib
import os
import re

from ..diagnostics import Diagnostic, InputError
from .verify import add_solver_arguments, settings_from, task_from

EXIT_OK, EXIT_FAILED = 0, 1


def add_arguments(parser) -> None:
    parser.add_argument("theory", metavar="THEORY", help="a theory file (.tr)")
    parser.add_argument("--task", metavar="CALL", help="the task call (default: the theory's task)")
    parser.add_argument("--bound", type=int, default=20, metavar="K", help="the largest lasso tried for counterexamples (default 20)")
    parser.add_argument("--jobs", type=int, default=None, metavar="N", help="worker processes (default: the number of cores)")
    parser.add_argument("--progress", action="store_true", help="also generate the stronger progress(C, j) obligations")
    parser.add_argument("--save-counterexamples", metavar="DIR",
                        help="write a .percepts file per refuted obligation (its loop marked) that tr-prove simulate replays")
    parser.add_argument("--proofs", metavar="DIR", help="count an obligation that a checked proof script in DIR proves as proved")
    parser.add_argument("--graph", metavar="FILE.svg|FILE.dot",
                        help="draw the regression picture: a cluster per call, a node per rule coloured by its verdict "
                             "(SVG needs Graphviz's dot; without it the .dot file is written)")
    parser.add_argument("--html", metavar="DIR",
                        help="write DIR/index.html, a self-contained report: summary, picture, obligations, counterexample timelines")
    parser.add_argument("--no-cache", action="store_true",
                        help="neither read nor write the proof cache (~/.cache/tr-proofs): discharge everything again")
    add_solver_arguments(parser)


def run(args, out) -> int:
    """Through the proof cache's run level (an unchanged theory, task and
    settings print the recorded run), unless --no-cache, --smt2,
    --save-counterexamples or --proofs (whose inputs are more files)."""
    from .check import replay_or_record, use_cache

    settings = settings_from(args)
    if not use_cache(args, settings) or args.save_counterexamples or args.proofs or args.graph or args.html:
        return _run(args, out)
    from ..cache import settings_part
    from ..cache.checking import theory_files

    verdicts: list[dict] = []

    def compute(capture, store):
        status = _run(args, capture, verdicts)
        return status, theory_files(args.theory)

    options = {"task": args.task, "bound": args.bound, "progress": args.progress, "settings": settings_part(settings),
               "json": out.json_mode, "theory": os.path.realpath(args.theory)}
    return replay_or_record(out, "obligations", options, [args.theory], compute, extra=lambda: {"verdicts": verdicts})


def _run(args, out, verdicts=None) -> int:
    from ..logic.theory import load_theory
    from ..obligations.run import default_jobs, run_obligations
    from ..files import prepare_output_dir, write_atomic

    if args.bound < 1:
        raise InputError.at(None, "--bound must be at least 1")
    jobs = args.jobs if args.jobs is not None else default_jobs()
    if jobs < 1:
        raise InputError.at(None, "--jobs must be at least 1")
    jobs = min(jobs, default_jobs())  # capped at the number of cores
    settings = settings_from(args)
    if args.save_counterexamples:
        prepare_output_dir(args.save_counterexamples, "--save-counterexamples")
    check_pictures(args)
    theory = load_theory(args.theory)
    task = task_from(args, theory)
    progress = _Progress(out)
    run_ = run_obligations(theory, task, bound=args.bound, settings=settings, jobs=jobs, progress=args.progress,
                           on_result=progress.update)
    progress.finish()
    proof_notes: list[str] = []
    if args.proofs:
        from ..proof.library import apply_proofs

        proof_notes = apply_proofs(run_, theory, task, args.proofs, settings)
        for note in proof_notes:
            out.diagnostic(Diagnostic("note", note))
    saved = {}
    if args.save_counterexamples:
        for r in run_.results:
            if r.status == "refuted" and r.percepts_text:
                path = os.path.join(args.save_counterexamples, _file_name(r.id) + ".percepts")
                write_atomic(path, r.percepts_text)
                saved[r.id] = path
    if verdicts is not None:  # for the editor's code lenses (tr_proofs/editor/server.py)
        verdicts.extend({"call": r.call, "rule": r.rule, "kind": r.kind, "status": r.status} for r in run_.results)
    for r in run_.results:
        if r.warning:
            out.diagnostic(Diagnostic("warning", r.warning))
    document = json_document(run_, proof_notes, saved)
    if args.graph or args.html:
        from ..obligations.generate import survey
        from ..report.pictures import write_pictures

        write_pictures(args, survey(theory, task), task, document, out)
    if out.json_mode:
        out.json(document)
    else:
        out.print(format_table(run_))
        if saved:
            out.print(f"counterexamples saved in {args.save_counterexamples}: {len(saved)} .percepts files")
    return EXIT_OK if run_.all_proved and run_.results else EXIT_FAILED


def json_document(run_, proof_notes: list[str], saved: dict) -> dict:
    """What ``--json`` prints (and what the HTML report shows)."""
    return {
        "theory": run_.theory,
        "task": run_.task,
        "bound": run_.bound,
        "z3_version": run_.z3_version,
        "proof_scripts_skipped": proof_notes,
        "seconds": round(run_.seconds, 3),
        "summary": run_.counts(),
        "not_encoded": run_.problems,
        "obligations": [dict(r.to_json(), saved_counterexample=saved.get(r.id)) for r in run_.results],
    }


def check_pictures(args) -> None:
    """``--graph`` and ``--html`` checked before any work (a bad suffix, an
    output that is an input or cannot be written)."""
    if args.graph or args.html:
        from ..report.pictures import check_picture_outputs

        check_picture_outputs(args)


def _file_name(ob_id: str, limit: int = 120) -> str:
    """A file name for an obligation's counterexample: its id made safe, cut
    to ``limit`` characters (far below NAME_MAX), and a hash of the whole id,
    so that ids that read alike (``q(a, 'b c')``, ``q('a b', c)``) or share a
    long prefix never share a file."""
    safe = re.sub(r"[^A-Za-z0-9_.#-]+", "_", ob_id).replace("#", "-rule").strip(".")
    digest = hashlib.sha256(ob_id.encode("utf-8")).hexdigest()[:12]
    return f"{safe[:limit]}-{digest}"


def format_table(run_) -> str:
    lines = [f"{run_.theory}: obligations of task {run_.task} (bound {run_.bound}, z3 {run_.z3_version})", ""]
    current = object()
    rows = []
    for r in run_.results:
        group = r.call or "(the whole theory)"
        if group != current:
            rows.append(("", group, "", "", "", ""))
            current = group
        what = r.kind + (f" rule {r.rule}" if r.rule is not None else "")
        status = r.status + (" (vacuous)" if r.vacuous else "") + (" (dead rule)" if r.kind == "live_rule" and r.status == "refuted" else "")
        detail = r.method
        if r.assumptions_used and r.status == "proved":
            detail += "; uses " + ", ".join(r.assumptions_used)
        if r.proof_script and r.proof_script not in detail:
            detail += f"; by {r.proof_script}"
        if r.status in ("unknown", "refuted") and r.notes:
            detail += "; " + r.notes[0]
        if r.status == "refuted" and r.counterexample:
            detail += "; " + lasso_summary(r.counterexample)
        rows.append(("  ", what, status, f"{r.seconds:.2f}s", detail, ""))
    width = max((len(w) for _, w, s, *_ in rows if s), default=10)
    swidth = max((len(s) for _, _, s, *_ in rows if s), default=8)
    for indent, what, status, secs, detail, _ in rows:
        if not status:
            lines.append(what)
        else:
            lines.append(f"{indent}{what.ljust(width)}  {status.ljust(swidth)}  {secs.rjust(7)}  {detail}")
    c = run_.counts()
    dead = sum(1 for r in run_.results if r.kind == "live_rule" and r.status == "refuted")
    lines.append("")
    summary = f"{len(run_.results)} obligations: {c['proved']} proved, {c['refuted']} refuted, {c['unknown']} unknown"
    if dead:
        summary += f" ({dead} dead rule{'s' if dead != 1 else ''}, a warning)"
    summary += f" in {run_.seconds:.1f} s"
    lines.append(summary)
    if run_.problems:
        lines.append("not encoded: " + "; ".join(dict.fromkeys(run_.problems)))
    return "\n".join(lines)


def lasso_summary(cex: dict, width: int = 110) -> str:
    """A counterexample in one line: the percept batches, the loop marked ↺.

    >>> lasso_summary({"steps": [{"percepts": ["see(bottle, far, right)"]}], "loop_start": 1})
    'percepts ↺[see(bottle, far, right)] forever'
    """
    steps = cex["steps"]
    loop = cex["loop_start"]
    stops = cex.get("stops")
    if stops is not None:
        # a run that stops with an error: the batches up to it, no loop
        batches = [step["percepts"] for step in steps] + [stops["percepts"]]
        text = "percepts " + " ".join("[" + ", ".join(b) + "]" for b in batches) + f", then the run stops at step {stops['step']}"
        if len(text) > width:
            text = f"a run that stops at step {stops['step']} (see --json or --save-counterexamples)"
        return text
    parts = []
    for n, step in enumerate(steps, start=1):
        batch = "[" + ", ".join(step["percepts"]) + "]"
        parts.append(("↺" if n == loop else "") + batch)
    text = "percepts " + " ".join(parts) + (" forever" if len(steps) == 1 else f" (loop from step {loop})")
    if len(text) > width:
        text = f"a lasso of {len(steps)} steps, loop from step {loop} (see --json or --save-counterexamples)"
    return text


class _Progress:
    """A one-line progress display on a terminal, shown once a run takes more
    than a second."""

    def __init__(self, out):
        import time

        self.out = out
        self.start = time.perf_counter()
        self.enabled = hasattr(out.stderr, "isatty") and out.stderr.isatty()
        self.shown = False

    def update(self, done: int, total: int, result) -> None:
        import time

        if not self.enabled or time.perf_counter() - self.start < 1.0:
            return
        self.shown = True
        self.out.stderr.write(f"\r  {done}/{total} obligations ({result.id[:50]})".ljust(78))
        self.out.stderr.flush()

    def finish(self) -> None:
        if self.shown:
            self.out.stderr.write("\r" + " " * 78 + "\r")
            self.out.stderr.flush()
