"""Checking a theory's assumptions against a logged run, in one streaming pass.

A log of n steps is the finite TeleoR trace (ε_0, β_0, ε′_0) … (ε_{n−1},
β_{n−1}, ε′_{n−1}).  β_i is computed by the runtime from the logged percepts
(:func:`~tr_proofs.runtime.evaluate.evaluate_call`), with its ``do`` facts
and active rules; every formula is evaluated by the reference semantics
(:class:`~tr_proofs.logic.semantics.TraceSemantics`) on the state or window
it reads.  What is checked, with the finite-trace reading of each:

* *conformance*: where the log has the actions, the program's action tuple at
  step i is the logged one (as sets, compared by value);
* every *sensor* and *action* assertion, the *frame* and ``init``: at every
  step (``init`` at the first);
* a *window* assumption ``∀x̄. G φ`` (φ reads one state and the next: most
  system assumptions, such as (7)): φ at every step that has a next one; the
  quantifier ranges over the values of those two states, exactly as the
  reference semantics quantifies;
* any other system or physics assumption: formula progression
  (:mod:`.progress`) over the states, or over the environment sequence
  ε_0 ε′_0 ε_1 ε′_1 … for physics; a conjunct that progresses to false is a
  violation at that position, and an eventuality still open at the end is
  pending, with the step and time it has been open since.

A ∀ of an assertion whose variables all occur in a positive ``do`` conjunct
of its left side (the paper's (1), ``∀S. do turn(right, S) ⊢ rot_spd = S ± S ∗
0.1``) is instantiated with the values of the matching ``do`` facts: for any
other value the left side is false, so this is the ∀ exactly (and it allows
arithmetic on S, which the reference semantics's own quantifier refuses).

Constant memory: one step is decoded at a time; what is kept between steps is
the previous state, the residual of each progression, counters and the first
finding of each assumption; results for repeated states are kept in bounded
caches.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, field
from typing import Iterable, Optional

from ..diagnostics import RuntimeEvalError, UnsupportedError
from ..lang import ast as A
from ..lang.printer import print_formula, print_term
from ..lang import formula as L
from ..logic.semantics import LassoTrace, TraceSemantics, TraceState
from ..logic.shapes import window_assumption
from ..logic.theory import FRAME, Theory
from ..runtime.evaluate import Evaluation, call_bindings, evaluate_call
from ..runtime.solve import Solver
from ..runtime.store import BeliefStore
from ..runtime.terms import Bindings, resolve, same_value, term_key, unify
from ..runtime.types import value_has_type
from .decode import BoundedCache, Decoder
from .log import RawStep
from .progress import Progression, has_eventuality


# ------------------------------------------------------------------ reports


@dataclass
class AssumptionReport:
    """What the log says about one assumption."""

    label: str
    kind: str
    formula: str
    how: str  # "every step", "every step and the next", "progression over states|the environment sequence"
    checked: int = 0
    violations: int = 0
    first: Optional[dict] = None
    pending: list = field(default_factory=list)

    @property
    def status(self) -> str:
        if self.violations:
            return "violated"
        if self.pending:
            return "pending"
        return "holds" if self.checked else "not checked"

    def to_json(self) -> dict:
        return {"label": self.label, "kind": self.kind, "formula": self.formula, "checked_by": self.how,
                "status": self.status, "steps_checked": self.checked, "violations": self.violations,
                "first_violation": self.first, "pending": self.pending}


@dataclass
class ConformanceReport:
    checked: int = 0
    differences: int = 0
    stuck: int = 0
    first: Optional[dict] = None

    def to_json(self) -> dict:
        return {"steps_checked": self.checked, "differences": self.differences, "program_stuck": self.stuck,
                "first_difference": self.first}


@dataclass
class MonitorResult:
    theory: str
    log: str
    task: str
    steps: int
    duration: float
    conformance: ConformanceReport
    assumptions: list

    @property
    def violated(self) -> bool:
        return bool(self.conformance.differences or self.conformance.stuck or any(a.violations for a in self.assumptions))

    def to_json(self) -> dict:
        return {"theory": self.theory, "log": self.log, "task": self.task, "steps": self.steps,
                "duration_seconds": self.duration, "status": "violated" if self.violated else "holds",
                "conformance": self.conformance.to_json(), "assumptions": [a.to_json() for a in self.assumptions]}


# ----------------------------------------------------- the reference semantics


class _GivenStates(TraceSemantics):
    """The reference semantics on a one- or two-state trace whose belief
    stores the monitor has already evaluated (once per distinct batch)."""

    def __init__(self, theory: Theory, task: A.Term, states: tuple, evaluations: tuple, solver: Solver):
        super().__init__(theory, task, LassoTrace(states, len(states) - 1))
        self.solver = solver
        self._given = evaluations

    def evaluation(self, i: int):
        return self._given[i]


@dataclass(frozen=True)
class _State:
    """One decoded state: the TeleoR state, its evaluation and what the step
    logged (for reports)."""

    trace: TraceState
    evaluation: Evaluation
    problem: Optional[str]  # the program stopped here (no fireable rule, a run-time error)


def _prime(f: L.Formula) -> L.Formula:
    """``f`` with every environment variable read in ε′ (the right side of an
    action assertion)."""
    from dataclasses import replace

    def walk_term(t):
        if isinstance(t, L.EnvRef):
            return replace(t, primed=True)
        if isinstance(t, A.BinOp):
            return replace(t, left=walk_term(t.left), right=walk_term(t.right))
        if isinstance(t, A.UnOp):
            return replace(t, arg=walk_term(t.arg))
        return t

    if isinstance(f, L.Prop):
        return replace(f, primed=True)
    if isinstance(f, L.Compare):
        return replace(f, left=walk_term(f.left), right=walk_term(f.right))
    changes = {}
    for name in ("arg", "left", "right", "body"):
        if hasattr(f, name) and isinstance(getattr(f, name), L.Formula):
            changes[name] = _prime(getattr(f, name))
    return replace(f, **changes) if changes else f


def _reads(f: L.Formula) -> tuple:
    """The environment variables ``f`` reads in ε and in ε′ (sorted), and
    whether it reads β (``bel``, ``do``, ``active``)."""
    pre, post = set(), set()
    beliefs = False

    def term(t):
        if isinstance(t, L.EnvRef):
            (post if t.primed else pre).add(t.name)
        elif isinstance(t, A.BinOp):
            term(t.left)
            term(t.right)
        elif isinstance(t, A.UnOp):
            term(t.arg)

    for g in L.subformulas(f):
        if isinstance(g, L.Prop):
            (post if g.primed else pre).add(g.name)
        elif isinstance(g, L.Compare):
            term(g.left)
            term(g.right)
        elif isinstance(g, (L.Bel, L.Do, L.Active, L.Raises)):
            beliefs = True
    return tuple(sorted(pre)), tuple(sorted(post)), beliefs


def _conjuncts(g: L.Formula):
    if isinstance(g, L.And):
        yield from _conjuncts(g.left)
        yield from _conjuncts(g.right)
    else:
        yield g


class _Binders:
    """The one-point rule for ``∀x̄. A ⇒ B``: the conjuncts of A that bind
    the x̄ (``do P`` with P mentioning them, bound against the do facts;
    ``X = e`` or ``e = X`` with e an environment variable, bound to its
    reading).  For any other values A is false and the implication true, so
    checking the instances they give is checking the ∀ (each instance is
    still evaluated whole, A included, by the reference semantics).
    ``usable`` is False when some variable is bound by none of them."""

    def __init__(self, program, vs: tuple, antecedent: L.Formula):
        self.program = program
        self.vars = vs
        names = {v.name for v in vs}
        self.equalities: list = []
        self.patterns: list = []
        for g in _conjuncts(antecedent):
            if isinstance(g, L.Do) and set(A.term_vars(g.action)) & names:
                self.patterns.append(g.action)
            elif isinstance(g, L.Compare) and g.op == "=":
                for var, ref in ((g.left, g.right), (g.right, g.left)):
                    if isinstance(var, A.Var) and var.name in names and isinstance(ref, L.EnvRef):
                        self.equalities.append((var.name, ref))
        covered = {n for n, _ in self.equalities} | {n for p in self.patterns for n in A.term_vars(p)}
        self.usable = bool(names) and names <= covered

    def instances(self, evaluation: Evaluation, pre: dict, post: dict):
        """Each assignment of x̄ that the binding conjuncts allow, with every
        value of its variable's type."""
        first: dict = {}
        for name, ref in self.equalities:
            value = (post if ref.primed else pre)[ref.name]
            if name in first and not same_value(first[name], value):
                return  # two readings that differ: no value makes A true
            first[name] = value
        envs = [first]
        names = {v.name for v in self.vars}
        for pattern in self.patterns:
            extended = []
            for env in envs:
                for fact in evaluation.do_facts:
                    b = Bindings(dict(env))
                    if unify(A.substitute_term(pattern, env), fact, b):
                        new = dict(env)
                        for n in set(A.term_vars(pattern)) & names:
                            new[n] = _bound(b, n)
                        extended.append(new)
            envs = extended
        for env in envs:
            if all(v.name in env and value_has_type(self.program, env[v.name], v.type) is None for v in self.vars):
                yield env


