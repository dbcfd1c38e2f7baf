"""Discharging obligations automatically.

Each obligation ends proved (the kernel returned a theorem), refuted (a lasso
the reference semantics confirmed, or a static violation) or unknown (with
what was tried).  The strategies, per kind:

completeness   state validity (one symbolic state) first; a countermodel of a
               lone state is not a refutation until bounded model checking finds
               a real lasso; k-induction otherwise.  Where C's guards call a
               ``fun`` that may have no rule for its arguments (or divide by a
               value that may be 0), the run would stop with an error there,
               which the guards formula reads as a false guard: completeness is
               then proved only with a second theorem, ``G ¬raises(C)``, by
               state validity or k-induction
live_rule      search for a lasso on which the rule is active (a witness the
               kernel re-checks): first one of one state, by one check in the
               kept solver of one state (most live rules have one, and verify's
               state validity, which it would try first, fails on them), then
               verify; if instead G ¬active is proved, the rule is dead
regression     a dead rule regresses vacuously (kernel rule *vacuous*); otherwise
               the paper's argument through a physics assumption (kernel rule
               *physics progress*), then bounded model checking for a
               counterexample (first, where the rule is active on a lasso of
               one state, the canonical lasso of one state, which is what
               verify's lasso of one state would be replaced by); unknown says
               which of the three was tried and why each failed
goal           F active(T, 1) by the paper's argument for R = ¬active(T, 1)
               (physics progress, then kernel rule *eventually*), else bounded
               model checking for a counterexample
progress       bounded model checking for a counterexample
ground_action  the mode check (static)
vacuity        a consistent lasso is the witness; when there is none of k states,
               a prefix of k states that is already unsatisfiable, under what
               every assumption requires of a prefix (physics and LTL system
               assumptions included), is the kernel theorem ``G false`` (rule
               *inconsistent prefix*), whose minimised unsat core is a minimal
               conflicting set of labels

Counterexamples are made *canonical* before they are reported
(:mod:`tr_proofs.search.canonical`): among the lassos of the length bounded
model checking found, the one with the fewest percept facts, then the earliest
loop start, then the lexicographically least facts, choices and environment
values (0 and the theory's own numbers first).  So a counterexample is small,
and it is the same whatever else the solver was asked before (the same with
``--jobs 1`` and ``--jobs 8``).  The canonical lasso is re-checked by the
reference semantics like any other; if it does not re-check, the lasso found
first is reported.

A lasso of one state asked for before verify (a live rule's witness, a
regression's counterexample) is reported only when the reference semantics
confirms it, as verify's are; where verify would have found a first lasso
of one state that does not re-check (or has an irrational value) and gone on
to longer ones, the confirmed one of one state is reported instead.
"""

from __future__ import annotations

import dataclasses
import time
from fractions import Fraction
from typing import Optional

from ..diagnostics import InternalError, RuntimeEvalError, SoundnessError, UnsupportedError
from ..solver import SolverSettings
from ..strategies import (PROGRESS_SHAPES, Outcome, n_states, physics_goal, physics_progress_obligation,
                          physics_regression, vacuity)
from ..kernel.oracle import kept_solvers
from ..kernel.rules import dead_rule_regression, witness
from ..kernel.theorem import Theorem
from ..kernel.theory import KernelTheory
from ..lang import ast as A
from ..lang.printer import print_term
from ..lang import formula as L
from ..logic.semantics import TraceSemantics
from ..logic.theory import Theory
from ..program.modes import ground_action_violations
from ..report.trace import replay
from ..runtime.terms import same_value
from ..search.canonical import CanonicalBases, canonical_counterexample, theory_numbers
from ..verify import LIVENESS_AFTER, VerifyResult, verify_property
from .generate import Obligation
from .reach import physics_reach



