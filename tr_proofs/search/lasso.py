"""Incremental bounded model checking: untrusted search for lasso counterexamples.

Nothing here can prove anything.  :class:`IncrementalLasso` asks Z3 for a lasso
of k = 1, 2, … states that satisfies every assumption and violates the
property, in one solver; a sat answer is only a candidate, decoded by
:mod:`tr_proofs.search.decode` and confirmed by the reference semantics
(:mod:`tr_proofs.logic.semantics`) before it is reported, and an unsat answer
only says that no lasso of that bound exists.  A wrong answer here can cost a
counterexample, never give a proof: proofs go through the kernel.

The constraints themselves (what a state, an assumption and the property
mean) are the trusted encoding's, :class:`~tr_proofs.encode.bmc.TraceEncoder`.
"""

from __future__ import annotations

import time
import weakref
from typing import Callable, Optional

import z3

from ..diagnostics import InternalError
from ..encode.bmc import RigidValues, TraceEncoder
from ..encode.ltl import LassoUnrolling, term_count
from ..encode.state import INIT, LoopTarget
from ..lang.classcode import dataclass
from ..solver import SolverSettings, Tracked, z3_version
from ..lang import formula as L
from ..logic.theory import ACTION, FRAME


def incremental(te: TraceEncoder, prop: Optional[L.Formula], settings: SolverSettings = SolverSettings(),
                description: str = "lasso") -> "IncrementalLasso":
    """Bounded model checking with one solver for k = 1, 2, … (see
    :class:`IncrementalLasso`), started in the kept solver of the encoding's
    state 0 when no other search holds it (:class:`StateZero`)."""
    return IncrementalLasso(te, prop, settings, description, base=StateZero.free(te, settings))


class StateZero:
    """A kept solver that holds the constraints of state 0 of an encoding
    (what :meth:`IncrementalLasso.extend` asserts for it, tracked by the same
    labels), lent to one search at a time.

    The search asserts everything else (the unrolling, state 0's loop view,
    the formulas, the later states) after a push, and the pop when the search
    is dropped takes all of it away: each search sees exactly the constraints
    a fresh solver of its own would hold, state 0's first instead of after
    the unrolling's first selectors.  What is kept is a cache of the
    encoding (it saves asserting and internalising state 0 for every
    property of a run), never shared by two searches at once; a solver that
    answered unknown is not lent again."""

    _kept: "weakref.WeakKeyDictionary" = weakref.WeakKeyDictionary()  # encoding -> {settings: StateZero}

    def __init__(self, te: TraceEncoder, settings: SolverSettings):
        self.tracked = Tracked(settings)
        _assert_state(self.tracked, te, 0)
        self.busy = False
        self.broken = False

    @classmethod
    def free(cls, te: TraceEncoder, settings: SolverSettings) -> Optional["StateZero"]:
        """The kept state-0 solver of ``te``'s encoding (made if there is
        none), or None while a search holds it or with SMT-LIB dumps (a
        dump is of one search's whole query)."""
        if settings.smt2_dir:
            return None
        kept = cls._kept.setdefault(te.enc, {})
        base = kept.get(settings)
        if base is None or base.broken:
            base = kept[settings] = cls(te, settings)
        return None if base.busy else base

    def lend(self) -> tuple[Tracked, int]:
        """A view of the kept solver with its own copy of the labels' literals,
        and the scope depth to pop back to."""
        if self.busy:
            raise InternalError("the kept state-0 solver is lent to one search at a time")
        self.busy = True
        depth = self.tracked.solver.num_scopes()
        self.tracked.solver.push()
        return self.tracked.sharing(), depth

    def give_back(self, depth: int) -> None:
        solver = self.tracked.solver
        solver.pop(solver.num_scopes() - depth)
        self.busy = False


def _assert_state(tracked: Tracked, te: TraceEncoder, i: int) -> None:
    """Assert state i's constraints (see :class:`IncrementalLasso`)."""
    enc = te.enc
    st = enc.state(i)
    for c in st.typing:
        tracked.solver.add(c)
    for c in st.action_constraints:
        tracked.track(ACTION, c)
    for a in te.per_state:
        tracked.track(a.tag, enc.assertion_constraint(a, i))
    for a, vars_, body in te.state_windows:
        tracked.track(a.tag, enc.window(vars_, body, i, i, {}))
    tracked.track(FRAME, enc.frame_constraint(i))
    if i == 0:
        for f in enc.theory.init:
            tracked.track(INIT, enc.state_formula(f, 0, {}))
        tracked.track(ACTION, enc.history_start())
    else:
        tracked.track(ACTION, enc.history(i - 1, i))
        for a, vars_, body in te.windows:
            tracked.track(a.tag, enc.window(vars_, body, i - 1, i, {}))


