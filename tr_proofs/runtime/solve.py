"""Answering QuLog queries against a belief store, in Prolog order.

The rule (SLD resolution, the manual's Semantics of Relations): a conjunction
is solved left to right; a call of a relation tries the relation's rules and
facts in source order, a call of a percept tries the store's facts in arrival
order; the first solution found this way is the *first inferable instance*.

    G1 & G2 & ... & Gn      solve G1, then G2 under its bindings, ...; on
                            failure, backtrack into the latest choice left
    H :: C <= B             if the call unifies with H and C has a solution,
                            commit to this rule (later rules are not tried)
                            and solve B (Prolog's  H :- C, !, B)
    not C                   C ground when reached; succeeds iff C has no solution
    forall X (A => B)       every solution of A extends to a solution of B
    exists X C              C, with X local
    once C                  C's first solution only

Arithmetic is exact: numbers are :class:`fractions.Fraction` values, compared by
value (``3 = 3.0``).  Arguments of calls are expressions: function calls and
arithmetic in them are evaluated before the call (``D \\= op_dir(Dir)``); a
``fun`` call uses the first rule whose head matches and whose ``::`` condition
holds.

The machine is iterative (an explicit goal list and choice-point stack), so a
deep recursion such as the corpus's ``stack`` over a long list uses no Python
stack.  Sub-queries (``not``, ``forall``, ``once``, ``::`` conditions, function
calls, comprehensions) nest, up to ``depth_limit``.  A query that takes more
than ``step_limit`` steps ends in :class:`~tr_proofs.diagnostics.RuntimeEvalError`
(runaway recursion), never a hang.

>>> from tr_proofs.syntax.parser import parse_program
>>> from tr_proofs.program.model import build_program
>>> from tr_proofs.diagnostics import DiagnosticSink
>>> prog = build_program([parse_program("rel p(?int)\\np(2)\\np(1)")], DiagnosticSink())
>>> from tr_proofs.runtime.store import BeliefStore
>>> from tr_proofs.lang.printer import print_term
>>> from tr_proofs.syntax.parser import parse_term
>>> q = Solver(prog).first(A.Query(parse_term("p(X)")), BeliefStore(prog, []), {})
>>> print_term(q["X"])
'2'
"""

from __future__ import annotations

import itertools
import math
from fractions import Fraction
from typing import Callable, Iterator, Optional

from ..diagnostics import InternalError, RuntimeEvalError, UnsupportedError
from ..lang import ast as A
from ..lang.arithmetic import COMPUTED_FUNCTIONS, UNSUPPORTED_FUNCTIONS
from ..program.model import FunctionInfo, Program, RelationInfo
from ..lang.printer import print_term
from .store import BeliefStore
from .terms import (
    Bindings,
    Renamer,
    deref,
    display_term,
    list_parts,
    make_list,
    num,
    order_key,
    proper_list,
    resolve,
    term_key,
    unify,
    variant,
)
from .types import type_from_term, value_has_type, values_of_type

DEFAULT_STEP_LIMIT = 200_000
DEFAULT_DEPTH_LIMIT = 100

_FAIL = object()


class _Choice:
    """An expansion with alternatives: an iterator of goal lists, each made
    (with its bindings) only when the machine asks for it."""

    __slots__ = ("alternatives",)

    def __init__(self, alternatives: Iterator):
        self.alternatives = alternatives


def node_text(node) -> str:
    """The source text of an AST node (for messages), or its printed form."""
    span = getattr(node, "span", None)
    if span is not None:
        lines = span.source.text.splitlines()
        if 1 <= span.line <= len(lines) and span.end_line >= span.line:
            if span.line == span.end_line:
                text = lines[span.line - 1][span.column - 1 : span.end_column - 1]
            else:
                parts = [lines[span.line - 1][span.column - 1 :]]
                parts += lines[span.line : span.end_line - 1]
                if span.end_line - 1 < len(lines):
                    parts.append(lines[span.end_line - 1][: span.end_column - 1])
                text = " ".join(p.strip() for p in parts)
            if text.strip():
                return " ".join(text.split())
    if isinstance(node, A.Term):
        try:
            return print_term(display_term(node))
        except TypeError:
            pass
    return type(node).__name__


def _where(node) -> str:
    span = getattr(node, "span", None)
    return f" at line {span.line}" if span is not None else ""


