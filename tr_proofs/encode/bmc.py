"""Trace queries: bounded lassos and k-induction windows.

:class:`TraceEncoder` turns a :class:`~tr_proofs.encode.state.TheoryEncoding`
into :class:`~tr_proofs.solver.SolverQuery` objects:

* :meth:`lasso_query` — k states and a loop back (selectors l_0..l_{k−1}) that
  satisfy every assumption and violate the property: a real infinite
  counterexample when satisfiable.  Per state: the Action formula, sensor and
  action assertions, the frame, the system assumptions ``∀x̄. G φ`` with φ
  about one state (so that state validity uses them too); between states: the
  window system
  assumptions (``∀x̄. G φ`` with only X on state formulas), including from the
  last state back to the loop target; over the whole lasso: the other system
  assumptions (LTL over states) and the physics assumptions (LTL over the
  environment sequence ε_0 ε′_0 ε_1 …, whose loop goes back to ε_l); ``init``
  at state 0.  LTL is encoded by :mod:`tr_proofs.encode.ltl`.
* :meth:`base_query` and :meth:`step_query` — k-induction for ``G P`` with P a
  state or window formula.  The step starts from an arbitrary window, so it
  uses only what holds in every window: the per-state constraints, the frame
  and the window system assumptions (never an F, U or W assumption).

Trusted: the kernel's theorems rest on these constraints meaning exactly what
the reference semantics means.  The incremental search over them, which proves
nothing, is :mod:`tr_proofs.search.lasso`.
"""

from __future__ import annotations

from dataclasses import field
from typing import Callable, Optional

import z3

from ..diagnostics import InternalError, UnsupportedError
from ..lang import formula as L
from ..lang.classcode import dataclass
from ..logic.shapes import is_window, window_assumption
from ..logic.theory import ACTION, FRAME, Assumption
from ..solver import SolverQuery
from .ltl import LoopStructure, encode_lasso, encode_prefix
from .state import INIT, TheoryEncoding
from .symbolic import ZVal, conj, disj


@dataclass
class RigidValues:
    """Skolem constants chosen for rigid variables of a negated property."""

    names: list[tuple[str, z3.ExprRef, str]] = field(default_factory=list)  # (name, const, type)
    # rigid ∀s of the negated property instantiated with only some of their
    # type's values (an open enumeration has values no encoding names): a lasso
    # found then may not violate the property, and must be confirmed
    partial: list[str] = field(default_factory=list)


@dataclass
class LassoQuery:
    query: SolverQuery
    loop: LoopStructure
    k: int
    rigid: RigidValues
    weakened: list[str]


