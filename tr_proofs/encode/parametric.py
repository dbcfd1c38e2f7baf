"""Guards of a procedure whose parameters are symbolic (trusted).

A call instance of the obligations has ground arguments: ``makeTower([2, 5,
9, 6])``.  Here a procedure's parameters are *symbolic values*: a scalar of a
finite type is one Z3 constant, and a ``list(T)`` parameter is, for each length
k = 0 … N, the list ``[x_0, …, x_(k-1)]`` of Z3 constants of type T.  The
list's structure (its length) is concrete and its items are symbolic, so the
guard evaluator of :mod:`tr_proofs.encode.symbolic` applies as it stands to
patterns (``Blocks = [B1, B2, ..Rest]`` binds B1, B2 to items and Rest to a
shorter list of items), to percept queries (``on(B1, B2)`` is the
disjunction of the facts whose arguments equal the items) and to relation
calls (``stack([B2, ..Rest])`` unfolds the relation's rules).  What the base
evaluator does not allow, and :class:`ListEvaluator` adds, is a list *value*
built from symbolic items (``[Block2, ..Blocks]`` in a rule body); equality of
such lists is item by item.  Where the first solution of a sub-query would
decide a binding that holds a symbolic list, it is not encoded.

Exactness: the runtime evaluates the guard against one ground list; for each
assignment of values to the x_i (meeting their type), the constraints here are
those the base evaluator builds for that ground list, because every step the
base evaluator takes on a list (unify a pattern with it, pass it to a
relation, compare it) depends only on its length and is applied item by item.
tests/encode/test_parametric_guards.py checks the two against each other on
random lists and belief stores.

Not encoded (``UnsupportedError``): a parameter of an infinite or
unstructured type (num, term, a list of lists), an open enumeration among the
percepts' argument types (its unnamed values would need the surveys of a
whole theory encoding), a percept with a num or int argument (fact slots
bound the store), rules with ``while``, ``commit_while``, ``or_while`` or
``min_time`` (the active rule then depends on the previous step), actions
with expressions or timed sequences.
"""

from __future__ import annotations

from dataclasses import dataclass
import itertools

import z3

from ..diagnostics import UnsupportedError
from ..lang import ast as A
from ..lang.printer import print_term, print_type
from ..program.model import Program
from .sorts import Sorts
from .symbolic import (FALSE, Bindings, Evaluator, PerceptSource, Sol, SVal, ZVal, condition_vars, conj, disj, is_false, neg,
                       terms_equal)


def has_symbolic(v) -> bool:
    """The value holds a Z3 constant somewhere (a symbolic value or item)."""
    if isinstance(v, ZVal):
        return True
    if isinstance(v, A.ListTerm):
        return any(has_symbolic(x) for x in v.items) or (v.tail is not None and has_symbolic(v.tail))
    if isinstance(v, A.Compound):
        return any(has_symbolic(x) for x in v.args)
    if isinstance(v, A.TupleTerm):
        return any(has_symbolic(x) for x in v.items)
    return False