class _Assertion:
    """A sensor or action assertion ``∀x̄. E ⊢ P`` as ``∀x̄. E ⇒ P`` with P
    primed for an action (read in ε′), checked by the one-point rule where
    it applies (:class:`_Binders`)."""

    def __init__(self, program, formula: L.Formula, kind: str):
        vs: list[L.QVar] = []
        f = formula
        while isinstance(f, L.Forall):
            vs.extend(f.vars)
            f = f.body
        if not isinstance(f, L.Entails):
            raise UnsupportedError(f"a {kind} assumption that is not E |- P", formula.span)
        right = _prime(f.right) if kind == "action" else f.right
        self.body = L.Implies(f.left, right)
        self.whole = L.Forall(tuple(vs), self.body) if vs else self.body
        self.binders = _Binders(program, tuple(vs), f.left)
        self.pre, self.post, self.beliefs = _reads(self.whole)
        self.cache = BoundedCache()

    def key(self, percepts, st: TraceState) -> tuple:
        """What the assertion's truth at a state depends on: the readings it
        reads, and the percepts when it reads β."""
        return (percepts if self.beliefs else None, tuple([st.env[n] for n in self.pre]), tuple([st.post[n] for n in self.post]))

    def holds(self, sem: TraceSemantics, evaluation: Evaluation, st: TraceState) -> bool:
        if not self.binders.usable:
            return sem.state_holds(self.whole, 0)
        return all(sem.state_holds(self.body, 0, env) for env in self.binders.instances(evaluation, st.env, st.post))


