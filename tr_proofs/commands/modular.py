"""``tr-prove modular THEORY --procedure NAME [--rule J] [--max-length N]``.

The modular regression of a procedure's calling rules, for every call whose
list parameter has at most N items (kernel rule :func:`tr_proofs.kernel.
modular.callee_goal_regression`): each rule j > 1 that calls a procedure D
regresses on every trace on which D's contract holds,
``G((do D W bel g1(D)) => F bel g1(D))`` (g1: the guard of D's first rule),
for every value of the parameters at once (one Z3 query per rule).  Each
proved line names its premise; rules whose action is a primitive action are
listed as outside the rule (physics progress proves them per instance).

Exit status: 0 every calling rule asked for is proved; 1 some is not (with
the reason, and a countermodel where Z3 gave one); 2 bad input, or a guard the
symbolic encoding cannot evaluate ("not encoded").
"""

from __future__ import annotations

from ..diagnostics import InputError
from .verify import add_solver_arguments, settings_from

EXIT_OK, EXIT_FAILED = 0, 1


def add_arguments(parser) -> None:
    parser.add_argument("theory", metavar="THEORY", help="a theory file (.tr); only its program is used")
    parser.add_argument("--procedure", required=True, metavar="NAME", help="the procedure whose rules to prove, e.g. makeTower")
    parser.add_argument("--rule", type=int, action="append", metavar="J",
                        help="a rule number (repeatable; default: every rule after the first that calls a procedure)")
    parser.add_argument("--max-length", type=int, default=4, metavar="N",
                        help="the theorem covers lists of 0 to N items (default 4)")
    add_solver_arguments(parser)


def run(args, out) -> int:
    from ..kernel.modular import callee_goal_regression
    from ..logic.theory import load_theory

    if args.max_length < 0:
        raise InputError.at(None, "--max-length must be at least 0")
    settings = settings_from(args)
    theory = load_theory(args.theory)
    info = theory.program.procedures.get(args.procedure)
    if info is None or info.definition is None:
        known = ", ".join(sorted(n for n, i in theory.program.procedures.items() if i.definition is not None))
        raise InputError.at(None, f"--procedure {args.procedure}: no procedure of that name with rules (the program has {known})")
    rules = info.definition.rules
    asked = args.rule or []
    for j in asked:
        if not 2 <= j <= len(rules):
            raise InputError.at(None, f"--rule {j}: {args.procedure} has rules 1 to {len(rules)}, and regression is for rules 2 and after")
    results = []
    for j in (asked or range(2, len(rules) + 1)):
        item = _called(theory.program, rules[j - 1])
        if item is None:
            if asked:
                raise InputError.at(None, f"--rule {j}: rule {j} of {args.procedure} does not call a procedure")
            results.append((j, "outside", None))
            continue
        r = callee_goal_regression(theory, args.procedure, j, args.max_length, settings)
        results.append((j, "proved" if hasattr(r, "premises") else "unproved", r))
    failed = any(status == "unproved" for _, status, _ in results)
    if out.json_mode:
        out.json({"theory": theory.path, "procedure": args.procedure, "max_length": args.max_length,
                  "rules": [_json(j, status, r) for j, status, r in results]})
    else:
        out.print(f"{theory.path}: modular regression of {args.procedure}, parameters symbolic (a list parameter: 0 to {args.max_length} items)")
        for j, status, r in results:
            if status == "outside":
                out.print(f"rule {j}: outside this rule (its action is a primitive action or a tuple)")
            elif status == "proved":
                out.print(f"rule {j}: proved (modular regression, {sum(c.seconds for c in r.checks):.1f} s)")
                out.print("  " + r.render().replace("\n", "\n  "))
            else:
                out.print(f"rule {j}: not proved: {r.reason}")
    return EXIT_FAILED if failed else EXIT_OK


def _called(program, rule):
    act = rule.action
    if act is None or act.timed is not None or len(act.items) != 1:
        return None
    from ..lang import ast as A

    item = act.items[0]
    return item if A.call_key(item)[0] in program.procedures else None


def _json(j, status, r) -> dict:
    if status == "proved":
        return {"rule": j, "status": "proved", **r.to_json()}
    if status == "outside":
        return {"rule": j, "status": "outside", "reason": "its action is a primitive action or a tuple"}
    return {"rule": j, "status": "unproved", "reason": r.reason, "bounded": r.bounded}