class ListEvaluator(Evaluator):
    """The guard evaluator, with lists of symbolic items as values."""

    def _eval(self, t, ps, b, depth, *, allow_unbound):
        if isinstance(t, A.ListTerm):
            parts = list(t.items) + ([t.tail] if t.tail is not None else [])
            n = len(t.items)
            out = []
            for c, vals, b1 in self._eval_args(parts, ps, b, depth, allow_unbound=allow_unbound):
                if any(v is None for v in vals):
                    out.append((c, None, b1))
                    continue
                if t.tail is None:
                    out.append((c, A.ListTerm(tuple(vals)), b1))
                    continue
                tail = vals[n]
                if isinstance(tail, A.ListTerm):
                    out.append((c, A.ListTerm(tuple(vals[:n]) + tail.items, tail.tail), b1))
                elif isinstance(tail, ZVal):
                    raise UnsupportedError("a list whose tail is a symbolic value", t.span)
                else:
                    out.append((c, A.ListTerm(tuple(vals[:n]), tail), b1))
            return out
        return super()._eval(t, ps, b, depth, allow_unbound=allow_unbound)

    def _equal(self, a: SVal, b: SVal) -> z3.BoolRef:
        if has_symbolic(a) or has_symbolic(b):
            return self.value_equal(a, b)
        return super()._equal(a, b)

    def value_equal(self, a: SVal, b: SVal) -> z3.BoolRef:
        """Z3's condition for two values (with symbolic items) to be equal by
        the runtime's ``same_value``: structure by structure, item by item."""
        if isinstance(a, ZVal) or isinstance(b, ZVal):
            other = b if isinstance(a, ZVal) else a
            if isinstance(other, (A.ListTerm, A.Compound, A.TupleTerm)) and not (isinstance(other, A.Compound) and not other.args):
                return FALSE  # a scalar of a finite type is never a structure
            return self._zequal(a, b)
        if isinstance(a, A.ListTerm) and isinstance(b, A.ListTerm):
            if a.tail is not None or b.tail is not None:
                raise UnsupportedError("comparing partial lists", None)
            if len(a.items) != len(b.items):
                return FALSE
            return conj(*[self.value_equal(x, y) for x, y in zip(a.items, b.items)])
        if isinstance(a, A.Compound) and isinstance(b, A.Compound) and a.args and b.args:
            if a.functor != b.functor or len(a.args) != len(b.args):
                return FALSE
            return conj(*[self.value_equal(x, y) for x, y in zip(a.args, b.args)])
        if isinstance(a, A.TupleTerm) and isinstance(b, A.TupleTerm):
            if len(a.items) != len(b.items):
                return FALSE
            return conj(*[self.value_equal(x, y) for x, y in zip(a.items, b.items)])
        if has_symbolic(a) or has_symbolic(b):
            return FALSE  # a structure with symbolic items against an atom or another kind
        return z3.BoolVal(terms_equal(a, b))

    def _percept(self, name, args, ps, b, depth, span):
        alts = self._eval_args(args, ps, b, depth, allow_unbound=True)
        for _c, vals, _b in alts:
            if any(has_symbolic(v) and not isinstance(v, ZVal) for v in vals):
                raise UnsupportedError(f"the percept {name} queried with a structure of symbolic values", span)
        if all(v is not None or (isinstance(a, A.Var) and a.anonymous)
               for _c, vals, _b in alts for a, v in zip(args, vals)):
            # nothing to bind: the query holds where one of the facts that
            # agree with the bound arguments is present (the percept source
            # states that agreement in each fact's constraint, as the
            # unification of the base evaluator would)
            out = []
            for c0, vals, b1 in alts:
                c = conj(c0, disj(c1 for c1, _fact in ps.query(name, tuple(vals), span)))
                if not is_false(c):
                    out.append(Sol(c, b1))
            return merge(out)
        return merge(super()._percept(name, args, ps, b, depth, span))

    def _relation(self, name, args, ps, b, depth, span):
        return merge(super()._relation(name, args, ps, b, depth, span))

    # values computed statically (comparisons, operators, built-in functions)
    # are the runtime's own functions on ground terms: a structure holding a
    # symbolic item is not one of them
    def _relop(self, op, lv, rv, span):
        _refuse_structures((lv, rv), f"the comparison {op}", span)
        return super()._relop(op, lv, rv, span)

    def _apply_op(self, t, lv, rv):
        _refuse_structures((lv, rv), f"the operator {t.op}", t.span)
        return super()._apply_op(t, lv, rv)

    def _by_the_runtime(self, compute, values, where):
        _refuse_structures(values, "a function", getattr(where, "span", None))
        return super()._by_the_runtime(compute, values, where)

    def _first_solution(self, sols, used, what, span, cond=None, ps=None):
        for s in sols:
            if any(has_symbolic(s.bindings.get(n)) and not isinstance(s.bindings.get(n), ZVal) for n in used):
                raise UnsupportedError(what + " whose first solution binds a list of symbolic values", span)
        return super()._first_solution(sols, used, what, span, cond, ps)


def same_syntax(x, y) -> bool:
    """The two values are the same term (Z3 constants compared as terms): a
    sufficient condition for equal values, never a necessary one."""
    if isinstance(x, ZVal) or isinstance(y, ZVal):
        return isinstance(x, ZVal) and isinstance(y, ZVal) and x == y
    if isinstance(x, A.ListTerm) and isinstance(y, A.ListTerm):
        return (len(x.items) == len(y.items) and all(same_syntax(a, c) for a, c in zip(x.items, y.items))
                and ((x.tail is None and y.tail is None) or (x.tail is not None and y.tail is not None and same_syntax(x.tail, y.tail))))
    if isinstance(x, A.Compound) and isinstance(y, A.Compound):
        return x.functor == y.functor and len(x.args) == len(y.args) and all(same_syntax(a, c) for a, c in zip(x.args, y.args))
    if isinstance(x, A.TupleTerm) and isinstance(y, A.TupleTerm):
        return len(x.items) == len(y.items) and all(same_syntax(a, c) for a, c in zip(x.items, y.items))
    if has_symbolic(x) or has_symbolic(y):
        return False
    return type(x) is type(y) and x == y