class Solver:
    """``Solver(program, step_limit=..., depth_limit=...)``: answers queries
    (guards, ``bel`` conditions) against belief stores of ``program``."""

    def __init__(self, program: Program, step_limit: int = DEFAULT_STEP_LIMIT, depth_limit: int = DEFAULT_DEPTH_LIMIT):
        if step_limit < 1 or depth_limit < 1:
            raise ValueError("step_limit and depth_limit must be positive")
        self.program = program
        self.step_limit = step_limit
        self.depth_limit = depth_limit
        self._rule_vars: dict[int, bool] = {}

    # ---- public API
    def solve(self, cond: A.Condition, store: BeliefStore, bindings: Optional[dict[str, A.Term]] = None) -> Iterator[dict[str, A.Term]]:
        """The solutions of ``cond`` in Prolog order, each as ``bindings``
        extended with the values of ``cond``'s free variables (a variable
        left unbound by a solution is absent)."""
        bindings = dict(bindings or {})
        ctx = _Context(self, store, Bindings(bindings))
        names = list(bindings)
        for name in _free_names(cond):
            if name not in names:
                names.append(name)
        query = Renamer("q", ctx.fresh, frozenset(names)).cond(cond)
        run = ctx.run(query)
        try:
            for _ in run:
                solution: dict[str, A.Term] = {}
                for name in names:
                    value = resolve(A.Var(name), ctx.b)
                    if not (isinstance(value, A.Var) and value.name == name):
                        solution[name] = value
                yield solution
        except RecursionError:
            raise RuntimeEvalError(
                f"the query {node_text(cond)}{_where(cond)} nests too deeply (a runaway recursion building ever deeper terms?)",
                cond.span,
            ) from None
        finally:
            run.close()

    def first(self, cond: A.Condition, store: BeliefStore, bindings: Optional[dict[str, A.Term]] = None) -> Optional[dict[str, A.Term]]:
        """The first solution of ``cond``, or None."""
        solutions = self.solve(cond, store, bindings)
        try:
            return next(solutions, None)
        finally:
            solutions.close()

    def holds(self, cond: A.Condition, store: BeliefStore, bindings: Optional[dict[str, A.Term]] = None) -> bool:
        return self.first(cond, store, bindings) is not None

    def all(self, cond: A.Condition, store: BeliefStore, bindings: Optional[dict[str, A.Term]] = None) -> list[dict[str, A.Term]]:
        return list(self.solve(cond, store, bindings))

    def evaluate(self, term: A.Term, store: BeliefStore, bindings: Optional[dict[str, A.Term]] = None) -> A.Term:
        """``term`` with ``bindings`` substituted and its function calls and
        arithmetic evaluated (an action's arguments, a task's arguments)."""
        ctx = _Context(self, store, Bindings(dict(bindings or {})))
        try:
            return resolve(ctx.eval(term), ctx.b)
        except RecursionError:
            raise RuntimeEvalError(f"evaluating {node_text(term)}{_where(term)} nests too deeply", term.span) from None

    # ---- renaming rules apart
    def has_vars(self, rule) -> bool:
        key = id(rule)
        known = self._rule_vars.get(key)
        if known is None:
            known = _rule_has_vars(rule)
            self._rule_vars[key] = known
        return known


def _rule_has_vars(rule) -> bool:
    if isinstance(rule, A.RelRule):
        parts: list = [rule.head]
        conds = [c for c in (rule.guard, rule.body) if c is not None]
    else:
        parts = [rule.head, rule.result]
        conds = [rule.guard] if rule.guard is not None else []
    for t in parts:
        if not A.is_ground(t):
            return True
    for c in conds:
        if _free_names(c, include_anonymous=True) or _has_quantifier(c):
            return True
    return False


def _has_quantifier(c: A.Condition) -> bool:
    if isinstance(c, (A.ExistsCond, A.ForallCond, A.NOf)):
        return True
    if isinstance(c, A.Conj):
        return any(_has_quantifier(i) for i in c.items)
    if isinstance(c, (A.Negation, A.Once)):
        return _has_quantifier(c.body)
    return False


def _free_names(c: A.Condition, include_anonymous: bool = False) -> list[str]:
    """The named variables of a condition that are not bound by one of its
    quantifiers, left to right."""
    out: list[str] = []

    def term(t: A.Term, bound: frozenset) -> None:
        if isinstance(t, A.Var):
            if t.anonymous:
                if include_anonymous and "_" not in out:
                    out.append("_")
            elif t.name not in bound and t.name not in out:
                out.append(t.name)
            return
        if isinstance(t, A.Comprehension):
            term(t.elem, bound)
            cond(t.cond, bound)
            return
        for name in A.term_vars(t):
            if name not in bound and name not in out:
                out.append(name)
        if include_anonymous and _has_anonymous(t) and "_" not in out:
            out.append("_")

    def cond(x: A.Condition, bound: frozenset) -> None:
        if isinstance(x, A.Query):
            term(x.term, bound)
        elif isinstance(x, A.Comparison):
            term(x.left, bound)
            term(x.right, bound)
        elif isinstance(x, A.Conj):
            for i in x.items:
                cond(i, bound)
        elif isinstance(x, (A.Negation, A.Once)):
            cond(x.body, bound)
        elif isinstance(x, A.ExistsCond):
            cond(x.body, bound | set(x.vars))
        elif isinstance(x, A.ForallCond):
            cond(x.antecedent, bound | set(x.vars))
            cond(x.consequent, bound | set(x.vars))
        elif isinstance(x, A.NOf):
            term(x.count, bound)
            cond(x.body, bound | set(x.vars))
        elif isinstance(x, A.TypeTest):
            term(x.term, bound)

    cond(c, frozenset())
    return out


