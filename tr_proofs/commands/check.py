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
    add_solver_arguments(parser)


def run(args, out) -> int:
    # here, not at the top: `tr-prove --help` imports every command module
    from ..obligations.discharge import vacuity_json
    from ..proof.checker import check_script

    if not args.script.endswith(".trp"):
        raise InputError.at(None, f"{args.script}: a proof script ends in .trp")
    result = check_script(args.script, settings_from(args))
    ok = result.ok(allow_sorry=args.allow_sorry)
    if out.json_mode:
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