def merge(sols: list[Sol]) -> list[Sol]:
    """Solutions with the same bindings as one (the disjunction of their
    constraints), where that keeps the runtime's first solution: the stores
    where some solution exists, and what every later step computes from the
    bindings, are unchanged.  (Without it, ``on(B1, B2)`` with symbolic B1, B2
    is one solution per fact, and a relation over a list multiplies them level
    by level.)

    Order.  A solution merged into an earlier one takes its place, so the
    solutions between the two would come after it.  ``_first_solution`` reads
    the list's order only where no solution uses a percept fact (Prolog order;
    ``once r(L, X)`` over rules giving ta, tb, ta has tb first where the first
    rule fails and the second holds).  So a solution is merged into the one
    just before it (adjacent: their places are one stretch, which has the same
    first solution whichever of the two comes first), or into an earlier one
    when both use percept facts: a list holding a solution with facts is never
    read in Prolog order (every solution built from it keeps its facts), and
    its first solution is decided by other means (equal bindings, pairwise
    exclusive constraints, both exact for a merged list) or not encoded.  The
    merged solution keeps the facts of both (a merged solution is then never
    taken for a one-fact solution ranked by arrival)."""
    out: list[Sol] = []
    for s in sols:
        k = None
        if out and _same_bindings(out[-1], s):
            k = len(out) - 1
        elif s.support:
            k = next((i for i, o in enumerate(out) if o.support and _same_bindings(o, s)), None)
        if k is None:
            out.append(s)
        else:
            o = out[k]
            out[k] = Sol(disj([o.constraint, s.constraint]), o.bindings, o.support + s.support)
    return out


def _same_bindings(o: Sol, s: Sol) -> bool:
    return o.bindings.keys() == s.bindings.keys() and all(same_syntax(o.bindings[n], s.bindings[n]) for n in o.bindings)


def list_item_type(program: Program, proc_name: str) -> "str | None":
    """The item type of the procedure's list parameter, if it has one."""
    info = program.procedures.get(proc_name)
    if info is None or info.sig is None:
        return None
    for param in info.sig.params:
        t = _param_type(param)
        if isinstance(t, A.TypeName) and t.name == "list" and len(t.args) == 1 and isinstance(t.args[0], A.TypeName):
            return t.args[0].name
    return None


def _refuse_structures(values, what: str, span) -> None:
    if any(has_symbolic(v) and not isinstance(v, ZVal) for v in values):
        raise UnsupportedError(f"{what} on a list or structure of symbolic values", span,
                               "the runtime computes it on ground terms; with a symbolic list parameter it is not encoded")


@dataclass
class SymbolicCall:
    """One shape of a call with symbolic parameters: ``params`` (name →
    value), the lengths of its list parameters, and the range constraints of
    its Z3 constants."""

    call: A.Term
    params: Bindings
    lengths: tuple[int, ...]
    constraints: list[z3.BoolRef]
    constants: list[tuple[z3.ExprRef, str]]


def _param_type(p: A.Param):
    t = p.type.type if isinstance(p.type, A.ModedType) else p.type
    return t