class Workspace:
    """What discharging the obligations of one theory and task shares: the
    encoding (built once, or the construct that keeps it from being built) and
    the constructs the survey found that cannot be encoded."""

    def __init__(self, theory: Theory, task: A.Term, *, bound: int = 20, settings: SolverSettings = SolverSettings(),
                 problems: tuple[str, ...] = (), kernel: Optional[KernelTheory] = None):
        self.theory = theory
        self.task = task
        self.bound = bound
        self.settings = settings
        self.problems = tuple(problems)
        # the kernel builds the encoding (once, or the construct that keeps it from being built)
        self.kernel = kernel if kernel is not None else KernelTheory.load(theory, task)
        self._numbers: Optional[list[Fraction]] = None
        # G ¬active(C, j) verified to bound min(bound, 3), per (call, rule): the
        # live_rule and the regression obligations of a rule both ask it
        self._never_active: dict = {}
        self._canonical: Optional[CanonicalBases] = None

    @property
    def context(self):
        return self.kernel.context

    def encoding(self):
        """The theory encoding; raises the UnsupportedError that prevents it."""
        return self.kernel.encoding()

    def never_active(self, ob: Obligation):
        """``G ¬active(C, j)`` for the rule of ``ob``, verified to bound
        min(bound, 3) once per workspace (:data:`DEAD_BOUND`)."""
        prop = L.Always(L.Not(L.Active(ob.call_term, ob.rule)))
        r = self._never_active.get(prop)
        if r is None:
            # a live rule is most often active on a lasso of one state: one
            # check in a kept solver shows it (what verify would find first,
            # after a state validity that fails); else verify, without
            # fair-cycle freedom, which a search to DEAD_BOUND would try
            # last, at length: the whole bound tries it after DEAD_BOUND too
            r = self._never_active[prop] = (self._active_at_once(prop)
                                            or _verify(prop, self, bound=min(self.bound, DEAD_BOUND), liveness=False))
        # a copy: the caller may extend the notes
        return dataclasses.replace(r, notes=list(r.notes))

    def _active_at_once(self, prop: L.Formula) -> Optional[VerifyResult]:
        """``prop`` refuted by a confirmed lasso of one state (verify's
        answer when it finds one at bound 1), or None."""
        start = time.perf_counter()
        try:
            found = self.canonical().some_lasso(prop, 1)
        except UnsupportedError:
            return None  # verify reports it
        if found is None:
            return None
        return VerifyResult("refuted", f"bounded model checking (lasso of {n_states(1)})", time.perf_counter() - start,
                            min(self.bound, DEAD_BOUND), counterexample=found)

    def canonical(self) -> CanonicalBases:
        """The kept solvers of the canonical counterexamples (one per number
        of states, made when first asked for)."""
        if self._canonical is None:
            self._canonical = CanonicalBases(self.encoding(), self.settings)
        return self._canonical

    def numbers(self) -> list[Fraction]:
        """The numbers written in the theory, smallest magnitude first: the
        values a canonical counterexample tries after 0."""
        if self._numbers is None:
            self._numbers = theory_numbers(self.theory)
        return self._numbers


#: the bound to which a regression asks whether its rule is dead, and to
#: which the live_rule obligation first asks the same question: the bound
#: after which verify tries the liveness proof, so that up to it both
#: searches take the same steps (see :func:`_live_rule`)
DEAD_BOUND = LIVENESS_AFTER


def discharge_obligation(ob: Obligation, ws: Workspace) -> Outcome:
    start = time.perf_counter()
    with kept_solvers():  # the labels of its theorems depend on this obligation alone
        try:
            if ob.kind == "ground_action":
                out = _ground_action(ob, ws)
            elif ob.kind == "vacuity":
                out = vacuity(ws.kernel, bound=ws.bound, settings=ws.settings)
            elif ob.kind == "completeness":
                out = _completeness(ob, ws)
            elif ob.kind == "live_rule":
                out = _live_rule(ob, ws)
            elif ob.kind == "regression":
                out = _regression(ob, ws)
            elif ob.kind == "goal":
                out = _goal(ob, ws)
            elif ob.kind == "invariant":
                out = _from_verify(ob, ws, _verify(ob.formula, ws))
            elif ob.kind == "progress":
                out = _progress(ob, ws)
            else:
                raise InternalError(f"unknown obligation kind {ob.kind}")
        except UnsupportedError as exc:
            also = [p for p in ws.problems if p != exc.message]
            out = Outcome("unknown", "not encoded", notes=[exc.message] + [f"also not encoded: {p}" for p in also])
    _check_proved(ob, out)
    out.seconds = time.perf_counter() - start
    return out


UNIVERSAL = ("completeness", "regression", "progress", "goal", "invariant")


