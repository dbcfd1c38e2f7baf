"""Verifying one LTL property of a theory: proved, refuted or unknown.

:func:`verify_property` searches for a lasso counterexample with bounded model
checking, k = 1, 2, … up to the bound, in one incremental solver
(:class:`~tr_proofs.search.lasso.IncrementalLasso`: no bound's answer proves
anything, so it need not go through the kernel; after bound 3 sparsely, by
:func:`~tr_proofs.search.lasso.leap`), and, for ``G P`` with P a
state or window formula, tries state validity and k-induction at each k
through the kernel.  A counterexample is reported only after the reference
semantics has confirmed it on the decoded trace (one it does not confirm is
an internal error); "proved" only when the kernel returned a theorem.
Everything else is unknown, with what was tried and where the search
stopped: a timeout or an unknown answer of Z3 ends it there.
"""

from __future__ import annotations

import time
from dataclasses import field
from typing import Optional

from .diagnostics import InternalError, UnsupportedError
from .encode.bmc import TraceEncoder
from .lang.classcode import dataclass
from .solver import SolverSettings, z3_version
from .kernel.oracle import kept_solvers
from .kernel.rules import initial_state, k_induction, state_validity
from .kernel.theorem import Theorem
from .kernel.theory import KernelTheory
from .lang import ast as A
from .lang import formula as L
from .logic.shapes import inductive_body
from .logic.theory import Theory
from .strategies import Outcome, theory_vacuity
from .search.decode import DecodedLasso, confirm, decode_lasso
from .search.lasso import incremental, leap
from .strategies import liveness_theorem, progress_theorem

#: the lasso search runs to this bound before the liveness-to-safety proof is
#: tried (short counterexamples are found first; a proof ends the search)
LIVENESS_AFTER = 3

def _decode_rational(enc, search, model, k: int, notes: list[str]) -> Optional[DecodedLasso]:
    """The lasso of ``model``, or None (with a note) when Z3 chose an
    irrational value for it: no trace of exact rationals shows that lasso, so
    the property is left unknown, which is not bad input."""
    try:
        return decode_lasso(enc, search, model)
    except UnsupportedError as exc:
        if exc.construct != "an irrational model value":
            raise
        notes.insert(0, f"Z3 found a lasso of {k} state{'s' if k > 1 else ''} only with an irrational value ({exc.detail}), "
                        "which no counterexample of exact rationals shows" + (f"; no counterexample up to bound {k - 1}" if k > 1 else ""))
        return None


@dataclass
class VerifyResult:
    status: str  # proved | refuted | unknown
    method: str
    seconds: float
    bound: int
    labels: tuple[str, ...] = ()
    counterexample: Optional[DecodedLasso] = None
    theorem: Optional[Theorem] = None
    notes: list[str] = field(default_factory=list)
    z3_version: str = field(default_factory=z3_version)
    vacuity: Optional[Outcome] = None  # the theory's vacuity obligation, where it was checked

    @property
    def vacuous(self) -> bool:
        """The assumptions admit no trace: whatever was proved holds vacuously."""
        return self.vacuity is not None and self.vacuity.status == "refuted"


def verify_property(theory: Theory, prop: L.Formula, *, task: Optional[A.Term] = None, bound: int = 20,
                    settings: SolverSettings = SolverSettings(), kernel: Optional[KernelTheory] = None,
                    progress: bool = True, vacuity: bool = True, liveness: bool = True) -> VerifyResult:
    """Prove, refute or leave unknown the LTL property ``prop`` (resolved) of
    ``theory`` running ``task``: lassos of k = 1 … ``bound`` states in one
    incremental solver, and k-induction (through the kernel) at each k for
    ``G P``.  With ``progress``, a property of the shape ``G(A ⇒ F B)`` or
    ``F B`` (A, B state formulas) is first tried by the paper's argument
    through a physics assumption (:func:`progress_theorem`).  A timeout or an
    unknown answer ends the search as unknown.

    With ``vacuity``, a result that is not refuted (a refutation is a
    consistent trace) also carries the theory's vacuity obligation
    (:func:`~tr_proofs.strategies.theory_vacuity`): when it is
    refuted, the assumptions admit no trace and ``vacuous`` is true.

    Without ``liveness``, kernel rule fair-cycle freedom is not tried (a
    caller that only wants a quick answer: it may spend its whole timeout)."""
    if bound < 1:
        raise InternalError(f"verify_property needs a bound of at least 1, not {bound}")
    kt = kernel or KernelTheory.load(theory, task, formulas=[prop])
    with kept_solvers():  # the labels of its theorems depend on this property alone
        result = _verify(theory, prop, kt, bound, settings, progress, liveness)
        if vacuity and result.status != "refuted":
            start = time.perf_counter()
            result.vacuity = theory_vacuity(theory, kt.task, bound=bound, settings=settings, kernel=kt)
            result.seconds += time.perf_counter() - start
    return result


