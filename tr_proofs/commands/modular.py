"""``tr-prove modular THEORY --procedure NAME [--rule J] [--max-length N]``.

The modular regression of a procedure's calling rules, for every call whose
list parameter has at most N items (kernel rule :func:`tr_proofs.kernel.
modular.callee_goal_regression`): each rule j > 1 that calls a procedure D
regresses on every trace on which D's contract holds,
``G((do D W bel g1(D)) => F bel g1(D))`` (g1: the guard of D's first rule),
for every value of the parameters at once (one Z3 query per rule).  Each
proved line names its premise; rules whose action is a primitive action are
listed as outside the rule (physics progress proves them per instance).

With ``--contracts`` the contracts are discharged too, in the kernel theory
of the theory and its task (:mod:`tr_proofs.obligations.contracts`): each
call of another procedure by the kernel's ranked-contract rule over the
primitive actions, with the measure given by ``--measure``, and each call of
the procedure itself from the regressions of its rules, shorter lists first.
Every rule 2 … n of every call of the procedure on the task's chain is then
reported "unconditional" only when its regression is a kernel theorem whose
premises are all kernel theorems, with every assumption it used.

Exit status: 0 every calling rule asked for is proved (with ``--contracts``:
and every rule of the chain is unconditional); 1 some is not (with the
reason, and a countermodel where Z3 gave one); 2 bad input, or a guard the
symbolic encoding cannot evaluate ("not encoded").
"""

from __future__ import annotations

from ..diagnostics import InputError
from .verify import add_solver_arguments, settings_from, task_from

EXIT_OK, EXIT_FAILED = 0, 1


def add_arguments(parser) -> None:
    parser.add_argument("theory", metavar="THEORY", help="a theory file (.tr); only its program is used")
    parser.add_argument("--procedure", required=True, metavar="NAME", help="the procedure whose rules to prove, e.g. makeTower")
    parser.add_argument("--rule", type=int, action="append", metavar="J",
                        help="a rule number (repeatable; default: every rule after the first that calls a procedure)")
    parser.add_argument("--max-length", type=int, default=4, metavar="N",
                        help="the theorem covers lists of 0 to N items (default 4)")
    parser.add_argument("--contracts", action="store_true",
                        help="also prove the callees' contracts in the theory (its task, or --task) and report the "
                             "regressions of every rule of the task's chain of calls, unconditional where every "
                             "contract they rest on is a kernel theorem")
    parser.add_argument("--measure", action="append", default=[], metavar="SPEC",
                        help="with --contracts: the measure of a callee's contract, "
                             "'PROC(X, ..): ITEM; ITEM ...', ITEM a state formula or 'for V: TYPE. FORMULA' "
                             "(counted once per value); the measure is how many items hold (repeatable, one per procedure)")
    parser.add_argument("--task", metavar="CALL", help="with --contracts: the task call (default: the theory's task)")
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
    if args.contracts:
        return _contracts(args, out, theory, settings, results, failed)
    if args.measure or args.task:
        raise InputError.at(None, "--measure and --task are for --contracts")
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


