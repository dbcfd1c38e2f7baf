"""Brute force over explicit lassos, judged by the reference semantics.

For a theory over finite domains (enumerations, ranges and booleans; an open
enumeration contributes one value it does not name, ``c#1``, and those the
formulas name, ``named``),
:class:`StateSpace` lists every explicit TeleoR state (ε, percepts, ε′): every
environment valuation before and after, and every belief store as an
*ordered* set of percept facts (the order decides the runtime's first
inferable instance, and a trace may deliver facts in any order).

Every verdict here is :class:`~tr_proofs.logic.semantics.TraceSemantics`'s.
:class:`SharedSemantics` is that class with its per-state results shared
between the lassos of one search: the runtime's evaluation of a belief store
and a state formula's truth at a state depend on that state alone, so they
are computed once per distinct state; everything else (LTL, consistency,
rigid quantifiers) is the reference code itself.
"""

from __future__ import annotations

import dataclasses
import itertools
from dataclasses import dataclass, field
from typing import Iterator, Optional

import z3

from tr_proofs.diagnostics import RuntimeEvalError, UnsupportedError
from tr_proofs.search.decode import pin_trace
from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import print_term
from tr_proofs.lang import formula as L
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState, value_equal
from tr_proofs.logic.theory import Theory



def _state_key(st: TraceState) -> tuple:
    return (tuple(sorted(st.env.items())), st.percepts, tuple(sorted(st.post.items())))


def _env_key(env: Optional[dict]) -> tuple:
    return tuple(sorted((env or {}).items()))