def _has_anonymous(t: A.Term) -> bool:
    if isinstance(t, A.Var):
        return t.anonymous
    if isinstance(t, A.Compound):
        return any(_has_anonymous(a) for a in t.args)
    if isinstance(t, (A.TupleTerm, A.SetTerm)):
        return any(_has_anonymous(a) for a in t.items)
    if isinstance(t, A.ListTerm):
        return any(_has_anonymous(a) for a in t.items) or (t.tail is not None and _has_anonymous(t.tail))
    if isinstance(t, A.BinOp):
        return _has_anonymous(t.left) or _has_anonymous(t.right)
    if isinstance(t, A.UnOp):
        return _has_anonymous(t.arg)
    return False


# ------------------------------------------------------------------ the machine


class _Context:
    """The state of one top-level query: its bindings (shared by every
    sub-query, so a committed sub-query's bindings stay), its step count and
    its nesting depth."""

    def __init__(self, solver: Solver, store: BeliefStore, b: Bindings):
        self.solver = solver
        self.program = solver.program
        self.store = store
        self.b = b
        self.steps = 0
        self.depth = 0
        self.fresh = itertools.count(1)
        self.uses = itertools.count(1)

    # ---- limits
    def tick(self, node) -> None:
        self.steps += 1
        if self.steps > self.solver.step_limit:
            raise RuntimeEvalError(
                f"the query did not finish within {self.solver.step_limit} steps: runaway recursion? "
                f"(it was solving {node_text(node)}{_where(node)})",
                getattr(node, "span", None),
            )

    def deeper(self, node) -> None:
        self.depth += 1
        if self.depth > self.solver.depth_limit:
            raise RuntimeEvalError(
                f"sub-queries (not, forall, once, function calls) nest more than {self.solver.depth_limit} deep: "
                f"runaway recursion through {node_text(node)}{_where(node)}?",
                getattr(node, "span", None),
            )

    # ---- running goals
    def run(self, cond: A.Condition) -> Iterator[None]:
        """Yield once per solution of ``cond`` (its bindings are in ``self.b``
        while the caller holds the solution)."""
        b = self.b
        start = b.mark()
        stack: list[tuple[int, Iterator]] = []
        goals: object = (cond, None)
        while True:
            if goals is _FAIL:
                goals = self._backtrack(stack)
                if goals is _FAIL:
                    b.undo(start)
                    return
                continue
            if goals is None:
                yield
                goals = _FAIL
                continue
            goal, rest = goals  # type: ignore[misc]
            self.tick(goal)
            out = self.expand(goal, rest)
            if isinstance(out, _Choice):
                stack.append((b.mark(), out.alternatives))
                goals = self._backtrack(stack)
            else:
                goals = out

    def _backtrack(self, stack: list) -> object:
        b = self.b
        while stack:
            mark, alternatives = stack[-1]
            b.undo(mark)
            nxt = next(alternatives, _FAIL)
            if nxt is not _FAIL:
                return nxt
            stack.pop()
        return _FAIL

    def first_sub(self, cond: A.Condition) -> bool:
        """Solve ``cond`` for its first solution, keeping its bindings."""
        self.deeper(cond)
        run = self.run(cond)
        try:
            return next(run, _FAIL) is not _FAIL
        finally:
            run.close()
            self.depth -= 1

    def each_sub(self, cond: A.Condition) -> Iterator[None]:
        self.deeper(cond)
        run = self.run(cond)
        try:
            yield from run
        finally:
            run.close()
            self.depth -= 1

    # ---- one goal
    def expand(self, g: A.Condition, rest):
        if isinstance(g, A.Conj):
            goals = rest
            for item in reversed(g.items):
                goals = (item, goals)
            return goals
        if isinstance(g, A.Query):
            return self.query(g, rest)
        if isinstance(g, A.Comparison):
            return self.compare(g, rest)
        if isinstance(g, A.Truth):
            return rest if g.value else _FAIL
        if isinstance(g, A.Negation):
            return self.negation(g, rest)
        if isinstance(g, A.ExistsCond):
            return (g.body, rest)
        if isinstance(g, A.ForallCond):
            return self.forall(g, rest)
        if isinstance(g, A.Once):
            return rest if self.first_sub(g.body) else _FAIL
        if isinstance(g, A.TypeTest):
            value = resolve(self.eval(g.term), self.b)
            if isinstance(value, A.Var):
                return _FAIL
            return rest if value_has_type(self.program, value, g.type) is None else _FAIL
        if isinstance(g, A.NOf):
            raise UnsupportedError("N of (a query that commits to N solutions)", g.span)
        if isinstance(g, A.OpaqueCondition):
            raise UnsupportedError(g.construct, g.span)
        raise UnsupportedError(f"the condition {node_text(g)}", getattr(g, "span", None))

    # ---- calls
    def query(self, g: A.Query, rest):
        b = self.b
        t = deref(g.term, b)
        if isinstance(t, A.Var):
            raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: a call of the unbound variable {display_term(t).name}", g.span)
        if isinstance(t, A.Apply):
            raise UnsupportedError("higher-order call", g.span, node_text(g))
        if not isinstance(t, (A.Compound, A.Atom)):
            raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: {node_text(t)} is not a condition", g.span)
        name, arity = A.call_key(t)
        args = tuple(self.eval(a) for a in A.head_args(t))
        program = self.program
        if name in program.percepts:
            return _Choice(self._percept_alternatives(name, arity, args, rest))
        rel = program.relations.get(name)
        if rel is not None:
            return _Choice(self._rule_alternatives(rel, args, rest, g))
        builtin = BUILTIN_RELATIONS.get((name, arity))
        if builtin is not None:
            return builtin(self, args, rest, g)
        if name == "task":
            raise UnsupportedError("task/2 (the relation of running TeleoR tasks)", g.span)
        if name in program.globals and arity == 1:
            raise UnsupportedError(
                f"the global value {name}", g.span, "globals change through QuLog actions, which the runtime does not run"
            )
        if name in program.functions:
            raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: {name} is a function, not a relation", g.span)
        raise UnsupportedError(
            f"the relation {name}/{arity}", g.span, "it is neither defined in the program nor a built-in the runtime knows"
        )

    def _percept_alternatives(self, name: str, arity: int, args: tuple, rest) -> Iterator:
        b = self.b
        mark = b.mark()
        for fact in self.store.facts(name, arity):
            if all(unify(a, f, b) for a, f in zip(args, fact.args)):
                yield rest
            b.undo(mark)

    def _rule_alternatives(self, rel: RelationInfo, args: tuple, rest, g) -> Iterator:
        b = self.b
        mark = b.mark()
        for rule in rel.rules:
            head_args = A.head_args(rule.head)
            if len(head_args) != len(args):
                continue
            guard, body = rule.guard, rule.body
            if self.solver.has_vars(rule):
                renamer = Renamer(str(next(self.uses)), self.fresh)
                head_args = tuple(renamer.term(h) for h in head_args)
                guard = None if guard is None else renamer.cond(guard)
                body = None if body is None else renamer.cond(body)
            if all(unify(a, h, b) for a, h in zip(args, head_args)):
                if guard is not None:
                    if self.first_sub(guard):
                        # committed: no later rule is tried (H :- C, !, B)
                        yield rest if body is None else (body, rest)
                        return
                else:
                    yield rest if body is None else (body, rest)
            b.undo(mark)

    # ---- negation and forall
    def _outer_unbound(self, conds: tuple, local: frozenset) -> list[str]:
        """The variables of ``conds`` that must be ground (every variable but
        the quantified ones and the underscore ones) and are not."""
        names: list[str] = []
        for c in conds:
            for name in _free_names(c):
                if name in local or name.startswith("_"):
                    continue
                value = resolve(A.Var(name), self.b)
                for unbound in A.term_vars(value):
                    shown = unbound.split("#", 1)[0]
                    if not unbound.startswith("_") and shown not in names:
                        names.append(shown)
        return names

    def negation(self, g: A.Negation, rest):
        unbound = self._outer_unbound((g.body,), frozenset())
        if unbound:
            raise RuntimeEvalError(
                f"{node_text(g)}{_where(g)}: negation as failure needs a ground goal, but "
                f"{_names(unbound)} {'is' if len(unbound) == 1 else 'are'} unbound when it is reached",
                g.span,
                "hint: bind the variable earlier in the condition, or make it local with `not exists X ...`",
            )
        b = self.b
        mark = b.mark()
        found = self.first_sub(g.body)
        b.undo(mark)
        return _FAIL if found else rest

    def forall(self, g: A.ForallCond, rest):
        unbound = self._outer_unbound((g.antecedent, g.consequent), frozenset(g.vars))
        if unbound:
            raise RuntimeEvalError(
                f"{node_text(g)}{_where(g)}: forall needs its other variables ground, but "
                f"{_names(unbound)} {'is' if len(unbound) == 1 else 'are'} unbound when it is reached",
                g.span,
            )
        b = self.b
        mark = b.mark()
        for _ in self.each_sub(g.antecedent):
            inner = b.mark()
            ok = self.first_sub(g.consequent)
            b.undo(inner)
            if not ok:
                b.undo(mark)
                return _FAIL
        b.undo(mark)
        return rest

    # ---- comparisons
    def compare(self, g: A.Comparison, rest):
        op = g.op
        b = self.b
        if op == "in":
            return self._member(g, rest)
        left = self.eval(g.left)
        right = self.eval(g.right)
        if op == "=":
            return rest if unify(left, right, b) else _FAIL
        if op == "\\=":
            mark = b.mark()
            unifiable = unify(left, right, b)
            b.undo(mark)
            return _FAIL if unifiable else rest
        if op == "==":
            return rest if term_key(resolve(left, b)) == term_key(resolve(right, b)) else _FAIL
        if op == "\\==":
            return _FAIL if term_key(resolve(left, b)) == term_key(resolve(right, b)) else rest
        if op == "=@":
            return rest if variant(left, right, b) else _FAIL
        if op in _NUMERIC_TESTS:
            x = self.number(left, g, g.left)
            y = self.number(right, g, g.right)
            return rest if _NUMERIC_TESTS[op](x.value, y.value) else _FAIL
        if op in _ORDER_TESTS:
            return rest if _ORDER_TESTS[op](order_key(left, b), order_key(right, b)) else _FAIL
        raise UnsupportedError(f"the comparison {op}", g.span)

    def _member(self, g: A.Comparison, rest):
        b = self.b
        element = self.eval(g.left)
        container = deref(self.eval(g.right), b)
        if isinstance(container, A.SetTerm):
            items = list(container.items)
        else:
            items, tail = list_parts(container, b)
            if tail is not None or not isinstance(container, A.ListTerm):
                shown = node_text(g.right)
                raise RuntimeEvalError(
                    f"{node_text(g)}{_where(g)}: `in` needs a list or a set, and {shown} is "
                    + ("unbound" if isinstance(container, A.Var) else "not a closed list")
                    + " when it is reached",
                    g.span,
                )

        def alternatives():
            mark = b.mark()
            for item in items:
                if unify(element, item, b):
                    yield rest
                b.undo(mark)

        return _Choice(alternatives())

    # ---- evaluation of expressions
    def number(self, value: A.Term, where, operand: A.Term) -> A.Num:
        value = deref(value, self.b)
        if isinstance(value, A.Num):
            return value
        if isinstance(value, A.Var):
            raise RuntimeEvalError(
                f"{node_text(where)}{_where(where)}: {node_text(operand)} is unbound when the arithmetic is reached", where.span
            )
        raise RuntimeEvalError(
            f"{node_text(where)}{_where(where)}: {print_term(display_term(resolve(value, self.b)))} is not a number", where.span
        )

    def eval(self, t: A.Term) -> A.Term:
        """Evaluate the function calls and arithmetic of ``t`` (QuLog
        expressions); data stays as it is, unbound variables included."""
        b = self.b
        t = deref(t, b)
        if isinstance(t, (A.Var, A.Atom, A.Num, A.Str)):
            return t
        if isinstance(t, A.Compound):
            fn = self.program.functions.get(t.functor)
            args = tuple(self.eval(a) for a in t.args)
            if fn is not None:
                return self.call_function(fn, args, t)
            builtin = BUILTIN_FUNCTIONS.get((t.functor, len(args)))
            if builtin is not None:
                return builtin(self, args, t)
            if t.functor in UNSUPPORTED_FUNCTIONS:
                raise UnsupportedError(f"the function {t.functor}", t.span, UNSUPPORTED_FUNCTIONS[t.functor])
            if all(x is y for x, y in zip(args, t.args)):
                return t
            return A.Compound(t.functor, args, span=t.span)
        if isinstance(t, A.ListTerm):
            items = tuple(self.eval(a) for a in t.items)
            tail = None if t.tail is None else self.eval(t.tail)
            if tail is t.tail and all(x is y for x, y in zip(items, t.items)):
                return t
            return A.ListTerm(items, tail, span=t.span)
        if isinstance(t, A.TupleTerm):
            return A.TupleTerm(tuple(self.eval(a) for a in t.items), span=t.span)
        if isinstance(t, A.SetTerm):
            return self.make_set([resolve(self.eval(a), b) for a in t.items], t)
        if isinstance(t, A.BinOp):
            return self.binop(t)
        if isinstance(t, A.UnOp):
            return self.unop(t)
        if isinstance(t, A.Comprehension):
            return self.comprehension(t)
        if isinstance(t, A.Apply):
            raise UnsupportedError("higher-order call", t.span, node_text(t))
        return t

    def make_set(self, items: list[A.Term], where) -> A.SetTerm:
        unique: dict = {}
        for item in items:
            unique.setdefault(term_key(item), item)
        ordered = sorted(unique.values(), key=lambda x: order_key(x, self.b))
        return A.SetTerm(tuple(ordered), span=getattr(where, "span", None))

    def call_function(self, info: FunctionInfo, args: tuple, call: A.Compound) -> A.Term:
        b = self.b
        self.tick(call)
        self.deeper(call)
        try:
            for rule in info.rules:
                head_args = A.head_args(rule.head)
                if len(head_args) != len(args):
                    continue
                guard, result = rule.guard, rule.result
                if self.solver.has_vars(rule):
                    renamer = Renamer(str(next(self.uses)), self.fresh)
                    head_args = tuple(renamer.term(h) for h in head_args)
                    guard = None if guard is None else renamer.cond(guard)
                    result = renamer.term(result)
                mark = b.mark()
                if all(unify(h, a, b) for h, a in zip(head_args, args)):
                    if guard is None or self.first_sub(guard):
                        return resolve(self.eval(result), b)
                b.undo(mark)
        finally:
            self.depth -= 1
        shown = print_term(display_term(A.Compound(call.functor, tuple(resolve(a, b) for a in args))))
        raise RuntimeEvalError(f"no rule of the function {info.name} applies to {shown}{_where(call)}", call.span)

    def binop(self, t: A.BinOp) -> A.Term:
        op = t.op
        b = self.b
        left = self.eval(t.left)
        right = self.eval(t.right)
        if op in _ARITHMETIC:
            x = self.number(left, t, t.left)
            y = self.number(right, t, t.right)
            return _ARITHMETIC[op](x, y, t)
        if op == "<>":
            items = proper_list(left, b)
            if items is None:
                raise RuntimeEvalError(f"{node_text(t)}{_where(t)}: the left side of <> is not a closed list", t.span)
            tail = deref(right, b)
            if not isinstance(tail, (A.ListTerm, A.Var)):
                raise RuntimeEvalError(f"{node_text(t)}{_where(t)}: the right side of <> is not a list", t.span)
            return make_list(items, None if (isinstance(tail, A.ListTerm) and not tail.items and tail.tail is None) else tail)
        if op == "++":
            x, y = deref(left, b), deref(right, b)
            if isinstance(x, A.Str) and isinstance(y, A.Str):
                return A.Str(x.value + y.value)
            raise RuntimeEvalError(f"{node_text(t)}{_where(t)}: ++ joins two strings", t.span)
        if op in ("union", "diff", "inter"):
            x, y = deref(left, b), deref(right, b)
            if not (isinstance(x, A.SetTerm) and isinstance(y, A.SetTerm)):
                raise RuntimeEvalError(f"{node_text(t)}{_where(t)}: {op} works on sets", t.span)
            ykeys = {term_key(i) for i in y.items}
            if op == "union":
                items = list(x.items) + list(y.items)
            elif op == "diff":
                items = [i for i in x.items if term_key(i) not in ykeys]
            else:
                items = [i for i in x.items if term_key(i) in ykeys]
            return self.make_set(items, t)
        raise UnsupportedError(f"the operator {op}", t.span)

    def unop(self, t: A.UnOp) -> A.Term:
        b = self.b
        if t.op == "$":
            raise UnsupportedError(
                f"the global value {node_text(t)}", t.span, "globals change through QuLog actions, which the runtime does not run"
            )
        arg = self.eval(t.arg)
        if t.op == "-":
            x = self.number(arg, t, t.arg)
            return num(-x.value, x.is_int)
        if t.op == "#":
            value = deref(arg, b)
            if isinstance(value, A.Str):
                return num(Fraction(len(value.value)), True)
            if isinstance(value, A.SetTerm):
                return num(Fraction(len(value.items)), True)
            items = proper_list(value, b)
            if items is None:
                raise RuntimeEvalError(f"{node_text(t)}{_where(t)}: # needs a closed list, a set or a string", t.span)
            return num(Fraction(len(items)), True)
        if t.op == "\\":
            x = self.number(arg, t, t.arg)
            _need_int(x, t)
            return num(Fraction(~int(x.value)), True)
        raise UnsupportedError(f"the operator {t.op}", t.span)

    def comprehension(self, t: A.Comprehension) -> A.Term:
        b = self.b
        mark = b.mark()
        results: list[A.Term] = []
        for _ in self.each_sub(t.cond):
            results.append(resolve(self.eval(t.elem), b))
        b.undo(mark)
        if t.kind == "set":
            return self.make_set(results, t)
        return A.ListTerm(tuple(results), None, span=t.span)


