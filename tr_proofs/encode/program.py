"""The program side of the encoding: reachable call instances and their rules.

From the task call, every ground call instance the program can reach is found
statically: a rule's procedure-call action is instantiated with the call's
arguments and, where it uses variables the guard binds, with every value those
variables can take (the guard is surveyed over all possible belief stores).
Each instance's rules are instantiated with its arguments; for each rule the
possible *outcomes* (distinct action tuples, with the guard solutions that
produce them) are what the Action formula chooses among.
"""

from __future__ import annotations

from dataclasses import field, fields, is_dataclass, replace
from typing import Iterator, Optional

import z3

from ..diagnostics import InternalError, Span, UnsupportedError
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..program.model import Program, ProcedureInfo
from ..lang.printer import print_term
from .symbolic import TRUE, Evaluator, PerceptSource, Sol, SVal, ZVal, is_builtin_function, terms_equal

MAX_INSTANCES = 400


@dataclass(frozen=True)
class CallInstance:
    """A ground call of a TeleoR procedure, e.g. ``approach_until(near, bottle, 4.5, 0.5)``."""

    call: A.Term
    proc: ProcedureInfo
    bindings: tuple[tuple[str, A.Term], ...]  # parameter -> argument

    @property
    def key(self) -> str:
        """The instance's identity: its call by value (:func:`value_key`), so
        that ``approach_until(close, bottle, 3, 1)`` and ``... 3.0, 1.0)`` are
        one instance, as the runtime compares calls."""
        return value_key(self.call)

    @property
    def text(self) -> str:
        """The call as written (by the first rule that reaches it), for users."""
        return print_term(self.call)

    @property
    def rules(self) -> tuple[A.TelRule, ...]:
        return self.proc.rules

    def params(self) -> dict[str, A.Term]:
        return dict(self.bindings)


@dataclass
class RuleOutcome:
    """One possible action of a rule: its items after the guard's bindings."""

    items: tuple[A.Term | "SymbolicItem", ...]
    child: Optional[CallInstance] = None
    is_call: bool = False


@dataclass(frozen=True)
class SymbolicItem:
    """A primitive action whose arguments include values from percept slots."""

    functor: str
    args: tuple[SVal, ...]


def value_key(term: A.Term) -> str:
    """A text that two ground terms share exactly when they are equal by value
    (the runtime's ``same_value``: 3 = 3.0, ``beep`` = ``beep()``): the term
    printed with every number in one normal form, and with a 0-ary call always
    written ``name()`` at the top and ``name`` inside.  It keys call instances,
    their ``do`` and ``active`` symbols and outcomes; users see the term as
    written (:attr:`CallInstance.text`).

    >>> value_key(A.Compound("f", (A.Num.of("3.0"), A.Compound("a", ()))))
    'f(3, a)'
    """
    if isinstance(term, (A.Atom, A.Compound)) and not A.head_args(term):
        return print_term(A.Compound(A.head_name(term), ()))
    return print_term(_normal(term))


def _normal(t: A.Term) -> A.Term:
    if isinstance(t, A.Num):
        return A.Num(t.value, t.value.denominator == 1, "")
    if isinstance(t, A.Compound):
        if not t.args:
            return A.Atom(t.functor)
        return A.Compound(t.functor, tuple(_normal(a) for a in t.args))
    if isinstance(t, A.ListTerm):
        return A.ListTerm(tuple(_normal(a) for a in t.items), None if t.tail is None else _normal(t.tail), t.bar)
    if isinstance(t, A.TupleTerm):
        return A.TupleTerm(tuple(_normal(a) for a in t.items))
    if isinstance(t, (A.Atom, A.Str)):
        return t
    raise UnsupportedError(f"the term {print_term(t)} as (part of) a call instance", t.span,
                           "call instances are compared by value: numbers, atoms, strings, compounds, lists and tuples")


