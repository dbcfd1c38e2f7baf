"""Symbolic evaluation of QuLog guards over a symbolic belief store.

A guard is evaluated as the runtime would (left to right, rules and facts of
the program's relations unfolded), but against a belief store whose percept
facts are Z3 variables.  The result is a list of *symbolic solutions*
``Sol(constraint, bindings)``: the guard has the solution ``bindings`` exactly in
the stores where ``constraint`` holds, and the guard holds iff the disjunction of
the constraints does.

Guard truth is exact (negation as failure, ``forall``, a ``fun``'s first
matching rule, a relation rule's ``::`` commitment); only *which* solution of a
TR rule's guard the percept handler's fact order makes the first is left open,
as DESIGN.md pins it.  Where a sub-query's first solution decides a value (a
``fun``'s guard, a ``::`` guard, ``once``) it is exact (see
:meth:`Evaluator._first_solution`) or not encoded.  Values known statically are
computed by the runtime's own functions (its operators, comparisons and
built-in functions), errors included.  Values are concrete terms where
they are known statically and :class:`ZVal` (a Z3 expression of a known type)
where they come from a percept slot or a quantified variable.

Where the runtime would stop with an error (a ``fun`` with no rule for its
arguments, a division by zero, ``not``/``forall`` reached with a variable
unbound, an operator the runtime rejects on static values) the encoding reads
the branch as having no solution (tests/soundness/test_guards.py lists every
run-time error of guard evaluation and what the encoding does with it).  While
:meth:`Evaluator.recording_raises` is on, each such place is recorded as a
:class:`Raise`: a constraint under which evaluation may reach it
(the path to it, less the solution order, which is left open: an
over-approximation, so that ``G ¬raises(C)`` proved means the run never stops
there).

Whatever cannot be evaluated exactly raises :class:`UnsupportedError` naming the
construct; a recursive relation unfolded past ``depth_limit`` is cut off and
the evaluator's ``bounded`` set records it, so that nothing resting on it is
reported proved.
"""

from __future__ import annotations

import itertools
from contextlib import contextmanager
from dataclasses import field
from typing import Iterable, Optional, Union

import z3

from ..diagnostics import RuntimeEvalError, Span, UnsupportedError
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..program.model import Program
from ..solver import shown_unsat
from .fact_order import first_by_arrival
from .sorts import Sorts, num_val


@dataclass(frozen=True)
class ZVal:
    """A symbolic value: a Z3 expression of the TeleoR type ``type``."""

    expr: z3.ExprRef
    type: str

    def __hash__(self) -> int:
        return hash((self.expr.hash() if hasattr(self.expr, "hash") else id(self.expr), self.type))

    def __eq__(self, other) -> bool:
        return isinstance(other, ZVal) and self.type == other.type and z3.eq(self.expr, other.expr)


SVal = Union[A.Term, ZVal]
Bindings = dict[str, SVal]

TRUE = z3.BoolVal(True)
FALSE = z3.BoolVal(False)


@dataclass
class Sol:
    """A symbolic solution.  ``support``: the percept facts it uses positively,
    in the order the guard queries them (a counterexample lists them first so
    that the runtime's first solution is this one)."""

    constraint: z3.BoolRef
    bindings: Bindings
    support: tuple = ()


def is_true(c) -> bool:
    """``is_true(c)``, answered by one call into Z3 instead of five: the
    encoder asks it of every conjunct and disjunct it builds (it was a third of
    the time of encoding a bound).  Z3_get_bool_value is L_TRUE exactly for
    the constant ``true`` (a syntactic test, like z3.is_true).

    >>> is_true(TRUE), is_true(z3.Bool("p")), is_true(z3.And(TRUE, TRUE)), is_true(None)
    (True, False, False, False)
    """
    return isinstance(c, z3.ExprRef) and z3.Z3_get_bool_value(c.ctx_ref(), c.as_ast()) == z3.Z3_L_TRUE


def is_false(c) -> bool:
    """``is_false(c)`` in one call into Z3 (see :func:`is_true`).

    >>> is_false(FALSE), is_false(z3.Not(TRUE)), is_false(z3.Bool("p"))
    (True, False, False)
    """
    return isinstance(c, z3.ExprRef) and z3.Z3_get_bool_value(c.ctx_ref(), c.as_ast()) == z3.Z3_L_FALSE


def conj(*cs: z3.BoolRef) -> z3.BoolRef:
    items = [c for c in cs if not is_true(c)]
    if any(is_false(c) for c in items):
        return FALSE
    if not items:
        return TRUE
    if len(items) == 1:
        return items[0]
    return _connective(z3.Z3_mk_and, z3.And, items)


def disj(cs: Iterable[z3.BoolRef]) -> z3.BoolRef:
    items = [c for c in cs if not is_false(c)]
    if any(is_true(c) for c in items):
        return TRUE
    if not items:
        return FALSE
    if len(items) == 1:
        return items[0]
    return _connective(z3.Z3_mk_or, z3.Or, items)


def _connective(make, general, items: list) -> z3.BoolRef:
    """``general(*items)`` (z3.And or z3.Or), built by one call of ``make``
    when every item is a Boolean expression of one context: then z3.And's
    casts and coercions leave each item as it is, so the term is the same;
    anything else goes through ``general``.

    >>> p, q = z3.Bools("p q")
    >>> _connective(z3.Z3_mk_and, z3.And, [p, q]).eq(z3.And(p, q))
    True
    >>> _connective(z3.Z3_mk_or, z3.Or, [p, True]).eq(z3.Or(p, True))
    True
    """
    ctx = getattr(items[0], "ctx", None)
    if ctx is None or not all(type(c) is z3.BoolRef and c.ctx is ctx for c in items):
        return general(*items)
    array = (z3.Ast * len(items))()
    for i, c in enumerate(items):
        array[i] = c.as_ast()
    return z3.BoolRef(make(ctx.ref(), len(items), array), ctx)


def neg(c: z3.BoolRef) -> z3.BoolRef:
    if is_true(c):
        return FALSE
    if is_false(c):
        return TRUE
    return z3.Not(c)


