"""Helpers shared by the runtime tests: build programs from text, run queries,
evaluate calls, and assert in the runtime's own words."""

from __future__ import annotations

from pathlib import Path
from typing import Iterable, Optional

from tr_proofs.diagnostics import DiagnosticSink
from tr_proofs.lang import ast as A
from tr_proofs.program.model import Program, build_program
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.theory import load_theory
from tr_proofs.runtime.evaluate import Evaluation, evaluate_call
from tr_proofs.runtime.solve import Solver
from tr_proofs.runtime.store import BeliefStore
from tr_proofs.syntax.parser import parse_program, parse_term, parse_theory_text

REPO = Path(__file__).resolve().parents[2]
BOTTLE_THEORY = REPO / "theories" / "bottle_robot.tr"
DATA = Path(__file__).resolve().parent / "data"


def program(text: str) -> Program:
    """A program from source text, without the static checks (so tests can
    build programs that only fail at run time)."""
    sink = DiagnosticSink()
    prog = build_program([parse_program(text, "<test>")], sink)
    if sink.errors:
        raise AssertionError("test program does not build: " + "; ".join(d.message for d in sink.errors))
    return prog


def theory_program(text: str) -> Program:
    sink = DiagnosticSink()
    return build_program([parse_theory_text(text, "<test.tr>")], sink)


def bottle_program() -> Program:
    return load_theory(str(BOTTLE_THEORY)).program


def facts(*texts: str) -> list[A.Term]:
    return [parse_term(t) for t in texts]


def store(prog: Program, *texts: str) -> BeliefStore:
    return BeliefStore(prog, facts(*texts))


def condition(text: str) -> A.Condition:
    """A guard written in TeleoR syntax, parsed as the guard of a one-rule procedure."""
    module = parse_program(f"q__() {{ {text} ~> () }}", "<query>")
    proc = next(module.of_type(A.Procedure))
    return proc.rules[0].guard


def solutions(prog: Program, query: str, *percepts: str, bindings: Optional[dict] = None, solver: Optional[Solver] = None) -> list[dict[str, str]]:
    """Every solution of ``query``, with values printed as TeleoR source."""
    solver = solver or Solver(prog)
    out = []
    for sol in solver.solve(condition(query), store(prog, *percepts), bindings or {}):
        out.append({k: print_term(v) for k, v in sol.items()})
    return out


def first(prog: Program, query: str, *percepts: str, **kw) -> Optional[dict[str, str]]:
    sols = solutions(prog, query, *percepts, **kw)
    return sols[0] if sols else None


def evaluate(prog: Program, call: str, *percepts: str, **kw) -> Evaluation:
    return evaluate_call(prog, parse_term(call), store(prog, *percepts), Solver(prog), **kw)


def shown(terms: Iterable[A.Term]) -> list[str]:
    return [print_term(t) for t in terms]


def chain(ev: Evaluation) -> list[tuple[str, int]]:
    """The firing chain as (call, rule) pairs."""
    return [(print_term(f.call), f.rule) for f in ev.firings]


def do_facts(ev: Evaluation) -> set[str]:
    return {print_term(t) for t in ev.do_facts}