def _names(names: list[str]) -> str:
    return ", ".join(names)


# ------------------------------------------------------------------- arithmetic


def _need_int(x: A.Num, where) -> None:
    if not x.is_int or x.value.denominator != 1:
        raise RuntimeEvalError(f"{node_text(where)}{_where(where)}: {print_term(x)} is not an integer", where.span)


def _nonzero(y: A.Num, where) -> None:
    if y.value == 0:
        raise RuntimeEvalError(f"{node_text(where)}{_where(where)}: division by zero", where.span)


def _trunc_div(a: int, c: int) -> int:
    q = abs(a) // abs(c)
    return q if (a >= 0) == (c > 0) else -q


def _int_op(fn: Callable[[int, int], int], check_zero: bool = False):
    def apply(x: A.Num, y: A.Num, where) -> A.Num:
        _need_int(x, where)
        _need_int(y, where)
        if check_zero:
            _nonzero(y, where)
        return num(Fraction(fn(int(x.value), int(y.value))), True)

    return apply


def _power(x: A.Num, y: A.Num, where) -> A.Num:
    if y.value.denominator != 1:
        raise UnsupportedError("** with a fractional exponent", where.span, "the runtime computes with exact rationals")
    n = int(y.value)
    if x.value == 0 and n < 0:
        _nonzero(x, where)
    if abs(n) > 10_000:
        raise RuntimeEvalError(f"{node_text(where)}{_where(where)}: exponent {n} is too large", where.span)
    return num(x.value**n, x.is_int and y.is_int and n >= 0)


