"""Trace queries: bounded lassos and k-induction windows.

:class:`TraceEncoder` turns a :class:`~tr_proofs.encode.state.TheoryEncoding`
into :class:`~tr_proofs.solver.Query` objects:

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
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Optional

import z3

from ..diagnostics import InternalError, UnsupportedError
from ..logic import formula as L
from ..logic.theory import ACTION, FRAME, Assumption
from ..solver import Query, SolverSettings, Tracked, z3_version
from .ltl import LassoUnrolling, LoopStructure, encode_lasso, encode_prefix, term_count
from .state import INIT, LoopTarget, TheoryEncoding, is_window, window_assumption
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
    def add_state(self, q: Query, i: int) -> None:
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

    def add_transition(self, q: Query, i: int, j: int, guard: Optional[z3.BoolRef] = None) -> None:
        for a, vars_, body in self.windows:
            c = self.enc.window(vars_, body, i, j, {})
            q.add(a.tag, c if guard is None else z3.Implies(guard, c))
        if j == i + 1:
            q.add(ACTION, self.enc.history(i, j))

    def add_init(self, q: Query) -> None:
        for f in self.enc.theory.init:
            q.add(INIT, self.enc.state_formula(f, 0, {}))
        q.add(ACTION, self.enc.history_start())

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

    def incremental(self, prop: Optional[L.Formula], settings: SolverSettings = SolverSettings(),
                    description: str = "lasso") -> "IncrementalLasso":
        """Bounded model checking with one solver for k = 1, 2, … (see
        :class:`IncrementalLasso`)."""
        return IncrementalLasso(self, prop, settings, description)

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

    def prefix_query(self, k: int) -> tuple[Query, list[str]]:
        """Is there a trace prefix of k states at all?  Unsat means no
        consistent trace exists.  The first k states with their per-state
        constraints, windows and ``init``, and of every other assumption what
        a prefix must already satisfy (:func:`~tr_proofs.encode.ltl.encode_prefix`):
        the system assumptions over states 0..k−1, the physics assumptions over
        ε_0 ε′_0 … ε′_{k−1}; an eventuality beyond the prefix is met at a fresh
        state k, k+1, … with its per-state constraints (no window links it to
        the prefix: any later state of a consistent trace is one).  Also the notes: assumptions that could not be
        encoded so (left out, which only weakens the query)."""
        q = Query(f"a trace prefix of {k} states")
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


# ---------------------------------------------------------------------------
# Incremental bounded model checking


@dataclass
class BoundVerdict:
    """What one bound of an :class:`IncrementalLasso` found.  Not a proof of
    anything: unsat only says that no lasso of exactly ``k`` states violates
    the property (and ``labels``, the unsat core, which assumptions rule them
    out); sat comes with a model to decode and confirm; unknown (a timeout,
    Z3 giving up) says why in ``reason``."""

    status: str  # "sat" | "unsat" | "unknown"
    k: int
    seconds: float
    labels: tuple[str, ...] = ()
    model: Optional[z3.ModelRef] = None
    reason: str = ""
    smt2_path: Optional[str] = None


class IncrementalLasso:
    """Lassos of k = 1, 2, … states in one solver, each state's constraints
    asserted once (the protocol of :class:`~tr_proofs.encode.ltl.LassoUnrolling`).

        search = TraceEncoder(enc).incremental(prop, settings)
        for k in 1, 2, …:
            search.extend()          # state k−1: its constraints, its positions
            v = search.check()       # bound k: sat (a model), unsat, unknown

    Asserted once, when state i is added: its typing, the Action formula, the
    sensor and action assertions and the frame at i, ``init`` at 0, and the
    window system assumptions from i−1 to i.  Under the bound literal act_k
    only: the window system assumptions from state k−1 back to the loop
    target (read in the :class:`~tr_proofs.encode.state.LoopTarget` view, one
    constraint per assumption and bound) and the LTL layer's closing
    constraints.  The LTL system assumptions and the physics assumptions are
    formulas of the unrolling over the state and the environment sequences,
    the negated property one over the states.

    Every assumption is tracked by a literal per label, exactly as in
    :func:`~tr_proofs.kernel.discharge.discharge` (``Implies(label, c)``, by
    :class:`~tr_proofs.solver.Tracked`), and
    every check assumes act_k and all the label literals: an unsat answer
    comes with the labels of its core (act_k, the bound, is not a label).
    The model of a sat answer decodes with
    :func:`~tr_proofs.encode.decode.decode_lasso` (this object stands for the
    query: ``k``, ``loop``, ``rigid``, ``weakened``).
    """

    def __init__(self, te: TraceEncoder, prop: Optional[L.Formula], settings: SolverSettings, description: str = "lasso"):
        self.te = te
        self.enc = te.enc
        self.prop = prop
        self.settings = settings
        self.description = description
        self.tracked = Tracked(settings)
        self.solver = self.tracked.solver
        self.unrolling = LassoUnrolling(self.solver, name="lasso")
        self.states = self.unrolling.sequence("state")
        self.env = self.unrolling.sequence("env", positions_per_step=2)
        self.loop = self.states  # loop_start(model) gives the state the last one goes back to
        self.target = LoopTarget(self.enc)
        self.rigid = RigidValues()
        self.weakened: list[str] = []
        self.literals = self.tracked.literals
        self.k = 0
        self._formulas_added = False
        self._closed: set[int] = set()

    # ------------------------------------------------------------ pieces
    def _track(self, label: str, c: z3.BoolRef) -> None:
        self.tracked.track(label, c)

    def _add_state(self, i: int) -> None:
        st = self.enc.state(i)
        for c in st.typing:
            self.solver.add(c)
        for c in st.action_constraints:
            self._track(ACTION, c)
        for a in self.te.per_state:
            self._track(a.tag, self.enc.assertion_constraint(a, i))
        for a, vars_, body in self.te.state_windows:
            self._track(a.tag, self.enc.window(vars_, body, i, i, {}))
        self._track(FRAME, self.enc.frame_constraint(i))
        if i == 0:
            for f in self.enc.theory.init:
                self._track(INIT, self.enc.state_formula(f, 0, {}))
            self._track(ACTION, self.enc.history_start())
        else:
            self._track(ACTION, self.enc.history(i - 1, i))
            for a, vars_, body in self.te.windows:
                self._track(a.tag, self.enc.window(vars_, body, i - 1, i, {}))

    def _add_formulas(self) -> None:
        te = self.te

        def on(seq):
            def make(g: L.Formula, leaf: Callable) -> z3.BoolRef:
                return seq.formula(g, leaf, name=f"{seq.name}.ltl{self.enc.fresh('')}").holds
            return make

        for a in te.ltl_system:
            self._track(a.tag, te.positive(a.formula, {}, "states", on(self.states), None, a.tag))
        for a in te.physics:
            self._track(a.tag, te.positive(a.formula, {}, "env", on(self.env), None, a.tag))
        if self.prop is not None:
            self.solver.add(te.positive(L.Not(self.prop), {}, "states", on(self.states), self.rigid, "the property"))

    # -------------------------------------------------------------- bounds
    def extend(self) -> int:
        """Add the next state; returns the new bound k."""
        i = self.unrolling.add_step()
        self._add_state(i)
        self.target.extend(self.enc.state(i), self.unrolling.selectors[i])
        self.k = i + 1
        if not self._formulas_added:
            self._formulas_added = True
            self._add_formulas()
        return self.k

    def activate(self) -> z3.BoolRef:
        """The literal of the current bound, with its guarded constraints."""
        if self.k == 0:
            raise InternalError("check() before the first extend()")
        act = self.unrolling.activate()
        if self.k not in self._closed:
            self._closed.add(self.k)
            last = self.enc.state(self.k - 1)
            for a, vars_, body in self.te.windows:
                self._track(a.tag, z3.Implies(act, self.enc.window_on(vars_, body, last, self.target.view, {})))
        return act

    def check(self, *, minimise: bool = False, extra: tuple[z3.BoolRef, ...] = (),
              labels: Optional[tuple[str, ...]] = None) -> BoundVerdict:
        """Lassos of exactly k states (the current bound) that satisfy every
        assumption and violate the property.  ``extra``: further assumptions
        for this check only (e.g. :func:`~tr_proofs.encode.decode.pin_trace`
        and a loop choice); ``labels``: assume only these labels (default:
        all of them)."""
        start = time.perf_counter()
        act = self.activate()
        chosen = [lit for label, lit in self.literals.items() if labels is None or label in labels]
        assumptions = [act] + chosen + list(extra)
        path = self._dump(assumptions)
        v = self.tracked.check(assumptions, start, path)
        if v.status == "sat":
            return BoundVerdict("sat", self.k, v.seconds, model=v.model, smt2_path=path)
        if v.status == "unknown":
            return BoundVerdict("unknown", self.k, v.seconds, reason=v.reason, smt2_path=path)
        core = list(self.tracked.z3_core)
        if minimise:
            core = self.tracked.minimise(core, fixed=[act], after=extra)
        labels = tuple(label for label in self.literals if label in core)
        return BoundVerdict("unsat", self.k, time.perf_counter() - start, labels=labels, smt2_path=path)

    def loop_choice(self, j: int) -> z3.BoolRef:
        """The assumption that state k−1 loops back to state j (for ``extra``)."""
        if not 0 <= j < self.k:
            raise InternalError(f"loop target {j} outside 0..{self.k - 1}")
        return z3.And(*[lam if n == j else z3.Not(lam) for n, lam in enumerate(self.unrolling.selectors)])

    def size(self) -> tuple[int, int]:
        """(assertions, distinct Z3 terms) in the solver so far."""
        exprs = list(self.solver.assertions())
        return len(exprs), term_count(exprs)

    def _dump(self, assumptions: list[z3.BoolRef]) -> Optional[str]:
        header = [f"; tr-proofs incremental lasso search, bound {self.k}: {self.description}", f"; z3 {z3_version()}",
                  self.tracked.label_header(), f"; bound literal: |{assumptions[0]}|"]
        return self.tracked.dump(f"{self.description} k={self.k}", header, assumptions)