class PerceptSource:
    """The percept facts of one symbolic state (implemented by the encoder)."""

    def query(self, name: str, args: tuple[Optional[SVal], ...], span: Optional[Span]) -> list[tuple[z3.BoolRef, tuple[SVal, ...]]]:
        """Each possible fact p(v1..vn) agreeing with the bound ``args`` (None for
        unbound) as (constraint that the fact is in the store and agrees, values)."""
        raise NotImplementedError


@dataclass(frozen=True)
class Raise:
    """A place where the runtime may stop with an error, and a constraint on
    the store under which evaluation may reach it."""

    constraint: z3.BoolRef
    what: str
    span: Optional[Span]


@dataclass
class Evaluator:
    program: Program
    sorts: Sorts
    depth_limit: int = 8
    bounded: set[str] = field(default_factory=set)
    _fresh: itertools.count = field(default_factory=itertools.count)
    _raises: Optional[list[Raise]] = None
    _runtime: Optional[tuple] = None  # the runtime's solver and an empty store, for static values

    # ------------------------------------------------------ run-time errors
    @contextmanager
    def recording_raises(self, on: bool = True):
        """Record the places the evaluations inside may stop with an error
        (``on=False``: record nothing, e.g. for a survey)."""
        saved = self._raises
        self._raises = [] if on else None
        try:
            yield self._raises
        finally:
            self._raises = saved

    def _raise(self, constraint: z3.BoolRef, what: str, span: Optional[Span]) -> None:
        if self._raises is not None and not is_false(constraint):
            self._raises.append(Raise(constraint, what, span))

    def _mark(self) -> int:
        return len(self._raises) if self._raises is not None else 0

    def _under(self, path: z3.BoolRef, mark: int) -> None:
        """The raises recorded since ``mark`` are reached only along ``path``."""
        if self._raises is None or is_true(path):
            return
        for k in range(mark, len(self._raises)):
            r = self._raises[k]
            self._raises[k] = Raise(conj(path, r.constraint), r.what, r.span)

    # ------------------------------------------------------------ entry
    def solve(self, cond: A.Condition, percepts: PerceptSource, bindings: Bindings, *, keep: frozenset[str] = frozenset()) -> list[Sol]:
        """All symbolic solutions of ``cond`` extending ``bindings``.  ``keep``:
        variables used after the condition (the rule's action), which a ``once``
        may not bind."""
        return self._solve(cond, percepts, dict(bindings), keep, 0)

    def evaluate_static(self, term: A.Term, span: Optional[Span]) -> list[tuple[z3.BoolRef, Optional[SVal], Bindings]]:
        """A ground term's alternatives (constraint, value) without a belief
        store: a rule that reads a percept on the way is not encoded."""
        return self._eval(term, _NO_PERCEPTS_HERE, {}, 0, allow_unbound=False)

    def holds(self, cond: A.Condition, percepts: PerceptSource, bindings: Bindings) -> z3.BoolRef:
        return disj(s.constraint for s in self.solve(cond, percepts, bindings))

    # ----------------------------------------------------------- conditions
    def _solve(self, cond, ps, b: Bindings, keep, depth) -> list[Sol]:
        if isinstance(cond, A.Truth):
            return [Sol(TRUE, b)] if cond.value else []
        if isinstance(cond, A.Conj):
            return self._conj(cond.items, ps, b, keep, depth)
        if isinstance(cond, A.Query):
            return self._query(cond, ps, b, depth)
        if isinstance(cond, A.Comparison):
            return self._compare(cond, ps, b, depth)
        if isinstance(cond, A.Negation):
            if self._unbound_at(cond.body, b, ()):
                # the runtime stops: "negation as failure needs a ground goal"
                self._raise(TRUE, "negation as failure on an unbound variable", cond.span)
                return []
            inner = self._solve(cond.body, ps, dict(b), frozenset(), depth)
            c = neg(disj(s.constraint for s in inner))
            return [] if is_false(c) else [Sol(c, b)]
        if isinstance(cond, A.ExistsCond):
            local = self._localise(cond.vars, b)
            inner = self._solve(cond.body, ps, local, keep, depth)
            return self._project(inner, b, cond.vars)
        if isinstance(cond, A.ForallCond):
            if self._unbound_at(A.Conj((cond.antecedent, cond.consequent)), b, cond.vars):
                # the runtime stops: "forall needs its other variables ground"
                self._raise(TRUE, "forall with an unbound variable", cond.span)
                return []
            local = self._localise(cond.vars, b)
            # a counterexample: a solution of the antecedent that the consequent
            # (solved as a sub-query, no groundness check of its own) lacks
            counter = []
            for a in self._solve(cond.antecedent, ps, local, frozenset(), depth):
                mark = self._mark()
                inner = self._solve(cond.consequent, ps, dict(a.bindings), frozenset(), depth)
                self._under(a.constraint, mark)
                counter.append(conj(a.constraint, neg(disj(s.constraint for s in inner))))
            c = neg(disj(counter))
            return [] if is_false(c) else [Sol(c, b)]
        if isinstance(cond, A.Once):
            inner = self._solve(cond.body, ps, dict(b), frozenset(), depth)
            newly = {v for s in inner for v in s.bindings if v not in b}
            if newly & keep:
                # the bindings of the first solution are used later
                return self._first_solution(inner, newly & keep, "once", cond.span, cond.body, ps)
            c = disj(s.constraint for s in inner)
            return [] if is_false(c) else [Sol(c, b)]
        if isinstance(cond, A.TypeTest):
            raise UnsupportedError("type(...) tests in guards", cond.span)
        if isinstance(cond, A.NOf):
            raise UnsupportedError("N of ... in guards", cond.span)
        if isinstance(cond, A.OpaqueCondition):
            raise UnsupportedError(cond.construct, cond.span)
        raise UnsupportedError(type(cond).__name__, getattr(cond, "span", None))

    def _conj(self, items, ps, b, keep, depth) -> list[Sol]:
        sols = [Sol(TRUE, b)]
        # the variables used after each conjunct, by one pass from the end (a
        # set rebuilt from every later conjunct made a long guard quadratic); a
        # conjunct that adds no variable shares its successor's set
        afters = [frozenset(keep)] * len(items)
        for i in range(len(items) - 1, 0, -1):
            new = set(condition_vars(items[i])) - afters[i]
            afters[i - 1] = afters[i] | new if new else afters[i]
        for i, item in enumerate(items):
            later = afters[i]
            out: list[Sol] = []
            for s in sols:
                mark = self._mark()
                for t in self._solve(item, ps, dict(s.bindings), later, depth):
                    c = conj(s.constraint, t.constraint)
                    if not is_false(c):
                        out.append(Sol(c, t.bindings, s.support + t.support))
                self._under(s.constraint, mark)
            sols = out
            if not sols:
                break
        return sols

    @staticmethod
    def _unbound_at(cond: A.Condition, b: Bindings, local) -> bool:
        """Whether the runtime finds a variable of ``cond`` unbound where it must
        be ground (``not``, ``forall``): its ``_outer_unbound`` check, with the
        runtime's own reading of the free variables.  Bound values are ground
        here (a binding to a term with variables is not encoded)."""
        from ..runtime.solve import _free_names

        return any(n not in local and not n.startswith("_") and n not in b for n in _free_names(cond))

    def _localise(self, names, b: Bindings) -> Bindings:
        local = dict(b)
        for n in names:
            local.pop(n, None)
        return local

    def _project(self, sols: list[Sol], outer: Bindings, hidden) -> list[Sol]:
        out = []
        for s in sols:
            nb = {k: v for k, v in s.bindings.items() if k not in hidden}
            for n in hidden:
                if n in outer:
                    nb[n] = outer[n]
            out.append(Sol(s.constraint, nb, s.support))
        return out

    # ------------------------------------------------------------- calls
    def _query(self, q: A.Query, ps, b, depth) -> list[Sol]:
        term = q.term
        if isinstance(term, A.Var):
            raise UnsupportedError("a variable used as a condition", q.span)
        if isinstance(term, A.Apply):
            raise UnsupportedError("higher-order calls in guards", q.span)
        if not isinstance(term, (A.Compound, A.Atom)):
            raise UnsupportedError("a term that is not a condition, used as one", q.span)
        name, arity = A.call_key(term)
        args = term.args if isinstance(term, A.Compound) else ()
        prog = self.program
        if name in prog.percepts:
            return self._percept(name, args, ps, b, depth, q.span)
        if name in prog.relations and prog.relations[name].rules:
            return self._relation(name, args, ps, b, depth, q.span)
        if name in prog.relations:
            raise UnsupportedError(f"{name}: a {prog.relations[name].keyword} relation with no rules (its facts change at run time)", q.span)
        return self._builtin(name, args, ps, b, depth, q.span)

    def _percept(self, name, args, ps: PerceptSource, b, depth, span) -> list[Sol]:
        # evaluate the argument terms that are bound; unbound variables stay open
        alts = self._eval_args(args, ps, b, depth, allow_unbound=True)
        out: list[Sol] = []
        for c0, vals, b1 in alts:
            for c1, fact_vals in ps.query(name, tuple(vals), span):
                for c2, b2 in self._unify_all(args, fact_vals, b1):
                    c = conj(c0, c1, c2)
                    if not is_false(c):
                        out.append(Sol(c, b2, ((name, tuple(fact_vals)),)))
        return out

    def _relation(self, name, args, ps, b, depth, span) -> list[Sol]:
        """A call of a relation: its rules in source order.  A rule with a
        ``::`` guard commits (Prolog's ``H :- C, !, B``): once its head matches
        and its guard has a solution, no later rule is tried, and the body runs
        with the guard's *first* solution."""
        if depth >= self.depth_limit:
            self.bounded.add(name)
            return []
        info = self.program.relations[name]
        alts = self._eval_args(args, ps, b, depth, allow_unbound=True)
        out: list[Sol] = []
        for c0, vals, b1 in alts:
            committed = FALSE  # an earlier rule with a guard has committed
            for rule in info.rules:
                renaming = self._rename_map(rule)
                head_args = [rename(a, renaming) for a in A.head_args(rule.head)]
                if len(head_args) != len(args):
                    continue
                for h in head_args:
                    _refuse_expression_in_head(h, name)
                # unify the rule head with the call: the call's unbound variables
                # become bound to the head's terms (in the rule's namespace)
                heads = [(TRUE, {})]
                for h, v in zip(head_args, vals):
                    if v is None:
                        continue  # bound after the body, below
                    heads = [(conj(c, c2), lb2) for c, lb in heads for c2, lb2 in self._unify(h, v, lb)]
                body = None if rule.body is None else rename_cond(rule.body, renaming)
                starts: list[Sol] = []  # where the body starts, and with which bindings
                if rule.guard is None:
                    starts = [Sol(c, lb) for c, lb in heads]
                else:
                    guard = rename_cond(rule.guard, renaming)
                    sols: list[Sol] = []
                    for c, lb in heads:
                        mark = self._mark()
                        for s in self._solve(guard, ps, lb, frozenset(), depth + 1):
                            sols.append(Sol(conj(c, s.constraint), s.bindings, s.support))
                        self._under(conj(c0, neg(committed), c), mark)
                    used = set(condition_vars(body)) if body is not None else set()
                    for h in head_args:
                        used |= set(A.term_vars(h))
                    starts = self._first_solution(sols, used, f"the relation {name}: a :: guard", rule.guard.span, guard, ps)
                for st in starts:
                    path = conj(c0, neg(committed), st.constraint)
                    if is_false(path):
                        continue
                    mark = self._mark()
                    for s in (self._solve(body, ps, st.bindings, frozenset(), depth + 1) if body is not None else [Sol(TRUE, st.bindings)]):
                        # pass the head's values back to the call's unbound arguments
                        for c3, ob2 in self._return(args, vals, head_args, s.bindings, b1, ps, depth):
                            cc = conj(path, s.constraint, c3)
                            if not is_false(cc):
                                out.append(Sol(cc, ob2, st.support + s.support))
                    self._under(path, mark)
                if rule.guard is not None:
                    committed = disj([committed, disj(st.constraint for st in starts)])
                    if is_true(committed):
                        break
        return out

    def _first_solution(self, sols: list[Sol], used, what: str, span, cond=None, ps=None) -> list[Sol]:
        """The runtime's first solution of a sub-query (a ``::`` guard, a
        ``fun``'s guard): each returned solution's constraint says that it is
        the first.  Exact when the variables ``used`` later have one value in
        all solutions, when the solutions' order is the program's (no percept
        fact is used positively: the list is in Prolog order), or when no two
        solutions hold together, or when the solutions follow the facts of one
        percept query (``cond`` over ``ps``: the facts' arrival ranks decide,
        encode/fact_order.py); otherwise the first one depends on the order
        of the percept facts in a way not encoded, and the sub-query is refused."""
        if len(sols) <= 1:
            return sols
        first = sols[0]
        if all(_same_bindings(first.bindings, s.bindings, used) for s in sols[1:]):
            return [Sol(disj(s.constraint for s in sols), first.bindings, first.support)]
        if not any(s.support for s in sols):
            out, earlier = [], FALSE
            for s in sols:
                c = conj(s.constraint, neg(earlier))
                if not is_false(c):
                    out.append(Sol(c, s.bindings, s.support))
                earlier = disj([earlier, s.constraint])
            return out
        if self._exclusive(sols):
            return sols
        ranked = first_by_arrival(sols, cond, ps, self.program)
        if ranked is not None:
            return ranked
        raise UnsupportedError(what + " with several solutions that depend on the order of the percept facts", span,
                               "the runtime uses the first solution in the order the facts arrived, which the encoding does not model")

    @staticmethod
    def _exclusive(sols: list[Sol]) -> bool:
        """No two of the solutions hold in one store (Z3 proves each pair apart)."""
        if len(sols) > 12:
            return False
        for i in range(len(sols)):
            for j in range(i + 1, len(sols)):
                if not shown_unsat(sols[i].constraint, sols[j].constraint, timeout=5.0):
                    return False
        return True

    def _return(self, args, vals, head_args, local: Bindings, outer: Bindings, ps, depth):
        results = [(TRUE, dict(outer))]
        for a, v, h in zip(args, vals, head_args):
            if v is not None:
                continue
            nxt = []
            for c, ob in results:
                for c1, hv, _ in self._eval(h, ps, local, depth, allow_unbound=True):
                    if hv is None:
                        raise UnsupportedError("a relation that leaves an output argument unbound", getattr(h, "span", None))
                    for c2, ob2 in self._unify(a, hv, ob):
                        nxt.append((conj(c, c1, c2), ob2))
            results = nxt
        return results

    def _rename_map(self, rule) -> dict[str, str]:
        """Fresh names for every variable of a rel or fun rule."""
        k = next(self._fresh)
        names = set(A.term_vars(rule.head))
        for part in (rule.guard, getattr(rule, "body", None)):
            if part is not None:
                names |= set(condition_vars(part))
        if isinstance(rule, A.FunRule):
            names |= set(A.term_vars(rule.result))
        return {n: f"{n}~{k}" for n in names}

    def _builtin(self, name, args, ps, b, depth, span) -> list[Sol]:
        # (true and false are conditions, A.Truth; the runtime knows no relation true/0)
        if name == "member" and len(args) == 2:
            return self._compare(A.Comparison("in", args[0], args[1], span=span), ps, b, depth)
        raise UnsupportedError(f"the built-in or undefined relation {name}/{len(args)} in a guard", span)

    # -------------------------------------------------------- comparisons
    def _compare(self, cmp: A.Comparison, ps, b, depth) -> list[Sol]:
        op = cmp.op
        if op == "in":
            return self._member(cmp, ps, b, depth)
        out: list[Sol] = []
        for c1, lv, b1 in self._eval(cmp.left, ps, b, depth, allow_unbound=(op == "=")):
            for c2, rv, b2 in self._eval(cmp.right, ps, b1, depth, allow_unbound=(op == "=")):
                if op == "=":
                    if lv is None and rv is None:
                        raise UnsupportedError("= between two unbound variables", cmp.span)
                    if lv is None:
                        pairs = self._unify(self._pattern(cmp.left), rv, b2)
                    elif rv is None:
                        pairs = self._unify(self._pattern(cmp.right), lv, b2)
                    else:
                        pairs = [(c, b2) for c in [self._equal(lv, rv)]]
                    for c3, b3 in pairs:
                        c = conj(c1, c2, c3)
                        if not is_false(c):
                            out.append(Sol(c, b3))
                    continue
                if lv is None or rv is None:
                    raise UnsupportedError(f"{op} on an unbound variable", cmp.span)
                mark = self._mark()
                c3 = self._relop(op, lv, rv, cmp.span)
                self._under(conj(c1, c2), mark)
                c = conj(c1, c2, c3)
                if not is_false(c):
                    out.append(Sol(c, b2))
        return out

    def _member(self, cmp, ps, b, depth) -> list[Sol]:
        """``X in L`` over a list known statically, in the list's order (the
        runtime evaluates the element first, then the list)."""
        out = []
        for c1, lv, b1 in self._eval(cmp.left, ps, b, depth, allow_unbound=True):
            for c2, lst, b2 in self._eval(cmp.right, ps, b1, depth, allow_unbound=False):
                if not isinstance(lst, A.ListTerm) or lst.tail is not None:
                    raise UnsupportedError("in over a list that is not known statically", cmp.span)
                for item in lst.items:
                    pairs = self._unify(self._pattern(cmp.left), item, b2) if lv is None else [(self._equal(lv, item), b2)]
                    for c3, b3 in pairs:
                        c = conj(c1, c2, c3)
                        if not is_false(c):
                            out.append(Sol(c, b3))
        return out

    def _pattern(self, t: A.Term) -> A.Term:
        """A term with unbound variables, unified as it stands: the runtime
        would evaluate its arithmetic and function calls first, which the
        encoding does not do for a term that is not all bound."""
        if _evaluable(t, self.program):
            raise UnsupportedError("an expression with an unbound variable unified with a value", getattr(t, "span", None))
        return t

    def _relop(self, op, lv: SVal, rv: SVal, span) -> z3.BoolRef:
        if not isinstance(lv, ZVal) and not isinstance(rv, ZVal):
            # both known: the runtime's own comparison, its errors included
            ok = object()
            cmp = A.Comparison(op, lv, rv, span=span)
            out = self._by_the_runtime(lambda ctx: ctx.compare(cmp, ok), (lv, rv), cmp)
            return TRUE if out is ok else FALSE
        if op in ("==", "=@"):
            return self._equal(lv, rv)
        if op in ("\\=", "\\=="):
            return neg(self._equal(lv, rv))
        if op in ("=:=", "=\\="):
            # arithmetic comparison: both sides are numbers, compared by value
            l, r = self._arith_expr(lv, span), self._arith_expr(rv, span)
            return (l == r) if op == "=:=" else (l != r)
        if op in ("<", ">", "=<", ">="):
            l, r = self._arith_expr(lv, span), self._arith_expr(rv, span)
            return {"<": l < r, ">": l > r, "=<": l <= r, ">=": l >= r}[op]
        if op in ("@<", "@>", "@=<", "@>="):
            if isinstance(lv, ZVal) or isinstance(rv, ZVal):
                raise UnsupportedError(f"{op} on values from percepts", span)
            from ..runtime.terms import Bindings as RB, order_key

            a, b_ = order_key(lv, RB()), order_key(rv, RB())
            return z3.BoolVal({"@<": a < b_, "@>": a > b_, "@=<": a <= b_, "@>=": a >= b_}[op])
        raise UnsupportedError(f"the comparison {op}", span)

    def _equal(self, a: SVal, b: SVal) -> z3.BoolRef:
        if isinstance(a, ZVal) or isinstance(b, ZVal):
            return self._zequal(a, b)
        return z3.BoolVal(terms_equal(a, b))

    def _zequal(self, a: SVal, b: SVal) -> z3.BoolRef:
        """Equality by value (the runtime's ``same_value``) with a symbolic side."""
        if isinstance(a, ZVal) and isinstance(b, ZVal):
            ka, kb = self._kind(a.type), self._kind(b.type)
            if ka in _NUMBERS and kb in _NUMBERS:
                return _as_real(a.expr) == _as_real(b.expr)
            if a.type == b.type:
                return a.expr == b.expr
            if (ka in _NUMBERS) != (kb in _NUMBERS) and self._no_numbers(a.type, b.type):
                return FALSE  # a number is never an atom
            ia, ib = self.sorts.info(a.type), self.sorts.info(b.type)
            if ia.finite and ib.finite and not ia.open and not ib.open:
                # two finite types: the pairs of equal values
                return disj(conj(a.expr == self.sorts.const(x, a.type), b.expr == self.sorts.const(y, b.type))
                            for x in ia.values for y in ib.values if terms_equal(x, y))
            raise UnsupportedError(f"comparing a value of type {a.type} with a value of type {b.type}", None)
        z, c = (a, b) if isinstance(a, ZVal) else (b, a)
        kind = self._kind(z.type)
        if kind in _NUMBERS:
            if isinstance(c, A.Num):
                return _as_real(z.expr) == num_val(c.value)
            return FALSE  # a number is never an atom, a string or a structure
        info = self.sorts.info(z.type)
        for v in info.values:
            if terms_equal(v, c):
                return z.expr == self.sorts.const(v, z.type)
        if info.finite and not info.open:
            return FALSE  # not one of the type's values
        from ..lang.printer import print_term

        raise UnsupportedError(f"comparing a value of the open type {z.type} with {print_term(c)}", getattr(c, "span", None),
                               "the constant is not one of the values the encoding gives the type")

    def _kind(self, type_name: str) -> str:
        if type_name in ("num", "int", "nat"):
            return "num"
        return self.sorts.info(type_name).kind

    def _no_numbers(self, *types: str) -> bool:
        """The non-numeric ones of ``types`` have no number among their values."""
        for t in types:
            if self._kind(t) not in _NUMBERS:
                info = self.sorts.info(t)
                if not info.finite or any(isinstance(v, A.Num) for v in info.values):
                    return False
        return True

    def _arith_expr(self, v: SVal, span) -> z3.ArithRef:
        if isinstance(v, ZVal):
            if not _numeric(v.type) and self.sorts.info(v.type).kind != "range":
                raise UnsupportedError(f"arithmetic on a value of type {v.type}", span)
            return _as_real(v.expr)
        if isinstance(v, A.Num):
            return num_val(v.value)
        from ..lang.printer import print_term

        raise UnsupportedError(f"arithmetic on {print_term(v)}", span)

    # ---------------------------------------------------------------- terms
    def _eval_args(self, args, ps, b, depth, *, allow_unbound: bool):
        results = [(TRUE, [], b)]
        for a in args:
            nxt = []
            for c, vals, bb in results:
                for c1, v, b1 in self._eval(a, ps, bb, depth, allow_unbound=allow_unbound):
                    nxt.append((conj(c, c1), vals + [v], b1))
            results = nxt
        return results

    def _eval(self, t: A.Term, ps, b: Bindings, depth, *, allow_unbound: bool) -> list[tuple[z3.BoolRef, Optional[SVal], Bindings]]:
        """Alternatives (constraint, value, bindings) for a term; value None for a
        term that is (or contains) an unbound variable, when that is allowed."""
        if isinstance(t, A.Var):
            if not t.anonymous and t.name in b:
                return [(TRUE, b[t.name], b)]
            if allow_unbound:
                return [(TRUE, None, b)]
            raise UnsupportedError(f"the unbound variable {t.name} where a value is needed", t.span)
        if isinstance(t, (A.Atom, A.Num, A.Str)):
            return [(TRUE, t, b)]
        if isinstance(t, A.Compound):
            if t.functor in self.program.functions:
                return self._function(t, ps, b, depth)
            if is_builtin_function(t.functor, len(t.args)):
                return self._builtin_function(t, ps, b, depth)
            return self._structure(t, ps, b, depth, allow_unbound, lambda items: A.Compound(t.functor, tuple(items)))
        if isinstance(t, A.TupleTerm):
            return self._structure_items(t.items, ps, b, depth, allow_unbound, lambda items: A.TupleTerm(tuple(items)))
        if isinstance(t, A.ListTerm):
            parts = list(t.items) + ([t.tail] if t.tail is not None else [])
            n = len(t.items)

            def build(items):
                if t.tail is None:
                    return A.ListTerm(tuple(items))
                tail = items[n]
                if isinstance(tail, A.ListTerm):
                    return A.ListTerm(tuple(items[:n]) + tail.items, tail.tail)
                return A.ListTerm(tuple(items[:n]), tail)

            return self._structure_items(parts, ps, b, depth, allow_unbound, build)
        if isinstance(t, A.BinOp):
            return self._binop(t, ps, b, depth)
        if isinstance(t, A.UnOp):
            return self._unop(t, ps, b, depth)
        raise UnsupportedError(f"the term {type(t).__name__} in a guard", t.span)

    def _builtin_function(self, t: A.Compound, ps, b, depth):
        """A built-in function (abs, floor, ceiling, round), as the runtime
        evaluates it: by the runtime's own function on a value known statically,
        symbolically on a percept value; the others (sqrt, random_int, ...) are
        not encoded."""
        from ..runtime.solve import BUILTIN_FUNCTIONS

        name = t.functor
        fn = BUILTIN_FUNCTIONS.get((name, len(t.args)))
        if fn is None:
            raise UnsupportedError(f"the function {name}", t.span)
        out = []
        for c, vals, b1 in self._eval_args(t.args, ps, b, depth, allow_unbound=False):
            if not any(isinstance(v, ZVal) for v in vals):
                mark = self._mark()
                call = A.Compound(name, tuple(vals), span=t.span)
                value = self._by_the_runtime(lambda ctx: fn(ctx, tuple(vals), call), vals, t)
                self._under(c, mark)
                if value is not None:
                    out.append((c, value, b1))
            elif name in _EXACT_BUILTINS and len(vals) == 1:
                x = self._arith_expr(vals[0], t.span)
                out.append((c, _symbolic_builtin(name, x, vals[0].type), b1))
            else:
                raise UnsupportedError(f"the function {name} on values from percepts", t.span)
        return out

    def _by_the_runtime(self, compute, values, where) -> Optional[A.Term]:
        """A value known statically, computed by the runtime's own function; where
        the runtime stops with an error, a raise site and no value."""
        from ..runtime.solve import _Context, Solver
        from ..runtime.store import BeliefStore
        from ..runtime.terms import Bindings as RB

        for v in values:
            if _evaluable(v, self.program) or not A.is_ground(v):
                from ..lang.printer import print_term

                raise UnsupportedError(f"the value {print_term(v)} in an expression", getattr(where, "span", None))
        if self._runtime is None:
            solver = Solver(self.program)
            self._runtime = (solver, BeliefStore(self.program, []))
        solver, store = self._runtime
        ctx = _Context(solver, store, RB())
        try:
            return compute(ctx)
        except RuntimeEvalError as e:
            self._raise(TRUE, _error_kind(str(e)), getattr(where, "span", None))
            return None

    def _structure(self, t, ps, b, depth, allow_unbound, build):
        return self._structure_items(t.args, ps, b, depth, allow_unbound, build)

    def _structure_items(self, items, ps, b, depth, allow_unbound, build):
        out = []
        for c, vals, b1 in self._eval_args(items, ps, b, depth, allow_unbound=allow_unbound):
            if any(v is None for v in vals):
                out.append((c, None, b1))
            elif any(isinstance(v, ZVal) for v in vals):
                raise UnsupportedError("a compound term built from percept values", None)
            else:
                out.append((c, build(vals), b1))
        return out

    def _binop(self, t: A.BinOp, ps, b, depth):
        out = []
        for c1, lv, b1 in self._eval(t.left, ps, b, depth, allow_unbound=False):
            for c2, rv, b2 in self._eval(t.right, ps, b1, depth, allow_unbound=False):
                path = conj(c1, c2)
                mark = self._mark()
                value = self._apply_op(t, lv, rv)
                self._under(path, mark)
                if value is not None:
                    out.append((path, value, b2))
        return out

    def _apply_op(self, t: A.BinOp, lv, rv) -> Optional[SVal]:
        op, span = t.op, t.span
        if not isinstance(lv, ZVal) and not isinstance(rv, ZVal):
            # both known: the runtime's own operator, its errors included
            return self._by_the_runtime(lambda ctx: ctx.binop(A.BinOp(op, lv, rv, span=span)), (lv, rv), t)
        if op in ("/", "//", "mod", "rem") and isinstance(rv, A.Num) and rv.value == 0:
            # the runtime stops here: no value, and a place it raises
            self._raise(TRUE, "division by zero", span)
            return None
        if op in ("+", "-", "*", "/"):
            l, r = self._arith_expr(lv, span), self._arith_expr(rv, span)
            if op == "/":
                self._raise(r == 0, "division by zero", span)
            expr = {"+": l + r, "-": l - r, "*": l * r, "/": l / r}[op]
            return ZVal(expr, "num")
        raise UnsupportedError(f"the operator {op} on values from percepts", span)

    def _unop(self, t: A.UnOp, ps, b, depth):
        out = []
        for c, v, b1 in self._eval(t.arg, ps, b, depth, allow_unbound=False):
            if not isinstance(v, ZVal):
                mark = self._mark()
                value = self._by_the_runtime(lambda ctx: ctx.unop(A.UnOp(t.op, v, span=t.span)), (v,), t)
                self._under(c, mark)
                if value is not None:
                    out.append((c, value, b1))
            elif t.op == "-":
                out.append((c, ZVal(-self._arith_expr(v, t.span), "num"), b1))
            else:
                raise UnsupportedError(f"the operator {t.op} on values from percepts", t.span)
        return out

    def _function(self, t: A.Compound, ps, b, depth):
        """A ``fun`` call: its first matching rule, exactly."""
        if depth >= self.depth_limit:
            self.bounded.add(t.functor)
            return []
        info = self.program.functions[t.functor]
        out = []
        for c0, vals, b1 in self._eval_args(t.args, ps, b, depth, allow_unbound=False):
            earlier = FALSE  # some earlier rule matched
            for rule in info.rules:
                renaming = self._rename_map(rule)
                head_args = [rename(a, renaming) for a in A.head_args(rule.head)]
                if len(head_args) != len(vals):
                    continue
                for h in head_args:
                    _refuse_expression_in_head(h, t.functor)
                matches = [(TRUE, {})]
                for h, v in zip(head_args, vals):
                    matches = [(conj(c, c2), lb2) for c, lb in matches for c2, lb2 in self._unify(h, v, lb)]
                rule_matches = []
                if rule.guard is not None:
                    sols: list[Sol] = []
                    for c, lb in matches:
                        mark = self._mark()
                        for s in self._solve(rename_cond(rule.guard, renaming), ps, lb, frozenset(), depth + 1):
                            sols.append(Sol(conj(c, s.constraint), s.bindings, s.support))
                        self._under(conj(c0, neg(earlier), c), mark)
                    # the result is the one of the guard's first solution
                    used = set(A.term_vars(rename(rule.result, renaming)))
                    for s in self._first_solution(sols, used, f"the function {t.functor}: a guard", rule.guard.span,
                                                  rename_cond(rule.guard, renaming), ps):
                        rule_matches.append((s.constraint, s.bindings))
                else:
                    rule_matches = list(matches)
                this = disj(c for c, _ in rule_matches)
                for c, lb in rule_matches:
                    mark = self._mark()
                    for c5, value, _ in self._eval(rename(rule.result, renaming), ps, lb, depth + 1, allow_unbound=False):
                        cc = conj(c0, neg(earlier), c, c5)
                        if not is_false(cc):
                            out.append((cc, value, b1))
                    self._under(conj(c0, neg(earlier), c), mark)
                earlier = disj([earlier, this])
                if is_true(earlier):
                    break
            # no rule applies: the runtime stops with an error
            self._raise(conj(c0, neg(earlier)), f"no rule of the function {t.functor} applies", t.span)
        return out

    # ------------------------------------------------------------ unification
    def _unify_all(self, patterns, values, b):
        results = [(TRUE, b)]
        for p, v in zip(patterns, values):
            results = [(conj(c, c2), b2) for c, bb in results for c2, b2 in self._unify(p, v, bb)]
        return results

    def _unify(self, pattern: A.Term, value: SVal, b: Bindings) -> list[tuple[z3.BoolRef, Bindings]]:
        """Unify a pattern term (possibly with variables) with a value."""
        if isinstance(pattern, A.Var):
            if pattern.anonymous:
                return [(TRUE, b)]
            if pattern.name in b:
                c = self._equal(b[pattern.name], value)
                return [] if is_false(c) else [(c, b)]
            nb = dict(b)
            nb[pattern.name] = value
            return [(TRUE, nb)]
        if isinstance(value, ZVal):
            if isinstance(pattern, (A.Atom, A.Num, A.Str)) or (isinstance(pattern, A.Compound) and not pattern.args):
                c = self._zequal(value, pattern)
                return [] if is_false(c) else [(c, b)]
            raise UnsupportedError("matching a structured pattern against a percept value", pattern.span)
        if isinstance(pattern, (A.Atom, A.Num, A.Str)) or (isinstance(pattern, A.Compound) and not pattern.args):
            return [(TRUE, b)] if terms_equal(pattern, value) else []
        if isinstance(pattern, A.Compound):
            if not isinstance(value, A.Compound) or value.functor != pattern.functor or len(value.args) != len(pattern.args):
                return []
            return self._unify_all(pattern.args, value.args, b)
        if isinstance(pattern, A.TupleTerm):
            if not isinstance(value, A.TupleTerm) or len(value.items) != len(pattern.items):
                return []
            return self._unify_all(pattern.items, value.items, b)
        if isinstance(pattern, A.ListTerm):
            if not isinstance(value, A.ListTerm):
                return []
            n = len(pattern.items)
            if len(value.items) < n or (len(value.items) > n and pattern.tail is None):
                return []
            if value.tail is not None:
                raise UnsupportedError("unifying with a partial list", pattern.span)
            res = self._unify_all(pattern.items, value.items[:n], b)
            if pattern.tail is not None:
                rest = A.ListTerm(value.items[n:])
                res = [(conj(c, c2), b2) for c, bb in res for c2, b2 in self._unify(pattern.tail, rest, bb)]
            elif len(value.items) != n:
                return []
            return res
        if isinstance(pattern, (A.BinOp, A.UnOp)):
            # the runtime evaluates a comparison's sides before it unifies them,
            # and matches a rule head as data: callers refuse both (above)
            raise UnsupportedError("an expression in a pattern", pattern.span)
        raise UnsupportedError(f"unification with {type(pattern).__name__}", pattern.span)