class TraceEncoder:
    def __init__(self, enc: TheoryEncoding):
        self.enc = enc
        self.per_state: list[Assumption] = []
        self.windows: list[tuple[Assumption, tuple, L.Formula]] = []
        self.state_windows: list[tuple[Assumption, tuple, L.Formula]] = []  # G P with P about one state
        self.ltl_system: list[Assumption] = []
        self.physics: list[Assumption] = []
        for a in enc.theory.assumptions:
            if a.kind in ("sensor", "action"):
                self.per_state.append(a)
            elif a.kind == "system":
                w = window_assumption(a.formula)
                if w is not None and not L.is_temporal(w[1]):
                    self.state_windows.append((a, w[0], w[1]))
                elif w is not None:
                    self.windows.append((a, w[0], w[1]))
                else:
                    self.ltl_system.append(a)
            elif a.kind == "physics":
                self.physics.append(a)

    # ------------------------------------------------------------- pieces
    def add_state(self, q: SolverQuery, i: int) -> None:
        st = self.enc.state(i)
        q.background.extend(st.typing)
        for c in st.action_constraints:
            q.add(ACTION, c)
        for a in self.per_state:
            q.add(a.tag, self.enc.assertion_constraint(a, i))
        for a, vars_, body in self.state_windows:
            # a system assumption G P with P a state formula holds in every state
            q.add(a.tag, self.enc.window(vars_, body, i, i, {}))
        frame = self.enc.frame_constraint(i)
        q.add(FRAME, frame)

    def add_transition(self, q: SolverQuery, i: int, j: int, guard: Optional[z3.BoolRef] = None) -> None:
        for a, vars_, body in self.windows:
            c = self.enc.window(vars_, body, i, j, {})
            q.add(a.tag, c if guard is None else z3.Implies(guard, c))
        if j == i + 1:
            q.add(ACTION, self.enc.history(i, j))

    def add_init(self, q: SolverQuery) -> None:
        for f in self.enc.theory.init:
            q.add(INIT, self.enc.state_formula(f, 0, {}))
        q.add(ACTION, self.enc.history_start())

    # --------------------------------------------------------------- lasso
    def lasso_query(self, prop: Optional[L.Formula], k: int, *, description: str = "") -> LassoQuery:
        """Lassos of k states satisfying the assumptions and, if ``prop`` is given,
        violating it (without ``prop``: any consistent lasso, the vacuity check)."""
        q = SolverQuery(description or f"lasso of {k} states")
        loop = LoopStructure.selectors(k, prefix="loop")
        env_loop = loop.stretched(2)
        q.background.append(loop.exactly_one())
        for i in range(k):
            self.add_state(q, i)
        for i in range(k - 1):
            self.add_transition(q, i, i + 1)
        for j, lit in loop.targets:
            self.add_transition(q, k - 1, j, guard=lit)
        self.add_init(q)
        weakened: list[str] = []
        for a in self.ltl_system:
            q.add(a.tag, self._positive(a.formula, {}, loop, "states", weakened, rigid=None, label=a.tag))
        for a in self.physics:
            q.add(a.tag, self._positive(a.formula, {}, env_loop, "env", weakened, rigid=None, label=a.tag))
        rigid = RigidValues()
        if prop is not None:
            q.goal.append(self._positive(L.Not(prop), {}, loop, "states", weakened, rigid=rigid, label="the property"))
        return LassoQuery(q, loop, k, rigid, weakened)

    def lasso_goal(self, prop: L.Formula, lq: LassoQuery) -> tuple[z3.BoolRef, RigidValues, list[str]]:
        """What :meth:`lasso_query` adds for ``prop`` to the query ``lq`` made
        without a property: the goal (``prop`` violated on its loop), the
        rigid values chosen and what the goal's encoding weakened."""
        rigid = RigidValues()
        weakened: list[str] = []
        goal = self._positive(L.Not(prop), {}, lq.loop, "states", weakened, rigid=rigid, label="the property")
        return goal, rigid, weakened

    def _positive(self, f: L.Formula, env: dict, loop: LoopStructure, over: str, weakened: list[str],
                  rigid: Optional[RigidValues], label: str) -> z3.BoolRef:
        """A Boolean that is satisfiable exactly on the lassos where ``f`` holds,
        with rigid (top-level) quantifiers eliminated."""
        def make(g: L.Formula, leaf: Callable) -> z3.BoolRef:
            return encode_lasso(g, loop, leaf, name=f"ltl{self.enc.fresh('')}").as_bool()

        return self.positive(f, env, over, make, rigid, label)

    def positive(self, f: L.Formula, env: dict, over: str, make: Callable, rigid: Optional[RigidValues],
                 label: str) -> z3.BoolRef:
        """``f`` holds, with its rigid (top-level) quantifiers eliminated: a
        finite domain is expanded, an ∃ over an infinite type becomes one
        Skolem constant for the whole trace (recorded in ``rigid``), and each
        remaining LTL formula g is encoded by ``make(g, leaf)`` over the state
        sequence (``over="states"``) or the environment sequence
        (``over="env"``).  ``make`` must return a Boolean that is satisfiable
        exactly on the lassos where g holds (used positively only)."""
        enc = self.enc
        rec = lambda g, e=env: self.positive(g, e, over, make, rigid, label)  # noqa: E731
        if isinstance(f, L.Not) and isinstance(f.arg, (L.Forall, L.Exists)) and L.is_temporal(f.arg.body):
            dual = L.Exists if isinstance(f.arg, L.Forall) else L.Forall
            return rec(dual(f.arg.vars, L.Not(f.arg.body), span=f.arg.span))
        if isinstance(f, L.Not) and isinstance(f.arg, L.Not):
            return rec(f.arg.arg)
        if isinstance(f, L.Not) and _has_rigid(f.arg) and isinstance(f.arg, (L.And, L.Or, L.Implies)):
            # push the negation through the connective to reach the quantifier
            g = f.arg
            if isinstance(g, L.And):
                return rec(L.Or(L.Not(g.left), L.Not(g.right)))
            if isinstance(g, L.Or):
                return rec(L.And(L.Not(g.left), L.Not(g.right)))
            return rec(L.And(g.left, L.Not(g.right)))
        if isinstance(f, (L.Forall, L.Exists)) and L.is_temporal(f.body):
            envs = [dict(env)]
            typing: list[z3.BoolRef] = []
            for v in f.vars:
                dom = enc.sorts.domain(v.type)
                if dom is not None:
                    envs = [dict(e, **{v.name: val}) for e in envs for val in dom]
                    if isinstance(f, L.Forall) and rigid is not None and enc.sorts.info(v.type).open:
                        rigid.partial.append(f"∀{v.name} over the open enumeration {enc.sorts.info(v.type).name} "
                                             "is tried on its named values and two unnamed ones")
                elif isinstance(f, L.Exists):
                    info = enc.sorts.info(v.type)
                    const = z3.Const(enc.fresh(f"rigid {v.name}"), info.sort)
                    if rigid is not None:
                        rigid.names.append((v.name, const, info.name))
                    rc = enc.sorts.range_constraint(const, v.type)
                    if rc is not None:
                        typing.append(rc)
                    envs = [dict(e, **{v.name: ZVal(const, info.name)}) for e in envs]
                else:
                    raise UnsupportedError(f"a rigid ∀{v.name} over an infinite type around a temporal formula in {label}", f.span,
                                           "write the formula so that the quantifier is inside G, over a window, or give the variable a finite type")
            parts = [rec(f.body, e) for e in envs]
            return conj(*parts) if isinstance(f, L.Forall) else conj(*typing, disj(parts))
        if isinstance(f, (L.And, L.Or)) and _has_rigid(f):
            a, b = rec(f.left), rec(f.right)
            return conj(a, b) if isinstance(f, L.And) else disj([a, b])
        if isinstance(f, L.Implies) and _has_rigid(f):
            return rec(L.Or(L.Not(f.left), f.right))
        if _has_rigid(f):
            # located at the quantifier (a negated property has no span of its own)
            inner = next(g for g in L.subformulas(f) if isinstance(g, (L.Forall, L.Exists)) and L.is_temporal(g.body))
            raise UnsupportedError(f"a quantifier around a temporal formula nested inside another in {label}", inner.span or f.span)
        if over == "states":
            leaf: Callable = lambda g, p: enc.state_formula(g, p, env)  # noqa: E731
        else:
            leaf = lambda g, p: enc.env_formula(g, p, env)  # noqa: E731
        return make(f, leaf)

    # ---------------------------------------------------------- induction
    def base_query(self, body: L.Formula, k: int) -> SolverQuery:
        """No trace prefix of the first k positions violates P (P a state or
        window formula)."""
        span = 2 if L.is_temporal(body) else 1
        q = SolverQuery(f"k-induction base, k = {k}")
        n = k + span - 1
        for i in range(n):
            self.add_state(q, i)
        for i in range(n - 1):
            self.add_transition(q, i, i + 1)
        self.add_init(q)
        q.goal.append(disj([z3.Not(self._local(body, i)) for i in range(k)]))
        return q

    def prefix_query(self, k: int) -> tuple[SolverQuery, list[str]]:
        """Is there a trace prefix of k states at all?  Unsat means no
        consistent trace exists.  The first k states with their per-state
        constraints, windows and ``init``, and of every other assumption what
        a prefix must already satisfy (:func:`~tr_proofs.encode.ltl.encode_prefix`):
        the system assumptions over states 0..k−1, the physics assumptions over
        ε_0 ε′_0 … ε′_{k−1}; an eventuality beyond the prefix is met at a fresh
        state k, k+1, … with its per-state constraints (no window links it to
        the prefix: any later state of a consistent trace is one).  Also the notes: assumptions that could not be
        encoded so (left out, which only weakens the query)."""
        q = SolverQuery(f"a trace prefix of {k} states")
        for i in range(k):
            self.add_state(q, i)
        for i in range(k - 1):
            self.add_transition(q, i, i + 1)
        self.add_init(q)
        left_out: list[str] = []
        later = [k]  # the next free state index: states after the prefix

        def fresh_state() -> int:
            m = later[0]
            later[0] += 1
            self.add_state(q, m)  # a state of the trace after the prefix: consistent
            return m

        def make(g: L.Formula, leaf: Callable, over: str, n: int) -> z3.BoolRef:
            def beyond(h: L.Formula) -> z3.BoolRef:
                m = fresh_state()
                return leaf(h, m) if over == "states" else z3.Or(leaf(h, 2 * m), leaf(h, 2 * m + 1))
            return encode_prefix(g, n, leaf, beyond)

        for a, over, n in [(a, "states", k) for a in self.ltl_system] + [(a, "env", 2 * k) for a in self.physics]:
            try:
                q.add(a.tag, self.positive(a.formula, {}, over, lambda g, leaf, o=over, n=n: make(g, leaf, o, n), None, a.tag))
            except UnsupportedError as exc:
                left_out.append(f"{a.tag} is not used on prefixes: {exc.message}")
        return q, left_out

    def step_query(self, body: L.Formula, k: int) -> SolverQuery:
        """From any window where P holds at k consecutive positions, it holds at
        the next one."""
        span = 2 if L.is_temporal(body) else 1
        q = SolverQuery(f"k-induction step, k = {k}")
        n = k + span
        for i in range(n):
            self.add_state(q, i)
        for i in range(n - 1):
            self.add_transition(q, i, i + 1)
        for i in range(k):
            q.background.append(self._local(body, i))
        q.goal.append(z3.Not(self._local(body, k)))
        return q

    def _local(self, body: L.Formula, i: int) -> z3.BoolRef:
        if L.is_temporal(body):
            if not is_window(body):
                raise InternalError("k-induction on a formula that is not a window")
            return self.enc.window((), body, i, i + 1, {})
        return self.enc.state_formula(body, i, {})


def _has_rigid(f: L.Formula) -> bool:
    return any(isinstance(g, (L.Forall, L.Exists)) and L.is_temporal(g.body) for g in L.subformulas(f))