def probes(known: int, bound: int) -> list[int]:
    """The bounds :func:`leap` checks when every bound up to ``known`` has
    no lasso: 2·known, 4·known, … while below ``bound``, then ``bound``."""
    out, p = [], max(1, known)
    while 2 * p < bound:
        p *= 2
        out.append(p)
    if bound > known:
        out.append(bound)
    return out


def leap(search: "IncrementalLasso", bound: int) -> "IncrementalLasso":
    """Sparse bounds: check ``search`` (at bound k0, no bound up to k0 with a
    lasso) only at the :func:`probes` up to ``bound``, and return a search at
    the largest bound K that leaves no lasso of at most K states: ``search``
    itself at ``bound`` when every probe is unsat, otherwise a fresh search of
    the same question extended (unchecked) to the last unsat probe, from
    which the caller checks every bound in turn, so that the lasso it finds
    is still a shortest one.

    Only for a :meth:`IncrementalLasso.monotone` search: there a lasso of k
    states whose state k−1 goes back to state j is also one of k + 1 states
    (state j repeated as state k, which goes back to state j + 1) that the
    encoding admits as well, so an unsat probe at K rules out every lasso of
    at most K states.  A probe that is not unsat (sat, or unknown: a timeout
    of the larger query) proves nothing about the bounds before it."""
    if not search.monotone():
        raise InternalError("sparse bounds on a search whose encoding does not only depend on the trace")
    known = search.k
    for p in probes(known, bound):
        while search.k < p:
            search.extend()
        if search.check().status != "unsat":
            break
        known = p
    else:
        return search
    fresh = IncrementalLasso(search.te, search.prop, search.settings, search.description)
    while fresh.k < known:
        fresh.extend()
    return fresh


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

        search = incremental(TraceEncoder(enc), prop, settings)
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
    :func:`~tr_proofs.kernel.oracle.discharge` (``Implies(label, c)``, by
    :class:`~tr_proofs.solver.Tracked`), and
    every check assumes act_k and all the label literals: an unsat answer
    comes with the labels of its core (act_k, the bound, is not a label).
    The model of a sat answer decodes with
    :func:`~tr_proofs.search.decode.decode_lasso` (this object stands for the
    query: ``k``, ``loop``, ``rigid``, ``weakened``).
    """

    def __init__(self, te: TraceEncoder, prop: Optional[L.Formula], settings: SolverSettings, description: str = "lasso",
                 base: Optional[StateZero] = None):
        self.te = te
        self.enc = te.enc
        self.prop = prop
        self.settings = settings
        self.description = description
        self._base = base
        self._first_state = 0  # the states before it are in the kept solver
        if base is not None:
            self.tracked, depth = base.lend()
            self._first_state = 1
            # popped when this search is dropped (nothing of it refers to itself from outside)
            weakref.finalize(self, base.give_back, depth)
        else:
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
        if i >= self._first_state:
            _assert_state(self.tracked, self.te, i)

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
        for this check only (e.g. :func:`~tr_proofs.search.decode.pin_trace`
        and a loop choice); ``labels``: assume only these labels (default:
        all of them)."""
        start = time.perf_counter()
        act = self.activate()
        chosen = [lit for label, lit in self.literals.items() if labels is None or label in labels]
        assumptions = [act] + chosen + list(extra)
        path = self._dump(assumptions)
        v = self.tracked.check(assumptions, start, path)
        if v.status == "unknown" and self._base is not None:
            self._base.broken = True
        if v.status == "sat":
            return BoundVerdict("sat", self.k, v.seconds, model=v.model, smt2_path=path)
        if v.status == "unknown":
            return BoundVerdict("unknown", self.k, v.seconds, reason=v.reason, smt2_path=path)
        core = list(self.tracked.z3_core)
        if minimise:
            core = self.tracked.minimise(core, fixed=[act], after=extra)
        labels = tuple(label for label in self.literals if label in core)
        return BoundVerdict("unsat", self.k, time.perf_counter() - start, labels=labels, smt2_path=path)

    def monotone(self) -> bool:
        """Whether the constraints at a bound depend only on the infinite
        trace the lasso stands for (and on its states' representation), so
        that a lasso the encoding admits at k is admitted at every larger
        bound (:func:`leap`).  Not when a formula or construct is
        over-approximated or a rigid value only partly fixed (a spurious
        lasso need not unroll), nor when a rule can be kept active beyond
        its guard (the history between two states is asserted along the
        prefix but not across the loop back).  Known after the first
        :meth:`extend`."""
        if self.k == 0:
            raise InternalError("monotone() before the first extend()")
        return not (self.weakened or self.rigid.partial or self.enc.weakenings or self.enc.plain(1))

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