def same_instance(program: Program, inst: CallInstance, call: A.Term, span: Optional[Span]) -> CallInstance:
    """``inst``, reached again by ``call``, a call of the same value (same
    :func:`value_key`).  The runtime treats the two as one call (``active``,
    ``do`` and the history of commit_while compare by value), but it evaluates
    the rules with the arguments as spelt, and an int and a num of one value
    differ there (``3.0 rem 2`` is an error, ``3 rem 2`` is 1; type tests).
    The instance keeps its first spelling, which is exact only when every
    parameter spelt differently is used where only its value counts: a direct
    argument of a percept query or of an action, or an operand of ``<``, ``>``,
    ``=<``, ``>=``.  Anything else is not encoded."""
    if call == inst.call:
        return inst
    new = dict(zip((p.name for p in inst.proc.definition.params if isinstance(p, A.Var)), A.head_args(call)))
    differ = {name for name, value in inst.bindings if name in new and new[name] != value}
    for rule in inst.rules:
        where = _spelling_matters(program, rule, differ)
        if where is not None:
            raise UnsupportedError(f"the call {print_term(call)}, reached also as {inst.text}: one value spelt as an int and as a num",
                                   where or span, f"the rules of {A.head_name(call)} use the parameter there in a way "
                                   "that may depend on the spelling (arithmetic, a type test, a relation, a binding)")
    return inst


_ORDER = ("<", ">", "=<", ">=")


def _spelling_matters(program: Program, rule: A.TelRule, names: set[str]) -> Optional[Span]:
    """A span (or the rule's) where a parameter in ``names`` is used other than
    by value (see :func:`same_instance`); None when there is no such use."""
    if not names:
        return None
    conds = [rule.guard] + ([rule.while_cond] if rule.while_cond is not None else [])
    for c in conds:
        for node in _conditions(c):
            if isinstance(node, A.Query):
                t = node.term
                ok = isinstance(t, A.Compound) and t.functor in program.percepts
                args = t.args if ok else (t,)
            elif isinstance(node, A.Comparison):
                ok = node.op in _ORDER
                args = (node.left, node.right)
            elif isinstance(node, (A.Conj, A.Truth)):
                continue
            else:
                ok, args = False, (node,)
            for a in args:
                if not (ok and isinstance(a, A.Var)) and _uses(a, names):
                    return getattr(node, "span", None) or rule.span
    if rule.min_time is not None and _uses(rule.min_time, names):
        return rule.span
    if rule.pp and _uses(rule.pp, names):
        return rule.span
    if rule.action is not None:
        items = list(rule.action.items) + [x for pair in (rule.action.timed or ()) for x in pair if x is not None]
        for item in items:
            direct = isinstance(item, A.Compound) and (item.functor in program.actions or item.functor in program.procedures)
            for a in (item.args if direct else (item,)):
                if not (direct and isinstance(a, A.Var)) and _uses(a, names):
                    return rule.span
    return None


def _conditions(c: A.Condition) -> Iterator[A.Condition]:
    """The condition and, inside a conjunction, its parts (other compound
    conditions are taken whole: a parameter inside one counts as a use)."""
    yield c
    if isinstance(c, A.Conj):
        for item in c.items:
            yield from _conditions(item)


def _uses(node, names: set[str]) -> bool:
    """Does ``node`` (any AST node or tuple of them) mention a variable of
    ``names``, or hold text that might (an opaque condition)?"""
    if isinstance(node, A.Var):
        return node.name in names
    if isinstance(node, A.OpaqueCondition):
        return True
    if isinstance(node, (tuple, list)):
        return any(_uses(x, names) for x in node)
    if is_dataclass(node):
        return any(_uses(getattr(node, f.name), names) for f in fields(node) if f.name != "span")
    return False


