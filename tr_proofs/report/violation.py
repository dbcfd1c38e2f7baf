"""Where a confirmed counterexample violates the property: the step to mark.

Computed by the reference semantics (:mod:`tr_proofs.logic.semantics`) on the
decoded lasso, after the search has confirmed it; nothing here decides a
verdict.  The step is the first position of the state sequence where the
property's negation is witnessed:

* ``G φ``: the first step where φ fails (for ``G P`` the first step where P is
  false; for ``G(A ⇒ F B)`` the first step where A holds and B never follows);
* a formula without a temporal operator: the first step (it is a claim about
  state 0);
* ``F B``: no step; B holds at no step, neither before the loop nor on it;
* any other shape: no step is marked.

Steps are numbered from 1, as the counterexample table numbers them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from ..diagnostics import RuntimeEvalError, UnsupportedError
from ..lang import formula as L
from ..lang.printer import print_formula
from ..logic.ltl import LTLFormulaError, evaluate
from ..logic.semantics import TraceSemantics


@dataclass(frozen=True)
class ViolationPoint:
    step: Optional[int]  # 1-based; None when no single step witnesses the violation
    text: str  # one plain sentence, "" when nothing is said


def violation_point(theory, task, trace, rigid: Optional[dict], prop: L.Formula) -> ViolationPoint:
    """The step of ``trace`` (a confirmed counterexample to ``prop``) to mark, and a sentence saying why."""
    env = dict(rigid or {})
    f = prop
    # rigid variables fixed by the model (the negation's witnesses), as confirm() reads them
    while isinstance(f, L.Forall) and L.is_temporal(f.body) and all(v.name in env for v in f.vars):
        f = f.body
    stops = any(isinstance(g, L.Raises) for g in L.subformulas(prop))
    sem = TraceSemantics(theory, task, trace, stop_at_errors=stops)
    leaf = lambda g, i: sem.state_holds(g, i, env)  # noqa: E731
    show = lambda g: print_formula(g, unicode=True)  # noqa: E731
    try:
        if not L.is_temporal(f):
            if sem.state_holds(f, 0, env):
                return ViolationPoint(None, "")
            return ViolationPoint(1, f"{show(f)} is false at step 1")
        if isinstance(f, L.Always):
            values = evaluate(f.arg, trace.lasso, leaf)[f.arg]
            failing = [i for i, ok in enumerate(values) if not ok]
            if not failing:
                return ViolationPoint(None, "")
            step = failing[0] + 1
            body = f.arg
            if (isinstance(body, L.Implies) and isinstance(body.right, L.Eventually)
                    and not L.is_temporal(body.left) and not L.is_temporal(body.right.arg)):
                return ViolationPoint(step, f"at step {step} {show(body.left)} holds and {show(body.right.arg)} "
                                            "never holds from there on, the loop included")
            if not L.is_temporal(body):
                return ViolationPoint(step, f"step {step} is the first step where {show(body)} is false")
            return ViolationPoint(step, f"step {step} is the first step where {show(body)} does not hold")
        if isinstance(f, L.Eventually) and not L.is_temporal(f.arg):
            values = evaluate(f.arg, trace.lasso, leaf)[f.arg]
            if any(values):
                return ViolationPoint(None, "")
            return ViolationPoint(None, f"no single step violates it: {show(f.arg)} holds at no step, "
                                        "neither before the loop nor on it, so it never holds")
    except (LTLFormulaError, UnsupportedError, RuntimeEvalError):
        # a shape the step-wise evaluator does not take (a quantifier over a
        # temporal body): the counterexample stands, no step is marked
        return ViolationPoint(None, "")
    return ViolationPoint(None, "")
