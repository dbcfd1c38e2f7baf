"""Z3, once: queries, settings, verdicts, label tracking, minimised cores and
SMT-LIB dumps, for the kernel and for the untrusted search alike.

Every Z3 solver of the package is made by :func:`new_solver` (the timeout and
the random seed of :class:`SolverSettings`, so that verdicts repeat).  A
:class:`Tracked` solver tracks labelled constraints with one assumption
literal per label (``Implies(label, c)``): one check answers a query and gives
the labels of its unsat core, which :meth:`Tracked.minimise` shrinks by
deletion.  :func:`decide` runs a whole :class:`SolverQuery`; the kernel's
:func:`~tr_proofs.kernel.oracle.discharge` is the one call of it whose unsat
answer proves anything.

    unsat    a :class:`Verdict` with status "unsat" and the labels of a
             (minimised) unsat core, in the query's order;
    sat      status "sat" and the model;
    unknown  status "unknown" with Z3's reason (timeout, incomplete
             quantifier reasoning, ...): never a pass.

This module is a leaf: it imports Z3, the diagnostics and the exclusive file
creation of :mod:`tr_proofs.files`, nothing that encodes or searches, so
that the kernel and the search both depend on it and not on each other.
"""

from __future__ import annotations

import os
import re
import time
from dataclasses import dataclass, field
from typing import Iterable, Optional, Sequence

import z3

from .diagnostics import SoundnessError
from .files import create_new


@dataclass(frozen=True)
class SolverSettings:
    """Per-query timeout (seconds) and random seed; fixed by default so that
    verdicts repeat.  ``smt2_dir``: write each query as SMT-LIB2 there."""

    timeout: float = 60.0
    seed: int = 0
    smt2_dir: Optional[str] = None
    minimise: bool = True


@dataclass
class SolverQuery:
    description: str
    labelled: list[tuple[str, z3.BoolRef]] = field(default_factory=list)
    background: list[z3.BoolRef] = field(default_factory=list)
    goal: list[z3.BoolRef] = field(default_factory=list)

    def add(self, label: str, constraint: z3.BoolRef) -> None:
        if _is_true(constraint):
            return
        self.labelled.append((label, constraint))

    def labels(self) -> list[str]:
        out: list[str] = []
        for label, _ in self.labelled:
            if label not in out:
                out.append(label)
        return out


def _is_true(c) -> bool:
    """``z3.is_true(c)``: a Boolean term asked through the C API (the Python
    API's test, through the term's kind, was a tenth of an obligations run)."""
    if type(c) is z3.BoolRef:
        return z3.Z3_get_bool_value(c.ctx_ref(), c.as_ast()) == z3.Z3_L_TRUE
    return z3.is_true(c)


def add_term(solver: z3.Solver, c) -> None:
    """``solver.add(c)``, a Boolean term of the solver's context straight
    through the C API (``Z3_solver_assert``), without the Python API's
    coercions, which were most of the time of asserting many small terms."""
    if type(c) is z3.BoolRef and c.ctx is solver.ctx:
        z3.Z3_solver_assert(c.ctx_ref(), solver.solver, c.as_ast())
    else:
        solver.add(c)


def true_in(model: z3.ModelRef, c) -> bool:
    """``z3.is_true(model.eval(c, model_completion=True))``, a Boolean term
    evaluated through the C API (the Python API's ``eval`` and ``is_true``
    were most of the time of decoding a lasso, which asks it for every
    percept fact of every state)."""
    if type(c) is not z3.BoolRef or type(model) is not z3.ModelRef or c.ctx is not model.ctx:
        return z3.is_true(model.eval(c, model_completion=True))
    ref = model.ctx.ref()
    out = (z3.Ast * 1)()
    if not z3.Z3_model_eval(ref, model.model, c.as_ast(), True, out):
        # as model.eval: a term the model cannot evaluate is an error, not false
        raise z3.Z3Exception("failed to evaluate expression in the model")
    return z3.Z3_get_bool_value(ref, out[0]) == z3.Z3_L_TRUE


@dataclass
class Verdict:
    status: str  # "unsat" | "sat" | "unknown"
    seconds: float
    labels_used: tuple[str, ...] = ()
    model: Optional[z3.ModelRef] = None
    reason: str = ""
    smt2_path: Optional[str] = None

    @property
    def unsat(self) -> bool:
        return self.status == "unsat"


def z3_version() -> str:
    return z3.get_version_string()


def new_solver(settings: Optional[SolverSettings] = None, *, timeout: Optional[float] = None) -> z3.Solver:
    """A Z3 solver with the settings' timeout (or ``timeout`` seconds) and seed."""
    s = z3.Solver()
    seconds = timeout if timeout is not None else (settings.timeout if settings is not None else None)
    if seconds is not None:
        s.set("timeout", max(1, int(seconds * 1000)))
    if settings is not None:
        s.set("random_seed", settings.seed)
    return s


