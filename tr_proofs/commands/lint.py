"""tr-prove lint FILE: parse, type and mode check a program or theory, and
summarise it.

The summary (stdout) lists the program's types, percepts, primitive actions
(durative or discrete), procedures with their rule counts, relations,
functions and QuLog actions, and for a theory its environment variables, which of them actions
change (declared with ``actuated`` or inferred from the action assumptions),
the assumptions by kind and the task.  Warnings and then errors follow on
stderr, each as ``FILE:LINE:COL: severity: message`` with the source line and a
caret.  With ``--json`` stdout holds one JSON document with the summary and the
diagnostics.  Exit status 0 when there is no error, 2 otherwise.
"""

from __future__ import annotations

import os
from typing import TYPE_CHECKING, Optional

if TYPE_CHECKING:
    from ..lang import ast as A

from ..diagnostics import Diagnostic

EXIT_OK, EXIT_INPUT = 0, 2


def add_arguments(parser) -> None:
    parser.add_argument("file", metavar="FILE", help="a TeleoR program (.qlg) or theory (.tr)")


def run(args, out) -> int:
    from ..logic.theory import check_theory_file

    result = check_theory_file(args.file)
    summary = summarise(result.theory) if result.theory is not None else None
    errors, warnings = result.errors, result.warnings
    if out.json_mode:
        out.json({
            "file": args.file,
            "kind": _kind(args.file),
            "ok": not errors,
            "summary": summary,
            "errors": len(errors),
            "warnings": len(warnings),
            "diagnostics": [d.to_json() for d in warnings + errors],
        })
    elif summary is not None:
        for line in summary_lines(summary):
            out.print(line)
    for d in warnings + errors:
        out.diagnostic(d)
    if not out.json_mode:
        out.print(f"{_count(len(errors), 'error')}, {_count(len(warnings), 'warning')}")
    return EXIT_INPUT if errors else EXIT_OK


# ----------------------------------------------------------------- the summary


def summarise(theory) -> dict:
    """The lint summary of a loaded theory (or program) as plain data."""
    from ..program.builtins import system_hook
    from ..program.check import robotic_action_signatures
    from ..lang import ast as A
    from ..lang.printer import print_formula, print_term, print_type, print_type_body

    p = theory.program
    types = [{"name": name, "definition": f"def {_type_head(td)} {print_type_body(td.body)}",
              "open": isinstance(td.body, A.EnumType) and td.body.open}
             for name, td in p.types.items()]
    percepts = [{"name": n, "signature": _sig(i.sig, print_type)} for n, i in p.percepts.items()]
    actions = [{"name": n, "signature": _sig(i.sig, print_type), "durative": i.durative,
                "kind": "durative" if i.durative else "discrete"} for n, i in p.actions.items()]
    actions += [{"name": n, "signature": _sig(sig, print_type), "durative": True, "kind": "durative (robotic_action)"}
                for n, sig in robotic_action_signatures(p).items() if n not in p.actions]
    procedures = [{"name": n, "signature": _sig(i.sig, print_type) if i.sig is not None else f"{n}/{i.arity}",
                   "keyword": i.keyword, "declared": i.sig is not None, "defined": i.definition is not None,
                   "rules": len(i.rules)} for n, i in p.procedures.items()]
    relations = [{"name": n, "signature": _sig(i.sig, print_type) if i.sig is not None else f"{n}/{i.arity}",
                  "keyword": i.keyword, "rules": len(i.rules)} for n, i in p.relations.items()
                 if not (n in p.functions and i.sig is None)]
    functions = [{"name": n, "signature": _sig(i.sig, print_type) if i.sig is not None else n,
                  "rules": len(i.rules) + len(p.relations[n].rules if n in p.relations and p.relations[n].sig is None else [])}
                 for n, i in p.functions.items()]
    acts = [{"name": n, "signature": _sig(i.sig, print_type) if i.sig is not None
             else f"{n} (declared by the system)" if system_hook(n) is not None else f"{n} (undeclared)",
             "rules": len(i.rules)} for n, i in p.acts.items()]
    actuated = set(theory.actuated)
    env = [{"name": n, "type": print_type(v.type), "actuated": n in actuated} for n, v in theory.env.items()]
    assumptions = _assumptions(theory, print_formula)
    kinds: dict[str, list[str]] = {}
    for a in assumptions:
        kinds.setdefault(a["kind"], []).append(f"({a['label']})")
    return {
        "path": theory.path,
        "files": [m.path for m in theory.modules],
        "types": types,
        "percepts": percepts,
        "actions": actions,
        "procedures": procedures,
        "relations": relations,
        "functions": functions,
        "acts": acts,
        "env": env,
        "actuated": {"names": list(theory.actuated),
                     "source": "declared" if theory.actuated_declared else "inferred from the action assumptions"},
        "assumptions": assumptions,
        "assumptions_by_kind": kinds,
        "task": print_term(theory.task) if theory.task is not None else None,
    }