def instantiate_call(program: Program, call: A.Term, span: Optional[Span] = None) -> CallInstance:
    if not isinstance(call, (A.Compound, A.Atom)):
        raise UnsupportedError("a call that is not name(args)", span)
    name, arity = A.call_key(call)
    info = program.procedures.get(name)
    if info is None or info.definition is None:
        raise UnsupportedError(f"a call of {name}, which is not a defined procedure", span)
    params = info.definition.params
    args = A.head_args(call)
    if len(params) != len(args):
        raise UnsupportedError(f"{name} called with {len(args)} arguments", span)
    bindings = []
    for p, a in zip(params, args):
        if isinstance(p, A.Var):
            bindings.append((p.name, a))
        elif not terms_equal(p, a):
            raise UnsupportedError(f"procedure {name} with a non-variable parameter", info.definition.span)
    return CallInstance(call, info, tuple(bindings))


class SurveySource(PerceptSource):
    """Every fact any belief store could hold, used to find what a guard can bind.

    Each fact's presence is an unconstrained Boolean (not TRUE): a fact that
    may be absent keeps the solutions of a guard that negates it
    (``not p(X) ~> sub(X)`` calls sub(a) when p(a) is absent)."""

    def __init__(self, table):
        self.table = table
        self._present: dict = {}

    def query(self, name, args, span):
        out = []
        for vals in self.table.all_values(name, args, span):
            key = (name, tuple(str(v) if isinstance(v, ZVal) else value_key(v) for v in vals))
            flag = self._present.get(key)
            if flag is None:
                flag = self._present[key] = z3.Bool(f"survey {name}{key[1]}")
            out.append((flag, vals))
        return out

    def arrival(self, name, fact_vals):
        """An arrival rank and a place for each fact (encode/fact_order.py)."""
        key = (name, tuple(str(v) if isinstance(v, ZVal) else value_key(v) for v in fact_vals))
        if key not in self._present:
            return None
        pos = list(self._present).index(key)
        return z3.Int(f"survey rank {name}{key[1]}"), pos


def action_vars(rule: A.TelRule) -> frozenset[str]:
    if rule.action is None:
        return frozenset()
    names: set[str] = set()
    for item in rule.action.items:
        names |= set(A.term_vars(item))
    if rule.action.timed is not None:
        for item, _ in rule.action.timed:
            names |= set(A.term_vars(item))
    return frozenset(names)


def rule_outcomes(program: Program, rule: A.TelRule, bindings: dict, span, evaluator: Optional[Evaluator] = None) -> list[RuleOutcome]:
    """The possible actions of ``rule`` under guard solution ``bindings``: its
    action, or for a timed sequence ``[a:7, b:2]`` each of its actions, since a
    trace has no clock to say which is the current one.  ``evaluator``
    evaluates the ``fun`` calls in the action, as the runtime does."""
    action = rule.action
    if action is not None and action.timed is not None and not rule.pp_only:
        return [rule_outcome(program, replace(rule, action=A.TelAction((item,), span=action.span)), bindings, span, evaluator)
                for item, _ in action.timed]
    return [rule_outcome(program, rule, bindings, span, evaluator)]


def rule_outcome(program: Program, rule: A.TelRule, bindings: dict, span, evaluator: Optional[Evaluator] = None) -> RuleOutcome:
    """The action of ``rule`` under guard solution ``bindings``."""
    action = rule.action
    if rule.pp_only or action is None:
        return RuleOutcome(())
    if action.timed is not None:
        raise InternalError("a timed sequence has several outcomes: use rule_outcomes")
    items = []
    for item in action.items:
        items.append(_substitute(item, bindings, rule, program, evaluator))
    if len(items) == 1 and isinstance(items[0], A.Compound | A.Atom) and A.call_key(items[0])[0] in program.procedures:
        return RuleOutcome(tuple(items), None, True)
    for it in items:
        name = it.functor if isinstance(it, SymbolicItem) else A.call_key(it)[0]
        if name in program.procedures:
            raise UnsupportedError("a procedure call in a tuple with other actions", rule.span)
    return RuleOutcome(tuple(items))