def shown_unsat(*constraints: z3.BoolRef, timeout: float) -> bool:
    """Z3 shows the constraints cannot hold together within ``timeout``
    seconds; unknown or a timeout is not shown (the caller stays cautious)."""
    s = new_solver(timeout=timeout)
    s.add(*constraints)
    return s.check() == z3.unsat


class Tracked:
    """A solver whose labelled constraints are tracked by a literal per label."""

    def __init__(self, settings: SolverSettings, *, timeout: Optional[float] = None):
        self.settings = settings
        self.solver = new_solver(settings, timeout=timeout)
        self.literals: dict[str, z3.BoolRef] = {}
        self.z3_core: list[str] = []  # the labels of the last unsat core, in the order Z3 gave them

    def sharing(self) -> "Tracked":
        """A Tracked on the same solver with its own copy of the labels'
        literals (labels tracked through it are not this one's)."""
        view = Tracked.__new__(Tracked)
        view.settings = self.settings
        view.solver = self.solver
        view.literals = dict(self.literals)
        view.z3_core = []
        return view

    def add(self, c: z3.BoolRef) -> None:
        add_term(self.solver, c)

    def track(self, label: str, c: z3.BoolRef, *, drop_true: bool = True) -> None:
        """Assert ``c`` under the literal of ``label`` (a true ``c`` is dropped
        unless ``drop_true`` is False).

        A Boolean term of the solver's context goes straight to Z3's C API
        (``Z3_mk_implies``, ``Z3_solver_assert``): the same assertion
        ``solver.add(z3.Implies(lit, c))`` makes, without the Python API's
        coercions and sort checks, which were half the time of an obligations
        run that tracks a few hundred thousand constraints."""
        fast = type(c) is z3.BoolRef and c.ctx is self.solver.ctx
        if drop_true and (z3.Z3_get_bool_value(c.ctx_ref(), c.as_ast()) == z3.Z3_L_TRUE if fast else z3.is_true(c)):
            return
        lit = self.literals.get(label)
        if lit is None:
            lit = self.literals[label] = z3.Bool(f"label {label}", self.solver.ctx)
        if fast:
            ref = c.ctx_ref()
            implication = z3.BoolRef(z3.Z3_mk_implies(ref, lit.as_ast(), c.as_ast()), c.ctx)  # held: counted by Z3
            z3.Z3_solver_assert(ref, self.solver.solver, implication.as_ast())
        else:
            self.solver.add(z3.Implies(lit, c))

    def check(self, assumptions: Sequence[z3.BoolRef], start: float, smt2_path: Optional[str] = None) -> Verdict:
        """Check under ``assumptions``; an unsat verdict carries the labels of
        the core in the order the labels were first tracked (not minimised)."""
        result = self.solver.check(*assumptions)
        if result == z3.sat:
            return Verdict("sat", time.perf_counter() - start, model=self.solver.model(), smt2_path=smt2_path)
        if result == z3.unknown:
            return Verdict("unknown", time.perf_counter() - start, reason=self.solver.reason_unknown() or "unknown",
                           smt2_path=smt2_path)
        if result != z3.unsat:
            raise SoundnessError(f"Z3 answered {result!r}")
        by_name = {str(lit): label for label, lit in self.literals.items()}
        self.z3_core = [by_name[str(c)] for c in self.solver.unsat_core() if str(c) in by_name]
        in_core = set(self.z3_core)
        # in the order of the labels, so that a minimised core does not depend
        # on the order Z3 happens to report it in
        core = tuple(label for label in self.literals if label in in_core)
        return Verdict("unsat", time.perf_counter() - start, labels_used=core, smt2_path=smt2_path)

    def minimise(self, core: Iterable[str], fixed: Sequence[z3.BoolRef] = (), after: Sequence[z3.BoolRef] = ()) -> list[str]:
        """Drop each label of ``core`` in turn, keeping it only if the check
        (under ``fixed``, the kept labels and ``after``) is no longer unsat."""
        kept = list(core)
        for label in list(kept):
            trial = list(fixed) + [self.literals[x] for x in kept if x != label] + list(after)
            if self.solver.check(*trial) == z3.unsat:
                kept = [x for x in kept if x != label]
        return kept

    def dump(self, stem: str, header: list[str], assumptions: Sequence[z3.BoolRef]) -> Optional[str]:
        """Write the solver's assertions and its check as SMT-LIB2 to a new
        file of ``settings.smt2_dir`` (created exclusively), or None."""
        if not self.settings.smt2_dir:
            return None
        os.makedirs(self.settings.smt2_dir, exist_ok=True)
        stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", stem)[:80] or "query"
        text = self.solver.to_smt2()
        if assumptions:
            names = " ".join(f"|{a}|" if not str(a).isidentifier() else str(a) for a in assumptions)
            text = text.replace("(check-sat)", f"(check-sat-assuming ({names}))")
        return create_new(self.settings.smt2_dir, stem, ".smt2", "\n".join(header) + "\n" + text)

    def label_header(self) -> str:
        return "; labels: " + ", ".join(f"{label} = |{lit}|" for label, lit in self.literals.items())


