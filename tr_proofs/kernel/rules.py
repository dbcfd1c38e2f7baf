"""The kernel's inference rules for trace properties.

Every rule here either returns a :class:`~tr_proofs.kernel.theorem.Theorem` or
a :class:`Failure` saying why not; none trusts a caller's claim.  The kernel's
one failure convention: a rule applied where it does not apply (a premise or
formula of the wrong shape, a label the theory lacks) raises
:class:`~tr_proofs.diagnostics.RuleError` naming the rule; a rule that applies
but whose Z3 query is not unsat (sat, unknown, a timeout, unsat only on a
bounded encoding) returns a value saying so (:class:`Failure` here,
:class:`~tr_proofs.kernel.proof_rules.LocalStep` without a theorem for a local
step), never raises; :class:`~tr_proofs.diagnostics.SoundnessError` is a broken
invariant of the kernel (a forged theorem, premises of two kernel theories),
never a verdict.  A rule that
rests on Z3 builds its own queries from the theory encoding and decides them
through :func:`~tr_proofs.kernel.oracle.discharge`; an encoding that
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

Initial state (a state formula P about state 0, from ``init``)::

      Init ∧ Cons(0) ⊨ P(0)                            (Z3 unsat)
    ───────────────────────────────────────────────────  initial state
                          T, C ⊢ P

Inconsistent prefix (the vacuity check; pre_n below, at the rule)::

      Init ∧ Cons(0..k−1) ∧ ⋀ pre(LTL assumptions) ⊨ ⊥   (Z3 unsat)
    ───────────────────────────────────────────────────  inconsistent prefix
                        T, C ⊢ G false
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import z3

from ..diagnostics import RuleError, RuntimeEvalError, SoundnessError, UnsupportedError
from ..encode.bmc import TraceEncoder
from ..lang import formula as L
from ..lang.printer import print_formula
from ..logic.semantics import TraceSemantics
from ..logic.shapes import inductive_body, negate
from .oracle import SolverQuery, SolverSettings, Verdict, discharge
from .theorem import _KERNEL, Check, Theorem
from .theory import KernelTheory, kernel_theory


@dataclass
class Failure:
    """Why a rule that applies did not produce a theorem: a countermodel
    (``verdict.model``), an unknown or a timeout from Z3 (``verdict``), Z3's
    unsat only on a bounded encoding (``bounded``: the proof would rest on the
    bound), or a witness the reference semantics does not confirm.  A value,
    not an exception: the claim is unproved, the step was not wrong."""

    reason: str
    verdict: Optional[Verdict] = None
    checks: list[Check] = field(default_factory=list)
    bounded: bool = False

    @property
    def countermodel(self) -> bool:
        return self.verdict is not None and self.verdict.status == "sat"


def _check(query: SolverQuery, verdict: Verdict) -> Check:
    return Check(query.description, verdict.labels_used, verdict.seconds)


def _with_bounds(encoding, labels) -> tuple[str, ...]:
    """A theorem's labels: those its queries used, and the assumptions that make
    the encoding's fact slots exact (without them it would be no theorem)."""
    return tuple(dict.fromkeys(tuple(labels) + tuple(getattr(encoding, "bound_labels", ()))))


def _restricted(encoding) -> Optional[str]:
    notes = encoding.restrictions
    if notes:
        return "the encoding is bounded: " + "; ".join(notes)
    return None


def k_induction(kt: KernelTheory, prop: L.Formula, k: int,
                settings: SolverSettings = SolverSettings()) -> Theorem | Failure:
    """T, C ⊢ G P by k-induction (k ≥ 1), or a Failure."""
    encoding = kernel_theory(kt).encoding()

    if k < 1:
        raise RuleError("k-induction", f"k-induction needs k ≥ 1, not {k}")
    body = inductive_body(prop)
    if body is None:
        raise RuleError("k-induction", "k-induction applies to G P with P a state or window formula")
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
        return Failure(bounded, None, checks, bounded=True)
    labels = _with_bounds(encoding, base.labels_used + step.labels_used)
    return Theorem(_KERNEL, kt, prop, rule=f"k-induction (k = {k})", labels=labels, checks=tuple(checks))