# a left shift past this many bits would allocate gigabytes (1 << 10**10); the
# run stops there with an error, and the encoder, which computes static
# arithmetic with these functions, says the same
MAX_SHIFT = 1_000_000


def _shift_op(left: bool):
    def apply(x: A.Num, y: A.Num, where) -> A.Num:
        _need_int(x, where)
        _need_int(y, where)
        if y.value < 0:
            raise RuntimeEvalError(f"{node_text(where)}{_where(where)}: a negative shift", where.span)
        a, c = int(x.value), int(y.value)
        if left and c > MAX_SHIFT:
            raise RuntimeEvalError(f"{node_text(where)}{_where(where)}: a left shift by {c} bits is too large "
                                   f"(at most {MAX_SHIFT:,})", where.span)
        return num(Fraction(a << c if left else a >> c), True)

    return apply


def _divide(x: A.Num, y: A.Num, where) -> A.Num:
    _nonzero(y, where)
    return num(x.value / y.value, False)


_ARITHMETIC: dict[str, Callable[[A.Num, A.Num, object], A.Num]] = {
    "+": lambda x, y, w: num(x.value + y.value, x.is_int and y.is_int),
    "-": lambda x, y, w: num(x.value - y.value, x.is_int and y.is_int),
    "*": lambda x, y, w: num(x.value * y.value, x.is_int and y.is_int),
    "/": _divide,
    "//": _int_op(_trunc_div, check_zero=True),
    "mod": _int_op(lambda a, c: a % c, check_zero=True),  # floored: the sign of the divisor
    "rem": _int_op(lambda a, c: a - c * _trunc_div(a, c), check_zero=True),
    "**": _power,
    ">>": _shift_op(False),
    "<<": _shift_op(True),
    "/\\": _int_op(lambda a, c: a & c),
    "\\/": _int_op(lambda a, c: a | c),
}

