"""Canonical counterexamples: among the lassos of one length that violate a
property, the one with the fewest percept facts, then the earliest loop start,
then the lexicographically least facts, choices and environment values (0,
then the theory's own numbers and their negations, smallest magnitude first).

So a counterexample is small, and it is the same whatever else the solver was
asked before (the same with ``--jobs 1`` and ``--jobs 8``).  Untrusted search:
only sat answers are used, nothing is proved, and a canonical lasso is
reported only once the reference semantics has confirmed it
(:func:`~tr_proofs.search.decode.confirm`); where it does not, or cannot be
had within the budget, the lasso found first is kept.
"""

from __future__ import annotations

import ctypes
import dataclasses
import time
from contextlib import contextmanager
from fractions import Fraction
from typing import Iterator, Optional

import z3

from ..diagnostics import UnsupportedError
from ..encode.bmc import LassoQuery, TraceEncoder
from ..lang import ast as A
from ..lang import formula as L
from ..solver import SolverQuery, SolverSettings, add_term, new_solver, true_in
from .decode import confirm, decode_lasso


def canonical_counterexample(enc, prop: L.Formula, found, *, settings: SolverSettings, numbers: list[Fraction],
                             budget: float = 5.0, bases: Optional["CanonicalBases"] = None):
    """The canonical lasso of the length of ``found`` that violates ``prop``
    in the theory encoding ``enc`` (see the module docstring), or ``found`` if
    it cannot be had cheaply or does not re-check.  ``numbers``: the values an
    environment or percept number tries after 0 (:func:`theory_numbers`).
    ``bases``: the kept solvers of ``enc`` to search in (else a fresh one)."""
    k = len(found.trace.states)
    if bases is not None:
        canonical = bases.lasso(prop, k, numbers=numbers, budget=budget)
    else:
        canonical = canonical_lasso(enc, prop, k, settings=settings, numbers=numbers, budget=budget)
    return canonical if canonical is not None else found


def canonical_lasso(enc, prop: L.Formula, k: int, *, settings: SolverSettings, numbers: list[Fraction],
                    budget: float = 5.0):
    """The canonical lasso of k states that violates ``prop``, if there is one,
    it can be had cheaply and the reference semantics confirms it; else None."""
    lq = TraceEncoder(enc).lasso_query(prop, k, description=f"the canonical lasso of {k} states")
    return _canonical(enc, lq, _ModelSearch(lq.query, settings, budget), prop, k, numbers)


def _assert_query(solver: z3.Solver, query: SolverQuery) -> None:
    for c in query.background:
        solver.add(c)
    for c in query.goal:
        solver.add(c)
    for _, c in query.labelled:
        solver.add(c)