def symbolic_calls(program: Program, sorts: Sorts, proc_name: str, max_length: int) -> list[SymbolicCall]:
    """Every shape of a call of ``proc_name``: its list parameters of each
    length 0 … ``max_length`` (with fresh Z3 items of the list's item type),
    its scalar parameters one Z3 constant each."""
    info = program.procedures.get(proc_name)
    if info is None or info.definition is None:
        raise UnsupportedError(f"{proc_name}: not a procedure with rules", None)
    proc = info.definition
    if info.sig is None:
        raise UnsupportedError(f"{proc_name}: a procedure without a declared signature (its parameter types)", proc.span)
    names = []
    for p in proc.params:
        if not isinstance(p, A.Var) or p.anonymous or p.name in names:
            raise UnsupportedError(f"the parameter {print_term(p)} of {proc_name}: only distinct variables are encoded", proc.span)
        names.append(p.name)
    kinds = []  # (name, "list"|"scalar", item type name)
    for name, param in zip(names, info.sig.params):
        t = _param_type(param)
        if isinstance(t, A.TypeName) and t.name == "list" and len(t.args) == 1 and isinstance(t.args[0], A.TypeName) and not t.args[0].args:
            item = t.args[0].name
            kinds.append((name, "list", item))
        elif isinstance(t, A.TypeName) and not t.args:
            kinds.append((name, "scalar", t.name))
        else:
            raise UnsupportedError(f"the parameter {name} of {proc_name} (type {print_type(t)})",
                                   info.sig.span)
    for name, kind, tname in kinds:
        ti = sorts.info(tname)
        if not ti.finite or ti.open:
            raise UnsupportedError(f"the parameter {name} of {proc_name}: values of type {tname} "
                                   "(only closed finite types are encoded symbolically)", info.sig.span)
    list_params = [k for k in kinds if k[1] == "list"]
    if len(list_params) > 1:
        raise UnsupportedError(f"{proc_name} with more than one list parameter", info.sig.span)
    lengths = range(max_length + 1) if list_params else [None]
    out = []
    for n in lengths:
        params: Bindings = {}
        cons: list[z3.BoolRef] = []
        consts: list[tuple[z3.ExprRef, str]] = []
        for name, kind, tname in kinds:
            ti = sorts.info(tname)

            def fresh(label):
                x = z3.Const(label, ti.sort)
                rc = sorts.range_constraint(x, tname)
                if rc is not None:
                    cons.append(rc)
                consts.append((x, tname))
                return ZVal(x, ti.name)

            if kind == "list":
                params[name] = A.ListTerm(tuple(fresh(f"{name}[{i}]#{n}") for i in range(n)))
            else:
                params[name] = fresh(f"{name}#{n if n is not None else ''}")
        call = A.Compound(proc_name, tuple(params[nm] for nm in names)) if names else A.Atom(proc_name)
        out.append(SymbolicCall(call, params, (n,) if n is not None else (), cons, consts))
    return out


class FunctionPercepts(PerceptSource):
    """A symbolic belief store with one Z3 predicate per percept:
    ``on@0(x, y)`` holds exactly when the fact ``on(x, y)`` is in the store.
    Every percept's argument types are closed finite types and the arguments
    are kept in them (percept arguments are values of the percept's types;
    a query's symbolic arguments are range-constrained), so the predicates'
    values on the types' values are exactly the sets of facts a store may
    hold: the same store space as one Boolean per instance
    (:class:`~tr_proofs.encode.percepts.StatePercepts`), with a query on
    symbolic arguments one application instead of one disjunct per fact."""

    def __init__(self, program: Program, sorts: Sorts, index: int):
        self.program = program
        self.sorts = sorts
        self.index = index
        self.preds: dict[str, tuple[z3.FuncDeclRef, tuple[str, ...]]] = {}
        for name, info in program.percepts.items():
            types = []
            for p in info.sig.params:
                t = _param_type(p)
                if not (isinstance(t, A.TypeName) and not t.args):
                    raise UnsupportedError(f"the percept {name}/{info.arity} with an argument of type {print_type(t)}, "
                                           "in a guard with symbolic parameters", info.sig.span)
                ti = sorts.info(t.name)
                if not ti.finite or ti.open:
                    raise UnsupportedError(f"the percept {name}/{info.arity} over {t.name} (not a closed finite type), "
                                           "in a guard with symbolic parameters", info.sig.span)
                types.append(t.name)
            decl = z3.Function(f"{name}@{index}", *[sorts.info(t).sort for t in types], z3.BoolSort())
            self.preds[name] = (decl, tuple(types))

    def query(self, name, args, span):
        if name not in self.preds:
            raise UnsupportedError(f"the percept {name}", span)
        decl, types = self.preds[name]
        choices = []
        for a, t in zip(args, types):
            ti = self.sorts.info(t)
            if a is None:
                choices.append([(self.sorts.const(v, t), v, None) for v in ti.values])
            elif isinstance(a, ZVal):
                if a.expr.sort() != ti.sort:
                    raise UnsupportedError(f"a value of type {a.type} as an argument of {name} of type {t}", span)
                # a value outside the argument's type is in no fact
                in_type = self.sorts.range_constraint(a.expr, t)
                choices.append([(a.expr, a, in_type)])
            elif any(terms_equal(a, v) for v in ti.values):
                v = next(v for v in ti.values if terms_equal(a, v))
                choices.append([(self.sorts.const(v, t), v, None)])
            else:
                self.sorts.require_value(a, t, span)
                return []  # not a value of the type: no fact has it
        out = []
        for combo in itertools.product(*choices):
            fact = decl(*[e for e, _v, _r in combo]) if combo else decl()
            out.append((conj(*[r for _e, _v, r in combo if r is not None], fact), tuple(v for _e, v, _r in combo)))
        return out

    def decode(self, model: z3.ModelRef) -> list[A.Term]:
        """The facts of the store in ``model`` (over the types' values)."""
        facts = []
        for name, (decl, types) in self.preds.items():
            domains = [self.sorts.info(t).values for t in types]
            for combo in itertools.product(*domains):
                e = decl(*[self.sorts.const(v, t) for v, t in zip(combo, types)]) if combo else decl()
                if z3.is_true(model.eval(e, model_completion=True)):
                    facts.append(A.Compound(name, tuple(combo)))
        return facts