_NUMERIC_TESTS = {
    "<": lambda x, y: x < y,
    ">": lambda x, y: x > y,
    "=<": lambda x, y: x <= y,
    ">=": lambda x, y: x >= y,
    "=:=": lambda x, y: x == y,
    "=\\=": lambda x, y: x != y,
}

_ORDER_TESTS = {
    "@<": lambda x, y: x < y,
    "@>": lambda x, y: x > y,
    "@=<": lambda x, y: x <= y,
    "@>=": lambda x, y: x >= y,
}


def _round_half_away(v: Fraction) -> int:
    floor = math.floor(v)
    frac = v - floor
    if frac > Fraction(1, 2) or (frac == Fraction(1, 2) and v > 0):
        return floor + 1
    return floor


def _unary_number(fn: Callable[[A.Num], A.Num]):
    def apply(ctx: _Context, args: tuple, call: A.Compound) -> A.Term:
        return fn(ctx.number(args[0], call, call.args[0]))

    return apply


BUILTIN_FUNCTIONS: dict[tuple[str, int], Callable[[_Context, tuple, A.Compound], A.Term]] = {
    ("abs", 1): _unary_number(lambda x: num(abs(x.value), x.is_int)),
    ("floor", 1): _unary_number(lambda x: num(Fraction(math.floor(x.value)), True)),
    ("ceiling", 1): _unary_number(lambda x: num(Fraction(math.ceil(x.value)), True)),
    ("round", 1): _unary_number(lambda x: num(Fraction(_round_half_away(x.value)), True)),
}