class _Window:
    """A window assumption ``∀x̄. G φ``, checked as ``∀x̄. φ`` at a position
    whose next one is known; with φ = A ⇒ B and A without temporal
    operators, by the one-point rule where it applies."""

    def __init__(self, program, vs: tuple, body: L.Formula):
        self.body = body
        self.whole = L.Forall(vs, body) if vs else body
        usable = vs and isinstance(body, L.Implies) and not L.is_temporal(body.left)
        self.binders = _Binders(program, vs, body.left) if usable else None
        if self.binders is not None and not self.binders.usable:
            self.binders = None

    def holds(self, sem: TraceSemantics, evaluation: Evaluation, pre: dict, post: dict, over: str) -> bool:
        if self.binders is None:
            return sem.holds(self.whole, over=over)
        return all(_at_window(sem, self.body, env, over) for env in self.binders.instances(evaluation, pre, post))


def _at_window(sem: TraceSemantics, f: L.Formula, env: dict, over: str) -> bool:
    """A window formula at position 0 of a two-position trace: state
    formulas read at 0, ``X g`` reads g at 1 (the LTL meaning, position by
    position, through the reference semantics)."""
    if isinstance(f, L.Next):
        return sem.env_holds(f.arg, 1, env) if over == "env" else sem.state_holds(f.arg, 1, env)
    if not L.is_temporal(f):
        return sem.env_holds(f, 0, env) if over == "env" else sem.state_holds(f, 0, env)
    if isinstance(f, L.Not):
        return not _at_window(sem, f.arg, env, over)
    if isinstance(f, (L.And, L.Or, L.Implies, L.Iff)):
        a = _at_window(sem, f.left, env, over)
        if isinstance(f, L.And) and not a:
            return False
        if isinstance(f, L.Or) and a:
            return True
        if isinstance(f, L.Implies) and not a:
            return True
        b = _at_window(sem, f.right, env, over)
        return (a == b) if isinstance(f, L.Iff) else b
    return sem.holds(f, env, over=over)