def _verify(theory: Theory, prop: L.Formula, kt: KernelTheory, bound: int, settings: SolverSettings,
            progress: bool, liveness: bool = True) -> VerifyResult:
    start = time.perf_counter()
    enc = kt.encoding()
    te = TraceEncoder(enc)
    body = inductive_body(prop)
    # raises(C) is encoded as "may raise" (the solution order is left open)
    over_approximate = any(isinstance(g, L.Raises) for g in L.subformulas(prop))
    notes: list[str] = []
    elapsed = lambda: time.perf_counter() - start  # noqa: E731

    def unknown(method: str, reached: int) -> VerifyResult:
        for r in enc.restrictions:
            if r not in " ".join(notes):
                notes.append("bounded encoding: " + r)
        return VerifyResult("unknown", method, elapsed(), reached, notes=notes)

    if body is not None and not L.is_temporal(body):
        r = state_validity(kt, body, settings)
        if isinstance(r, Theorem):
            return VerifyResult("proved", "state validity (one symbolic state)", elapsed(), bound, r.labels, theorem=r)
        if r.bounded:
            # valid in every state the bounded encoding represents: no lasso of
            # it can violate the property, and a proof resting on the bound is none
            notes.append("every state of the bounded encoding satisfies the property, so no lasso search can refute it; "
                         "it is not proved because " + r.reason)
            return unknown("state validity on a bounded encoding", bound)
        if not r.countermodel:
            notes.append(r.reason)
    if not L.is_temporal(prop):
        # a state formula is a claim about state 0: init and one state decide it
        r = initial_state(kt, prop, settings)
        if isinstance(r, Theorem):
            return VerifyResult("proved", "initial state (init and one symbolic state)", elapsed(), bound, r.labels, theorem=r)
        if r.bounded:
            notes.append("the initial state satisfies the property on the bounded encoding; it is not proved because " + r.reason)
            return unknown("initial state on a bounded encoding", bound)
    if progress:
        thm, method, tried = progress_theorem(kt, prop, settings)
        if thm is not None:
            return VerifyResult("proved", method, elapsed(), bound, thm.labels, theorem=thm)
        notes.extend(tried)
    induction = body is not None
    induction_note = ""
    search = incremental(te, prop, settings, description="lasso violating the property")
    liveness_tried = not liveness

    def try_liveness() -> Optional[VerifyResult]:
        thm, why = liveness_theorem(kt, prop, settings)
        if thm is not None:
            return VerifyResult("proved", thm.rule, elapsed(), bound, thm.labels, theorem=thm, notes=notes)
        notes.append(why)
        return None

    k = 0
    while k < bound:
        k += 1
        if k == LIVENESS_AFTER + 1:
            if liveness:
                liveness_tried = True
                proved = try_liveness()
                if proved is not None:
                    return proved
            if not induction and not over_approximate and search.monotone():
                # sparse bounds, then every bound from the last empty one (a shortest lasso)
                search = leap(search, bound)
                if search.k == bound:
                    break
                k = search.k + 1
        search.extend()
        plain = enc.plain(k)
        if plain:
            # a lasso in which no rule is kept active beyond its guard is the
            # one the runtime can most often replay: look for one first
            v = search.check(extra=plain)
            if v.status == "sat":
                decoded = _decode_rational(enc, search, v.model, k, notes)
                if decoded is None:
                    return unknown("bounded model checking", k - 1)
                if confirm(enc, decoded, prop).ok:
                    return VerifyResult("refuted", f"bounded model checking (lasso of {k} state{'s' if k > 1 else ''})", elapsed(), bound,
                                        counterexample=decoded, notes=notes)
        v = search.check()
        if v.status == "sat":
            decoded = _decode_rational(enc, search, v.model, k, notes)
            if decoded is None:
                return unknown("bounded model checking", k - 1)
            check = confirm(enc, decoded, prop)
            if check.ok:
                return VerifyResult("refuted", f"bounded model checking (lasso of {k} state{'s' if k > 1 else ''})", elapsed(), bound,
                                    counterexample=decoded, notes=notes)
            if check.choice_mismatch or search.weakened or search.rigid.partial or enc.weakenings or over_approximate:
                # not a run the runtime makes; a longer lasso may be one
                unconfirmed = f"a lasso of {k} states was found but not confirmed: " + "; ".join(check.problems)
                if not any(n.startswith("a lasso of") for n in notes):
                    notes.append(unconfirmed)
                continue
            raise InternalError("the reference semantics does not confirm the decoded counterexample: " + "; ".join(check.problems))
        if v.status == "unknown":
            notes.insert(0, f"no counterexample up to bound {k - 1}; Z3 answered unknown for lassos of {k} states ({v.reason})"
                         if k > 1 else f"Z3 answered unknown for lassos of 1 state ({v.reason})")
            return unknown("bounded model checking", k - 1)
        if induction:
            r = k_induction(kt, prop, k, settings)
            if isinstance(r, Theorem):
                return VerifyResult("proved", f"k-induction (k = {k})", elapsed(), bound, r.labels, theorem=r, notes=notes)
            if r.bounded:
                # base and step hold on the bounded encoding: no lasso of it violates the property
                notes.insert(0, f"no counterexample up to bound {k}, and k-induction (k = {k}) closes on the bounded encoding, "
                                "so no lasso of it violates the property; it is not proved because " + r.reason)
                return unknown(f"k-induction (k = {k}) on a bounded encoding", bound)
            elif r.verdict.status == "unknown":
                notes.append(f"k-induction at k = {k}: {r.reason}")
                induction = False
            else:
                induction_note = r.reason
    if not liveness_tried:
        proved = try_liveness()
        if proved is not None:
            return proved
    tried = f"no counterexample up to bound {bound}"
    if body is not None:
        if induction:
            tried += f"; k-induction up to k = {bound} did not close ({induction_note})"
        else:
            tried += "; k-induction was stopped (see the notes)"
    else:
        tried += " (the property is not of the form G P with P a state or window formula, so no induction was tried)"
    notes.insert(0, tried)
    return unknown("bounded model checking", bound)
