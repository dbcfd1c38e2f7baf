"""Kernel rule *fair-cycle freedom*: any LTL property, by liveness to safety.

With P the fair product of the theory and ¬φ and its Biere–Artho–Schuppan
reduction (:mod:`tr_proofs.encode.liveness`, trusted): Init and Step its
first state and step, Bad "back at the saved state with every fairness
condition met", and I a formula over one state of the reduction::

      Init ⊨ I(0)                          (Z3 unsat of Init ∧ ¬I(0))
      I(1) ∧ Step(1, 2) ⊨ I(2)             (Z3 unsat of I(1) ∧ Step ∧ ¬I(2))
      I(1) ⊨ ¬Bad(1)                       (Z3 unsat of I(1) ∧ Bad(1))
      the state vector ranges over a finite set
    ─────────────────────────────────────────────────  fair-cycle freedom
                       T, C ⊢ φ

The invariant I comes from Spacer (Z3's IC3/PDR engine for Horn clauses,
through :func:`tr_proofs.solver.horn_invariant`), which is not trusted: the
rule checks the three premises itself, each an ordinary query through
:func:`~tr_proofs.kernel.oracle.discharge`, and the theorem's labels are
the union of their minimised cores (the assumptions the proof used).

Soundness.  Suppose a consistent trace τ of T running C violates φ.  Then τ
gives a fair run of the product (encode/liveness.py: the tableau of ¬φ and of
every LTL assumption with t(ψ, p) the truth of ψ at p, the fairness
conditions being the eventualities, each met infinitely often because τ
satisfies those formulas).  Its state vectors range over a finite set, so some
vector s occurs at positions l < k with every fairness condition met at some
position of l..k−1 (take l among the infinitely many positions where s
recurs, and k a later recurrence after each condition has been met once
more).  The run of the reduction that saves at l reaches, at k, a state where
saved holds, the state equals its copy and every seen flag is set: a Bad
state.  By the first two premises, I holds at every reachable state of the
reduction (induction over the run), so I holds there, against the third.
Hence no consistent trace violates φ.  Finiteness is needed only for the
recurrence: with an infinite sort in the vector the rule does not apply
(k-liveness would; it is not built yet).
"""

from __future__ import annotations

from typing import Optional

import z3

from ..diagnostics import RuleError, UnsupportedError
from ..lang import formula as L
from ..encode.liveness import Reduction, liveness_to_safety
from ..solver import horn_invariant
from .oracle import SolverQuery, SolverSettings, discharge
from .rules import Failure, _check, _restricted, _with_bounds, _word
from .theorem import _KERNEL, Check, Theorem
from .theory import KernelTheory, kernel_theory

RULE = "fair-cycle freedom (liveness to safety, invariant by Spacer, checked)"


def reduction(kt: KernelTheory, prop: L.Formula) -> Reduction:
    """The reduction the rule decides, for ``prop`` (may raise the
    UnsupportedError of a formula the encoding cannot take)."""
    return liveness_to_safety(kernel_theory(kt).encoding(), prop)


def fair_cycle_freedom(kt: KernelTheory, prop: L.Formula, settings: SolverSettings = SolverSettings(),
                       invariant: Optional[z3.BoolRef] = None) -> Theorem | Failure:
    """T, C ⊢ ``prop`` by fair-cycle freedom (the module docstring), or a
    Failure.  ``invariant``: a candidate over the reduction's current state;
    without one, Spacer is asked for it."""
    encoding = kernel_theory(kt).encoding()
    if isinstance(prop, (L.Entails,)):
        raise RuleError("fair-cycle freedom", "the property must be an LTL formula, not an assertion")
    try:
        red = liveness_to_safety(encoding, prop)
    except UnsupportedError as exc:
        return Failure(f"liveness to safety: {exc.message}")
    if red.infinite:
        shown = ", ".join(red.infinite[:3]) + (" ..." if len(red.infinite) > 3 else "")
        return Failure(f"liveness to safety needs a finite state space; {shown} range over an infinite sort")
    bounded = _restricted(encoding)
    if bounded:
        return Failure(bounded)
    if invariant is None:
        invariant, why = horn_invariant(red.init.background + red.init.goal + [c for _, c in red.init.labelled],
                                        red.step.background + [c for _, c in red.step.labelled], red.bad,
                                        red.first, red.current, red.after, settings)
        if invariant is None:
            return Failure(f"Spacer found no invariant ({why})")
    checks: list[Check] = []
    labels: list[str] = []

    def need(q: SolverQuery) -> Optional[Failure]:
        v = discharge(q, settings)
        checks.append(_check(q, v))
        if not v.unsat:
            return Failure(f"{q.description} is {_word(v)}", v, checks)
        labels.extend(x for x in v.labels_used if x not in labels)
        return None

    q = SolverQuery("the invariant holds in the first state of the fair product")
    q.labelled.extend(red.init.labelled)
    q.background.extend(red.init.background + red.init.goal)
    q.goal.append(z3.Not(red.at(invariant, 0)))
    failed = need(q)
    if failed:
        return failed
    q = SolverQuery("the invariant is kept by every step of the fair product")
    q.labelled.extend(red.step.labelled)
    q.background.extend(red.step.background + [invariant])
    q.goal.append(z3.Not(red.at(invariant, 2)))
    failed = need(q)
    if failed:
        return failed
    q = SolverQuery("the invariant excludes a fair lasso (back at the saved state, every fairness condition met)")
    q.background.append(invariant)
    q.goal.append(red.bad)
    failed = need(q)
    if failed:
        return failed
    return Theorem(_KERNEL, kt, prop, rule=RULE, labels=_with_bounds(encoding, labels), checks=tuple(checks),
                   note=f"{red.fairness} fairness condition{'s' if red.fairness != 1 else ''}, "
                        f"{len(red.current)} state variables")