def _bound(b: Bindings, name: str) -> A.Term:
    return resolve(A.Var(name), b)


# ---------------------------------------------------------------- the monitor


class Monitor:
    """Checks one theory's assumptions on one log: :meth:`run` streams it."""

    def __init__(self, theory: Theory, task: A.Term, decoder: Decoder, timeline=None):
        self.theory = theory
        self.timeline = timeline  # a timeline.Timeline that keeps what --html shows, or None
        self.program = theory.program
        self.task = task
        self.decoder = decoder
        self.solver = Solver(self.program)
        self.history = any(rule.while_kind is not None for info in self.program.procedures.values() for rule in info.rules)
        self.conformance = ConformanceReport()
        self.reports: list[AssumptionReport] = []
        self.assertions: list[tuple[AssumptionReport, _Assertion]] = []
        self.state_windows: list[tuple[AssumptionReport, L.Formula]] = []
        self.env_windows: list[tuple[AssumptionReport, L.Formula]] = []
        self.state_progressions: list[tuple[AssumptionReport, Progression]] = []
        self.env_progressions: list[tuple[AssumptionReport, Progression]] = []
        for a in theory.assumptions:
            self._classify(a)
        self.frame_vars = tuple(k for k, v in enumerate(theory.env) if v not in theory.actuated)
        self.frame = None
        if self.frame_vars:
            names = ", ".join(n for n in theory.env if n not in theory.actuated)
            self.frame = self._report(FRAME, "frame", f"ε = ε′ on {names}", "every step")
        self.init = [(self._report("(init)", "init", print_formula(f), "the first step"), f) for f in theory.init]
        self.eval_cache = BoundedCache()
        self.state_cache = BoundedCache()
        self.pair_cache = BoundedCache()
        self.action_cache = BoundedCache()

    def _report(self, label, kind, formula, how) -> AssumptionReport:
        r = AssumptionReport(label, kind, formula, how)
        self.reports.append(r)
        return r

    def _classify(self, a) -> None:
        text = print_formula(a.formula)
        if a.kind in ("sensor", "action"):
            self.assertions.append((self._report(a.tag, a.kind, text, "every step"), _Assertion(self.program, a.formula, a.kind)))
            return
        over_env = a.kind == "physics"
        window = window_assumption(a.formula)
        if window is not None:
            vs, body = window
            how = "every position and the next of the environment sequence" if over_env else "every step and the next"
            target = self.env_windows if over_env else self.state_windows
            target.append((self._report(a.tag, a.kind, text, how), _Window(self.program, tuple(vs), body)))
            return
        how = "progression over the environment sequence" if over_env else "progression over the states"
        try:
            monitor = Progression.of(a.formula)
        except UnsupportedError as exc:
            raise UnsupportedError(f"monitoring {a.tag}: {exc.construct}", a.span, exc.detail) from None
        (self.env_progressions if over_env else self.state_progressions).append((self._report(a.tag, a.kind, text, how), monitor))

    # ------------------------------------------------------------ states
    def _evaluate(self, facts: tuple, previous: Optional[Evaluation]) -> tuple[Evaluation, Optional[str]]:
        store = BeliefStore(self.program, facts)
        try:
            ev = evaluate_call(self.program, self.task, store, self.solver, allow_incomplete=True, previous=previous,
                               stop_at_errors=True)
        except RuntimeEvalError as exc:
            raise RuntimeEvalError(str(exc), exc.span, exc.detail) from None
        problem = None
        if ev.error is not None:
            problem = f"the program stops with an error in {print_term(ev.stuck_call)}: {ev.error}"
        elif not ev.complete:
            problem = f"no rule of {print_term(ev.stuck_call)} can fire"
        return ev, problem

    def _state(self, raw: RawStep, previous: Optional[_State]) -> tuple:
        """The decoded state of a step and what holds there: (state, failed
        assertion reports, atom values for each progression)."""
        decoder = self.decoder
        if self.history:
            facts = decoder.percepts(raw)
            ev, problem = self._evaluate(facts, previous.evaluation if previous is not None else None)
        else:
            entry = self.eval_cache.get(raw.percepts)
            if entry is None:
                facts = decoder.percepts(raw)
                entry = self.eval_cache.put(raw.percepts, (facts,) + self._evaluate(facts, None))
            facts, ev, problem = entry
        st = TraceState(decoder.env(raw, False), facts, decoder.env(raw, True))
        state = _State(st, ev, problem)
        sem = _GivenStates(self.theory, self.task, (st,), (ev,), self.solver)
        failed = []
        for r, asr in self.assertions:
            if self.history:
                ok = asr.holds(sem, ev, st)
            else:
                key = asr.key(raw.percepts, st)
                ok = asr.cache.get(key)
                if ok is None:
                    ok = asr.cache.put(key, asr.holds(sem, ev, st))
            if not ok:
                failed.append(r)
        failed = tuple(failed)
        frame = self.frame is not None and any(not same_value(st.env[n], st.post[n])
                                               for n in self.theory.env if n not in self.theory.actuated)
        state_vals = tuple(_valuation(m, lambda atom: sem.state_holds(atom, 0)) for _, m in self.state_progressions)
        env_vals = tuple((_valuation(m, lambda atom: sem.env_holds(atom, 0)), _valuation(m, lambda atom: sem.env_holds(atom, 1)))
                         for _, m in self.env_progressions)
        env_windows = tuple(r for r, f in self.env_windows if not _window(self, st.env, st.post, f))
        return state, failed, frame, state_vals, env_vals, env_windows

    # --------------------------------------------------------------- run
    def run(self, steps: Iterable[RawStep]) -> MonitorResult:
        # the loop runs once per step of a log that may be long: what it uses
        # is in local variables, and each part is skipped when it has nothing
        # to do (a state seen before has its results in state_cache)
        history = self.history
        state_cache, action_cache, pair_cache = self.state_cache, self.action_cache, self.pair_cache
        conf = self.conformance
        across = bool(self.state_windows or self.env_windows)
        state_progressions, env_progressions = self.state_progressions, self.env_progressions
        timeline = self.timeline
        progressions = state_progressions + env_progressions
        seen = [(None, None)] * len(progressions)
        eventualities: dict = {}
        prev_key = prev_state = prev_raw = None
        first_time = last_time = None
        count = 0
        for raw in steps:
            count += 1
            key = raw.key
            if history:  # β depends on the step before: nothing to share
                entry = self._state(raw, prev_state)
            else:
                entry = state_cache.get(key)
                if entry is None:
                    entry = state_cache.put(key, self._state(raw, None))
            state, failed, frame, state_vals, env_vals, env_windows = entry
            n, t = raw.number, raw.time
            if timeline is not None:
                timeline.step(n, t, (raw, state))
            if count == 1:
                first_time = t
                self._check_init(raw, state)
            if state.problem is not None:
                conf.stuck += 1
                if timeline is not None:
                    timeline.mark("the program stops", n)
                if conf.first is None:
                    conf.first = self._finding(raw, state, message=state.problem)
            if raw.actions is not None:
                conf.checked += 1
                diff = _MISSING if history else action_cache.get(key, _MISSING)
                if diff is _MISSING:
                    diff = self._difference(raw, state)
                    if not history:
                        action_cache.put(key, diff)
                if diff is not None:
                    conf.differences += 1
                    if timeline is not None:
                        timeline.mark("the actions differ", n)
                    if conf.first is None:
                        conf.first = self._finding(raw, state, **diff)
            if failed:
                for r in failed:
                    self._violation(r, raw, state)
            if frame:
                self._violation(self.frame, raw, state)
            if env_windows:
                for r in env_windows:
                    self._violation(r, raw, state, position="ε′ after ε")
            if across and prev_state is not None:
                pair = None if history else pair_cache.get((prev_key, key))
                if pair is None:
                    pair = self._across(prev_state, state)
                    if not history:
                        pair_cache.put((prev_key, key), pair)
                bad_states, bad_env = pair
                for r in bad_states:
                    self._violation(r, prev_raw, prev_state, next_step=self._finding(raw, state))
                for r in bad_env:
                    self._violation(r, prev_raw, prev_state, position="ε of the next step after ε′", next_step=self._finding(raw, state))
            if state_progressions:
                for (r, m), val in zip(state_progressions, state_vals):
                    for origin in m.read(val, (n, n, t)):
                        self._progression_violation(r, raw, state, origin)
            if env_progressions:
                for (r, m), (v0, v1) in zip(env_progressions, env_vals):
                    for origin in m.read(v0, (2 * n, n, t)):
                        self._progression_violation(r, raw, state, origin, "ε")
                    for origin in m.read(v1, (2 * n + 1, n, t)):
                        self._progression_violation(r, raw, state, origin, "ε′")
            if timeline is not None and progressions:
                for k, (r, m) in enumerate(progressions):
                    now = (m.rid, m.origins)
                    if seen[k][0] != now[0] or seen[k][1] is not now[1]:  # the residual or its origins changed
                        seen[k] = now
                        timeline.open(r.label, _open_starts(m, eventualities))
            prev_key, prev_state, prev_raw = key, state, raw
            last_time = t
        for r, _ in self.assertions:
            r.checked = count
        if self.frame is not None:
            self.frame.checked = count
        for r, _ in self.state_windows:
            r.checked = max(count - 1, 0)
        for r, _ in self.env_windows:
            r.checked = count
        for r, m in self.state_progressions + self.env_progressions:
            r.checked = count
            r.pending = [{"open": text, "awaiting": awaited, "since_step": o[1], "since_time": o[2],
                          "seconds": round(last_time - o[2], 9) if last_time is not None else 0.0}
                         for (text, o), awaited in zip(m.pending(), m.awaited())]
        if timeline is not None:
            timeline.finish(self.reports)
        duration = (last_time - first_time) if first_time is not None else 0.0
        return MonitorResult(self.theory.path, self.decoder.path, print_term(self.task), count, duration, conf, self.reports)

    def _check_init(self, raw: RawStep, state: _State) -> None:
        for r, f in self.init:
            r.checked = 1
            sem = _GivenStates(self.theory, self.task, (state.trace,), (state.evaluation,), self.solver)
            if not sem.state_holds(f, 0):
                self._violation(r, raw, state)

    def _across(self, before: _State, after: _State) -> tuple:
        """The window assumptions that fail from one step to the next: (over
        the states, over the environment from ε′ to the next ε)."""
        bad_states: tuple = ()
        if self.state_windows:
            sem = _GivenStates(self.theory, self.task, (before.trace, after.trace), (before.evaluation, after.evaluation), self.solver)
            first = before.trace
            bad_states = tuple(r for r, w in self.state_windows if not w.holds(sem, before.evaluation, first.env, first.post, "states"))
        bad_env = tuple(r for r, f in self.env_windows if not _window(self, before.trace.post, after.trace.env, f))
        return bad_states, bad_env

    def _violation(self, r: AssumptionReport, raw: RawStep, state: _State, **extra) -> None:
        r.violations += 1
        if self.timeline is not None:
            self.timeline.mark(r.label, raw.number)
        if r.first is None:
            r.first = self._finding(raw, state, **extra)

    # ---------------------------------------------------------- findings
    def describe(self, raw: RawStep, state: _State) -> dict:
        """A step as the findings show it (what ``--html`` prints a kept step from)."""
        return self._finding(raw, state)

    def _finding(self, raw: RawStep, state: _State, **extra) -> dict:
        st, ev = state.trace, state.evaluation
        out = {"step": raw.number, "time": raw.time, "line": raw.line,
               "env": {k: print_term(v) for k, v in st.env.items()},
               "env_after": {k: print_term(v) for k, v in st.post.items()},
               "percepts": [print_term(p) for p in st.percepts],
               "actions": [print_term(a) for a in ev.actions],
               "firings": ev.chain}
        out.update(extra)
        return out

    def _progression_violation(self, r: AssumptionReport, raw, state, origin, position: Optional[str] = None) -> None:
        r.violations += 1
        if self.timeline is not None:
            self.timeline.mark(r.label, raw.number)
        if r.first is None:
            extra = {"since_step": origin[1], "since_time": origin[2]}
            if position:
                extra["position"] = position
            r.first = self._finding(raw, state, **extra)

    def _difference(self, raw: RawStep, state: _State) -> Optional[dict]:
        logged = self.decoder.actions(raw)
        mine = state.evaluation.actions
        if _same_tuple(logged, mine):
            return None
        implied = implied_rule(self.program, self.task, BeliefStore(self.program, state.trace.percepts), self.solver, logged)
        return {"message": "the program's actions are not the logged ones",
                "logged_actions": [print_term(a) for a in logged],
                "program_rule": state.evaluation.chain,
                "logged_rule": implied}