def _check_proved(ob: Obligation, out: Outcome) -> None:
    """"proved" needs a kernel theorem of the obligation's own formula; one
    about every trace for a universal claim (a witness proves only ∃τ)."""
    if out.status != "proved" or ob.kind == "ground_action":
        return
    thm = out.theorem
    if not isinstance(thm, Theorem):
        raise SoundnessError(f"{ob.id} would be reported proved without a kernel theorem")
    if ob.formula is not None and thm.formula != ob.formula:
        raise SoundnessError(f"{ob.id}: the theorem is {thm!r}, not the obligation's formula")
    if not thm.closed or thm.admitted:
        raise SoundnessError(f"{ob.id}: the theorem has open hypotheses or rests on a sorry")
    if ob.kind in UNIVERSAL and thm.exists:
        raise SoundnessError(f"{ob.id} is about every trace, but its theorem is a witness for one")
    for side in out.side_theorems:
        if not isinstance(side, Theorem) or not side.closed or side.admitted or side.exists:
            raise SoundnessError(f"{ob.id}: a side theorem is not a closed kernel theorem about every trace")


def never_raises(ob: Obligation) -> L.Formula:
    """``G ¬raises(C)``: the evaluation of C never stops with a run-time error."""
    return L.Always(L.Not(L.Raises(ob.call_term)))


# ------------------------------------------------------------------ kinds


def _ground_action(ob: Obligation, ws: Workspace) -> Outcome:
    name = A.call_key(ob.call_term)[0]
    info = ws.theory.program.procedures[name]
    problems = [v for v in ground_action_violations(ws.theory.program, info) if v.rule == ob.rule]
    if problems:
        return Outcome("refuted", "mode check", notes=[p.message for p in problems])
    return Outcome("proved", "mode check (the guarantee of ground actions)")


def _encoded(ws: Workspace) -> KernelTheory:
    """The workspace's kernel theory, its encoding built (or its problem raised)."""
    ws.encoding()
    return ws.kernel


def _verify(formula: L.Formula, ws: Workspace, *, bound: Optional[int] = None, liveness: bool = True):
    # the strategies below try the paper's argument themselves, in their order
    return verify_property(ws.theory, formula, task=ws.task, bound=ws.bound if bound is None else bound,
                           settings=ws.settings, kernel=_encoded(ws), progress=False, vacuity=False, liveness=liveness)


def _from_verify(ob: Obligation, ws: Workspace, r, notes: Optional[list[str]] = None) -> Outcome:
    """An Outcome from a VerifyResult; a counterexample is made canonical."""
    cex = r.counterexample
    if r.status == "refuted" and cex is not None:
        cex = _canonical(ws, ob.formula, cex)
    return Outcome(r.status, r.method, labels=r.labels, counterexample=cex,
                   notes=list(notes if notes is not None else r.notes), theorem=r.theorem)


def _canonical(ws: Workspace, prop: L.Formula, found):
    return canonical_counterexample(ws.encoding(), prop, found, settings=ws.settings, numbers=ws.numbers(),
                                    bases=ws.canonical())


def _canonical_of_one_state(ws: Workspace, prop: L.Formula):
    """The canonical lasso of one state that violates ``prop``, confirmed, or
    None.  Where verify would refute ``prop`` at bound 1, its lasso is
    replaced by this one (:func:`_from_verify`): asked first, it saves
    verify's own search, decoding and confirmation of a lasso that is not
    reported."""
    try:
        return ws.canonical().lasso(prop, 1, numbers=ws.numbers())
    except UnsupportedError:
        return None  # verify reports it


def _by_verify(ob: Obligation, ws: Workspace) -> Outcome:
    # the obligations' bel queries are the program's own guards, already
    # surveyed by the shared encoding
    return _from_verify(ob, ws, _verify(ob.formula, ws))


def _completeness(ob: Obligation, ws: Workspace) -> Outcome:
    out = _by_verify(ob, ws)
    if out.status == "refuted" and out.counterexample is not None:
        note = _stuck_note(ws, ob, out.counterexample)
        if note:
            out.notes.insert(0, note)
    if out.status == "proved":
        sites = ws.encoding().may_raise(ob.call)
        if sites:
            out = _without_run_time_errors(ob, ws, out, sites)
    return out


