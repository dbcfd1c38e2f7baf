"""Trace queries: bounded lassos and k-induction windows.

:class:`TraceEncoder` turns a :class:`~tr_proofs.encode.state.TheoryEncoding`
into :class:`~tr_proofs.kernel.discharge.Query` objects:

* :meth:`lasso_query` — k states and a loop back (selectors l_0..l_{k−1}) that
  satisfy every assumption and violate the property: a real infinite
  counterexample when satisfiable.  Per state: the Action formula, sensor and
  action assertions, the frame; between states: the window system
  assumptions (``∀x̄. G φ`` with only X on state formulas), including from the
  last state back to the loop target; over the whole lasso: the other system
  assumptions (LTL over states) and the physics assumptions (LTL over the
  environment sequence ε_0 ε′_0 ε_1 …, whose loop goes back to ε_l); ``init``
  at state 0.  LTL is encoded by :mod:`tr_proofs.encode.ltl`.
* :meth:`base_query` and :meth:`step_query` — k-induction for ``G P`` with P a
  state or window formula.  The step starts from an arbitrary window, so it
  uses only what holds in every window: the per-state constraints, the frame
  and the window system assumptions (never an F, U or W assumption).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Optional

import z3

from ..diagnostics import InternalError, UnsupportedError
from ..lang import ast as A
from ..logic import formula as L
from ..logic.theory import ACTION, FRAME, Assumption
from ..kernel.discharge import Query
from .ltl import LoopStructure, encode_lasso
from .state import INIT, TheoryEncoding, is_window, window_assumption
from .symbolic import ZVal, conj, disj


@dataclass
class RigidValues:
    """Skolem constants chosen for rigid variables of a negated property."""

    names: list[tuple[str, z3.ExprRef, str]] = field(default_factory=list)  # (name, const, type)


@dataclass
class LassoQuery:
    query: Query
    loop: LoopStructure
    k: int
    rigid: RigidValues
    weakened: list[str]


class TraceEncoder:
    def __init__(self, enc: TheoryEncoding):
        self.enc = enc
        self.per_state: list[Assumption] = []
        self.windows: list[tuple[Assumption, tuple, L.Formula]] = []
        self.ltl_system: list[Assumption] = []
        self.physics: list[Assumption] = []
        for a in enc.theory.assumptions:
            if a.kind in ("sensor", "action"):
                self.per_state.append(a)
            elif a.kind == "system":
                w = window_assumption(a.formula)
                if w is not None:
                    self.windows.append((a, w[0], w[1]))
                else:
                    self.ltl_system.append(a)
            elif a.kind == "physics":
                self.physics.append(a)

    # ------------------------------------------------------------- pieces
    def add_state(self, q: Query, i: int) -> None:
        st = self.enc.state(i)
        q.background.extend(st.typing)
        for c in st.action_constraints:
            q.add(ACTION, c)
        for a in self.per_state:
            q.add(a.tag, self.enc.assertion_constraint(a, i))
        frame = self.enc.frame_constraint(i)
        q.add(FRAME, frame)

    def add_transition(self, q: Query, i: int, j: int, guard: Optional[z3.BoolRef] = None) -> None:
        for a, vars_, body in self.windows:
            c = self.enc.window(vars_, body, i, j, {})
            q.add(a.tag, c if guard is None else z3.Implies(guard, c))

    def add_init(self, q: Query) -> None:
        for f in self.enc.theory.init:
            q.add(INIT, self.enc.state_formula(f, 0, {}))

    # --------------------------------------------------------------- lasso
    def lasso_query(self, prop: Optional[L.Formula], k: int, *, description: str = "") -> LassoQuery:
        """Lassos of k states satisfying the assumptions and, if ``prop`` is given,
        violating it (without ``prop``: any consistent lasso, the vacuity check)."""
        q = Query(description or f"lasso of {k} states")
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

    def _positive(self, f: L.Formula, env: dict, loop: LoopStructure, over: str, weakened: list[str],
                  rigid: Optional[RigidValues], label: str) -> z3.BoolRef:
        """A Boolean that is satisfiable exactly on the lassos where ``f`` holds,
        with rigid (top-level) quantifiers eliminated."""
        enc = self.enc
        if isinstance(f, L.Not) and isinstance(f.arg, (L.Forall, L.Exists)) and L.is_temporal(f.arg.body):
            dual = L.Exists if isinstance(f.arg, L.Forall) else L.Forall
            return self._positive(dual(f.arg.vars, L.Not(f.arg.body)), env, loop, over, weakened, rigid, label)
        if isinstance(f, L.Not) and isinstance(f.arg, L.Not):
            return self._positive(f.arg.arg, env, loop, over, weakened, rigid, label)
        if isinstance(f, (L.Forall, L.Exists)) and L.is_temporal(f.body):
            envs = [dict(env)]
            for v in f.vars:
                dom = enc.sorts.domain(v.type)
                if dom is not None:
                    envs = [dict(e, **{v.name: val}) for e in envs for val in dom]
                elif isinstance(f, L.Exists):
                    info = enc.sorts.info(v.type)
                    const = z3.Const(enc.fresh(f"rigid {v.name}"), info.sort)
                    if rigid is not None:
                        rigid.names.append((v.name, const, info.name))
                    envs = [dict(e, **{v.name: ZVal(const, info.name)}) for e in envs]
                else:
                    raise UnsupportedError(f"a rigid ∀{v.name} over an infinite type around a temporal formula in {label}", f.span,
                                           "write the formula so that the quantifier is inside G, over a window, or give the variable a finite type")
            parts = [self._positive(f.body, e, loop, over, weakened, rigid, label) for e in envs]
            return conj(*parts) if isinstance(f, L.Forall) else disj(parts)
        if isinstance(f, (L.And, L.Or)) and _has_rigid(f):
            a = self._positive(f.left, env, loop, over, weakened, rigid, label)
            b = self._positive(f.right, env, loop, over, weakened, rigid, label)
            return conj(a, b) if isinstance(f, L.And) else disj([a, b])
        if isinstance(f, L.Implies) and _has_rigid(f):
            return self._positive(L.Or(L.Not(f.left), f.right), env, loop, over, weakened, rigid, label)
        if _has_rigid(f):
            raise UnsupportedError(f"a quantifier around a temporal formula nested inside another in {label}", f.span)
        if over == "states":
            leaf: Callable = lambda g, p: enc.state_formula(g, p, env)  # noqa: E731
        else:
            leaf = lambda g, p: enc.env_formula(g, p, env)  # noqa: E731
        return encode_lasso(f, loop, leaf, name=f"ltl{enc.fresh('')}").as_bool()

    # ---------------------------------------------------------- induction
    def base_query(self, body: L.Formula, k: int) -> Query:
        """No trace prefix of the first k positions violates P (P a state or
        window formula)."""
        span = 2 if L.is_temporal(body) else 1
        q = Query(f"k-induction base, k = {k}")
        n = k + span - 1
        for i in range(n):
            self.add_state(q, i)
        for i in range(n - 1):
            self.add_transition(q, i, i + 1)
        self.add_init(q)
        q.goal.append(disj([z3.Not(self._local(body, i)) for i in range(k)]))
        return q

    def step_query(self, body: L.Formula, k: int) -> Query:
        """From any window where P holds at k consecutive positions, it holds at
        the next one."""
        span = 2 if L.is_temporal(body) else 1
        q = Query(f"k-induction step, k = {k}")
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


def inductive_body(prop: L.Formula) -> Optional[L.Formula]:
    """P when the property is G P with P a state or window formula (k-induction
    applies), else None."""
    if isinstance(prop, L.Always) and (not L.is_temporal(prop.arg) or is_window(prop.arg)):
        return prop.arg
    return None