def _same_bindings(a: Bindings, b: Bindings, names) -> bool:
    """The two solutions give each of ``names`` the same value (or none)."""
    for n in names:
        x, y = a.get(n), b.get(n)
        if x is None or y is None:
            if x is not y:
                return False
        elif isinstance(x, ZVal) or isinstance(y, ZVal):
            if not (isinstance(x, ZVal) and x == y):
                return False
        elif not terms_equal(x, y):
            return False
    return True


def _evaluable(t: A.Term, program: Optional[Program] = None) -> bool:
    """Whether the runtime's evaluation of ``t`` changes it (arithmetic, a
    function call, a set): such a term is not a pattern the encoding unifies."""
    if isinstance(t, (A.BinOp, A.UnOp, A.SetTerm, A.Comprehension, A.Apply)):
        return True
    if isinstance(t, A.Compound):
        if is_builtin_function(t.functor, len(t.args)) or (program is not None and t.functor in program.functions):
            return True
        return any(_evaluable(a, program) for a in t.args)
    if isinstance(t, A.TupleTerm):
        return any(_evaluable(a, program) for a in t.items)
    if isinstance(t, A.ListTerm):
        return any(_evaluable(a, program) for a in t.items) or (t.tail is not None and _evaluable(t.tail, program))
    return False