def _substitute(term: A.Term, bindings: dict, rule: A.TelRule, program: Program, evaluator: Optional[Evaluator]):
    sub = lambda t: _substitute(t, bindings, rule, program, evaluator)  # noqa: E731
    if isinstance(term, A.Var):
        if term.name not in bindings:
            raise UnsupportedError(f"the action variable {term.name} that the guard does not bind", rule.span)
        return bindings[term.name]
    if isinstance(term, A.Compound):
        args = tuple(sub(a) for a in term.args)
        if term.functor in program.functions or is_builtin_function(term.functor, len(args)):
            # the runtime evaluates a function call in an action: so must we
            return _function_value(A.Compound(term.functor, args), rule, evaluator, term.span)
        if any(isinstance(a, ZVal) for a in args):
            return SymbolicItem(term.functor, args)
        return A.Compound(term.functor, args)
    if isinstance(term, A.BinOp) or isinstance(term, A.UnOp):
        raise UnsupportedError("arithmetic in an action", rule.span)
    if isinstance(term, A.ListTerm):
        return A.ListTerm(tuple(sub(a) for a in term.items), sub(term.tail) if term.tail is not None else None)
    if isinstance(term, A.TupleTerm):
        return A.TupleTerm(tuple(sub(a) for a in term.items))
    if not isinstance(term, (A.Atom, A.Num, A.Str)) and (A.term_vars(term) or isinstance(term, (A.Apply, A.SetTerm, A.Comprehension))):
        # not substituted or evaluated here: never left uninterpreted
        raise UnsupportedError(f"the term {print_term(term)} in an action", rule.span)
    return term


def _function_value(call: A.Compound, rule: A.TelRule, evaluator: Optional[Evaluator], span) -> A.Term:
    """The value of a ``fun`` call in an action, when it is one value whatever
    the belief store; anything else is not encoded (never left uninterpreted,
    which would make turn(op_dir(left)) a different action from turn(right))."""
    where = span or rule.span
    if evaluator is None or any(isinstance(a, ZVal) for a in call.args):
        raise UnsupportedError(f"the function call {call.functor}(...) in an action, on values from percepts", where)
    with evaluator.recording_raises(False):
        alts = evaluator.evaluate_static(call, where)
    if len(alts) == 1 and z3.is_true(alts[0][0]) and not isinstance(alts[0][1], ZVal) and alts[0][1] is not None:
        return alts[0][1]
    if not alts:
        raise UnsupportedError(f"{print_term(call)} in an action: no rule of the function {call.functor} applies "
                               "(the run would stop there)", where)
    raise UnsupportedError(f"{print_term(call)} in an action, whose value depends on the belief store", where)


def outcome_key(o: RuleOutcome):
    parts = []
    for it in o.items:
        if isinstance(it, SymbolicItem):
            return None  # symbolic values: not grouped
        parts.append(value_key(it))
    return tuple(parts)


@dataclass
class RuleSchema:
    """Rule j of a call instance, surveyed: its guard and possible outcomes."""

    instance: CallInstance
    index: int  # 1-based
    rule: A.TelRule
    outcomes: list[RuleOutcome] = field(default_factory=list)
    keep: frozenset[str] = frozenset()