class CanonicalBases:
    """The canonical lassos of one theory encoding, searched in one kept
    solver per number of states k: it holds the constraints of every lasso
    of k states (the states, the loop, the assumptions: the lasso query
    without a property, made once), and each search asserts the negated
    property and its preferences in a push of its own, all popped after it.

    So each search asks exactly the questions a fresh solver of its lasso
    query is asked (the same constraints, up to the names of the loop
    selectors and the auxiliary variables of the LTL encoding), and every
    preference is kept or not by whether some model of everything kept
    satisfies it: the same canonical lasso.  Only where a search falls back
    on what Z3's model happens to be (Z3 gives no answer, the budget runs
    out, no candidate value is allowed) may it differ, and it is confirmed by
    the reference semantics like any other."""

    def __init__(self, enc, settings: SolverSettings):
        self.enc = enc
        self.settings = settings
        self._bases: dict[int, tuple[TraceEncoder, LassoQuery, z3.Solver, _Flags]] = {}

    def _base(self, k: int) -> tuple[TraceEncoder, LassoQuery, z3.Solver, "_Flags"]:
        base = self._bases.get(k)
        if base is None:
            te = TraceEncoder(self.enc)
            lq = te.lasso_query(None, k, description=f"the canonical lasso of {k} states")
            solver = new_solver(self.settings, timeout=min(self.settings.timeout, 2.0))
            _assert_query(solver, lq.query)
            base = self._bases[k] = (te, lq, solver, _Flags(self.enc, k))
        return base

    @contextmanager
    def _scope(self, prop: L.Formula, k: int) -> Iterator[tuple[LassoQuery, z3.Solver, "_Flags"]]:
        """The kept solver of k with ``prop``'s goal asserted in a scope of
        its own (the lasso query of ``prop``), every scope opened inside
        popped when it is left."""
        te, base, solver, flags = self._base(k)
        goal, rigid, weakened = te.lasso_goal(prop, base)
        lq = LassoQuery(base.query, base.loop, k, rigid, list(base.weakened) + weakened)
        scopes = solver.num_scopes()
        solver.push()
        try:
            solver.add(goal)
            yield lq, solver, flags
        finally:
            solver.pop(solver.num_scopes() - scopes)

    def lasso(self, prop: L.Formula, k: int, *, numbers: list[Fraction], budget: float = 5.0, known: bool = True):
        """:func:`canonical_lasso` of ``prop`` and k, in the kept solver of k.
        ``known``: the caller has a lasso of k states (else one that may not
        exist costs two checks, :meth:`_ModelSearch.least`)."""
        with self._scope(prop, k) as (lq, solver, flags):
            search = _ModelSearch(None, self.settings, budget, solver)
            return _canonical(self.enc, lq, search, prop, k, numbers, flags, known)

    def some_lasso(self, prop: L.Formula, k: int):
        """Some lasso of k states that violates ``prop`` and that the
        reference semantics confirms: the first model of the kept solver of
        k (one check), decoded; or None (no such lasso, Z3 gave no answer,
        an irrational value, or the decoded trace does not re-check).  Which
        lasso it is depends on what the solver was asked before: for a
        caller that needs only that one exists, and its length.

        A lasso with at most :data:`LEAST_TRIED` percept facts is asked for
        first (a check about a third quicker than an unconstrained one where
        there is such a lasso, as in practice there is), then any lasso."""
        with self._scope(prop, k) as (lq, solver, flags):
            found = False
            if flags.flags:
                solver.push()
                solver.add(flags.at_most(LEAST_TRIED))
                found = solver.check() == z3.sat
                if not found:
                    solver.pop()
            if not found and solver.check() != z3.sat:
                return None
            try:
                decoded = decode_lasso(self.enc, lq, solver.model())
            except UnsupportedError:
                return None
            return decoded if confirm(self.enc, decoded, prop).ok else None


class _Flags:
    """The percept flags of the first k states (a fact present, a slot
    used), with what the preference for the fewest of them is built from:
    their negations, their count and the at-most constraint."""

    def __init__(self, enc, k: int):
        states = [enc.state(i) for i in range(k)]
        self.flags = [b for st in states for b in st.percepts.present.values()]
        self.flags += [flag for st in states for rows in st.percepts.slots.values() for flag, _ in rows]
        self.negations = [z3.Not(f) for f in self.flags]
        if self.flags:
            self.count = z3.Sum([z3.If(f, 1, 0) for f in self.flags])
            self.at_most = _AtMost(self.flags)


def _canonical(enc, lq: LassoQuery, search: "_ModelSearch", prop: L.Formula, k: int, numbers: list[Fraction],
               flags: Optional[_Flags] = None, known: bool = True):
    """The preferences of the module docstring, in ``search`` (which asserts
    the lasso query ``lq``), decoded and confirmed; or None.  ``flags``: the
    percept flags of k states, if made before."""
    states = [enc.state(i) for i in range(k)]
    flags = flags or _Flags(enc, k)
    if not search.least(flags, known=known):
        return None
    for _, lit in lq.loop.targets:
        if search.prefer(lit):
            break
    for f in flags.negations:
        search.prefer(f)
    search.first_each([[ch.sel for ch in choices if ch.sel is not None] for st in states for choices in st.choices.values()])
    for st in states:
        for name, var in enc.theory.env.items():
            info = enc.sorts.info(var.type)
            for x in (st.env[name], st.post[name]):
                search.value(x, _candidates(enc, info, numbers))
        for rows in st.percepts.slots.values():
            for flag, vals in rows:
                if search.holds(flag):
                    for v in vals:
                        search.value(v.expr, _candidates(enc, enc.sorts.info(v.type), numbers))
    for _, const, type_name in lq.rigid.names:
        search.value(const, _candidates(enc, enc.sorts.info(type_name), numbers))
    try:
        decoded = decode_lasso(enc, lq, search.model)
    except UnsupportedError:
        return None
    if confirm(enc, decoded, prop).ok:
        return decoded
    return None


#: the bounds on the number of percept facts :meth:`_ModelSearch.least`
#: tries before it asks for any model (the least is a few facts in practice)
LEAST_TRIED = 8