_MISSING = object()


def _same_tuple(a: tuple, b: tuple) -> bool:
    return len(a) == len(b) and sorted(term_key(x) for x in a) == sorted(term_key(x) for x in b)


def _open_starts(m: Progression, eventualities: dict) -> set:
    """The start steps of the eventualities ``m`` has open (what
    :meth:`Progression.pending` would report if the log ended here);
    ``eventualities`` caches which conjuncts of each residual they are."""
    key = (id(m), m.rid)
    which = eventualities.get(key)
    if which is None:
        which = eventualities[key] = tuple(k for k, c in enumerate(m.residual) if c[0] != "G" and has_eventuality(c))
    origins = m.origins
    return {origins[k][1] for k in which if origins[k] is not None}


def _valuation(m: Progression, truth) -> int:
    val = 0
    for k, atom in enumerate(m.atoms):
        if truth(atom):
            val |= 1 << k
    return val


def _window(monitor: Monitor, first: dict, second: dict, w: _Window) -> bool:
    """A window assumption of the environment sequence at a position
    (``first``) whose next position is ``second``."""
    st = TraceState(first, (), second)
    ev = Evaluation((), (), True, None, frozenset())
    sem = _GivenStates(monitor.theory, monitor.task, (st,), (ev,), monitor.solver)
    return w.holds(sem, ev, first, first, "env")


