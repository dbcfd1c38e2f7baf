"""Discharging obligations automatically.

Each obligation ends proved (the kernel returned a theorem), refuted (a lasso
the reference semantics confirmed, or a static violation) or unknown (with
what was tried).  The strategies, per kind:

completeness   state validity (one symbolic state) first; a countermodel of a
               lone state is not a refutation until bounded model checking finds
               a real lasso; k-induction otherwise
live_rule      search for a lasso on which the rule is active (a witness the
               kernel re-checks); if instead G ¬active is proved, the rule is dead
regression     a dead rule regresses vacuously; otherwise the paper's argument
               through a physics assumption (kernel rule *physics progress*),
               then bounded model checking for a counterexample
progress, goal bounded model checking for a counterexample
ground_action  the mode check (static)
vacuity        a one-state prefix that is unsatisfiable names a minimal set of
               conflicting labels; otherwise a consistent lasso is the witness
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Optional

from ..diagnostics import InternalError, UnsupportedError
from ..kernel.discharge import Query, SolverSettings, discharge, z3_version
from ..kernel.rules import Failure, dead_rule_regression, physics_progress, progress_shape, witness
from ..kernel.theorem import Context, Theorem
from ..lang import ast as A
from ..logic import formula as L
from ..logic.theory import Theory
from .generate import Obligation


@dataclass
class Outcome:
    status: str  # proved | refuted | unknown
    method: str
    seconds: float = 0.0
    labels: tuple[str, ...] = ()
    vacuous: bool = False
    counterexample: Optional[object] = None  # DecodedLasso
    notes: list[str] = field(default_factory=list)
    warning: Optional[str] = None
    theorem: Optional[Theorem] = None


class Workspace:
    """What discharging the obligations of one theory and task shares: the
    encoding (built once, or the construct that keeps it from being built)."""

    def __init__(self, theory: Theory, task: A.Term, *, bound: int = 20, settings: SolverSettings = SolverSettings()):
        from ..verify import ENCODING_VERSION

        self.theory = theory
        self.task = task
        self.bound = bound
        self.settings = settings
        self.context = Context.of(theory, task, ENCODING_VERSION)
        self._encoding = None
        self._problem: Optional[UnsupportedError] = None
        self._built = False

    def encoding(self, formulas=()):
        """The theory encoding; raises the UnsupportedError that prevents it."""
        from ..encode.state import TheoryEncoding

        if formulas:
            return TheoryEncoding(self.theory, self.task, formulas=formulas)
        if not self._built:
            self._built = True
            try:
                self._encoding = TheoryEncoding(self.theory, self.task)
            except UnsupportedError as exc:
                self._problem = exc
        if self._problem is not None:
            raise self._problem
        return self._encoding


def discharge_obligation(ob: Obligation, ws: Workspace) -> Outcome:
    start = time.perf_counter()
    try:
        if ob.kind == "ground_action":
            out = _ground_action(ob, ws)
        elif ob.kind == "vacuity":
            out = _vacuity(ws)
        elif ob.kind == "completeness":
            out = _by_verify(ob, ws)
        elif ob.kind == "live_rule":
            out = _live_rule(ob, ws)
        elif ob.kind == "regression":
            out = _regression(ob, ws)
        elif ob.kind in ("progress", "goal"):
            out = _by_verify(ob, ws)
        else:
            raise InternalError(f"unknown obligation kind {ob.kind}")
    except UnsupportedError as exc:
        out = Outcome("unknown", "not encoded", notes=[exc.message])
    out.seconds = time.perf_counter() - start
    return out


# ------------------------------------------------------------------ kinds


def _ground_action(ob: Obligation, ws: Workspace) -> Outcome:
    from ..lang.modes import ground_action_violations

    name = A.call_key(ob.call_term)[0]
    info = ws.theory.program.procedures[name]
    problems = [v for v in ground_action_violations(ws.theory.program, info) if v.rule == ob.rule]
    if problems:
        return Outcome("refuted", "mode check", notes=[p.message for p in problems])
    return Outcome("proved", "mode check (the guarantee of ground actions)")


def _verify(formula: L.Formula, ws: Workspace, formulas=()):
    from ..verify import verify_property

    enc = ws.encoding(formulas) if formulas else ws.encoding()
    return verify_property(ws.theory, formula, task=ws.task, bound=ws.bound, settings=ws.settings, encoding=enc)


def _by_verify(ob: Obligation, ws: Workspace) -> Outcome:
    # the obligations' bel queries are the program's own guards, already
    # surveyed by the shared encoding
    r = _verify(ob.formula, ws)
    return Outcome(r.status, r.method, labels=r.labels, counterexample=r.counterexample, notes=r.notes, theorem=r.theorem)


def _live_rule(ob: Obligation, ws: Workspace) -> Outcome:
    active = L.Active(ob.call_term, ob.rule)
    never = L.Always(L.Not(active))
    r = _verify(never, ws)
    if r.status == "refuted":
        enc = ws.encoding()
        thm = witness(ws.context, enc, r.counterexample.trace, ob.formula, f"rule {ob.rule} of {ob.call} is active on this trace")
        if isinstance(thm, Theorem):
            return Outcome("proved", f"witness ({r.method})", counterexample=r.counterexample, theorem=thm)
        return Outcome("unknown", "witness", notes=[thm.reason])
    if r.status == "proved":
        return Outcome("refuted", f"dead rule: G ¬active proved by {r.method}", labels=r.labels,
                       warning=f"rule {ob.rule} of {ob.call} can never fire", theorem=r.theorem)
    return Outcome("unknown", r.method, notes=["no trace found on which the rule is active and no proof that it never is: " + "; ".join(r.notes)])


def _regression(ob: Obligation, ws: Workspace) -> Outcome:
    from ..verify import verify_property

    enc = ws.encoding()
    active = L.Active(ob.call_term, ob.rule)
    tried: list[str] = []
    # a dead rule regresses vacuously
    never = L.Always(L.Not(active))
    dead = verify_property(ws.theory, never, task=ws.task, bound=min(ws.bound, 3), settings=ws.settings, encoding=enc)
    if dead.status == "proved" and dead.theorem is not None:
        thm = dead_rule_regression(dead.theorem, active)
        return Outcome("proved", "vacuous: the rule is never active", labels=thm.labels, vacuous=True, theorem=thm)
    # the paper's argument through a physics assumption
    for a in ws.theory.of_kind("physics"):
        if progress_shape(a.formula) is None:
            continue
        r = physics_progress(ws.context, enc, a.label, active, settings=ws.settings)
        if isinstance(r, Theorem):
            return Outcome("proved", r.rule, labels=r.labels, theorem=r)
        tried.append(f"progress through {a.tag}: {r.reason}")
    r = verify_property(ws.theory, ob.formula, task=ws.task, bound=ws.bound, settings=ws.settings, encoding=enc)
    if r.status != "unknown":
        return Outcome(r.status, r.method, labels=r.labels, counterexample=r.counterexample, notes=r.notes, theorem=r.theorem)
    if not tried:
        tried.append("no physics assumption of the form G((A W B) => F B) or G(A => F B) to argue progress through")
    return Outcome("unknown", "bounded model checking and physics progress", notes=r.notes + tried)


def _vacuity(ws: Workspace) -> Outcome:
    from ..encode.bmc import TraceEncoder
    from ..encode.decode import confirm, decode_lasso

    enc = ws.encoding()
    te = TraceEncoder(enc)
    q = Query("one consistent state")
    te.add_state(q, 0)
    te.add_init(q)
    v = discharge(q, ws.settings)
    if v.unsat:
        return Outcome("refuted", "inconsistent assumptions (no consistent first state)", labels=v.labels_used,
                       notes=["the assumptions " + ", ".join(v.labels_used) + " cannot all hold in one state"])
    for k in range(1, ws.bound + 1):
        lq = te.lasso_query(None, k, description=f"a consistent lasso of {k} states")
        v = discharge(lq.query, ws.settings)
        if v.status == "sat":
            decoded = decode_lasso(enc, lq, v.model)
            thm = witness(ws.context, enc, decoded.trace, None, "a consistent infinite trace")
            if isinstance(thm, Theorem):
                return Outcome("proved", f"witness (a consistent lasso of {k} states)", counterexample=None, theorem=thm)
            return Outcome("unknown", "witness", notes=[thm.reason])
        if v.status == "unknown":
            return Outcome("unknown", "lasso search", notes=[f"Z3 answered unknown ({v.reason})"])
    return Outcome("unknown", "lasso search", notes=[f"no consistent lasso of up to {ws.bound} states"])
