"""``tr-prove check FILE.trp`` (also ``tr-prove FILE.trp``).

Replays a proof script against its theory from the start, through the kernel,
and prints a status per step.  A failing step is reported as
``FILE:LINE:COL: error:`` with the goal, the hypotheses and, where Z3 has
one, a countermodel.  ``sorry`` is counted and fails the check unless
``--allow-sorry``.

The theory's vacuity obligation is checked as ``obligations`` does: when the
assumptions admit no trace, every theorem is vacuous; the summary line says
so, ``--json`` has ``"vacuous_theory": true`` and the ``vacuity`` object, and
the check fails.

Exit status: 0 every theorem proved; 1 a step failed (or a sorry without
--allow-sorry, or the assumptions are inconsistent); 2 bad input (the script
or its theory does not parse).
"""

from __future__ import annotations

from ..diagnostics import InputError
from .verify import add_solver_arguments, inconsistency_sentence, settings_from

EXIT_OK, EXIT_FAILED = 0, 1

_MARK = {"ok": "ok", "failed": "FAILED", "sorry": "SORRY", "skipped": "--"}


def add_arguments(parser) -> None:
    parser.add_argument("script", metavar="FILE.trp", help="a proof script")
    parser.add_argument("--allow-sorry", action="store_true", help="do not fail the check because of `sorry` steps (they are still counted)")
    add_no_cache_argument(parser)
    add_solver_arguments(parser)


def add_no_cache_argument(parser) -> None:
    parser.add_argument("--no-cache", action="store_true",
                        help="neither read nor write the proof cache (~/.cache/tr-proofs): re-check everything")


def use_cache(args, settings) -> bool:
    """The proof cache is on unless --no-cache, TR_PROOFS_NO_CACHE is set, or
    --smt2 asks for the queries to be written."""
    import os

    from ..cache import cacheable

    return not getattr(args, "no_cache", False) and not os.environ.get("TR_PROOFS_NO_CACHE") and cacheable(settings)


def replay_or_record(out, command: str, options: dict, first_files: list, compute, extra=None) -> int:
    """A run through the proof cache's run level: the recorded output when
    every file the run read is unchanged, else ``compute(capture)`` (which
    writes to the capture and returns the status and the files read)."""
    import io

    from .. import cache as C
    from ..cli import Output

    store = C.ProofCache()
    hit = C.replay(store, command, options, first_files)
    if hit is not None:
        out.stdout.write(hit["stdout"])
        out.stderr.write(hit["stderr"])
        if not out.json_mode:
            out.stderr.write(C.REPLAYED)
        return hit["status"]
    capture = Output(out.json_mode, io.StringIO(), io.StringIO())
    capture.stdout.encoding = out.stdout.encoding
    status, files = compute(capture, store)
    stdout, stderr = capture.stdout.stream.getvalue(), capture.stderr.stream.getvalue()
    if status in (EXIT_OK, EXIT_FAILED):
        C.record(store, command, options, first_files, files, stdout, stderr, status, extra() if extra else None)
    out.stdout.write(stdout)
    out.stderr.write(stderr)
    return status


def run(args, out) -> int:
    # here, not at the top: `tr-prove --help` imports every command module
    from ..proof.checker import check_script

    if not args.script.endswith(".trp"):
        raise InputError.at(None, f"{args.script}: a proof script ends in .trp")
    settings = settings_from(args)
    if not use_cache(args, settings):
        return report(check_script(args.script, settings), args, out)
    from ..cache import check_run_options, settings_part
    from ..cache.checking import check_script_cached

    def compute(capture, store):
        result, files = check_script_cached(args.script, settings, store)
        return report(result, args, capture), files

    options = check_run_options(args.allow_sorry, out.json_mode, args.script, settings_part(settings))
    return replay_or_record(out, "check", options, [args.script], compute)


def report(result, args, out) -> int:
    ok = result.ok(allow_sorry=args.allow_sorry)
    if out.json_mode:
        # here only: the text report does not need the obligations' modules (start-up)
        from ..obligations.discharge import vacuity_json

        out.json({
            "script": result.path,
            "theory": result.theory_path,
            "task": result.task,
            "status": "ok" if ok else "failed",
            "sorries": result.sorries,
            "seconds": round(result.seconds, 3),
            "z3_version": result.z3_version,
            "theorems": [t.to_json() for t in result.theorems],
            "errors": [d.to_json() for d in result.errors],
            "warnings": [d.to_json() for d in result.warnings],
            "vacuous_theory": result.vacuous,
            "vacuity": vacuity_json(result.vacuity),
        })
    else:
        out.print(f"{result.path}: theory {result.theory_path}, task {result.task}")
        for t in result.theorems:
            out.print("")
            out.print(f"{t.kind} {t.name} (line {t.line}): {t.status}" + (f", using {', '.join(t.theorem.labels)}" if t.theorem and t.status == "proved" else ""))
            for s in t.steps:
                indent = "  " * (s.depth + 1)
                used = f"  [{', '.join(s.labels_used)}]" if s.labels_used else ""
                out.print(f"  {s.line:4d}  {_MARK.get(s.status, s.status):6s} {indent}{s.row_text()}{used}  ({s.seconds:.2f}s)")
        out.print("")
        proved = sum(1 for t in result.theorems if t.status == "proved")
        summary = f"{proved}/{len(result.theorems)} theorems proved"
        if result.sorries:
            summary += f", {result.sorries} sorry" + ("" if args.allow_sorry else " (failing the check; --allow-sorry accepts them)")
        if result.vacuous:
            summary += ", all vacuously (failing the check): " + inconsistency_sentence(result.vacuity)
        if result.errors and proved == len(result.theorems):
            # an error outside every proof (an unused definition that does not resolve) still fails the check
            n = len(result.errors)
            summary += f", but {n} error{'s' if n != 1 else ''} elsewhere in the script (failing the check)"
        summary += f" in {result.seconds:.2f} s (z3 {result.z3_version})"
        out.print(summary)
    for d in sorted(result.warnings + result.errors, key=lambda d: (d.span.line, d.span.column) if d.span else (0, 0)):
        out.diagnostic(d)
    if not result.theorems:
        out.stderr.write(f"{result.path}: error: the script states no theorem, so it proves nothing\n")
    if not result.errors and result.sorries and not args.allow_sorry:
        out.stderr.write(f"{result.path}: error: {result.sorries} sorry step{'s' if result.sorries != 1 else ''}: the proof is not complete\n")
    return EXIT_OK if ok else EXIT_FAILED