class _ModelSearch:
    """Lexicographic preferences over the models of a query, one incremental
    solver: each preference is kept if the query stays satisfiable with it."""

    def __init__(self, query: Optional[SolverQuery], settings: SolverSettings, budget: float,
                 solver: Optional[z3.Solver] = None):
        """A fresh solver of ``query``, or ``solver`` as it is (which asserts the query)."""
        if solver is None:
            solver = new_solver(settings, timeout=min(settings.timeout, 2.0))
            _assert_query(solver, query)
        self.solver = solver
        self.deadline = time.perf_counter() + budget
        self.model: Optional[z3.ModelRef] = None

    def start(self) -> bool:
        if self.solver.check() != z3.sat:
            return False
        self.model = self.solver.model()
        return True

    def holds(self, c: z3.BoolRef) -> bool:
        return true_in(self.model, c)

    def _add(self, c: z3.BoolRef) -> None:
        # through the C API: the Python API's add was most of the time of
        # keeping a few hundred preferences the model already satisfies
        add_term(self.solver, c)

    def _keep_if_sat(self, c: z3.BoolRef) -> z3.CheckSatResult:
        """Check with ``c`` asserted in a scope of its own: kept (and the
        model taken) if satisfiable, else the scope popped.  Z3's answer."""
        self.solver.push()
        self._add(c)
        r = self.solver.check()
        if r == z3.sat:
            self.model = self.solver.model()
        else:
            self.solver.pop()
        return r

    def prefer(self, c: z3.BoolRef) -> bool:
        """Keep ``c`` if some model of everything kept so far satisfies it."""
        if self.holds(c):
            # the current model already satisfies it: keep it without a check
            self._add(c)
            return True
        if time.perf_counter() > self.deadline:
            return False
        return self._keep_if_sat(c) == z3.sat

    def least(self, made: Optional[_Flags], tried: int = LEAST_TRIED, known: bool = True) -> bool:
        """The first model, with the least number of true flags of ``made``
        kept (what :meth:`fewest` keeps after :meth:`start`), or False when
        the query has no model.

        From below: at most 0 true flags, at most 1, … up to ``tried``; the
        first satisfiable bound is the least, and its model the first one.
        (A search from the first model's count down asks Z3 for one model
        with fewer flags after another, each as hard as an unconstrained
        check, and then the same last unsat question; a small bound is a
        strong constraint, and the least is a few facts in practice.)  Past
        ``tried``, or when Z3 gives no answer, a plain check, and the rest
        of the bounds up to its model's count, as :meth:`fewest` would.
        Unless ``known`` (the caller knows that the query has a model), one
        check with at most ``tried`` true flags comes first."""
        if made is None or not made.flags:
            return self.start()
        m = 0
        if not known:
            # one check whether there is a lasso within the bounds tried, so
            # that a query without one costs two checks, not one per bound;
            # kept if so (the bounds below are stronger)
            if self._keep_if_sat(made.at_most(tried)) == z3.unsat:
                m = tried + 1
        while m <= tried and time.perf_counter() <= self.deadline:
            r = self._keep_if_sat(made.at_most(m))
            if r == z3.sat:
                return True
            if r != z3.unsat:
                break
            m += 1
        if not self.start():
            return False
        n = self._count(made.count)
        while m < n and not self.prefer(made.at_most(m)):
            m += 1
        # keep the minimum found for the preferences that follow
        self.prefer(made.at_most(min(m, n)))
        return True

    def fewest(self, flags: list[z3.BoolRef], made: Optional[_Flags] = None) -> None:
        """Lower the number of true ``flags`` while the query stays satisfiable
        (``made``: their count and at-most constraint, if made before)."""
        if not flags:
            return
        if made is not None:
            at_most, count = made.at_most, made.count
        else:
            at_most = _AtMost(flags)
            count = z3.Sum([z3.If(f, 1, 0) for f in flags])
        n = self._count(count)
        while n > 0 and self.prefer(at_most(n - 1)):
            n = self._count(count)
        # keep the minimum for the preferences that follow (the current model has it)
        self.prefer(at_most(n))

    def _count(self, count: z3.ArithRef) -> int:
        """How many of the flags summed in ``count`` the current model makes true."""
        return self.model.eval(count, model_completion=True).as_long()

    def value(self, x: z3.ExprRef, candidates: list[z3.ExprRef]) -> None:
        """Fix ``x`` to the first candidate some model allows, else to its value
        in the current model."""
        if self.first([x == c for c in candidates if c.sort() == x.sort()]) is None:
            self.solver.add(x == self.model.eval(x, model_completion=True))

    def first(self, options: list[z3.BoolRef]) -> Optional[int]:
        """Keep the first of ``options`` that some model of everything kept
        satisfies, as ``prefer`` on each in turn until one is kept would: its
        index, or None.

        In fewer checks than one per option: with the first option the
        current model satisfies at index e (or e the number of options), one
        check whether some model satisfies one of the options before e (no:
        the one at e is kept, the common case), and while one does, the same
        before the first option that check's model satisfies."""
        end = next((n for n, c in enumerate(options) if self.holds(c)), len(options))
        while end > 0 and time.perf_counter() <= self.deadline:
            found = self._some(options[:end])
            if found is None:
                break
            if found < 0:  # Z3 gave no answer: one by one, as prefer does
                return next((n for n, c in enumerate(options[:end]) if self.prefer(c)), None)
            end = found  # the current model satisfies options[found]
        if end < len(options):
            self._add(options[end])
            return end
        return None

    def first_each(self, groups: list[list[z3.BoolRef]]) -> list[Optional[int]]:
        """``first`` of each group of options in turn (what it keeps and
        returns), in fewer checks: one check whether some model of
        everything kept satisfies, for some group, one of the options before
        the one the current model satisfies.  Unsat (the common case: the
        model already has each group's first possible option) settles every
        group at once, since each later ``first`` would ask the same
        question under more constraints; sat splits the groups in two halves,
        settled in turn."""
        if not groups:
            return []
        ends = [next((n for n, c in enumerate(g) if self.holds(c)), len(g)) for g in groups]
        earlier = [z3.Or(*g[:e]) for g, e in zip(groups, ends) if e > 0]
        if len(groups) > 1 and earlier:
            if time.perf_counter() > self.deadline:
                r = z3.unsat  # first keeps the current model's option once the budget is spent
            else:
                self.solver.push()
                self.solver.add(z3.Or(*earlier))
                r = self.solver.check()
                self.solver.pop()
            if r == z3.sat:
                half = len(groups) // 2
                return self.first_each(groups[:half]) + self.first_each(groups[half:])
            if r != z3.unsat:
                return [self.first(g) for g in groups]
        elif len(groups) == 1:
            return [self.first(groups[0])]
        out: list[Optional[int]] = []
        for g, e in zip(groups, ends):
            if e < len(g):
                self._add(g[e])
                out.append(e)
            else:
                out.append(None)
        return out

    def _some(self, options: list[z3.BoolRef]) -> Optional[int]:
        """Whether some model of everything kept satisfies one of ``options``:
        the index of the first one the new model (kept as the current one)
        satisfies, None if no model does, -1 if Z3 gave no answer."""
        self.solver.push()
        self.solver.add(z3.Or(*options))
        r = self.solver.check()
        model = self.solver.model() if r == z3.sat else None
        self.solver.pop()
        if r == z3.unsat:
            return None
        if model is None:
            return -1
        n = next((n for n, c in enumerate(options) if z3.is_true(model.eval(c, model_completion=True))), None)
        if n is None:
            return -1
        self.model = model
        return n