def _refuse_expression_in_head(h: A.Term, name: str) -> None:
    """The runtime matches a rule head as data (an expression in it is never
    equal to a number, and an unbound argument is bound to the unevaluated
    expression): not encoded."""
    if _evaluable(h):
        raise UnsupportedError(f"an expression in a head of {name}", getattr(h, "span", None),
                               "the runtime matches rule heads as data, without evaluating them")


class _NoPercepts(PerceptSource):
    def __init__(self, what: str = "a percept query inside a rule head expression"):
        self.what = what

    def query(self, name, args, span):
        raise UnsupportedError(self.what, span)


_NO_PERCEPTS_HERE = _NoPercepts("a function that reads percepts, called in an action")


# ------------------------------------------------------------------ helpers


_EXACT_BUILTINS = ("abs", "floor", "ceiling", "round")


def is_builtin_function(name: str, arity: int) -> bool:
    """A built-in function the runtime evaluates (or rejects), so that a call
    of it is a value, not a data term."""
    from ..runtime.solve import BUILTIN_FUNCTIONS, UNSUPPORTED_FUNCTIONS

    return (name, arity) in BUILTIN_FUNCTIONS or name in UNSUPPORTED_FUNCTIONS


def _static_builtin(name: str, v: A.Num) -> A.Num:
    """The runtime's built-in function on a number (its own function)."""
    from ..runtime.solve import BUILTIN_FUNCTIONS

    from ..runtime.solve import _Context
    from ..runtime.terms import Bindings as RB

    ctx = _Context.__new__(_Context)  # a built-in function on a number reads no store
    ctx.b = RB()
    return BUILTIN_FUNCTIONS[(name, 1)](ctx, (v,), A.Compound(name, (v,)))