def _without_run_time_errors(ob: Obligation, ws: Workspace, out: Outcome, sites) -> Outcome:
    """Some rule's guard holds whenever C executes, in the formula's reading;
    the run also gets there only if evaluating the guards never stops with an
    error.  Proved when the kernel proves ``G ¬raises(C)``; refuted by a run
    that the runtime stops in C's guards (the smallest lasso first: which
    solution the runtime tries first depends on the order of the facts)."""
    where = "; ".join(f"{r.what} at line {r.span.line}" if r.span else r.what for r in sites)
    prop = never_raises(ob)
    r = _verify(prop, ws)
    if r.status == "proved":
        labels = tuple(dict.fromkeys(out.labels + r.theorem.labels))
        return dataclasses.replace(out, method=f"{out.method}; no run-time error in its guards ({r.method})", labels=labels,
                                   side_theorems=(r.theorem,))
    cex = _canonical(ws, prop, r.counterexample) if r.status == "refuted" else None
    for k in range(1, min(ws.bound, 3) + 1):
        if cex is not None:
            break
        cex = ws.canonical().lasso(prop, k, numbers=ws.numbers(), known=False)
    if cex is not None:
        note = _error_note(ws, ob, cex)
        return Outcome("refuted", "bounded model checking: a run that stops with a run-time error", counterexample=cex,
                       notes=[note] if note else [])
    return Outcome("unknown", out.method + "; run-time errors", labels=out.labels,
                   notes=[f"some guard holds whenever {ob.call} executes, but evaluating its guards may stop with a run-time error "
                          f"({where}), which the guards formula reads as a false guard; G ¬raises({ob.call}) was not proved: "
                          + "; ".join(r.notes)])


def _error_note(ws: Workspace, ob: Obligation, decoded) -> Optional[str]:
    """Where the counterexample's run stops with an error, and why."""
    sem = TraceSemantics(ws.theory, ws.task, decoded.trace)
    for i, st in enumerate(decoded.trace.states):
        try:
            sem.evaluation(i)
        except RuntimeEvalError as exc:
            store = "[" + ", ".join(print_term(t) for t in st.percepts) + "]"
            return f"at step {i + 1} the run stops while evaluating {ob.call} on the belief store {store}: {exc}"
    return None


def _stuck_note(ws: Workspace, ob: Obligation, decoded) -> Optional[str]:
    """Where the counterexample's run stops: the call and its belief store."""
    for step in replay(ws.theory, ws.task, decoded.trace):
        stuck = step.evaluation.stuck_call
        if stuck is not None and ob.call_term is not None and same_value(stuck, ob.call_term):  # by value, as the runtime
            store = "[" + ", ".join(print_term(t) for t in step.percepts) + "]"
            return f"at step {step.index} no guard of {ob.call} is inferable from the belief store {store}"
    return None


def _live_rule(ob: Obligation, ws: Workspace) -> Outcome:
    """A witness lasso on which the rule is active, or G ¬active proved.

    ``G ¬active`` is first verified to bound 3 without the liveness proof
    (shared with the regression's question whether the rule is dead,
    :meth:`Workspace.never_active`), and only when that is unknown to the
    whole bound, with it.  Both searches go through
    the same bounds 1, 2, 3 in the same way (the liveness proof comes after
    bound 3 in either, :data:`DEAD_BOUND`), so an answer by bound 3 is the
    answer the whole bound gives."""
    never = L.Always(L.Not(L.Active(ob.call_term, ob.rule)))
    r = ws.never_active(ob)
    if r.status == "unknown":
        # to the whole bound, and with the liveness proof never_active leaves out
        r = _verify(never, ws)
    if r.status == "refuted":
        thm = witness(_encoded(ws), r.counterexample.trace, ob.formula,
                      f"rule {ob.rule} of {ob.call} is active on this trace")
        if isinstance(thm, Theorem):
            return Outcome("proved", f"witness ({r.method})", theorem=thm)
        return Outcome("unknown", "witness", notes=[thm.reason])
    if r.status == "proved":
        return Outcome("refuted", f"dead rule: G ¬active proved by {r.method}", labels=r.labels,
                       warning=f"rule {ob.rule} of {ob.call} can never fire", theorem=r.theorem)
    return Outcome("unknown", r.method, notes=["no trace found on which the rule is active and no proof that it never is: "
                                               + "; ".join(r.notes)])