def decide(query: SolverQuery, settings: SolverSettings = SolverSettings(),
           shared: Optional["SharedBackgrounds"] = None) -> Verdict:
    """Decide ``background ∧ labelled ∧ goal``: unsat, with the labels of a
    (minimised) core in the query's order; sat, with a model; or unknown.

    With ``shared``, a query whose background and labelled constraints are
    those of an earlier query (the same terms, labels and order) is checked
    in that query's solver, its goal asserted in a scope of its own
    (:class:`SharedBackgrounds`)."""
    start = time.perf_counter()
    if shared is not None and not settings.smt2_dir:
        tracked = shared.solver(query, settings)
        if tracked is not None:
            return _decide_in_scope(tracked, query, settings, start, shared)
    tracked = Tracked(settings)
    for c in query.background:
        tracked.add(c)
    for c in query.goal:
        tracked.add(c)
    for label, c in query.labelled:
        tracked.track(label, c, drop_true=False)
    literals = list(tracked.literals.values())
    path = tracked.dump(query.description, [f"; tr-proofs query: {query.description}", f"; z3 {z3_version()}",
                                            tracked.label_header()], literals)
    v = tracked.check(literals, start, path)
    if not v.unsat:
        return v
    core = list(v.labels_used)
    if settings.minimise and len(core) > 1:
        core = tracked.minimise(core)
    ordered = tuple(label for label in query.labels() if label in core)
    return Verdict("unsat", time.perf_counter() - start, labels_used=ordered, smt2_path=path)


def _decide_in_scope(tracked: Tracked, query: SolverQuery, settings: SolverSettings, start: float,
                     shared: "SharedBackgrounds") -> Verdict:
    """:func:`decide` on a solver that holds the query's background and
    labelled constraints: the goal is asserted after a push and gone after
    the pop, so the next query sees exactly its own constraints again."""
    literals = list(tracked.literals.values())
    tracked.solver.push()
    try:
        for c in query.goal:
            tracked.add(c)
        v = tracked.check(literals, start)
        if v.unsat:
            core = list(v.labels_used)
            if settings.minimise and len(core) > 1:
                core = tracked.minimise(core)
            ordered = tuple(label for label in query.labels() if label in core)
            v = Verdict("unsat", time.perf_counter() - start, labels_used=ordered)
    finally:
        tracked.solver.pop()
    if v.status == "unknown":
        # a solver that gave up once (a timeout, a resource limit) is not kept
        shared.forget(tracked)
    return v


class SharedBackgrounds:
    """Solvers kept for queries that share their background and labelled
    constraints (the kernel's queries about one symbolic state share them all
    and differ in their goal): a few, the most recently used first.

    A query is answered by a kept solver only when its background and its
    labelled constraints are the very terms of the kept query (Z3 shares equal
    terms, so equal constraints are one term), with the same labels, in the
    same order; the kept solver asserts exactly those, the goal is asserted in
    a push of its own and popped after the check (and after the minimisation
    of its core), so every query is decided on exactly its own constraints.
    Only the order differs from a fresh solver: the goal comes last.  What is
    kept is a cache: it changes the time, not what is asked, and not the
    verdict; but of two minimal unsat cores the one named can depend on the
    goals decided before in the solver (the adversarial review of session 5),
    which is why the kernel keeps solvers for one question only
    (:func:`tr_proofs.kernel.oracle.kept_solvers`)."""

    def __init__(self, size: int = 4):
        self.size = size
        self._kept: list[tuple[tuple, Tracked, SolverQuery]] = []  # the query holds the terms of the key

    @staticmethod
    def _key(query: SolverQuery, settings: SolverSettings) -> Optional[tuple]:
        parts: list = [settings]
        for c in query.background:
            if not isinstance(c, z3.ExprRef):
                return None
            parts.append(c.as_ast().value)
        parts.append(None)
        for label, c in query.labelled:
            if not isinstance(c, z3.ExprRef):
                return None
            parts.append((label, c.as_ast().value))
        return tuple(parts)

    def solver(self, query: SolverQuery, settings: SolverSettings) -> Optional[Tracked]:
        """The kept solver of ``query``'s background and labelled constraints
        (made and kept if there is none), or None for a query that cannot be
        keyed (a constraint that is not a Z3 term)."""
        key = self._key(query, settings)
        if key is None:
            return None
        for n, (k, tracked, _) in enumerate(self._kept):
            if k == key:
                self._kept.insert(0, self._kept.pop(n))
                return tracked
        tracked = Tracked(settings)
        for c in query.background:
            tracked.add(c)
        for label, c in query.labelled:
            tracked.track(label, c, drop_true=False)
        held = SolverQuery(query.description, list(query.labelled), list(query.background))
        self._kept.insert(0, (key, tracked, held))
        del self._kept[self.size:]
        return tracked

    def forget(self, tracked: Tracked) -> None:
        self._kept = [entry for entry in self._kept if entry[1] is not tracked]

    def __len__(self) -> int:
        return len(self._kept)