def _symbolic_builtin(name: str, x: z3.ArithRef, type_name: str) -> ZVal:
    if name == "abs":
        return ZVal(z3.If(x < 0, -x, x), "int" if type_name in ("int", "nat") else "num")
    if name == "floor":
        return ZVal(z3.ToInt(x), "int")
    if name == "ceiling":
        return ZVal(-z3.ToInt(-x), "int")
    # round half away from zero, as the runtime does
    half = z3.RealVal("1/2")
    return ZVal(z3.If(x >= 0, z3.ToInt(x + half), -z3.ToInt(-x + half)), "int")


_NUMBERS = ("num", "int", "range")


def _error_kind(message: str) -> str:
    """The runtime's error message without the expression and line it names."""
    return message.rsplit(": ", 1)[-1] if ": " in message else message


def _numeric(type_name: str) -> bool:
    return type_name in ("num", "int", "nat")


def _as_real(e: z3.ExprRef) -> z3.ArithRef:
    if e.sort() == z3.IntSort():
        return z3.ToReal(e)
    return e


def terms_equal(a: A.Term, b: A.Term) -> bool:
    """Equality of ground terms by value (3 = 3.0, beep = beep()), as the runtime has it."""
    from ..runtime.terms import same_value

    return same_value(a, b)


def rename(t: A.Term, m: dict[str, str]) -> A.Term:
    """``t`` with its variables renamed by ``m`` (a rule's fresh copy)."""
    return A.substitute_term(t, {old: A.Var(new) for old, new in m.items()})


