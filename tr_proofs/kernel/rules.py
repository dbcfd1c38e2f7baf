"""The kernel's inference rules for trace properties.

Every rule here either returns a :class:`~tr_proofs.kernel.theorem.Theorem` or
a :class:`Failure` saying why not; none trusts a caller's claim.  A rule that
rests on Z3 builds its own queries from the theory encoding and decides them
through :func:`~tr_proofs.kernel.discharge.discharge`; an encoding that
restricts the state space (bounded fact slots, an unfolding depth, unnamed
values of an open enumeration) never yields a theorem.

k-induction (for P a state formula or a window formula)::

      Init ∧ Cons(0..k−1) ⊨ P(0) ∧ … ∧ P(k−1)          (base, Z3 unsat)
      Cons(0..k) ∧ P(0) ∧ … ∧ P(k−1) ⊨ P(k)            (step, Z3 unsat)
    ───────────────────────────────────────────────────  k-induction
                          T, C ⊢ G P

where Cons(0..n) is n+1 consecutive states satisfying the per-state
constraints (Action formula, sensor and action assertions, frame) and the
window system assumptions between neighbours.

State validity (the case k = 0: no hypothesis, no base)::

      Cons(0) ⊨ P                                      (Z3 unsat)
    ───────────────────────────────────────────────────  state validity
                          T, C ⊢ G P
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import z3

from ..diagnostics import SoundnessError
from ..logic import formula as L
from .discharge import Query, SolverSettings, Verdict, discharge
from .theorem import _KERNEL, Check, Context, Theorem


@dataclass
class Failure:
    """Why a rule did not produce a theorem: a countermodel (``verdict.model``),
    an unknown or a timeout from Z3, or a bound the proof would rest on."""

    reason: str
    verdict: Optional[Verdict] = None
    checks: list[Check] = field(default_factory=list)

    @property
    def countermodel(self) -> bool:
        return self.verdict is not None and self.verdict.status == "sat"


def _check(query: Query, verdict: Verdict) -> Check:
    return Check(query.description, verdict.labels_used, verdict.seconds)


def _restricted(encoding) -> Optional[str]:
    notes = encoding.restrictions
    if notes:
        return "the encoding is bounded: " + "; ".join(notes)
    return None


def k_induction(context: Context, encoding, prop: L.Formula, k: int,
                settings: SolverSettings = SolverSettings()) -> Theorem | Failure:
    """T, C ⊢ G P by k-induction (k ≥ 1), or a Failure."""
    from ..encode.bmc import TraceEncoder, inductive_body

    if k < 1:
        raise SoundnessError(f"k-induction needs k ≥ 1, not {k}")
    body = inductive_body(prop)
    if body is None:
        raise SoundnessError("k-induction applies to G P with P a state or window formula")
    te = TraceEncoder(encoding)
    checks: list[Check] = []
    base_q = te.base_query(body, k)
    base = discharge(base_q, settings)
    checks.append(_check(base_q, base))
    if not base.unsat:
        return Failure(f"the base case for k = {k} is {_word(base)}", base, checks)
    step_q = te.step_query(body, k)
    step = discharge(step_q, settings)
    checks.append(_check(step_q, step))
    if not step.unsat:
        return Failure(f"the step case for k = {k} is {_word(step)}", step, checks)
    bounded = _restricted(encoding)
    if bounded:
        return Failure(bounded, None, checks)
    labels = tuple(dict.fromkeys(base.labels_used + step.labels_used))
    return Theorem(_KERNEL, context, prop, rule=f"k-induction (k = {k})", labels=labels, checks=tuple(checks))


def state_validity(context: Context, encoding, body: L.Formula,
                   settings: SolverSettings = SolverSettings()) -> Theorem | Failure:
    """T, C ⊢ G P for a state formula P that holds in every consistent state."""
    from ..encode.bmc import TraceEncoder

    if L.is_temporal(body):
        raise SoundnessError("state validity applies to a temporal-free formula")
    te = TraceEncoder(encoding)
    q = Query("state validity")
    te.add_state(q, 0)
    q.goal.append(z3.Not(encoding.state_formula(body, 0, {})))
    v = discharge(q, settings)
    checks = [_check(q, v)]
    if not v.unsat:
        return Failure(f"the state formula is {_word(v)}", v, checks)
    bounded = _restricted(encoding)
    if bounded:
        return Failure(bounded, None, checks)
    return Theorem(_KERNEL, context, L.Always(body), rule="state validity", labels=v.labels_used, checks=tuple(checks))


def _word(v: Verdict) -> str:
    if v.status == "sat":
        return "falsifiable"
    if v.status == "unknown":
        return f"unknown to Z3 ({v.reason})"
    return v.status
