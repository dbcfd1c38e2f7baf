"""``tr-prove verify THEORY --ltl FORMULA [--task CALL] [--bound K]``.

Proves or refutes one LTL property of a theory.  "proved" means the kernel
proved it (state validity or k-induction), with the assumptions it used;
"refuted" comes with a lasso counterexample that the reference semantics has
confirmed; anything else is "unknown", with what was tried.

When the property is not refuted, the theory's vacuity obligation is checked
too: if the assumptions admit no trace, the status line says "vacuously",
``--json`` has ``"vacuous_theory": true`` and the ``vacuity`` object (status,
method, the conflicting labels in ``assumptions_used``, notes), and the exit
status is 1.

Exit status: 0 proved (of a theory that has a trace, or whose vacuity is
unknown); 1 refuted, unknown, or proved of inconsistent assumptions; 2 bad input.
"""

from __future__ import annotations

import argparse
import math

from ..diagnostics import DiagnosticSink, InputError

EXIT_OK, EXIT_FAILED = 0, 1


#: the longest --timeout: Z3 takes a timeout in milliseconds as a 32-bit
#: unsigned number, so 2^32 ms or more would wrap round to a tiny timeout
MAX_TIMEOUT_SECONDS = (2 ** 32 - 1) // 1000


def timeout_seconds(text: str) -> float:
    """``--timeout SECONDS``: a finite number above 0 and at most
    :data:`MAX_TIMEOUT_SECONDS` (about 49 days); anything else is a usage error."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number of seconds: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number of seconds")
    if value <= 0:
        return value  # settings_from says "--timeout must be positive"
    if value > MAX_TIMEOUT_SECONDS:
        raise argparse.ArgumentTypeError(f"{text!r}: at most {MAX_TIMEOUT_SECONDS} seconds (Z3 counts milliseconds in 32 bits)")
    if value * 1000 < 1:
        raise argparse.ArgumentTypeError(f"{text!r}: at least 0.001 seconds (Z3 counts whole milliseconds)")
    return value


def add_solver_arguments(parser) -> None:
    parser.add_argument("--timeout", type=timeout_seconds, default=60.0, metavar="SECONDS",
                        help=f"per solver query, at most {MAX_TIMEOUT_SECONDS}; a query that runs out is reported unknown (default 60)")
    parser.add_argument("--seed", type=int, default=0, metavar="N", help="Z3's random seed (fixed by default, so verdicts repeat)")
    parser.add_argument("--smt2", metavar="DIR", help="write every solver query as an SMT-LIB2 file in DIR, to check it with another solver")


def add_arguments(parser) -> None:
    parser.add_argument("theory", metavar="THEORY", help="a theory file (.tr)")
    parser.add_argument("--ltl", required=True, metavar="FORMULA", help="the property, e.g. 'G(bel see(bottle, close, centre) => not (exists S. do move(S)))'")
    parser.add_argument("--task", metavar="CALL", help="the task call (default: the theory's task)")
    parser.add_argument("--bound", type=int, default=20, metavar="K", help="the largest lasso and induction depth tried (default 20)")
    parser.add_argument("--no-physics", action="store_true",
                        help="do not try the paper's argument through a physics assumption for G(A => F B) and F B "
                             "(bounded model checking and k-induction only)")
    add_solver_arguments(parser)


def settings_from(args):
    from ..solver import SolverSettings

    if args.timeout <= 0:
        raise InputError.at(None, "--timeout must be positive")
    if args.smt2:
        from ..files import prepare_output_dir

        prepare_output_dir(args.smt2, "--smt2")
    return SolverSettings(timeout=args.timeout, seed=args.seed, smt2_dir=args.smt2)


def task_from(args, theory):
    if args.task is None:
        if theory.task is None:
            raise InputError.at(None, f"{theory.path} has no task", "add `task CALL` to the theory or give --task CALL")
        return theory.task
    # the parser (and lark) only for a --task to parse: the theory's own task
    # comes with its tree, which may have been read back without them
    from ..program.check import check_ground_call
    from ..syntax.parser import parse_term

    task = parse_term(args.task, "--task")
    sink = DiagnosticSink()
    check_ground_call(theory.program, task, sink, what="task")
    sink.raise_if_errors()
    return task


def run(args, out) -> int:
    from ..lang.printer import print_formula, print_term
    from ..logic.resolve import resolve_property
    from ..logic.theory import load_theory
    from ..obligations.discharge import vacuity_json
    from ..report.trace import counterexample_json, format_counterexample
    from ..report.violation import violation_point
    from ..syntax.parser import parse_formula
    from ..verify import verify_property

    if args.bound < 1:
        raise InputError.at(None, "--bound must be at least 1")
    settings = settings_from(args)
    theory = load_theory(args.theory)
    task = task_from(args, theory)
    prop = resolve_property(theory, parse_formula(args.ltl, "--ltl"))
    result = verify_property(theory, prop, task=task, bound=args.bound, settings=settings, progress=not args.no_physics)
    cex = result.counterexample
    violation = violation_point(theory, task, cex.trace, cex.rigid, prop) if cex else None
    if out.json_mode:
        out.json({
            "theory": theory.path,
            "task": print_term(task),
            "property": print_formula(prop),
            "status": result.status,
            "method": result.method,
            "bound": result.bound,
            "seconds": round(result.seconds, 3),
            "assumptions_used": list(result.labels),
            "notes": result.notes,
            "z3_version": result.z3_version,
            "counterexample": counterexample_json(theory, task, cex.trace, cex.rigid, violation) if cex else None,
            "vacuous_theory": result.vacuous,
            "vacuity": vacuity_json(result.vacuity),
        })
    else:
        out.print(f"{theory.path}: task {print_term(task)}")
        out.print(f"  property: {print_formula(prop, unicode=True)}")
        vacuous = {"proved": ", vacuously: the assumptions admit no trace", "unknown": "; the assumptions admit no trace"}
        out.print(f"  status:   {result.status} ({result.method})" + (vacuous[result.status] if result.vacuous else ""))
        if result.status == "proved":
            out.print(f"  assumptions used: {', '.join(result.labels) or 'none'}")
        if result.vacuous:
            out.print(f"  vacuous:  {inconsistency_sentence(result.vacuity)}")
        for note in result.notes:
            out.print(f"  note: {note}")
        reached = f"bound {result.bound}" if result.status != "unknown" or result.bound == args.bound else \
            f"searched to bound {result.bound} of {args.bound}"
        out.print(f"  time: {result.seconds:.2f} s, {reached}, z3 {result.z3_version}")
        if cex is not None:
            out.print("")
            out.print("counterexample:")
            out.print(format_counterexample(theory, task, cex.trace, cex.rigid, violation))
    # a theory without a trace proves everything: that is no pass
    return EXIT_OK if result.status == "proved" and not result.vacuous else EXIT_FAILED


def inconsistency_sentence(vacuity) -> str:
    """What `verify` and `check` say when the vacuity obligation is refuted."""
    labels = ", ".join(vacuity.labels) or "the theory's own constraints"
    return f"{labels} conflict ({vacuity.method}): no trace satisfies them, so every theorem of this theory is vacuous"