if set(BUILTIN_FUNCTIONS) != COMPUTED_FUNCTIONS:
    raise InternalError("the runtime's arithmetic functions are not lang.arithmetic.COMPUTED_FUNCTIONS")


# ----------------------------------------------------------- built-in relations


def _proper(ctx: _Context, t: A.Term) -> Optional[list[A.Term]]:
    return proper_list(t, ctx.b)


def _append(ctx: _Context, args: tuple, rest, g):
    """append(X, Y, Z): Z is X followed by Y (Prolog's append/3)."""
    b = ctx.b
    x, y, z = args
    xs = _proper(ctx, x)
    if xs is not None:
        return rest if unify(z, make_list(xs, y), b) else _FAIL
    zs = _proper(ctx, z)
    if zs is None:
        raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: append needs its first or its third argument to be a closed list", g.span)

    def alternatives():
        mark = b.mark()
        for k in range(len(zs) + 1):
            if unify(x, A.ListTerm(tuple(zs[:k]), None), b) and unify(y, A.ListTerm(tuple(zs[k:]), None), b):
                yield rest
            b.undo(mark)

    return _Choice(alternatives())


def _reverse(ctx: _Context, args: tuple, rest, g):
    """reverse(X, Y): Y is X reversed."""
    b = ctx.b
    x, y = args
    xs = _proper(ctx, x)
    if xs is not None:
        return rest if unify(y, A.ListTerm(tuple(reversed(xs)), None), b) else _FAIL
    ys = _proper(ctx, y)
    if ys is not None:
        return rest if unify(x, A.ListTerm(tuple(reversed(ys)), None), b) else _FAIL
    raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: reverse needs a closed list", g.span)