def percept_stores(program: Program, sorts: Sorts, count: int) -> list[FunctionPercepts]:
    """``count`` independent symbolic belief stores (every fact free)."""
    return [FunctionPercepts(program, sorts, i) for i in range(count)]


def instantiate(t: A.Term, b: Bindings, span) -> SVal:
    """An action term with the guard's bindings put in (values may hold Z3
    constants); an unbound variable or an expression is not encoded."""
    if isinstance(t, A.Var):
        if t.anonymous or t.name not in b:
            raise UnsupportedError(f"the unbound variable {t.name} in an action", span)
        return b[t.name]
    if isinstance(t, (A.Atom, A.Num, A.Str)):
        return t
    if isinstance(t, A.Compound):
        return A.Compound(t.functor, tuple(instantiate(a, b, span) for a in t.args))
    if isinstance(t, A.ListTerm):
        items = tuple(instantiate(a, b, span) for a in t.items)
        if t.tail is None:
            return A.ListTerm(items)
        tail = instantiate(t.tail, b, span)
        if not isinstance(tail, A.ListTerm):
            raise UnsupportedError("an action argument whose list tail is not a list", span)
        return A.ListTerm(items + tail.items, tail.tail)
    raise UnsupportedError(f"the term {print_term(t)} in an action with symbolic parameters", span)


def refuse_unmodelled(proc: A.Procedure) -> None:
    """Rules whose choice depends on the step before, or timers: not encoded."""
    for i, r in enumerate(proc.rules, start=1):
        if r.while_kind is not None or r.min_time is not None:
            raise UnsupportedError(f"rule {i} of {proc.name}: {r.while_kind or 'min_time'} with symbolic parameters",
                                   r.span, "the active rule then depends on the step before")


def goal_of(ev: ListEvaluator, program: Program, call: SVal, ps, span) -> tuple[z3.BoolRef, A.Condition]:
    """``bel g1`` of the called procedure (the guard of its first rule) for
    the call ``call`` (a procedure call with symbolic values), in store
    ``ps``; and the guard itself."""
    if not isinstance(call, (A.Compound, A.Atom)):
        raise UnsupportedError("an action that is not a call", span)
    name = call.functor if isinstance(call, A.Compound) else call.name
    args = call.args if isinstance(call, A.Compound) else ()
    info = program.procedures.get(name)
    if info is None or info.definition is None or not info.definition.rules:
        raise UnsupportedError(f"{name}: not a procedure with rules", span)
    callee = info.definition
    if len(callee.params) != len(args):
        raise UnsupportedError(f"{name} called with {len(args)} arguments", span)
    b: Bindings = {}
    for p, a in zip(callee.params, args):
        if not isinstance(p, A.Var) or p.anonymous or p.name in b:
            raise UnsupportedError(f"the parameter {print_term(p)} of {name}: only distinct variables are encoded", callee.span)
        b[p.name] = a
    first = callee.rules[0]
    return ev.holds(first.guard, ps, b), first.guard


__all__ = ["FALSE", "Sorts", "terms_equal", "has_symbolic", "condition_vars", "ZVal", "conj", "disj", "neg", "list_item_type", "ListEvaluator", "SymbolicCall", "symbolic_calls", "percept_stores", "instantiate", "goal_of",
           "refuse_unmodelled"]