def implied_rule(program, task: A.Term, store: BeliefStore, solver: Solver, logged: tuple, limit: int = 8) -> Optional[str]:
    """The first rule, searching from the task in rule order, whose action
    tuple can be the logged one: ``get_close_to(bottle)#4`` (with whether its
    guard holds on the logged percepts), or None when no rule's can.  A rule
    that calls a procedure is followed for each solution of its guard (at
    most ``limit``), since its call's arguments may come from the guard."""

    def search(call: A.Term, depth: int):
        if depth > 20:
            return None
        info = program.procedures.get(A.call_key(call)[0])
        if info is None:
            return None
        params = call_bindings(info.definition, call)
        if params is None:
            return None
        for j, rule in enumerate(info.rules, start=1):
            items = tuple(rule.action.items) if rule.action is not None else ()
            holds = solver.first(rule.guard, store, dict(params)) is not None
            if len(items) == 1 and isinstance(items[0], (A.Compound, A.Atom)) and A.call_key(items[0])[0] in program.procedures:
                for theta in itertools.islice(solver.solve(rule.guard, store, dict(params)), limit):
                    inner = solver.evaluate(items[0], store, theta)
                    found = search(inner, depth + 1)
                    if found is not None:
                        return [f"{print_term(call)}#{j}"] + found
                continue
            if _matches(items, logged, params):
                return [f"{print_term(call)}#{j}" + ("" if holds else " (its guard does not hold on the logged percepts)")]
        return None

    found = search(task, 0)
    return " > ".join(found) if found else None


def _matches(patterns: tuple, logged: tuple, params: dict) -> bool:
    if len(patterns) != len(logged):
        return False
    b = Bindings(dict(params))
    remaining = list(logged)
    for p in patterns:
        p = A.Compound(p.name, ()) if isinstance(p, A.Atom) else p
        for k, fact in enumerate(remaining):
            mark = b.mark()
            if unify(p, fact, b):
                del remaining[k]
                break
            b.undo(mark)
        else:
            return False
    return True