def reachable_instances(program: Program, task: A.Term, evaluator: Evaluator, table, span=None,
                        problems: Optional[list[UnsupportedError]] = None) -> tuple[list[CallInstance], dict[str, list[RuleSchema]], dict[str, list[tuple[str, int]]]]:
    """All call instances reachable from ``task`` (task first), their rule
    schemas, and for each instance the (parent key, rule) pairs that call it.

    With a ``problems`` list, a rule that cannot be encoded (a timed sequence,
    a guard construct the encoder lacks) is recorded there instead of raising,
    and the procedure calls it can make are still followed, so that the
    instances are known even when the traces cannot be encoded."""
    survey = SurveySource(table)
    root = instantiate_call(program, task, span)
    order: list[CallInstance] = [root]
    seen: dict[str, CallInstance] = {root.key: root}
    schemas: dict[str, list[RuleSchema]] = {}
    callers: dict[str, list[tuple[str, int]]] = {root.key: []}
    i = 0
    while i < len(order):
        inst = order[i]
        i += 1
        rules = []
        for j, rule in enumerate(inst.rules, start=1):
            schema = RuleSchema(inst, j, rule, keep=action_vars(rule))
            try:
                sols = evaluator.solve(rule.guard, survey, inst.params(), keep=schema.keep)
                if rule.while_cond is not None:
                    sols = sols + held_solutions(evaluator, rule, sols, survey, schema.keep)
            except UnsupportedError as exc:
                if problems is None:
                    raise
                problems.append(exc)
                sols = _static_solutions(rule, inst)
            seen_outcomes: set = set()
            for s, o in _solution_outcomes(program, rule, sols, problems, evaluator):
                k = outcome_key(o)
                if k is not None and k in seen_outcomes:
                    continue
                if k is not None:
                    seen_outcomes.add(k)
                if o.is_call:
                    child_call = o.items[0]
                    if isinstance(child_call, SymbolicItem):
                        raise UnsupportedError("a procedure call whose arguments come from percepts of infinite type", rule.span)
                    child = seen.get(value_key(child_call))
                    if child is not None:
                        child = same_instance(program, child, child_call, rule.span)
                    else:
                        child = instantiate_call(program, child_call, rule.span)
                        seen[child.key] = child
                        order.append(child)
                        callers[child.key] = []
                        if len(order) > MAX_INSTANCES:
                            raise UnsupportedError(f"more than {MAX_INSTANCES} reachable call instances", rule.span)
                    o.child = child
                    if (inst.key, j) not in callers[child.key]:
                        callers[child.key].append((inst.key, j))
                schema.outcomes.append(o)
            rules.append(schema)
        schemas[inst.key] = rules
    # a call graph with cycles is fine here: the encoding gives calls depths
    return order, schemas, callers


def _static_solutions(rule: A.TelRule, inst: CallInstance) -> list[Sol]:
    """When a guard cannot be surveyed, its action can still be followed if it
    uses only the procedure's parameters."""
    if action_vars(rule) <= set(inst.params()):
        return [Sol(TRUE, inst.params())]
    return []


def held_solutions(evaluator: Evaluator, rule: A.TelRule, guard_survey: list[Sol], percepts: PerceptSource, keep) -> list[Sol]:
    """The solutions of a commit_while or or_while condition "with the same
    instantiation of variables" as the guard had when the rule fired: for
    every binding the guard can give (its survey solutions), the condition's
    solutions in this store."""
    seen: list[dict] = []
    out: list[Sol] = []
    for g in guard_survey:
        theta = dict(g.bindings)
        if any(isinstance(v, ZVal) for v in theta.values()):
            raise UnsupportedError(f"{rule.while_kind} on a guard whose bindings come from percepts of infinite type", rule.span)
        if theta in seen:
            continue
        seen.append(theta)
        out.extend(evaluator.solve(rule.while_cond, percepts, theta, keep=keep))
    return out


def _solution_outcomes(program: Program, rule: A.TelRule, sols, problems, evaluator: Optional[Evaluator] = None):
    """(solution, outcome) for every possible outcome of every solution; an
    outcome that cannot be encoded is recorded in ``problems`` (or raised)."""
    for s in sols:
        try:
            outcomes = rule_outcomes(program, rule, s.bindings, rule.span, evaluator)
        except UnsupportedError as exc:
            if problems is None:
                raise
            if not any(str(p) == str(exc) for p in problems):
                problems.append(exc)
            continue
        for o in outcomes:
            yield s, o


def check_acyclic(edges: dict[str, set[str]]) -> None:
    """No call instance may reach itself within one evaluation: the ``do``
    definitions would then be circular (and the runtime reports a cycle)."""
    state: dict[str, int] = {}

    def visit(k: str, path: list[str]) -> None:
        state[k] = 1
        for n in sorted(edges.get(k, ())):
            if state.get(n) == 1:
                cycle = " -> ".join(path[path.index(n):] + [n]) if n in path else n
                raise UnsupportedError("procedure calls that can form a cycle in one evaluation", None, cycle)
            if state.get(n) is None:
                visit(n, path + [n])
        state[k] = 2

    for k in edges:
        if state.get(k) is None:
            visit(k, [k])