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
               kernel re-checks); if instead G ¬active is proved, the rule is dead
regression     a dead rule regresses vacuously (kernel rule *vacuous*); otherwise
               the paper's argument through a physics assumption (kernel rule
               *physics progress*), then bounded model checking for a
               counterexample; unknown says which of the three was tried and why
               each failed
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
(:func:`canonical_counterexample`): among the lassos of the length bounded
model checking found, the one with the fewest percept facts, then the earliest
loop start, then the lexicographically least facts, choices and environment
values (0 and the theory's own numbers first).  So a counterexample is small,
and it is the same whatever else the solver was asked before (the same with
``--jobs 1`` and ``--jobs 8``).  The canonical lasso is re-checked by the
reference semantics like any other; if it does not re-check, the lasso found
first is reported.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from fractions import Fraction
from typing import Optional

import z3

from ..diagnostics import InternalError, SoundnessError, UnsupportedError
from ..solver import Query, SolverSettings, decide, new_solver
from ..strategies import PROGRESS_SHAPES, liveness_theorem, physics_goal, physics_progress_obligation, physics_regression
from ..kernel.rules import dead_rule_regression, inconsistent_prefix, witness
from ..kernel.theorem import Theorem
from ..kernel.theory import KernelTheory
from ..lang import ast as A
from ..lang.printer import print_term
from ..logic import formula as L
from ..logic.theory import Theory
from ..runtime.terms import same_value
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
    side_theorems: tuple[Theorem, ...] = ()  # completeness: G ¬raises(C)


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

    @property
    def context(self):
        return self.kernel.context

    def encoding(self):
        """The theory encoding; raises the UnsupportedError that prevents it."""
        return self.kernel.encoding()

    def numbers(self) -> list[Fraction]:
        """The numbers written in the theory, smallest magnitude first: the
        values a canonical counterexample tries after 0."""
        if self._numbers is None:
            self._numbers = _theory_numbers(self.theory)
        return self._numbers


def discharge_obligation(ob: Obligation, ws: Workspace) -> Outcome:
    start = time.perf_counter()
    try:
        if ob.kind == "ground_action":
            out = _ground_action(ob, ws)
        elif ob.kind == "vacuity":
            out = _vacuity(ws)
        elif ob.kind == "completeness":
            out = _completeness(ob, ws)
        elif ob.kind == "live_rule":
            out = _live_rule(ob, ws)
        elif ob.kind == "regression":
            out = _regression(ob, ws)
        elif ob.kind == "goal":
            out = _goal(ob, ws)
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


UNIVERSAL = ("completeness", "regression", "progress", "goal")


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
    from ..lang.modes import ground_action_violations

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


def _verify(formula: L.Formula, ws: Workspace, *, bound: Optional[int] = None):
    from ..verify import verify_property

    # the strategies below try the paper's argument themselves, in their order
    return verify_property(ws.theory, formula, task=ws.task, bound=ws.bound if bound is None else bound,
                           settings=ws.settings, kernel=_encoded(ws), progress=False, vacuity=False)


def _from_verify(ob: Obligation, ws: Workspace, r, notes: Optional[list[str]] = None) -> Outcome:
    """An Outcome from a VerifyResult; a counterexample is made canonical."""
    cex = r.counterexample
    if r.status == "refuted" and cex is not None:
        cex = canonical_counterexample(ws, ob.formula, cex)
    return Outcome(r.status, r.method, labels=r.labels, counterexample=cex,
                   notes=list(notes if notes is not None else r.notes), theorem=r.theorem)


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
    cex = canonical_counterexample(ws, prop, r.counterexample) if r.status == "refuted" else None
    for k in range(1, min(ws.bound, 3) + 1):
        if cex is not None:
            break
        cex = canonical_lasso(ws, prop, k)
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
    from ..diagnostics import RuntimeEvalError
    from ..logic.semantics import TraceSemantics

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
    from ..report.trace import replay

    for step in replay(ws.theory, ws.task, decoded.trace):
        stuck = step.evaluation.stuck_call
        if stuck is not None and ob.call_term is not None and same_value(stuck, ob.call_term):  # by value, as the runtime
            store = "[" + ", ".join(print_term(t) for t in step.percepts) + "]"
            return f"at step {step.index} no guard of {ob.call} is inferable from the belief store {store}"
    return None


def _live_rule(ob: Obligation, ws: Workspace) -> Outcome:
    active = L.Active(ob.call_term, ob.rule)
    never = L.Always(L.Not(active))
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
    # 1. a dead rule regresses vacuously
    dead = _verify(L.Always(L.Not(active)), ws, bound=min(ws.bound, 3))
    if dead.status == "proved" and dead.theorem is not None:
        thm = dead_rule_regression(dead.theorem, active)
        return Outcome("proved", f"vacuous: the rule is never active (G ¬active by {dead.method})", labels=thm.labels,
                       vacuous=True, theorem=thm)
    if dead.status == "refuted":
        tried.append(f"not vacuous: the rule is active on a consistent lasso of {_states(len(dead.counterexample.trace.states))}")
    else:
        tried.append("not shown to be dead: " + ("; ".join(dead.notes) or dead.method))
    # 2. the paper's argument through a physics assumption
    thm, shaped = physics_regression(_encoded(ws), active, ws.settings, tried)
    if thm is not None:
        return Outcome("proved", thm.rule, labels=thm.labels, theorem=thm)
    # 3. a counterexample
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
    thm, method = physics_goal(_encoded(ws), L.Active(ob.call_term, 1), ws.settings, tried)
    if thm is not None:
        return Outcome("proved", method, labels=thm.labels, theorem=thm)
    r = _verify(ob.formula, ws)
    if r.status != "unknown":
        return _from_verify(ob, ws, r)
    return Outcome("unknown", r.method, notes=list(r.notes) + tried)


def _vacuity(ws: Workspace) -> Outcome:
    """A consistent lasso (the witness), or a prefix that no trace has."""
    from ..encode.bmc import TraceEncoder
    from ..search.decode import decode_lasso

    enc = ws.encoding()
    te = TraceEncoder(enc)
    notes: list[str] = []
    for k in range(1, ws.bound + 1):
        lq = te.lasso_query(None, k, description=f"a consistent lasso of {k} states")
        v = decide(lq.query, ws.settings)  # a search: a lasso found is re-checked as a witness
        if v.status == "sat":
            decoded = decode_lasso(enc, lq, v.model)
            thm = witness(ws.kernel, decoded.trace, None, "a consistent infinite trace")
            if isinstance(thm, Theorem):
                return Outcome("proved", f"witness (a consistent lasso of {_states(k)})", theorem=thm)
            return Outcome("unknown", "witness", notes=[thm.reason])
        if v.status == "unknown":
            return Outcome("unknown", "lasso search", notes=[f"Z3 answered unknown for a consistent lasso of {k} states ({v.reason})"] + notes)
        # no lasso of k states: is a prefix of k states already impossible,
        # under what every assumption (physics and LTL system ones included)
        # requires of a prefix?  That is the kernel theorem G false.
        r = inconsistent_prefix(ws.kernel, k, ws.settings)
        if isinstance(r, Theorem):
            labels = r.labels
            states = _states(k)
            return Outcome("refuted", f"inconsistent assumptions (no consistent prefix of {states})", labels=labels,
                           notes=[f"{', '.join(labels)} conflict: no trace prefix of {states} satisfies them all"
                                  " (a minimal conflicting set, minimised by deletion)"],
                           theorem=r)
        if r.verdict is None:
            # the prefix is impossible only in a bounded encoding
            return Outcome("unknown", "lasso search", notes=[f"no consistent prefix of {_states(k)}, but only in a bounded encoding: {r.reason}"])
        if r.verdict.status == "unknown":
            notes.append(f"whether a prefix of {k} states is consistent: {r.reason}")
    # no fair run of the product at all (an inconsistency only infinite
    # traces show, such as G(true => F false)): the kernel theorem G false
    never, why = liveness_theorem(ws.kernel, L.Always(L.BoolConst(False)), ws.settings)
    if never is not None:
        return Outcome("refuted", "inconsistent assumptions (no consistent infinite trace: fair-cycle freedom)",
                       labels=never.labels, notes=[f"{', '.join(never.labels)} admit no consistent infinite trace"],
                       theorem=never)
    _, left_out = te.prefix_query(1)
    return Outcome("unknown", "lasso search",
                   notes=[f"no consistent lasso of up to {ws.bound} states, and no prefix of up to {ws.bound} states shown impossible", why]
                   + notes + left_out)


def theory_vacuity(theory: Theory, task: A.Term, *, bound: int = 20, settings: SolverSettings = SolverSettings(),
                   kernel: Optional[KernelTheory] = None) -> Outcome:
    """The vacuity obligation of ``theory`` running ``task``, as ``obligations``
    discharges it: proved (a consistent lasso), refuted (inconsistent
    assumptions: the conflicting labels in ``labels``; every theorem of the
    theory is then vacuous) or unknown.  ``verify`` and ``check`` report it."""
    ws = Workspace(theory, task, bound=bound, settings=settings, kernel=kernel)
    try:
        return _vacuity(ws)
    except UnsupportedError as exc:
        return Outcome("unknown", "not encoded", notes=[exc.message])


def vacuity_json(out: Optional[Outcome]) -> Optional[dict]:
    """The ``vacuity`` object of ``verify --json`` and ``check --json``."""
    if out is None:
        return None
    return {"status": out.status, "method": out.method, "assumptions_used": list(out.labels), "notes": list(out.notes)}


def _states(k: int) -> str:
    return f"{k} state{'s' if k != 1 else ''}"


# -------------------------------------------------------- counterexamples


def canonical_counterexample(ws: Workspace, prop: L.Formula, found, *, budget: float = 5.0):
    """The canonical lasso of the length of ``found`` that violates ``prop``
    (see the module docstring), or ``found`` if it cannot be had cheaply or does
    not re-check.  Only sat answers are used here: nothing is proved."""
    canonical = canonical_lasso(ws, prop, len(found.trace.states), budget=budget)
    return canonical if canonical is not None else found


def canonical_lasso(ws: Workspace, prop: L.Formula, k: int, *, budget: float = 5.0):
    """The canonical lasso of k states that violates ``prop``, if there is one,
    it can be had cheaply and the reference semantics confirms it; else None."""
    from ..encode.bmc import TraceEncoder
    from ..search.decode import confirm, decode_lasso

    enc = ws.encoding()
    lq = TraceEncoder(enc).lasso_query(prop, k, description=f"the canonical lasso of {k} states")
    search = _ModelSearch(lq.query, ws.settings, budget)
    if not search.start():
        return None
    states = [enc.state(i) for i in range(k)]
    flags = [b for st in states for b in st.percepts.present.values()]
    flags += [flag for st in states for rows in st.percepts.slots.values() for flag, _ in rows]
    search.fewest(flags)
    for _, lit in lq.loop.targets:
        if search.prefer(lit):
            break
    for f in flags:
        search.prefer(z3.Not(f))
    for st in states:
        for choices in st.choices.values():
            for ch in choices:
                if ch.sel is not None and search.prefer(ch.sel):
                    break
    for st in states:
        for name, var in ws.theory.env.items():
            info = enc.sorts.info(var.type)
            for x in (st.env[name], st.post[name]):
                search.value(x, _candidates(enc, info, ws.numbers()))
        for rows in st.percepts.slots.values():
            for flag, vals in rows:
                if search.holds(flag):
                    for v in vals:
                        search.value(v.expr, _candidates(enc, enc.sorts.info(v.type), ws.numbers()))
    for _, const, type_name in lq.rigid.names:
        search.value(const, _candidates(enc, enc.sorts.info(type_name), ws.numbers()))
    try:
        decoded = decode_lasso(enc, lq, search.model)
    except UnsupportedError:
        return None
    if confirm(enc, decoded, prop).ok:
        return decoded
    return None


class _ModelSearch:
    """Lexicographic preferences over the models of a query, one incremental
    solver: each preference is kept if the query stays satisfiable with it."""

    def __init__(self, query: Query, settings: SolverSettings, budget: float):
        self.solver = new_solver(settings, timeout=min(settings.timeout, 2.0))
        for c in query.background:
            self.solver.add(c)
        for c in query.goal:
            self.solver.add(c)
        for _, c in query.labelled:
            self.solver.add(c)
        self.deadline = time.perf_counter() + budget
        self.model: Optional[z3.ModelRef] = None

    def start(self) -> bool:
        if self.solver.check() != z3.sat:
            return False
        self.model = self.solver.model()
        return True

    def holds(self, c: z3.BoolRef) -> bool:
        return z3.is_true(self.model.eval(c, model_completion=True))

    def prefer(self, c: z3.BoolRef) -> bool:
        """Keep ``c`` if some model of everything kept so far satisfies it."""
        if self.holds(c):
            # the current model already satisfies it: keep it without a check
            self.solver.add(c)
            return True
        if time.perf_counter() > self.deadline:
            return False
        self.solver.push()
        self.solver.add(c)
        if self.solver.check() == z3.sat:
            self.model = self.solver.model()
            return True
        self.solver.pop()
        return False

    def fewest(self, flags: list[z3.BoolRef]) -> None:
        """Lower the number of true ``flags`` while the query stays satisfiable."""
        if not flags:
            return
        n = sum(1 for f in flags if self.holds(f))
        while n > 0 and self.prefer(z3.PbLe([(f, 1) for f in flags], n - 1)):
            n = sum(1 for f in flags if self.holds(f))
        # keep the minimum for the preferences that follow (the current model has it)
        self.prefer(z3.PbLe([(f, 1) for f in flags], n))

    def value(self, x: z3.ExprRef, candidates: list[z3.ExprRef]) -> None:
        """Fix ``x`` to the first candidate some model allows, else to its value
        in the current model."""
        for c in candidates:
            if c.sort() == x.sort() and self.prefer(x == c):
                return
        self.solver.add(x == self.model.eval(x, model_completion=True))


def _candidates(enc, info, numbers: list[Fraction]) -> list[z3.ExprRef]:
    if info.kind == "bool":
        return [z3.BoolVal(False), z3.BoolVal(True)]
    if info.kind in ("enum", "range"):
        return [enc.sorts.const(v, info.name) for v in info.values]
    if info.kind == "num":
        return [z3.RealVal(f"{x.numerator}/{x.denominator}") for x in numbers]
    if info.kind == "int":
        return [z3.IntVal(x.numerator) for x in numbers if x.denominator == 1]
    return []


def _theory_numbers(theory: Theory, limit: int = 16) -> list[Fraction]:
    """0 and the numbers written in the theory's modules, smallest magnitude first."""
    found: set[Fraction] = {Fraction(0)}
    seen: set[int] = set()
    stack: list = [theory.modules]
    while stack:
        x = stack.pop()
        if isinstance(x, A.Num):
            found.add(x.value)
            continue
        if x is None or isinstance(x, (str, int, float, bool, Fraction)) or id(x) in seen:
            continue
        seen.add(id(x))
        if isinstance(x, dict):
            stack.extend(x.values())
        elif isinstance(x, (list, tuple, set, frozenset)):
            stack.extend(x)
        elif dataclasses.is_dataclass(x) and not isinstance(x, type):
            stack.extend(getattr(x, f.name) for f in dataclasses.fields(x) if f.name not in ("span", "meta", "source"))
    return sorted(found, key=lambda v: (abs(v), v < 0))[:limit]