def _assumptions(theory, print_formula) -> list[dict]:
    """Every assumption written in the theory, in order, with its resolved
    formula when it resolved (its text as parsed otherwise)."""
    from ..lang import ast as A

    resolved = {a.label: a for a in theory.assumptions}
    out = []
    for module in theory.modules:
        for item in module.items:
            if isinstance(item, A.Assume):
                a = resolved.get(item.label)
                formula = a.formula if a is not None and a.span == item.span else item.formula
                out.append({"label": item.label, "kind": item.kind, "formula": print_formula(formula),
                            "line": item.span.line if item.span is not None else None})
    return out


def summary_lines(s: dict) -> list[str]:
    """The summary as text lines, section by section."""
    lines = [f"{s['path']}" + (f" (with {', '.join(os.path.basename(f) for f in s['files'][:-1])})" if len(s["files"]) > 1 else "")]

    def section(title: str, rows: list[str]) -> None:
        lines.append(f"{title}:" + ("" if rows else " none"))
        lines.extend("  " + r for r in rows)

    section("types", [t["definition"] for t in s["types"]])
    section("percepts", [p["signature"] for p in s["percepts"]])
    section("actions", _columns([(a["signature"], a["kind"]) for a in s["actions"]]))
    section("procedures", _columns([(p["signature"], _rules(p)) for p in s["procedures"]]))
    section("relations", _columns([(r["signature"], f"{r['keyword']}, {_count(r['rules'], 'rule')}" if r["keyword"] != "dyn" else "dyn")
                                   for r in s["relations"]]))
    section("functions", _columns([(f["signature"], _count(f["rules"], "rule")) for f in s["functions"]]))
    if s["acts"]:
        section("QuLog actions (act)", _columns([(a["signature"], _count(a["rules"], "rule")) for a in s["acts"]]))
    if s["env"] or s["assumptions"] or s["task"]:
        section("environment", _columns([(f"{e['name']} : {e['type']}", "actuated" if e["actuated"] else "")
                                         for e in s["env"]]))
        act = s["actuated"]
        lines.append(f"actuated: {', '.join(act['names']) or 'none'} ({act['source']})")
        rows = []
        for kind in ("sensor", "action", "physics", "system"):
            labelled = [a for a in s["assumptions"] if a["kind"] == kind]
            for a in labelled:
                rows.append(f"{kind:<8} ({a['label']}) {a['formula']}")
        for a in s["assumptions"]:
            if a["kind"] not in ("sensor", "action", "physics", "system"):
                rows.append(f"{a['kind']:<8} ({a['label']}) {a['formula']}")
        section("assumptions", rows)
        lines.append(f"task: {s['task'] or 'none'}")
    return lines


def _rules(p: dict) -> str:
    if not p["defined"]:
        return "declared, not defined"
    text = _count(p["rules"], "rule")
    if p["keyword"] != "tel":
        text += f" ({p['keyword']})"
    return text


def _columns(rows: list[tuple[str, str]]) -> list[str]:
    if not rows:
        return []
    width = max(len(a) for a, _ in rows)
    return [f"{a:<{width}}  {b}".rstrip() for a, b in rows]


def _sig(sig: Optional[A.Signature], print_type) -> str:
    params = []
    for p in sig.params:
        text = print_type(p.type)
        if p.name:
            text = f"{p.name}: {text}"
        params.append(text)
    out = f"{sig.name}({', '.join(params)})"
    if sig.result is not None:
        out += f" -> {print_type(sig.result)}"
    return out


def _type_head(td: A.TypeDef) -> str:
    return td.name + (f"({', '.join(td.params)})" if td.params else "")


def _kind(path: str) -> str:
    return "theory" if path.endswith(".tr") else "program"


def _count(n: int, word: str) -> str:
    return f"{n} {word}{'s' if n != 1 else ''}"


__all__ = ["add_arguments", "run", "summarise", "summary_lines", "Diagnostic"]
