"""The proof obligations of a theory, per call instance and rule (DESIGN.md).

For the task call T and every ground call instance C reachable from it, with
up_j = active(C,1) ∨ … ∨ active(C,j−1) ∨ ¬do C:

=================  ===========================================================
regression(C, j)   j > 1: G(active(C,j) ⇒ F ¬active(C,j)), the paper's
                   Definition 2 (equivalently G(active(C,j) ⇒
                   ((active(C,j) W up_j) ⇒ F up_j)))
progress(C, j)     with ``--progress``: G(active(C,j) ⇒ F up_j)
goal(T)            F active(T, 1), or the theory's ``goal FORMULA``
invariant(label)   the theory's ``invariant (label) FORMULA``
completeness(C)    G(do C ⇒ g1 ∨ … ∨ gn), gi the existential closure of C's
                   guard i
ground_action      every variable of rule j's action is a parameter or bound
                   by the guard in a ? position (static)
live_rule(C, j)    some consistent trace reaches a state where rule j is active
vacuity            the assumptions admit a consistent infinite trace
=================  ===========================================================
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

from ..diagnostics import UnsupportedError
from ..lang import ast as A
from ..lang.ast import substitute_condition
from ..encode.percepts import PerceptTable
from ..encode.program import instantiate_call, reachable_instances, value_key
from ..encode.sorts import Sorts
from ..encode.symbolic import Evaluator
from ..lang import formula as L
from ..logic.theory import Theory

KINDS = ("vacuity", "completeness", "ground_action", "live_rule", "regression", "progress", "goal", "invariant")


@dataclass(frozen=True)
class Obligation:
    id: str
    kind: str
    call: Optional[str]
    rule: Optional[int]
    formula: Optional[L.Formula]
    call_term: Optional[A.Term] = field(default=None, compare=False)

    @property
    def title(self) -> str:
        if self.kind == "invariant":
            return f"invariant {self.id.split(':', 1)[1]}"
        where = self.call or ""
        if self.rule is not None:
            where += f" rule {self.rule}"
        return f"{self.kind} {where}".strip()


@dataclass
class ProgramSurvey:
    """The call instances reachable from the task, and what cannot be encoded."""

    instances: list = field(default_factory=list)
    schemas: dict = field(default_factory=dict)
    problems: list[UnsupportedError] = field(default_factory=list)


def survey(theory: Theory, task: A.Term) -> ProgramSurvey:
    out = ProgramSurvey()
    sorts = Sorts(theory.program, sources=[a.formula for a in theory.assumptions] + list(theory.init) + [task])
    try:
        table = PerceptTable(theory.program, sorts)
    except UnsupportedError as exc:
        out.problems.append(exc)
        table = None
    evaluator = Evaluator(theory.program, sorts)
    if table is None:
        root = instantiate_call(theory.program, task)
        out.instances = [root]
        return out
    out.instances, out.schemas, _ = reachable_instances(theory.program, task, evaluator, table, theory.task_span, out.problems)
    return out


def guard_formula(inst, rule: A.TelRule) -> L.Formula:
    """The existential closure of the guard of ``rule`` instantiated for ``inst``."""
    return L.Bel(substitute_condition(rule.guard, inst.params()), guard=True)


def obligations(theory: Theory, task: A.Term, *, progress: bool = False, found: Optional[ProgramSurvey] = None) -> list[Obligation]:
    found = found or survey(theory, task)
    out: list[Obligation] = [Obligation("vacuity", "vacuity", None, None, None)]
    for inst in found.instances:
        call = inst.call
        key = inst.text  # as written: the instance is identified by value (inst.key)
        rules = inst.rules
        out.append(Obligation(f"completeness:{key}", "completeness", key, None,
                              L.Always(L.Implies(L.Do(call), L.disj([guard_formula(inst, r) for r in rules]))), call))
        for j, _ in enumerate(rules, start=1):
            out.append(Obligation(f"ground_action:{key}#{j}", "ground_action", key, j, None, call))
        for j, _ in enumerate(rules, start=1):
            out.append(Obligation(f"live_rule:{key}#{j}", "live_rule", key, j, L.Eventually(L.Active(call, j)), call))
        for j in range(2, len(rules) + 1):
            act = L.Active(call, j)
            out.append(Obligation(f"regression:{key}#{j}", "regression", key, j,
                                  L.Always(L.Implies(act, L.Eventually(L.Not(act)))), call))
            if progress:
                up = L.disj([L.Active(call, i) for i in range(1, j)] + [L.Not(L.Do(call))])
                out.append(Obligation(f"progress:{key}#{j}", "progress", key, j,
                                      L.Always(L.Implies(act, L.Eventually(up))), call))
        if inst.key == value_key(task):
            goal = theory.goal if theory.goal is not None else L.Eventually(L.Active(call, 1))
            out.append(Obligation(f"goal:{key}", "goal", key, None, goal, call))
            for inv in theory.invariants:
                out.append(Obligation(f"invariant:{inv.tag}", "invariant", key, None, inv.formula, call))
    return out