class _AtMost:
    """``z3.PbLe([(f, 1) for f in flags], n)`` for any n, the flags and their
    coefficients put in Z3's arrays once (building them was most of the time
    of the preference for the fewest percept facts)."""

    def __init__(self, flags: list[z3.BoolRef]):
        self.ctx = flags[0].ctx
        self.flags = flags  # held: the array refers to their terms
        self.n = len(flags)
        self.args = (z3.Ast * self.n)(*[f.as_ast() for f in flags])
        self.coeffs = (ctypes.c_int * self.n)(*([1] * self.n))

    def __call__(self, n: int) -> z3.BoolRef:
        return z3.BoolRef(z3.Z3_mk_pble(self.ctx.ref(), self.n, self.args, self.coeffs, n), self.ctx)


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


def theory_numbers(theory, limit: int = 16) -> list[Fraction]:
    """0 and the numbers written in the theory's modules and their negations,
    the ``limit`` smallest magnitudes, the positive one first.  (A negation, because a
    value the theory bounds by a number from the other side, ``v < 0`` beside
    a ``0.5``, would otherwise take its value from Z3's model, which depends on
    what the process asked before: ``-0.25`` in one run, ``-1`` in another.)"""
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
    magnitudes = sorted({abs(v) for v in found})[:limit]
    return [v for m in magnitudes for v in ((m,) if m == 0 else (m, -m))]
