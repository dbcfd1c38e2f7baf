"""Kernel rule *fair-cycle freedom*: any LTL property, by liveness to safety.

With P the fair product of the theory and ¬φ and its Biere–Artho–Schuppan
reduction (:mod:`tr_proofs.encode.liveness`, trusted): Init and Step its
first state and step, Bad "back at the saved state with every fairness
condition met", and I a formula over one state of the reduction::

      Init ⊨ I(0)                          (Z3 unsat of Init ∧ ¬I(0))
      I(1) ∧ Step(1, 2) ⊨ I(2)             (Z3 unsat of I(1) ∧ Step ∧ ¬I(2))
      I(1) ⊨ ¬Bad(1)                       (Z3 unsat of I(1) ∧ Bad(1))
      the state vector ranges over a finite set: Booleans and enumerations,
        and Ints x with lo ≤ x ≤ hi      (Z3 unsat of Init ∧ ¬B(0), of Step ∧ ¬B(2))
    ─────────────────────────────────────────────────  fair-cycle freedom
                       T, C ⊢ φ

The invariant I comes from an oracle, by default Spacer (Z3's IC3/PDR engine
for Horn clauses, through :func:`tr_proofs.solver.horn_invariant`); the
strategies use :mod:`tr_proofs.search.explicit`, which strengthens Spacer's
system by an explicit world graph.  No oracle is trusted (each sees a copy of
the reduction, and what it returns is only a candidate): the rule checks the
three premises itself, each an ordinary query through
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
(k-liveness would; it is not built yet).  An Int constant of the vector is
finite when the first state (Init) and the state every step reaches (Step's
second state) bound it, B the conjunction of the bounds: every state of the
fair run is one of these.  The bounds are the optimiser's candidates
(:func:`tr_proofs.solver.integer_bounds`, not trusted); the rule proves them,
and their cores join the theorem's labels (a block's position is bounded by
the world assumption that says where a block can be).  Without that check a
counter that grows for ever, which never comes back to a state, would "prove"
any eventuality (tests/kernel/test_liveness_bounds.py).  The invariant may
read only the current state vector (else it would not move with it).
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Optional

import z3

from ..diagnostics import RuleError, UnsupportedError
from ..lang import formula as L
from ..encode.liveness import Reduction, liveness_to_safety
from ..solver import free_constants, horn_invariant, integer_bounds
from .oracle import SolverQuery, SolverSettings
from .rules import Failure, Premises, _restricted, _with_bounds
from .theorem import _KERNEL, Check, Theorem
from .theory import KernelTheory, kernel_theory

RULE = "fair-cycle freedom (liveness to safety, invariant by Spacer, checked)"


def reduction(kt: KernelTheory, prop: L.Formula) -> Reduction:
    """The reduction the rule decides, for ``prop`` (may raise the
    UnsupportedError of a formula the encoding cannot take)."""
    return liveness_to_safety(kernel_theory(kt).encoding(), prop)


#: an untrusted source of candidate invariants: given a copy of the rule's
#: own reduction and the settings, a formula over its current vector and a
#: note on how it was found, or None and why there is none
Oracle = Callable[[Reduction, SolverSettings], tuple[Optional[z3.BoolRef], str]]


def spacer(red: Reduction, settings: SolverSettings) -> tuple[Optional[z3.BoolRef], str]:
    """The rule's own oracle: Spacer on the reduction as it is."""
    invariant, why = horn_invariant(red.init.background + red.init.goal + [c for _, c in red.init.labelled],
                                    red.step.background + [c for _, c in red.step.labelled], red.bad,
                                    red.first, red.current, red.after, settings)
    return (invariant, "") if invariant is not None else (None, f"Spacer found no invariant ({why})")