def _type_arg(ctx: _Context, t: A.Term, g) -> A.TypeExpr:
    ty = type_from_term(resolve(t, ctx.b))
    if ty is None:
        raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: {node_text(t)} is not a type", g.span)
    return ty


def _type_test(ctx: _Context, args: tuple, rest, g):
    """type(T, Ty): T is (ground and) a value of type Ty."""
    value = resolve(args[0], ctx.b)
    ty = _type_arg(ctx, args[1], g)
    if not A.is_ground(value):
        return _FAIL
    return rest if value_has_type(ctx.program, value, ty) is None else _FAIL


def _isa(ctx: _Context, args: tuple, rest, g):
    """isa(T, Ty): T is a value of type Ty; an unbound T ranges over the values
    of a finite type in declaration order."""
    b = ctx.b
    value = deref(args[0], b)
    ty = _type_arg(ctx, args[1], g)
    if not isinstance(value, A.Var):
        value = resolve(value, b)
        if not A.is_ground(value):
            raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: isa needs a ground term or an unbound variable", g.span)
        return rest if value_has_type(ctx.program, value, ty) is None else _FAIL
    values = values_of_type(ctx.program, ty)
    if values is None:
        raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: isa cannot enumerate the values of {node_text(args[1])}", g.span)

    def alternatives():
        mark = b.mark()
        for v in values:
            if unify(value, v, b):
                yield rest
            b.undo(mark)

    return _Choice(alternatives())


def _member(ctx: _Context, args: tuple, rest, g):
    """member(X, L): X in L, in the list's order."""
    b = ctx.b
    items = _proper(ctx, args[1])
    if items is None:
        raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: member needs a closed list", g.span)

    def alternatives():
        mark = b.mark()
        for item in items:
            if unify(args[0], item, b):
                yield rest
            b.undo(mark)

    return _Choice(alternatives())


def _length(ctx: _Context, args: tuple, rest, g):
    """length(L, N): N is the number of elements of the closed list L."""
    items = _proper(ctx, args[0])
    if items is None:
        raise RuntimeEvalError(f"{node_text(g)}{_where(g)}: length needs a closed list", g.span)
    return rest if unify(args[1], num(Fraction(len(items)), True), ctx.b) else _FAIL


BUILTIN_RELATIONS: dict[tuple[str, int], Callable] = {
    ("append", 3): _append,
    ("member", 2): _member,
    ("length", 2): _length,
    ("reverse", 2): _reverse,
    ("type", 2): _type_test,
    ("isa", 2): _isa,
}

__all__ = ["Solver", "DEFAULT_STEP_LIMIT", "DEFAULT_DEPTH_LIMIT", "BUILTIN_RELATIONS", "BUILTIN_FUNCTIONS", "node_text"]