class SharedSemantics(TraceSemantics):
    """The reference semantics with per-state memo tables shared across traces."""

    def __init__(self, theory: Theory, task: A.Term, trace: LassoTrace, memo: dict):
        super().__init__(theory, task, trace)
        self.memo = memo
        if "solver" in memo:
            self.solver = memo["solver"]
        else:
            memo["solver"] = self.solver

    def _beliefs_key(self, i: int) -> tuple:
        # a program that keeps history (commit_while, or_while) evaluates β_i
        # after β_0..β_{i-1}: its results depend on the whole prefix
        if self.keeps_history:
            return tuple(s.percepts for s in self.trace.states[: i + 1])
        return self.trace.states[i].percepts

    def evaluation(self, i: int):
        key = ("evaluation", self._beliefs_key(i))
        if key not in self.memo:
            self.memo[key] = super().evaluation(i)
        return self.memo[key]

    def state_holds(self, f, i, env=None, *, post_env=False):
        key = ("state", f, _state_key(self.trace.states[i]), self._beliefs_key(i), _env_key(env), post_env)
        if key not in self.memo:
            self.memo[key] = super().state_holds(f, i, env, post_env=post_env)
        return self.memo[key]

    def env_holds(self, f, position, env=None):
        st = self.trace.states[position // 2]
        table = st.env if position % 2 == 0 else st.post
        key = ("env", f, tuple(sorted(table.items())), _env_key(env))
        if key not in self.memo:
            self.memo[key] = super().env_holds(f, position, env)
        return self.memo[key]


def _domain(theory: Theory, t: A.TypeExpr, named: tuple[str, ...] = ()) -> list[A.Term]:
    if isinstance(t, A.ModedType):
        t = t.type
    if not isinstance(t, A.TypeName) or t.args:
        raise ValueError(f"not a finite type: {t!r}")
    if t.name == "bool":
        return [A.Atom("false"), A.Atom("true")]
    td = theory.program.types[t.name]
    if isinstance(td.body, A.MacroType) and len(td.body.alternatives) == 1:
        return _domain(theory, td.body.alternatives[0], named)  # an alias
    if isinstance(td.body, A.RangeType):
        return [A.Num.of(k) for k in range(td.body.low, td.body.high + 1)]
    if not isinstance(td.body, A.EnumType):
        raise ValueError(f"not an enumeration: {t.name}")
    # an open enumeration admits atoms it does not name: brute force tries one
    # (c#1, as the encoding calls its first unnamed value), and those that
    # formulas name (``named``: finite_theories.OPEN_VALUE, issue 9 H)
    if not td.body.open:
        return list(td.body.values)
    return list(td.body.values) + [A.Atom(f"{t.name}#1")] + [A.Atom(x) for x in named]


class StateSpace:
    """Every explicit state of a finite theory, and the lassos over them."""

    def __init__(self, theory: Theory, task: Optional[A.Term] = None, named: tuple[str, ...] = ()):
        self.theory = theory
        self.task = task if task is not None else theory.task
        self.memo: dict = {}
        self.env_names = list(theory.env)
        self.env_domains = [_domain(theory, theory.env[v].type, named) for v in self.env_names]
        self.instances: list[A.Term] = []
        for name, info in theory.program.percepts.items():
            domains = [_domain(theory, p.base_type, named) for p in info.sig.params]
            for args in itertools.product(*domains):
                self.instances.append(A.Compound(name, tuple(args)))
        self._per_state: dict[tuple, tuple[bool, bool]] = {}
        # the theory with its sensor and action assertions only: what local()
        # asks of one state (the system and physics assumptions are LTL
        # formulas over the whole lasso, and were evaluated on every
        # one-state lasso for nothing); its memo is its own, since the
        # reference semantics' candidate numbers come from the assumptions
        self._local_theory = dataclasses.replace(
            theory, assumptions=[a for a in theory.assumptions if a.kind in ("sensor", "action")])
        self._local_memo: dict = {}
        self._consistent: Optional[list[TraceState]] = None
        self._violating: dict = {}

    # ------------------------------------------------------------ states
    def all_stores(self) -> Iterator[tuple[A.Term, ...]]:
        """Every belief store, as every ordering of every subset of facts."""
        for n in range(len(self.instances) + 1):
            for subset in itertools.combinations(self.instances, n):
                yield from itertools.permutations(subset)

    def stores(self) -> Iterator[tuple[A.Term, ...]]:
        """Every belief store on which the runtime's evaluation does not stop
        with an error (a run stops there: no trace goes on from it; the
        encoding reads the error as a guard without a solution, and
        ``raises(C)`` says where, which :func:`compare_one_step` checks)."""
        for store in self.all_stores():
            if not self.stops(store):
                yield store

    def stops(self, store: tuple[A.Term, ...]) -> bool:
        key = ("stops", store)
        if key not in self.memo:
            try:
                TraceSemantics(self.theory, self.task, LassoTrace((TraceState({}, store, {}),), 0)).evaluation(0)
                self.memo[key] = False
            except RuntimeEvalError:
                self.memo[key] = True
        return self.memo[key]

    def envs(self) -> Iterator[dict]:
        for values in itertools.product(*self.env_domains):
            yield dict(zip(self.env_names, values))

    def states(self) -> Iterator[TraceState]:
        for store in self.stores():
            for env in self.envs():
                for post in self.envs():
                    yield TraceState(env, store, post)

    def size(self) -> int:
        return sum(1 for _ in self.stores()) * sum(1 for _ in self.envs()) ** 2

    def semantics(self, trace: LassoTrace) -> SharedSemantics:
        return SharedSemantics(self.theory, self.task, trace, self.memo)

    def local(self, st: TraceState) -> tuple[bool, bool]:
        """(the state satisfies every per-state constraint: sensor and action
        assertions and the frame; it satisfies ``init``), by the reference
        semantics on the one-state lasso."""
        key = _state_key(st)
        if key not in self._per_state:
            per_state = {a.tag for a in self._local_theory.assumptions} | {"(frame)"}
            one = SharedSemantics(self._local_theory, self.task, LassoTrace((st,), 0), self._local_memo)
            bad = {v.label for v in one.violations()}
            self._per_state[key] = (not (bad & per_state), "(init)" not in bad)
        return self._per_state[key]

    def consistent_states(self) -> list[TraceState]:
        # with history (commit_while, or_while) a state's do facts depend on the
        # states before it: no state can be ruled out alone.  Listed once per
        # space (the theory does not change); callers only read the list
        if self._consistent is None:
            self._consistent = list(self.states()) if self.keeps_history else [s for s in self.states() if self.local(s)[0]]
        return self._consistent

    @property
    def keeps_history(self) -> bool:
        return any(rule.while_kind is not None for info in self.theory.program.procedures.values() for rule in info.rules)

    # ------------------------------------------------------------ lassos
    def lassos(self, k: int, states: Optional[list[TraceState]] = None) -> Iterator[LassoTrace]:
        """Every lasso of exactly k states drawn from ``states`` (default: the
        locally consistent ones) whose first state satisfies init."""
        pool = states if states is not None else self.consistent_states()
        firsts = [s for s in pool if self.local(s)[1]]
        for first in firsts:
            for rest in itertools.product(pool, repeat=k - 1):
                seq = (first,) + rest
                for loop in range(k):
                    yield LassoTrace(seq, loop)

    def count_lassos(self, k: int) -> int:
        pool = self.consistent_states()
        firsts = sum(1 for s in pool if self.local(s)[1])
        return firsts * len(pool) ** (k - 1) * k

    def consistent(self, trace: LassoTrace) -> bool:
        return not self.semantics(trace).violations()

    def violating_lasso(self, prop: Optional[L.Formula], k: int) -> Optional[LassoTrace]:
        """A consistent lasso of exactly k states on which ``prop`` fails
        (``prop`` None: any consistent lasso), or None.  Searched once per
        (prop, k) and space: the answer depends on nothing else."""
        key = (prop, k)
        if key not in self._violating:
            self._violating[key] = next((trace for trace in self.lassos(k) if self._violates(trace, prop)), None)
        return self._violating[key]

    def _violates(self, trace: LassoTrace, prop: Optional[L.Formula]) -> bool:
        sem = self.semantics(trace)
        # the property first: most lassos satisfy it, and then whether they
        # are consistent (every assumption, on the whole lasso) is not asked
        return (prop is None or not sem.holds(prop)) and not sem.violations()


# ------------------------------------------------------------ one step


@dataclass
class OneStep:
    """What :func:`compare_one_step` compared: ordered belief stores, those on
    which the runtime stops with an error, and those the encoding does not
    represent (a fact with a value the encoding leaves unnamed)."""

    stores: int = 0
    raising: int = 0
    unrepresented: int = 0
    problems: list[str] = field(default_factory=list)


def _presence(enc, st, facts) -> list:
    out = []
    for (name, inst), present in st.percepts.present.items():
        fact = A.Compound(name, inst)
        out.append(present == z3.BoolVal(any(value_equal(fact, f) for f in facts)))
    return out


def _sat(s: z3.Solver, *extra) -> bool:
    r = s.check(*extra)
    if r == z3.unknown:
        raise AssertionError(f"Z3 answered unknown on a finite query: {s.reason_unknown()}")
    return r == z3.sat


def _instance(enc, call: A.Term):
    for inst in enc.instances:
        if value_equal(inst.call, call):
            return inst
    return None


def compare_one_step(space: StateSpace, enc) -> OneStep:
    """State 0 of the encoding against the runtime on every ordered belief
    store of the small universe: which rules are active, which ``do`` facts
    hold (calls and primitive actions, by value), and whether the evaluation
    stops with an error (then the encoding's ``raises`` of the call the
    runtime was evaluating must be possible on that store).  Every
    disagreement is listed in ``problems``, naming the store."""
    theory = space.theory
    st0 = enc.state(0)
    env = next(space.envs())
    base = list(st0.typing) + list(st0.action_constraints) + [enc.history_start()]
    instance_keys = {inst.key for inst in enc.instances}
    out = OneStep()
    for store in space.all_stores():
        shown = "[" + ", ".join(print_term(f) for f in store) + "]"
        trace = LassoTrace((TraceState(env, store, env),), 0)
        sem = TraceSemantics(theory, space.task, trace)
        try:
            pins = pin_trace(enc, trace)
        except UnsupportedError:
            out.unrepresented += 1
            continue
        except RuntimeEvalError as exc:
            out.stores += 1
            out.raising += 1
            s = z3.Solver()
            s.add(*base, *_presence(enc, st0, store))
            inst = _instance(enc, exc.evaluating) if exc.evaluating is not None else None
            if inst is None:
                if _sat(s):
                    out.problems.append(f"{shown}: the runtime stops ({exc}) and the encoding has a state for it")
                continue
            r = st0.raises.get(inst.key)
            if r is None or not _sat(s, r):
                out.problems.append(f"{shown}: the runtime stops in {inst.key} ({exc}); the encoding's raises({inst.key}) cannot hold")
            continue
        out.stores += 1
        ev = sem.evaluation(0)
        s = z3.Solver()
        s.add(*base, *pins)
        if not _sat(s):
            out.problems.append(f"{shown}: the encoding excludes this store (the runtime evaluates it: {[str(f) for f in ev.firings]})")
            continue
        m = s.model()
        for (key, j), act in st0.active.items():
            inst = enc.by_key[key]
            want = any(value_equal(f.call, inst.call) and f.rule == j for f in ev.firings)
            if _sat(s, act != z3.BoolVal(want)):
                out.problems.append(f"{shown}: active({key}, {j}) should be {want}")
        for key, do in st0.do.items():
            want = any(value_equal(inst_call, c) for inst_call in [enc.by_key[key].call] for c in ev.calls)
            if _sat(s, do != z3.BoolVal(want)):
                out.problems.append(f"{shown}: do {key} should be {want}")
        # primitive do facts: the templates that are not call instances
        done = []
        for t in st0.templates:
            holds = z3.is_true(m.eval(t.cond, model_completion=True))
            if _sat(s, t.cond != z3.BoolVal(holds)):
                out.problems.append(f"{shown}: whether do {t.functor}(...) holds is not determined")
                continue
            if not holds:
                continue
            args = []
            for a in t.args:
                if hasattr(a, "expr"):
                    v = m.eval(a.expr, model_completion=True)
                    if _sat(s, t.cond, a.expr != v):
                        out.problems.append(f"{shown}: an argument of do {t.functor}(...) is not determined")
                    args.append(enc.sorts.decode(v, a.type))
                else:
                    args.append(a)
            done.append(A.Compound(t.functor, tuple(args)) if args else A.Compound(t.functor, ()))
        calls = [c for c in done if any(value_equal(c, enc.by_key[k].call) for k in instance_keys)]
        prims = [c for c in done if c not in calls]
        for a in ev.actions:
            if not any(value_equal(a, c) for c in prims):
                out.problems.append(f"{shown}: the runtime does {print_term(a)}; the encoding does {[print_term(c) for c in prims]}")
        for c in prims:
            if not any(value_equal(a, c) for a in ev.actions):
                out.problems.append(f"{shown}: the encoding does {print_term(c)}; the runtime does {[print_term(a) for a in ev.actions]}")
    return out