def rename_cond(c: A.Condition, m: dict[str, str]) -> A.Condition:
    if isinstance(c, A.Query):
        return A.Query(rename(c.term, m), span=c.span)
    if isinstance(c, A.Comparison):
        return A.Comparison(c.op, rename(c.left, m), rename(c.right, m), span=c.span)
    if isinstance(c, A.Conj):
        return A.Conj(tuple(rename_cond(i, m) for i in c.items), span=c.span)
    if isinstance(c, A.Negation):
        return A.Negation(rename_cond(c.body, m), span=c.span)
    if isinstance(c, A.Once):
        return A.Once(rename_cond(c.body, m), span=c.span)
    if isinstance(c, A.ExistsCond):
        return A.ExistsCond(tuple(m.get(v, v) for v in c.vars), rename_cond(c.body, m), span=c.span)
    if isinstance(c, A.ForallCond):
        return A.ForallCond(tuple(m.get(v, v) for v in c.vars), rename_cond(c.antecedent, m), rename_cond(c.consequent, m), span=c.span)
    if isinstance(c, A.TypeTest):
        return A.TypeTest(rename(c.term, m), c.type, span=c.span)
    return c


def condition_vars(c: A.Condition) -> Iterable[str]:
    if isinstance(c, A.Query):
        yield from A.term_vars(c.term)
    elif isinstance(c, A.Comparison):
        yield from A.term_vars(c.left)
        yield from A.term_vars(c.right)
    elif isinstance(c, A.Conj):
        for i in c.items:
            yield from condition_vars(i)
    elif isinstance(c, (A.Negation, A.Once)):
        yield from condition_vars(c.body)
    elif isinstance(c, A.ExistsCond):
        yield from (v for v in condition_vars(c.body) if v not in c.vars)
    elif isinstance(c, A.ForallCond):
        yield from (v for v in condition_vars(c.antecedent) if v not in c.vars)
        yield from (v for v in condition_vars(c.consequent) if v not in c.vars)
    elif isinstance(c, A.TypeTest):
        yield from A.term_vars(c.term)