def inconsistent_prefix(kt: KernelTheory, k: int,
                        settings: SolverSettings = SolverSettings()) -> Theorem | Failure:
    """T, C ⊢ G false: the assumptions admit no trace, because no prefix of k
    states satisfies what each of them requires of a prefix::

      Init ∧ Cons(0..k−1) ∧ ⋀ pre_k(system) ∧ ⋀ pre_2k(physics) ⊨ ⊥   (Z3 unsat)
    ─────────────────────────────────────────────────────────────────  inconsistent prefix
                          T, C ⊢ G false

    where pre_n(φ) (encode.ltl.encode_prefix) holds on the first n positions
    of every infinite word satisfying φ.  Soundness: a consistent trace would
    give a model of the premise (its first k states, and its first k states or
    2k environment positions satisfy each pre), so there is none, and G false
    holds of every consistent trace."""
    encoding = kernel_theory(kt).encoding()
    if k < 1:
        raise RuleError("inconsistent prefix", f"a prefix needs at least one state, not {k}")
    q, _left_out = TraceEncoder(encoding).prefix_query(k)
    return _closed(kt, q, settings, L.Always(L.BoolConst(False)), f"inconsistent prefix (k = {k})",
                   lambda v: f"a prefix of {k} states is {'possible' if v.status == 'sat' else _word(v)}")


def state_validity(kt: KernelTheory, body: L.Formula,
                   settings: SolverSettings = SolverSettings()) -> Theorem | Failure:
    """T, C ⊢ G P for a state formula P that holds in every consistent state."""
    encoding = kernel_theory(kt).encoding()
    if L.is_temporal(body):
        raise RuleError("state validity", "state validity applies to a temporal-free formula")
    te = TraceEncoder(encoding)
    q = SolverQuery("state validity")
    te.add_state(q, 0)
    q.goal.append(z3.Not(encoding.state_formula(body, 0, {})))
    return _closed(kt, q, settings, L.Always(body), "state validity", lambda v: f"the state formula is {_word(v)}")


def initial_state(kt: KernelTheory, body: L.Formula,
                  settings: SolverSettings = SolverSettings()) -> Theorem | Failure:
    """T, C ⊢ P for a temporal-free P that holds in the first state of every
    consistent trace: the theory's ``init`` and the constraints of one state
    (the k-induction base for k = 1, without its step)."""
    encoding = kernel_theory(kt).encoding()
    if L.is_temporal(body):
        raise RuleError("initial state", "the initial-state rule applies to a temporal-free formula")
    q = TraceEncoder(encoding).base_query(body, 1)
    q.description = "initial state"
    return _closed(kt, q, settings, body, "initial state", lambda v: f"the formula at state 0 is {_word(v)}")


def _closed(kt: KernelTheory, q: SolverQuery, settings: SolverSettings, formula: L.Formula, rule: str,
            why_not) -> Theorem | Failure:
    """The theorem ``formula`` by ``rule`` when the query ``q`` (its negation
    under the theory) is unsat on an unrestricted encoding; else a Failure:
    ``why_not(verdict)`` when it is not unsat, the encoding's restrictions
    (``bounded``) when unsat holds only because of them."""
    encoding = kernel_theory(kt).encoding()
    v = discharge(q, settings)
    checks = [_check(q, v)]
    if not v.unsat:
        return Failure(why_not(v), v, checks)
    bounded = _restricted(encoding)
    if bounded:
        return Failure(bounded, None, checks, bounded=True)
    return Theorem(_KERNEL, kt, formula, rule=rule, labels=_with_bounds(encoding, v.labels_used), checks=tuple(checks))


def _word(v: Verdict) -> str:
    if v.status == "sat":
        return "falsifiable"
    if v.status == "unknown":
        return f"unknown to Z3 ({v.reason})"
    return v.status


class Premises:
    """The Z3 premises of one application of a kernel rule: :meth:`need`
    discharges a query, records its check, and collects the labels of its
    core, or gives the Failure that ends the rule (a premise not unsat)."""

    def __init__(self, settings: SolverSettings, labels: Sequence[str] = ()):
        self.settings = settings
        self.checks: list[Check] = []
        self.labels: list[str] = list(labels)

    def need(self, q: SolverQuery) -> Optional[Failure]:
        v = discharge(q, self.settings)
        self.checks.append(_check(q, v))
        if not v.unsat:
            return Failure(f"{q.description} is {_word(v)}", v, list(self.checks))
        self.labels.extend(x for x in v.labels_used if x not in self.labels)
        return None


# --------------------------------------------------------------- progress