def fair_cycle_freedom(kt: KernelTheory, prop: L.Formula, settings: SolverSettings = SolverSettings(),
                       invariant: Optional[z3.BoolRef] = None, oracle: Optional[Oracle] = None) -> Theorem | Failure:
    """T, C ⊢ ``prop`` by fair-cycle freedom (the module docstring), or a
    Failure.  ``invariant``: a candidate over the reduction's current state;
    without one, ``oracle`` is asked for it (Spacer by default), on a copy of
    the reduction.  Every candidate, whatever its source, is checked by the
    same three premises."""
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
    premises = Premises(settings)
    checks, labels, need = premises.checks, premises.labels, premises.need

    if red.integers:
        failed = _integers_bounded(red, settings, need)
        if failed:
            return failed
    source = ""
    if invariant is None:
        invariant, source = (oracle or spacer)(_copy(red), settings)
        if invariant is None:
            return Failure(source)
    failed = _invariant_premises(red, invariant, need)
    if failed:
        return failed
    return _theorem(kt, prop, encoding, red, labels, checks, source)


def _theorem(kt: KernelTheory, prop: L.Formula, encoding, red: Reduction, labels: list[str], checks: list[Check],
             source: str) -> Theorem:
    return Theorem(_KERNEL, kt, prop, rule=RULE, labels=_with_bounds(encoding, labels), checks=tuple(checks),
                   note=f"{red.fairness} fairness condition{'s' if red.fairness != 1 else ''}, "
                        f"{len(red.current)} state variables" + (f"; {source}" if source else ""))


def _copy(red: Reduction) -> Reduction:
    """A copy of the reduction for an untrusted oracle: whatever it does to
    its lists, the rule's own queries stay as the encoding built them."""
    def query(q: SolverQuery) -> SolverQuery:
        return SolverQuery(q.description, list(q.labelled), list(q.background), list(q.goal))

    return dataclasses.replace(red, init=query(red.init), step=query(red.step), first=list(red.first),
                               current=list(red.current), after=list(red.after), infinite=list(red.infinite),
                               integers=list(red.integers), local=list(red.local))


def _invariant_premises(red: Reduction, invariant: z3.BoolRef, need) -> Optional[Failure]:
    """The three premises of the rule for the candidate ``invariant``, each an
    unsat query through ``need``, or the Failure of the first that is not."""
    if not isinstance(invariant, z3.BoolRef):
        return Failure("the invariant is not a formula")
    stray = sorted({c.decl().name() for c in free_constants([invariant])} - {v.decl().name() for v in red.current})
    if stray:
        # an invariant over anything but the current state vector would not
        # move with it to the first state and the next
        return Failure(f"the invariant reads {', '.join(stray[:3])}, which is not in the state vector")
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
    return need(q)


def _integers_bounded(red: Reduction, settings: SolverSettings, need) -> Optional[Failure]:
    """The premise "the state vector ranges over a finite set" for the Int
    constants of the product's vector: bounds lo ≤ x ≤ hi (the optimiser's
    candidates, not trusted) that the first state and the state each step
    reaches imply, each an unsat query through ``need``.  Every state of a
    run is one of these, so its Int constants take finitely many values."""
    first = [red.first[k] for k in red.integers]
    after = [red.after[k] for k in red.integers]
    names = ", ".join(str(red.current[k]) for k in red.integers[:3]) + (" ..." if len(red.integers) > 3 else "")
    step = red.step.background + [c for _, c in red.step.labelled]
    found = integer_bounds(step, after, settings)
    if found is None:
        return Failure(f"liveness to safety needs a finite state space; no bound was found on every state's {names}")
    for query, xs in ((red.init, first), (red.step, after)):
        q = SolverQuery("every Int of the state vector is bounded in the first state" if query is red.init
                        else "every Int of the state vector is bounded in the state a step reaches")
        q.labelled.extend(query.labelled)
        q.background.extend(query.background + (query.goal if query is red.init else []))
        q.goal.append(z3.Not(z3.And(*[z3.And(x >= lo, x <= hi) for x, (lo, hi) in zip(xs, found)])))
        failed = need(q)
        if failed:
            return failed
    return None
