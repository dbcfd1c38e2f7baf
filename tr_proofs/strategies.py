"""The automatic proof strategies: which kernel rules to try, in which order.

Nothing here is trusted: a strategy proposes, the kernel's rules decide, and
a strategy's answer is a kernel :class:`~tr_proofs.kernel.theorem.Theorem` or
None with what was tried.  ``verify`` (:func:`progress_theorem`), the
obligations (:func:`physics_regression`, :func:`physics_progress_obligation`,
:func:`physics_goal`) and the proof checker's ``auto`` (:func:`auto_closed`)
all call these, each with its own wording of what failed.  The vacuity check
(:func:`theory_vacuity`), which ``verify``, ``check`` and the obligations
report, is here too, with :class:`Outcome`, the answer of an automatic attempt.

The paper's argument (Section 4.3) through a physics assumption of the shape
``G((A W B) => F B)`` or ``G(A => F B)`` gives, for a state formula R, kernel
rule *physics progress* ``G(R => F ¬R)``; kernel rule *stronger antecedent*
turns it into ``G(R′ => F ¬R)`` for an R′ that implies R in every state, and
kernel rule *eventually* into ``F ¬R``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import field
from typing import Iterator, Optional

from .diagnostics import UnsupportedError
from .encode.bmc import TraceEncoder
from .lang.classcode import dataclass
from .logic.shapes import inductive_body, negate
from .kernel.rules import (Failure, eventually_from_progress, inconsistent_prefix, k_induction, physics_progress,
                           progress_shape, weaken_antecedent, witness)
from .kernel.liveness import fair_cycle_freedom
from .kernel.theorem import Theorem
from .kernel.theory import KernelTheory
from .lang import ast as A
from .lang import formula as L
from .lang.printer import print_formula
from .logic.theory import Theory
from .report.progress_notes import physics_attempt_note, stronger_antecedent_note  # the kernel's reasons in the theory's terms
from .search import witnesses
from .search.decode import decode_lasso
from .search.explicit import explicit_oracle
from .solver import SolverSettings, decide

PROGRESS_SHAPES = "G((A W B) => F B) or G(A => F B)"


def progress_assumptions(theory) -> list:
    """The physics assumptions of the theory of a progress shape, in order."""
    return [a for a in theory.of_kind("physics") if progress_shape(a.formula) is not None]


def physics_attempts(kt: KernelTheory, r: L.Formula, settings: SolverSettings) -> Iterator[tuple[object, Theorem | Failure]]:
    """Kernel rule physics progress for G(R ⇒ F ¬R) through each physics
    assumption of a progress shape, in order: (assumption, theorem or failure)."""
    for a in progress_assumptions(kt.theory):
        yield a, physics_progress(kt, a.label, r, settings=settings)


# ----------------------------------------------------------------- verify


def progress_theorem(kt: KernelTheory, prop: L.Formula, settings: SolverSettings):
    """A kernel theorem of exactly ``prop`` by the paper's argument and how it
    was had, or None, with what was tried.  For R a state formula, kernel rule *physics progress*
    through a physics assumption G((A W B) ⇒ F B) or G(A ⇒ F B) gives
    G(R ⇒ F ¬R); that is ``prop`` itself, or gives ``G(A ⇒ F B)`` with
    R = ¬B when A implies ¬B in every state (kernel rule *stronger
    antecedent*), or ``F B`` (kernel rule *eventually*)."""
    if isinstance(prop, L.Eventually) and not L.is_temporal(prop.arg):
        antecedent, target = None, prop.arg
    elif (isinstance(prop, L.Always) and isinstance(prop.arg, L.Implies) and isinstance(prop.arg.right, L.Eventually)
          and not L.is_temporal(prop.arg.left) and not L.is_temporal(prop.arg.right.arg)):
        antecedent, target = prop.arg.left, prop.arg.right.arg
    else:
        return None, "", []
    if not progress_assumptions(kt.theory):
        return None, "", ["physics progress: no physics assumption of the form G((A W B) => F B) or G(A => F B)"]
    tried = []
    for r in dict.fromkeys([antecedent, negate(target)]):
        if r is None:
            continue
        for a, thm in physics_attempts(kt, r, settings):
            if not isinstance(thm, Theorem):
                tried.append(physics_attempt_note(a, r, thm))
                continue
            if antecedent is None:
                thm = eventually_from_progress(thm)
            elif r != antecedent:
                weaker = weaken_antecedent(kt, thm, antecedent, settings)
                if not isinstance(weaker, Theorem):
                    tried.append(stronger_antecedent_note(a, r, antecedent, thm.formula, weaker))
                    continue
                thm = weaker
            if thm.formula == prop:
                steps = [t.rule for t in _chain(thm)]
                return thm, ", then ".join(steps), tried
            tried.append(f"physics progress through {a.tag} proves {_show(thm.formula)}, not the property")
    return None, "", tried


def liveness_theorem(kt: KernelTheory, prop: L.Formula, settings: SolverSettings) -> tuple[Optional[Theorem], str]:
    """A kernel theorem of exactly ``prop`` by kernel rule *fair-cycle
    freedom* (liveness to safety, the invariant found by Spacer and checked
    by the kernel), or None, with what was tried.  It applies to any LTL
    property of a theory with a finite state space; the assumptions'
    eventualities (physics F and W ⇒ F, system F) are its fairness."""
    thm = fair_cycle_freedom(kt, prop, settings, oracle=explicit_oracle)
    if isinstance(thm, Theorem):
        return thm, ""
    return None, f"fair-cycle freedom (liveness to safety, Spacer): {thm.reason}"


def _chain(thm: Theorem) -> list[Theorem]:
    """The theorem and its first premises, first premise first."""
    out = [thm]
    while out[0].premises:
        out.insert(0, out[0].premises[0])
    return out


# ------------------------------------------------------------ obligations


def physics_regression(kt: KernelTheory, r: L.Formula, settings: SolverSettings, tried: list[str]):
    """G(R ⇒ F ¬R) through the first physics assumption of a progress shape
    that gives it (kernel rule physics progress), or None; what failed is
    added to ``tried``.  Also returns the assumptions of that shape."""
    shaped = progress_assumptions(kt.theory)
    for a, thm in physics_attempts(kt, r, settings):
        if isinstance(thm, Theorem):
            return thm, shaped
        tried.append(physics_attempt_note(a, r, thm))
    if not shaped:
        tried.append(f"physics progress: no physics assumption of the form {PROGRESS_SHAPES}")
    return None, shaped


def physics_progress_obligation(kt: KernelTheory, active: L.Formula, up: L.Formula, settings: SolverSettings,
                                tried: list[str]) -> tuple[Optional[Theorem], str]:
    """progress(C, j) = G(active(C,j) ⇒ F up_j): physics progress with
    R = ¬up_j, then a stronger antecedent active(C, j); the theorem and how
    it was had, or None."""
    progress, _ = physics_regression(kt, L.Not(up), settings, tried)
    if progress is None:
        return None, ""
    thm = weaken_antecedent(kt, progress, active, settings)
    if isinstance(thm, Theorem):
        return thm, f"{progress.rule}, then {thm.rule}"
    tried.append(f"a stronger antecedent: {thm.reason}")
    return None, ""


def physics_goal(kt: KernelTheory, first_rule: L.Formula, settings: SolverSettings,
                 tried: list[str]) -> tuple[Optional[Theorem], str]:
    """goal(T) = F active(T, 1): physics progress with R = ¬active(T, 1),
    then kernel rule eventually; the theorem and how it was had, or None."""
    progress, _ = physics_regression(kt, L.Not(first_rule), settings, tried)
    if progress is None:
        return None, ""
    thm = eventually_from_progress(progress)
    return thm, f"{progress.rule}, then {thm.rule}"


# ------------------------------------------------------------------ auto


def auto_closed(kt: KernelTheory, f: L.Formula, settings: SolverSettings, *, max_k: int = 5) -> tuple[Optional[Theorem], list[str]]:
    """The checker's ``auto`` on a closed goal: physics progress for
    G(R ⇒ F ¬R), then k-induction for k = 1 … ``max_k``; the theorem (which
    may state an equivalent formula: the caller checks) or None, and what
    was tried."""
    tried = []
    if isinstance(f, L.Always) and isinstance(f.arg, L.Implies) and isinstance(f.arg.right, L.Eventually) \
            and f.arg.right.arg == L.Not(f.arg.left) and not L.is_temporal(f.arg.left):
        for a, th in physics_attempts(kt, f.arg.left, settings):
            if isinstance(th, Theorem):
                return th, tried
            tried.append(physics_attempt_note(a, f.arg.left, th))
    if inductive_body(f) is not None:
        for k in range(1, max_k + 1):
            th = k_induction(kt, f, k, settings)
            if isinstance(th, Theorem):
                return th, tried
        tried.append(f"k-induction up to k = {max_k}")
    return None, tried


# ------------------------------------------------------------ outcomes, vacuity


@dataclass
class Outcome:
    """What an automatic attempt concluded: proved (with the kernel's
    theorem), refuted (with a confirmed counterexample or the labels in
    conflict) or unknown (with what was tried)."""

    status: str  # proved | refuted | unknown
    method: str
    seconds: float = 0.0
    labels: tuple[str, ...] = ()
    vacuous: bool = False
    counterexample: Optional[object] = None  # DecodedLasso
    notes: list[str] = field(default_factory=list)
    warning: Optional[str] = None
    theorem: Optional[Theorem] = None
    side_theorems: tuple[Theorem, ...] = ()  # completeness: G ¬raises(C)
    reaches: Optional[dict] = None  # a proved regression: the earlier rules it reaches (obligations/reach.py)


def theory_vacuity(theory: Theory, task: A.Term, *, bound: int = 20, settings: SolverSettings = SolverSettings(),
                   kernel: Optional[KernelTheory] = None) -> Outcome:
    """The vacuity obligation of ``theory`` running ``task``, as ``obligations``
    discharges it: proved (a consistent lasso), refuted (inconsistent
    assumptions: the conflicting labels in ``labels``; every theorem of the
    theory is then vacuous) or unknown.  ``verify`` and ``check`` report it."""
    kt = kernel if kernel is not None else KernelTheory.load(theory, task)
    try:
        return vacuity(kt, bound=bound, settings=settings)
    except UnsupportedError as exc:
        return Outcome("unknown", "not encoded", notes=[exc.message])


def vacuity(kt: KernelTheory, *, bound: int, settings: SolverSettings) -> Outcome:
    """The vacuity obligation in ``kt``: a consistent lasso (the witness), or a
    prefix that no trace has; raises the UnsupportedError that keeps the
    theory from being encoded."""
    # a lasso kept from an earlier search (search/witnesses.py) goes to the
    # kernel's witness rule first: accepted, it is the proof, and the
    # encoding is not even built; rejected (stale), the search runs
    found = witnesses.kept(kt, bound, settings)
    if found is not None:
        thm = witness(kt, found[1], None, "a consistent infinite trace")
        if isinstance(thm, Theorem):
            return Outcome("proved", f"witness (a consistent lasso of {n_states(found[0])})", theorem=thm)
    enc = kt.encoding()
    te = TraceEncoder(enc)
    notes: list[str] = []
    for k in range(1, bound + 1):
        lq = te.lasso_query(None, k, description=f"a consistent lasso of {k} states")
        # a search: a lasso found is re-checked as a witness, and an unsat
        # answer's labels are not reported (the kernel's inconsistent prefix
        # below names them), so its core is not minimised
        v = decide(lq.query, dataclasses.replace(settings, minimise=False))
        if v.status == "sat":
            decoded = decode_lasso(enc, lq, v.model)
            thm = witness(kt, decoded.trace, None, "a consistent infinite trace")
            if isinstance(thm, Theorem):
                witnesses.keep(kt, bound, settings, k, decoded.trace)
                return Outcome("proved", f"witness (a consistent lasso of {n_states(k)})", theorem=thm)
            return Outcome("unknown", "witness", notes=[thm.reason])
        if v.status == "unknown":
            return Outcome("unknown", "lasso search", notes=[f"Z3 answered unknown for a consistent lasso of {k} states ({v.reason})"] + notes)
        # no lasso of k states: is a prefix of k states already impossible,
        # under what every assumption (physics and LTL system ones included)
        # requires of a prefix?  That is the kernel theorem G false.
        r = inconsistent_prefix(kt, k, settings)
        if isinstance(r, Theorem):
            labels = r.labels
            states = n_states(k)
            return Outcome("refuted", f"inconsistent assumptions (no consistent prefix of {states})", labels=labels,
                           notes=[f"{', '.join(labels)} conflict: no trace prefix of {states} satisfies them all"
                                  " (a minimal conflicting set, minimised by deletion)"],
                           theorem=r)
        if r.bounded:
            # the prefix is impossible only in a bounded encoding
            return Outcome("unknown", "lasso search", notes=[f"no consistent prefix of {n_states(k)}, but only in a bounded encoding: {r.reason}"])
        if r.verdict.status == "unknown":
            notes.append(f"whether a prefix of {k} states is consistent: {r.reason}")
    # no fair run of the product at all (an inconsistency only infinite
    # traces show, such as G(true => F false)): the kernel theorem G false
    never, why = liveness_theorem(kt, L.Always(L.BoolConst(False)), settings)
    if never is not None:
        return Outcome("refuted", "inconsistent assumptions (no consistent infinite trace: fair-cycle freedom)",
                       labels=never.labels, notes=[f"{', '.join(never.labels)} admit no consistent infinite trace"],
                       theorem=never)
    _, left_out = te.prefix_query(1)
    return Outcome("unknown", "lasso search",
                   notes=[f"no consistent lasso of up to {bound} states, and no prefix of up to {bound} states shown impossible", why]
                   + notes + left_out)


def n_states(k: int) -> str:
    return f"{k} state{'s' if k != 1 else ''}"


def _show(f: L.Formula) -> str:
    return print_formula(f)