def physics_progress(kt: KernelTheory, physics_label: str, active: L.Formula, *,
                     settings: SolverSettings = SolverSettings()) -> Theorem | Failure:
    """Regression through a physics assumption (the paper's Section 4.3 argument).

    With π = G((A W B) ⇒ F B) the physics assumption labelled ``physics_label``
    and R = ``active`` (a state formula, e.g. active(C, j))::

        Cons(0) ⊨ R ⇒ A[ε′]                                  (a)
        Cons(0..1) ⊨ R@0 ∧ R@1 ∧ A[ε′_0] ⇒ A[ε_1]            (b)
        Cons(0) ⊨ B[ε] ⇒ ¬R      Cons(0) ⊨ B[ε′] ⇒ ¬R        (c) (d)
      ─────────────────────────────────────────────────────  physics progress
                   T, C ⊢ G(R ⇒ F ¬R)

    Soundness: take a consistent trace and i with R at i, and suppose R held at
    every m ≥ i.  By (a) A holds at every ε′_m, by (b) at every ε_{m+1}, so at
    every environment position from 2i+1; so A W B holds there and π gives
    F B from 2i+1; by (c) and (d) ¬R holds at the state of that B, at some
    m ≥ i: a contradiction.  For π = G(A ⇒ F B), A at 2i+1 is enough and (b)
    is not needed.
    """
    encoding = kernel_theory(kt).encoding()
    a = kt.theory.assumption(physics_label)
    if a is None or a.kind != "physics":
        raise RuleError("physics progress", f"{physics_label} is not a physics assumption of the theory")
    shape = progress_shape(a.formula)
    if shape is None:
        raise RuleError("physics progress", f"{physics_label} is not of the form G((A W B) => F B) or G(A => F B)")
    cond, goal, weak_until = shape
    if L.is_temporal(active):
        raise RuleError("physics progress", "physics progress needs a state formula R")
    te = TraceEncoder(encoding)
    premises = Premises(settings, [a.tag])
    checks, labels, need = premises.checks, premises.labels, premises.need

    q = SolverQuery(f"(a) {_show(active)} gives A in ε′")
    te.add_state(q, 0)
    q.goal.append(z3.And(encoding.state_formula(active, 0, {}), z3.Not(encoding.env_formula(cond, 1, {}))))
    failed = need(q)
    if failed:
        return failed
    if weak_until:
        q = SolverQuery("(b) A carries over from ε′_i to ε_i+1 while the rule stays active")
        te.add_state(q, 0)
        te.add_state(q, 1)
        te.add_transition(q, 0, 1)
        q.goal.append(z3.And(encoding.state_formula(active, 0, {}), encoding.state_formula(active, 1, {}),
                             encoding.env_formula(cond, 1, {}), z3.Not(encoding.env_formula(cond, 2, {}))))
        failed = need(q)
        if failed:
            return failed
    for position, where in ((0, "ε"), (1, "ε′")):
        q = SolverQuery(f"({'c' if position == 0 else 'd'}) B in {where} ends {_show(active)}")
        te.add_state(q, 0)
        q.goal.append(z3.And(encoding.env_formula(goal, position, {}), encoding.state_formula(active, 0, {})))
        failed = need(q)
        if failed:
            return failed
    bounded = _restricted(encoding)
    if bounded:
        return Failure(bounded, None, checks, bounded=True)
    statement = L.Always(L.Implies(active, L.Eventually(negate(active))))
    return Theorem(_KERNEL, kt, statement, rule=f"physics progress by {a.tag}", labels=_with_bounds(encoding, labels),
                   checks=tuple(checks))


def progress_shape(f: L.Formula):
    """(A, B, weak) for G((A W B) ⇒ F B) (weak) or G(A ⇒ F B); else None."""
    if not isinstance(f, L.Always) or not isinstance(f.arg, L.Implies):
        return None
    left, right = f.arg.left, f.arg.right
    if not isinstance(right, L.Eventually) or L.is_temporal(right.arg):
        return None
    b = right.arg
    if isinstance(left, L.Unless) and left.right == b and not L.is_temporal(left.left):
        return left.left, b, True
    if not L.is_temporal(left):
        return left, b, False
    return None


def dead_rule_regression(dead: Theorem, active: L.Formula) -> Theorem:
    """A rule that is never active regresses vacuously::

          T, C ⊢ G ¬R
        ─────────────────── vacuous
          T, C ⊢ G(R ⇒ F ¬R)
    """
    if not isinstance(dead, Theorem):
        raise RuleError("vacuous", "the premise is not a theorem")
    if not dead.closed or dead.formula != L.Always(L.Not(active)) or dead.exists:
        raise RuleError("vacuous", "the premise must be G ¬R for the same R")
    statement = L.Always(L.Implies(active, L.Eventually(L.Not(active))))
    return Theorem(_KERNEL, dead.origin, statement, rule="vacuous (the rule is never active)", premises=(dead,))