def horn_invariant(init: Sequence[z3.BoolRef], step: Sequence[z3.BoolRef], bad: z3.BoolRef,
                   first: Sequence[z3.ExprRef], current: Sequence[z3.ExprRef], after: Sequence[z3.ExprRef],
                   settings: SolverSettings) -> tuple[Optional[z3.BoolRef], str]:
    """Ask Spacer, Z3's engine for constrained Horn clauses (IC3/PDR), for an
    inductive invariant over ``current`` of the transition system ``init``
    (over ``first``) and ``step`` (from ``current`` to ``after``) that
    excludes ``bad``: the invariant, or None and why not ("reachable",
    Z3's reason for unknown).  Every other constant of a constraint is chosen
    afresh at each step.  An answer proves nothing: the kernel checks the
    invariant itself (kernel/liveness.py)."""
    reach = z3.Function("reach", *[v.sort() for v in current], z3.BoolSort())

    def clause(body: Sequence[z3.BoolRef], head: z3.BoolRef) -> z3.BoolRef:
        e = z3.Implies(z3.And(*body), head)
        consts = free_constants([e])
        return z3.ForAll(consts, e) if consts else e

    s = z3.SolverFor("HORN")
    s.set("timeout", max(1, int(settings.timeout * 1000)))
    s.set("random_seed", settings.seed)
    s.add(clause(list(init), reach(*first)))
    s.add(clause([reach(*current)] + list(step), reach(*after)))
    s.add(clause([reach(*current), bad], z3.BoolVal(False)))
    r = s.check()
    if r == z3.sat:
        # without model completion: the constants of ``current`` stay
        # symbolic (the model interprets the relation only)
        return s.model().eval(reach(*current), model_completion=False), ""
    if r == z3.unsat:
        return None, "a bad state is reachable"
    return None, s.reason_unknown() or "unknown"


def integer_bounds(constraints: Sequence[z3.BoolRef], xs: Sequence[z3.ExprRef],
                   settings: SolverSettings) -> Optional[list[tuple[int, int]]]:
    """Candidate bounds lo ≤ x ≤ hi for each Int ``x`` under ``constraints``
    (Z3's optimiser, each objective on its own), or None when one is
    unbounded or the optimiser gives no answer.  A candidate proves nothing:
    the kernel checks the bounds itself (kernel/liveness.py)."""
    opt = z3.Optimize()
    opt.set("timeout", max(1, int(settings.timeout * 1000)))
    opt.set("priority", "box")
    opt.add(*constraints)
    lows = [opt.minimize(x) for x in xs]
    highs = [opt.maximize(x) for x in xs]
    if opt.check() != z3.sat:
        return None
    out = []
    for lo, hi in zip(lows, highs):
        a, b = lo.value(), hi.value()
        if not (z3.is_int_value(a) and z3.is_int_value(b)):
            return None  # an unbounded objective's value is an infinity term
        out.append((a.as_long(), b.as_long()))
    return out


def free_constants(exprs: Sequence[z3.ExprRef]) -> list[z3.ExprRef]:
    """The uninterpreted constants of ``exprs`` (bound variables excluded), once each."""
    out: dict[str, z3.ExprRef] = {}
    seen: set[int] = set()
    todo = list(exprs)
    while todo:
        x = todo.pop()
        if x.get_id() in seen:
            continue
        seen.add(x.get_id())
        if z3.is_const(x) and x.decl().kind() == z3.Z3_OP_UNINTERPRETED:
            out[x.decl().name()] = x
        elif z3.is_quantifier(x):
            todo.append(x.body())
        elif z3.is_app(x):
            todo.extend(x.children())
    return list(out.values())
