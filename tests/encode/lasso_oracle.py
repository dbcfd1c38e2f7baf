"""Brute force over explicit lassos, judged by the reference semantics.

For a theory over finite domains (enumerations and booleans; an open
enumeration contributes one value it does not name, ``c#1``),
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

import itertools
from typing import Iterator, Optional

from tr_proofs.lang import ast as A
from tr_proofs.logic import formula as L
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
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

    def evaluation(self, i: int):
        key = ("evaluation", self.trace.states[i].percepts)
        if key not in self.memo:
            self.memo[key] = super().evaluation(i)
        return self.memo[key]

    def state_holds(self, f, i, env=None, *, post_env=False):
        key = ("state", f, _state_key(self.trace.states[i]), _env_key(env), post_env)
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


def _domain(theory: Theory, t: A.TypeExpr) -> list[A.Term]:
    if isinstance(t, A.ModedType):
        t = t.type
    if not isinstance(t, A.TypeName) or t.args:
        raise ValueError(f"not a finite type: {t!r}")
    if t.name == "bool":
        return [A.Atom("false"), A.Atom("true")]
    td = theory.program.types[t.name]
    if not isinstance(td.body, A.EnumType):
        raise ValueError(f"not an enumeration: {t.name}")
    # an open enumeration admits atoms it does not name: brute force tries one
    return list(td.body.values) + ([A.Atom(f"{t.name}#1")] if td.body.open else [])


class StateSpace:
    """Every explicit state of a finite theory, and the lassos over them."""

    def __init__(self, theory: Theory, task: Optional[A.Term] = None):
        self.theory = theory
        self.task = task if task is not None else theory.task
        self.memo: dict = {}
        self.env_names = list(theory.env)
        self.env_domains = [_domain(theory, theory.env[v].type) for v in self.env_names]
        self.instances: list[A.Term] = []
        for name, info in theory.program.percepts.items():
            domains = [_domain(theory, p.base_type) for p in info.sig.params]
            for args in itertools.product(*domains):
                self.instances.append(A.Compound(name, tuple(args)))
        self._per_state: dict[tuple, tuple[bool, bool]] = {}

    # ------------------------------------------------------------ states
    def stores(self) -> Iterator[tuple[A.Term, ...]]:
        """Every belief store, as every ordering of every subset of facts."""
        for n in range(len(self.instances) + 1):
            for subset in itertools.combinations(self.instances, n):
                yield from itertools.permutations(subset)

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
            per_state = {a.tag for a in self.theory.assumptions if a.kind in ("sensor", "action")} | {"(frame)"}
            bad = {v.label for v in self.semantics(LassoTrace((st,), 0)).violations()}
            self._per_state[key] = (not (bad & per_state), "(init)" not in bad)
        return self._per_state[key]

    def consistent_states(self) -> list[TraceState]:
        return [s for s in self.states() if self.local(s)[0]]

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
        (``prop`` None: any consistent lasso), or None."""
        for trace in self.lassos(k):
            sem = self.semantics(trace)
            if sem.violations():
                continue
            if prop is None or not sem.holds(prop):
                return trace
        return None