# ---------------------------------------------------------------- witness

def witness(kt: KernelTheory, trace, claim: Optional[L.Formula], description: str) -> Theorem | Failure:
    """An existential claim by an explicit lasso::

          τ is a consistent lasso of T, C      τ ⊨ φ     (reference semantics)
        ───────────────────────────────────────────────  witness
                     T, C ⊢ ∃τ. τ ⊨ φ

    ``claim`` None: the claim is that a consistent trace exists at all (the
    assumptions are not vacuous).  The lasso is re-checked here by the
    reference semantics; the solver that found it is not trusted."""
    kernel_theory(kt)
    sem = TraceSemantics(kt.theory, kt.task, trace)
    try:
        problems = [str(v) for v in sem.violations()]
        holds = claim is None or sem.holds(claim)
    except (RuntimeEvalError, UnsupportedError) as exc:
        return Failure(f"the runtime cannot run the witness: {exc}")
    if problems:
        return Failure("the witness is not a consistent trace: " + "; ".join(problems))
    if not holds:
        return Failure("the witness does not satisfy the claim")
    statement = claim if claim is not None else L.BoolConst(True)
    return Theorem(_KERNEL, kt, statement, rule="witness", exists=True, note=description)


def _show(f: L.Formula) -> str:
    return print_formula(f)


def eventually_from_progress(progress: Theorem) -> Theorem:
    """A progress theorem for ¬P gives F P from the start::

          T, C ⊢ G(R ⇒ F ¬R)
        ─────────────────────  eventually
          T, C ⊢ F ¬R

    At state 0 either R holds, and then F ¬R, or ¬R holds already.  With
    R = ¬active(T, 1) this proves a goal obligation F active(T, 1)."""
    if not isinstance(progress, Theorem) or not progress.closed or progress.exists:
        raise RuleError("eventually", "the premise is not a closed theorem about every trace")
    f = progress.formula
    if not (isinstance(f, L.Always) and isinstance(f.arg, L.Implies) and isinstance(f.arg.right, L.Eventually)):
        raise RuleError("eventually", "the premise is not G(R ⇒ F ¬R)")
    r, target = f.arg.left, f.arg.right.arg
    if target not in (L.Not(r), negate(r)):
        raise RuleError("eventually", "the premise is not G(R ⇒ F ¬R)")
    return Theorem(_KERNEL, progress.origin, L.Eventually(negate(r)), rule="eventually (from progress)", premises=(progress,))


def weaken_antecedent(kt: KernelTheory, th: Theorem, stronger: L.Formula,
                      settings: SolverSettings = SolverSettings()) -> Theorem | Failure:
    """A stronger antecedent, by state validity::

          Cons(0) ⊨ P′ ⇒ P  (Z3 unsat)      T, C ⊢ G(P ⇒ φ)
        ─────────────────────────────────────────────────  antecedent
                       T, C ⊢ G(P′ ⇒ φ)

    With P = ¬up_j (no earlier rule active, C still executing) and
    P′ = active(C, j) this turns physics progress into progress(C, j)."""
    encoding = kernel_theory(kt).encoding()
    if not isinstance(th, Theorem) or not th.closed or th.exists:
        raise RuleError("stronger antecedent", "the premise is not a closed theorem about every trace")
    if th.origin is not kt:
        raise SoundnessError("the premise is about another theory or task (another KernelTheory)")
    f = th.formula
    if not (isinstance(f, L.Always) and isinstance(f.arg, L.Implies)):
        raise RuleError("stronger antecedent", "the premise is not G(P ⇒ φ)")
    if L.is_temporal(stronger) or L.is_temporal(f.arg.left):
        raise RuleError("stronger antecedent", "the antecedents must be state formulas")
    te = TraceEncoder(encoding)
    q = SolverQuery("the stronger antecedent implies the weaker")
    te.add_state(q, 0)
    q.goal.append(z3.And(encoding.state_formula(stronger, 0, {}), z3.Not(encoding.state_formula(f.arg.left, 0, {}))))
    v = discharge(q, settings)
    checks = [_check(q, v)]
    if not v.unsat:
        return Failure(f"the stronger antecedent does not imply the weaker one ({_word(v)})", v, checks)
    bounded = _restricted(encoding)
    if bounded:
        return Failure(bounded, None, checks, bounded=True)
    return Theorem(_KERNEL, kt, L.Always(L.Implies(stronger, f.arg.right)), rule="stronger antecedent",
                   premises=(th,), labels=_with_bounds(encoding, v.labels_used), checks=tuple(checks))