def _contracts(args, out, theory, settings, results, failed) -> int:
    from ..kernel.theorem import Theorem
    from ..kernel.theory import KernelTheory
    from ..lang.printer import print_formula, print_term
    from ..obligations.contracts import chain_calls, parse_measure, unconditional

    measures = {}
    for text in args.measure:
        spec = parse_measure(theory.program, text)
        if spec.procedure in measures:
            raise InputError.at(None, f"--measure: two measures for {spec.procedure}")
        measures[spec.procedure] = spec
    task = task_from(args, theory)
    if A_call_name(task) != args.procedure:
        raise InputError.at(None, f"--contracts: the task {print_term(task)} is not a call of {args.procedure}")
    kt = KernelTheory.load(theory, task)
    outcome = unconditional(kt, args.procedure, args.max_length, measures, settings)

    def good(th) -> bool:
        return isinstance(th, Theorem) and th.closed and not th.exists and not th.admitted

    rows = []
    for call in chain_calls(theory.program, task, args.procedure):
        shown = print_term(call)
        for (c, j), th in outcome.regressions.items():
            if c != shown:
                continue
            row = {"call": shown, "rule": j, "unconditional": good(th)}
            if good(th):
                row.update(status="proved", statement=print_formula(th.formula), by=th.rule,
                           contracts=[print_formula(p.formula) for p in th.premises if p.rule.startswith("ranked contract")],
                           assumptions_used=list(th.labels))
            else:
                row.update(status="unproved", reason=th.reason if hasattr(th, "reason") else str(th))
            rows.append(row)
    leaf_rows = []
    for (shown, j), th in outcome.leaf_rules.items():
        row = {"call": shown, "rule": j, "status": "proved" if good(th) else "unproved"}
        if good(th):
            row.update(statement=print_formula(th.formula), by=th.rule, assumptions_used=list(th.labels))
        else:
            row.update(reason=th.reason)
        leaf_rows.append(row)
    contracts = []
    for shown, th in outcome.contracts.items():
        entry = {"call": shown, "status": "proved" if good(th) else "unproved"}
        if good(th):
            entry.update(formula=print_formula(th.formula), by=th.rule, note=th.note, assumptions_used=list(th.labels),
                         checks=[{"description": c.description, "seconds": round(c.seconds, 3)} for c in th.checks])
        else:
            entry.update(reason=th.reason)
        contracts.append(entry)
    from ..strategies import theory_vacuity

    # a theory whose assumptions admit no trace proves everything: say so
    vacuity = theory_vacuity(theory, task, bound=6, settings=settings, kernel=kt)
    every = bool(rows) and all(r["unconditional"] for r in rows) and not failed and vacuity.status != "refuted"
    if out.json_mode:
        out.json({"theory": theory.path, "procedure": args.procedure, "max_length": args.max_length,
                  "task": print_term(task), "unconditional": every,
                  "vacuity": {"status": vacuity.status, "method": vacuity.method, "labels": list(vacuity.labels)},
                  "measures": [m.text for m in measures.values()],
                  "rules": [_json(j, status, r) for j, status, r in results],
                  "instances": rows, "contracts": contracts, "callee_rules": leaf_rows})
    else:
        out.print(f"{theory.path}: task {print_term(task)}: the rules of every {args.procedure} call on its chain, "
                  f"with the callees' contracts proved (lists of 0 to {args.max_length} items)")
        for j, status, r in results:
            if status == "unproved":
                out.print(f"modular rule {j}: not proved: {r.reason}")
        for e in contracts:
            if e["status"] == "proved":
                th = outcome.contracts[e["call"]]
                spec = measures.get(e["call"].split("(")[0])
                measure = f"--measure '{spec.text}'" if spec is not None else "none"
                out.print(f"contract {e['call']}: proved ({e['by']} over {len(th.premises)} modes; measure: {measure})")
            else:
                out.print(f"contract {e['call']}: not proved: {e['reason']}")
        for r in rows:
            if r["unconditional"]:
                out.print(f"rule {r['rule']} of {r['call']}: proved, unconditional ({r['by']})")
            else:
                out.print(f"rule {r['rule']} of {r['call']}: not proved: {r['reason']}")
        for r in leaf_rows:
            if r["status"] == "proved":
                out.print(f"callee rule {r['rule']} of {r['call']}: proved ({r['by']})")
            else:
                out.print(f"callee rule {r['rule']} of {r['call']}: not proved: {r['reason']}")
        labels = list(dict.fromkeys(x for r in rows if r["unconditional"] for x in r["assumptions_used"]))
        out.print(f"assumptions used: {', '.join(labels) or 'none'}")
        trace = {"proved": "yes", "refuted": "no: the assumptions conflict, every theorem above is vacuous",
                 "unknown": "not shown"}[vacuity.status]
        out.print(f"the theory has a consistent trace: {trace} ({vacuity.method})")
        out.print("unconditional: " + ("yes, every rule of every call on the chain" if every else "no"))
    return EXIT_OK if every else EXIT_FAILED


def A_call_name(call) -> str:
    from ..lang import ast as A

    return A.call_key(call)[0]