def _regression(ob: Obligation, ws: Workspace) -> Outcome:
    """regression(C, j) = G(active(C,j) ⇒ F ¬active(C,j)); see the module docstring."""
    active = L.Active(ob.call_term, ob.rule)
    tried: list[str] = []
    # 1. a dead rule regresses vacuously; fair-cycle freedom is not tried for
    # G ¬active here (Workspace.never_active): on a live rule it would spend
    # its whole timeout, and a rule it could show dead is one whose
    # regression it proves in step 3
    dead = ws.never_active(ob)
    if dead.status == "proved" and dead.theorem is not None:
        thm = dead_rule_regression(dead.theorem, active)
        return Outcome("proved", f"vacuous: the rule is never active (G ¬active by {dead.method})", labels=thm.labels,
                       vacuous=True, theorem=thm)
    if dead.status == "refuted":
        tried.append(f"not vacuous: the rule is active on a consistent lasso of {n_states(len(dead.counterexample.trace.states))}")
    else:
        tried.append("not shown to be dead: " + ("; ".join(dead.notes) or dead.method))
    # 2. the paper's argument through a physics assumption
    thm, shaped = physics_regression(_encoded(ws), active, ws.settings, tried)
    if thm is not None:
        reaches = physics_reach(ws.kernel, ob.call_term, ob.rule, thm, ws.settings)  # reporting only
        return Outcome("proved", thm.rule, labels=thm.labels, theorem=thm, reaches=reaches)
    # 3. a counterexample: the canonical lasso of one state (what verify's
    # lasso of one state is replaced by), asked where the rule is active on a
    # lasso of one state: that lasso keeps it active forever, so violates the
    # regression, and verify would stop at bound 1; else verify's search
    if dead.status == "refuted" and len(dead.counterexample.trace.states) == 1:
        cex = _canonical_of_one_state(ws, ob.formula)
        if cex is not None:
            return Outcome("refuted", f"bounded model checking (lasso of {n_states(1)})", counterexample=cex)
    r = _verify(ob.formula, ws)
    if r.status != "unknown":
        return _from_verify(ob, ws, r)
    tried.append("bounded model checking: " + "; ".join(r.notes))
    # the bound the search went through (a timeout stops it early), as verify reports it
    searched = f"no counterexample up to bound {r.bound}" if r.bound else "no counterexample found"
    summary = (f"{searched} and no proof: "
               + ("physics progress failed through " + ", ".join(a.tag for a in shaped) if shaped
                  else f"no physics assumption of the form {PROGRESS_SHAPES}"))
    return Outcome("unknown", "vacuity, physics progress, bounded model checking", notes=[summary] + tried)


def _progress(ob: Obligation, ws: Workspace) -> Outcome:
    """progress(C, j) = G(active(C,j) ⇒ F up_j): the paper's argument with
    R = ¬up_j gives G(¬up_j ⇒ F up_j) (physics progress), and active(C, j)
    implies ¬up_j in every state (kernel rule: a stronger antecedent); else
    bounded model checking for a counterexample."""
    tried: list[str] = []
    up = ob.formula.arg.right.arg
    active = ob.formula.arg.left
    thm, method = physics_progress_obligation(_encoded(ws), active, up, ws.settings, tried)
    if thm is not None:
        return Outcome("proved", method, labels=thm.labels, theorem=thm)
    r = _verify(ob.formula, ws)
    if r.status != "unknown":
        return _from_verify(ob, ws, r)
    return Outcome("unknown", r.method, notes=list(r.notes) + tried)


def _goal(ob: Obligation, ws: Workspace) -> Outcome:
    """goal(T) = F active(T, 1): the paper's argument with R = ¬active(T, 1)
    (kernel rule physics progress gives G(R ⇒ F ¬R), kernel rule eventually
    gives F ¬R from it), else bounded model checking for a counterexample."""
    tried: list[str] = []
    if ob.formula == L.Eventually(L.Active(ob.call_term, 1)):  # not the theory's own `goal`
        thm, method = physics_goal(_encoded(ws), L.Active(ob.call_term, 1), ws.settings, tried)
        if thm is not None:
            return Outcome("proved", method, labels=thm.labels, theorem=thm)
    r = _verify(ob.formula, ws)
    if r.status != "unknown":
        return _from_verify(ob, ws, r)
    return Outcome("unknown", r.method, notes=list(r.notes) + tried)


def vacuity_json(out: Optional[Outcome]) -> Optional[dict]:
    """The ``vacuity`` object of ``verify --json`` and ``check --json``."""
    if out is None:
        return None
    return {"status": out.status, "method": out.method, "assumptions_used": list(out.labels), "notes": list(out.notes)}
