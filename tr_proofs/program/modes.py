"""Mode analysis: which variables a guard binds, left to right.

The paper's *guarantee of ground actions* (Section 2) rests on QuLog's modes.
A relation argument declared ``!T`` must be ground when the call is reached;
``?T`` may be unbound and is ground if the call succeeds; ``??T`` need not be
ground either way.  Percept arguments are all ``?`` (percepts are ground facts
of the belief store), and so are the arguments of ``dyn`` relations; an
argument of a ``rel`` declared without a mode is ``!``.  A guard binds
variables left to right:

    bound before C, C = r(t1, ..., tk), ti in a ? position
    ------------------------------------------------------  (query)
    vars(ti) are bound after C

    L ground   (or R ground)
    -------------------------------------------  (=)
    vars(R) (or vars(L)) are bound after L = R

``not C`` and ``forall X (A => B)`` bind nothing; ``exists X C`` binds what C
binds, except X.  A function call or arithmetic expression is evaluated, so its
variables must be bound where it is reached, whatever the position.

:func:`ground_action_violations` applies this to each rule of a TeleoR
procedure: every variable of the rule's action must be a parameter of the
procedure or bound by the guard.

>>> from tr_proofs.syntax.parser import parse_program
>>> from tr_proofs.program.model import build_program
>>> from tr_proofs.diagnostics import DiagnosticSink
>>> m = parse_program('''
... percept see(num)
... durative move(num)
... tel p()
... p() { see(D) ~> move(D)
...       not see(E) ~> move(E) }''')
>>> prog = build_program([m], DiagnosticSink())
>>> [(v.rule, v.variable) for v in ground_action_violations(prog, prog.procedures["p"])]
[(2, 'E')]
"""

from __future__ import annotations

import re
from dataclasses import field
from typing import Callable, Iterator, Optional

from ..diagnostics import Span
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..lang.printer import print_term
from . import builtins as B
from .model import Program, ProcedureInfo

# ----------------------------------------------------------------- callees


@dataclass(frozen=True)
class Callee:
    """What a call in condition position denotes, with the declarations that
    give its argument types and modes.

    ``kind`` is ``percept``, ``relation``, ``dyn``, ``builtin``, ``hook``,
    ``global`` (QuLog's ``collected(C)`` reading a global number) or
    ``defined`` (a relation with rules but no declaration: no modes known).
    ``default_mode`` is the mode of an argument whose type has no annotation.
    """

    kind: str
    name: str
    signatures: tuple[A.Signature, ...] = ()
    default_mode: str = "!"

    def overloads(self, arity: int) -> tuple[A.Signature, ...]:
        return tuple(s for s in self.signatures if s.arity == arity)


def relation_callee(program: Program, name: str, arity: int) -> Optional[Callee]:
    """The callee of ``name/arity`` in a guard or a rule body, or None when no
    percept, relation or built-in of that name exists (whatever its arity:
    an arity mismatch is the type checker's to report)."""
    if name in program.percepts:
        return Callee("percept", name, (program.percepts[name].sig,), "?")
    info = program.relations.get(name)
    if info is not None:
        if info.sig is None:
            hook = B.system_hook(name)
            if hook is not None and hook.kind == "relation":
                return Callee("hook", name, hook.signatures, "!")
            return Callee("defined", name)
        return Callee("dyn" if info.keyword == "dyn" else "relation", name, (info.sig,), "?" if info.keyword == "dyn" else "!")
    b = B.builtin_relation(name)
    if b is not None:
        return Callee("builtin", name, b.signatures, "!")
    if name in program.globals and arity == 1:
        return Callee("global", name, (), "?")
    return None


def param_mode(param: A.Param, default: str) -> str:
    """The mode of a declared argument: its annotation, or ``default``."""
    if isinstance(param.type, A.ModedType) and param.type.mode is not None:
        return param.type.mode
    return default


def is_function_call(program: Program, term: A.Term) -> bool:
    """Whether a compound term in argument position is evaluated: a call of a
    declared or built-in function (a data constructor otherwise)."""
    if not isinstance(term, A.Compound):
        return False
    info = program.functions.get(term.functor)
    if info is not None:
        return True
    if B.builtin_function(term.functor, len(term.args)) is None:
        return False
    return not _is_constructor(program, term.functor)


def _is_constructor(program: Program, name: str) -> bool:
    for td in program.types.values():
        if isinstance(td.body, A.EnumType):
            for v in td.body.values:
                if isinstance(v, A.Compound) and v.functor == name:
                    return True
    return False


# ----------------------------------------------------------------- variables

_VAR_IN_TEXT = re.compile(r"\"(?:\\.|[^\"\\])*\"|'(?:\\.|[^'\\])*'|%[^\n]*|\b([A-Z_][A-Za-z0-9_]*)")


def text_variables(text: str) -> list[str]:
    """The named variables written in a piece of source (strings, quoted atoms
    and comments skipped); used for conditions kept opaque, such as ``=?``."""
    out = []
    for m in _VAR_IN_TEXT.finditer(text):
        name = m.group(1)
        if name and name != "_" and name not in out:
            out.append(name)
    return out


def var_occurrences(term: A.Term) -> Iterator[A.Var]:
    """Every variable occurrence of a term, anonymous ones included, left to
    right (the variables local to a comprehension excepted)."""
    if isinstance(term, A.Var):
        yield term
    elif isinstance(term, A.Compound):
        for a in term.args:
            yield from var_occurrences(a)
    elif isinstance(term, (A.TupleTerm, A.SetTerm)):
        for a in term.items:
            yield from var_occurrences(a)
    elif isinstance(term, A.Apply):
        yield from var_occurrences(term.fn)
        for a in term.args:
            yield from var_occurrences(a)
    elif isinstance(term, A.ListTerm):
        for a in term.items:
            yield from var_occurrences(a)
        if term.tail is not None:
            yield from var_occurrences(term.tail)
    elif isinstance(term, A.BinOp):
        yield from var_occurrences(term.left)
        yield from var_occurrences(term.right)
    elif isinstance(term, A.UnOp):
        yield from var_occurrences(term.arg)
    elif isinstance(term, A.AgentHandle):
        for part in (term.name, term.thread, term.host):
            if part is not None:
                yield from var_occurrences(part)


def named_vars(term: A.Term) -> set[str]:
    return {v.name for v in var_occurrences(term) if not v.anonymous}


# ----------------------------------------------------------------- problems


@dataclass(frozen=True)
class ModeProblem:
    """A variable that must be bound where it is reached but is not."""

    variable: str
    span: Optional[Span]
    message: str


@dataclass(frozen=True)
class UngroundedActionVariable:
    """A variable of a TeleoR rule's action that is neither a parameter of the
    procedure nor bound by the rule's guard (the paper's guarantee of ground
    actions fails for it).

    ``rule`` counts from 1; ``variable`` is ``_`` for an anonymous variable;
    ``span`` is its first occurrence in the action and ``action`` the action
    item (or the ``min_time`` term) that holds it."""

    procedure: str
    rule: int
    variable: str
    span: Optional[Span]
    action: A.Term
    rule_span: Optional[Span] = field(default=None, compare=False)

    @property
    def message(self) -> str:
        what = "the anonymous variable _" if self.variable == "_" else f"variable {self.variable}"
        return (f"{what} of the action {print_term(self.action)} is not bound: it is not a parameter of "
                f"{self.procedure} and the guard does not bind it in a ? position (rule {self.rule} of {self.procedure})")


# ----------------------------------------------------------------- the analysis

VarTypeLookup = Callable[[str], Optional[A.TypeExpr]]


class ModeAnalysis:
    """One walk over conditions, left to right, tracking the bound variables
    and collecting :class:`ModeProblem` s.

    ``var_type`` (optional) gives the declared type of a variable, which lets a
    variable holding a relation (``GraphR: rel(?T, ?T)``) lend its modes to
    ``GraphR(X, Y)``."""

    def __init__(self, program: Program, var_type: Optional[VarTypeLookup] = None):
        self.program = program
        self.var_type = var_type
        self.problems: list[ModeProblem] = []

    # -- entry points
    def condition(self, cond: Optional[A.Condition], bound: frozenset[str]) -> frozenset[str]:
        """The variables bound after ``cond`` when ``bound`` are bound before."""
        if cond is None:
            return bound
        method = getattr(self, "_" + type(cond).__name__, None)
        if method is None:
            raise TypeError(f"mode analysis: unexpected condition {cond!r}")
        return method(cond, bound)

    def require(self, term: A.Term, bound: frozenset[str], where: str) -> None:
        """Every variable of ``term`` must be bound (an input that is evaluated
        or sent: a function call, an action argument)."""
        for v in var_occurrences(term):
            if v.anonymous or v.name not in bound:
                self._problem(v, f"{_name(v)} is not bound when {where} is reached")

    # -- helpers
    def _problem(self, v: A.Var, message: str) -> None:
        if not any(p.span == v.span and p.variable == v.name for p in self.problems):
            self.problems.append(ModeProblem(v.name, v.span, message))

    def _evaluated(self, term: A.Term, bound: frozenset[str]) -> None:
        """Function calls and arithmetic inside ``term`` need bound variables."""
        for sub in self._evaluable_subterms(term):
            for v in var_occurrences(sub):
                if v.anonymous or v.name not in bound:
                    self._problem(v, f"{_name(v)} is not bound when {print_term(sub)} is evaluated")

    def _evaluable_subterms(self, term: A.Term) -> Iterator[A.Term]:
        if isinstance(term, (A.BinOp, A.UnOp)):
            yield term
        elif isinstance(term, A.Compound):
            if is_function_call(self.program, term):
                yield term
            else:
                for a in term.args:
                    yield from self._evaluable_subterms(a)
        elif isinstance(term, A.Apply):
            yield term
        elif isinstance(term, (A.TupleTerm, A.SetTerm)):
            for a in term.items:
                yield from self._evaluable_subterms(a)
        elif isinstance(term, A.ListTerm):
            for a in term.items:
                yield from self._evaluable_subterms(a)
            if term.tail is not None:
                yield from self._evaluable_subterms(term.tail)

    def is_ground(self, term: A.Term, bound: frozenset[str]) -> bool:
        return all(not v.anonymous and v.name in bound for v in var_occurrences(term))

    # -- conditions
    def _Truth(self, c: A.Truth, bound):
        return bound

    def _Conj(self, c: A.Conj, bound):
        for item in c.items:
            bound = self.condition(item, bound)
        return bound

    def _Negation(self, c: A.Negation, bound):
        self.condition(c.body, bound)
        return bound

    def _ExistsCond(self, c: A.ExistsCond, bound):
        local = set(c.vars)
        inner = self.condition(c.body, frozenset(bound - local))
        return frozenset((inner - local) | (bound & local))

    def _ForallCond(self, c: A.ForallCond, bound):
        local = frozenset(c.vars)
        after = self.condition(c.antecedent, bound - local)
        self.condition(c.consequent, after)
        return bound

    def _Once(self, c: A.Once, bound):
        return self.condition(c.body, bound)

    def _NOf(self, c: A.NOf, bound):
        self.require(c.count, bound, "the count of an `of` condition")
        local = set(c.vars)
        inner = self.condition(c.body, frozenset(bound - local))
        return frozenset(inner | bound)

    def _TypeTest(self, c: A.TypeTest, bound):
        self.require(c.term, bound, "a type test")
        return bound

    def _OpaqueCondition(self, c: A.OpaqueCondition, bound):
        # Not interpreted (=? patterns, listof, remote queries): whatever it
        # names may be bound by it.  `L =? Patterns` splits a ground L, so the
        # variables left of =? must be bound.
        if c.construct.startswith("=?") and "=?" in c.text:
            subject = c.text.split("=?", 1)[0]
            for name in text_variables(subject):
                if name not in bound:
                    self._problem(A.Var(name, span=c.span), f"{name} is not bound when {subject.strip()} =? ... is reached, "
                                                            f"but =? splits a ground list or string")
        return bound | frozenset(text_variables(c.text))

    def _Comparison(self, c: A.Comparison, bound):
        left, right = c.left, c.right
        self._evaluated(left, bound)
        self._evaluated(right, bound)
        if c.op == "=":
            return bound | self._unify(left, right, bound)
        if c.op == "in":
            where = f"{print_term(right)} (the list of an `in` test)"
            self.require(right, bound, where)
            return bound | frozenset(named_vars(left))
        if c.op in ("<", ">", "=<", ">="):
            for side in (left, right):
                self.require(side, bound, f"the comparison {print_term(left)} {c.op} {print_term(right)}")
        return bound

    def _unify(self, left: A.Term, right: A.Term, bound: frozenset[str]) -> frozenset[str]:
        if self.is_ground(left, bound):
            return frozenset(named_vars(right))
        if self.is_ground(right, bound):
            return frozenset(named_vars(left))
        if isinstance(left, A.Compound) and isinstance(right, A.Compound) and \
                left.functor == right.functor and len(left.args) == len(right.args) and \
                not is_function_call(self.program, left) and not is_function_call(self.program, right):
            out = frozenset()
            for a, b in zip(left.args, right.args):
                out |= self._unify(a, b, bound | out)
            return out
        if isinstance(left, A.ListTerm) and isinstance(right, A.ListTerm):
            out = frozenset()
            for a, b in zip(left.items, right.items):
                out |= self._unify(a, b, bound | out)
            return out
        return frozenset()

    def _Query(self, c: A.Query, bound):
        t = c.term
        if isinstance(t, A.Var):
            self.require(t, bound, "a variable used as a condition")
            return bound
        if isinstance(t, A.Apply):
            return self._apply(t, bound)
        if not isinstance(t, (A.Compound, A.Atom)):
            return bound
        name, arity = A.call_key(t)
        args = A.head_args(t)
        callee = relation_callee(self.program, name, arity)
        sigs = callee.overloads(arity) if callee is not None else ()
        if not sigs:
            # undefined, undeclared, or of another arity: reported elsewhere;
            # here everything the call names may be bound by it.
            for a in args:
                self._evaluated(a, bound)
            return bound | frozenset(v for a in args for v in named_vars(a))
        return self._call(t, args, sigs, callee.default_mode, bound)

    def _call(self, t: A.Term, args, sigs, default: str, bound: frozenset[str]) -> frozenset[str]:
        for a in args:
            self._evaluated(a, bound)
        chosen = None
        first_missing: list = []
        for sig in sigs:
            missing = []
            for index, (a, p) in enumerate(zip(args, sig.params), 1):
                missing.extend((v, index) for v in _required(a, p.type, param_mode(p, default), bound))
            if not missing:
                chosen = sig
                break
            if sig is sigs[0]:
                first_missing = missing
        if chosen is None:
            chosen = sigs[0]
            shown = print_term(t)
            for v, index in first_missing:
                self._problem(v, f"{_name(v)} is not bound when {shown} is reached, but argument {index} "
                                 f"of {A.head_name(t)} is an input (mode !)")
        out = set(bound)
        for a, p in zip(args, chosen.params):
            out |= _binds(a, p.type, param_mode(p, default))
        return frozenset(out)

    def _apply(self, t: A.Apply, bound: frozenset[str]) -> frozenset[str]:
        fn = t.fn
        self.require(fn, bound, f"the relation of {print_term(t)}")
        code = None
        if isinstance(fn, A.Var) and self.var_type is not None:
            code = self.var_type(fn.name)
        elif isinstance(fn, A.Compound):
            info = self.program.functions.get(fn.functor)
            if info is not None and info.sig is not None:
                code = info.sig.result
        if isinstance(code, A.ModedType):
            code = code.type
        if isinstance(code, A.CodeType) and code.kind in ("rel", "dyn") and len(code.args) == len(t.args):
            sig = A.Signature("", tuple(A.Param(a) for a in code.args))
            return self._call(t, t.args, (sig,), "!", bound)
        for a in t.args:
            self._evaluated(a, bound)
        return bound | frozenset(v for a in t.args for v in named_vars(a))


def _name(v: A.Var) -> str:
    return "the anonymous variable _" if v.anonymous else v.name


def _required(term: A.Term, type_: Optional[A.TypeExpr], mode: str, bound: frozenset[str]) -> list[A.Var]:
    """Variables of an argument in a ``!`` position that are not bound.
    ``!list(?T)`` requires the list's spine but not its elements."""
    if mode != "!":
        return []
    inner_mode = _inner_list_mode(type_)
    if inner_mode is not None and inner_mode != "!" and isinstance(term, A.ListTerm):
        missing = []
        if term.tail is not None:
            missing.extend(_required(term.tail, type_, "!", bound))
        return missing
    return [v for v in var_occurrences(term) if v.anonymous or v.name not in bound]


def _binds(term: A.Term, type_: Optional[A.TypeExpr], mode: str) -> set[str]:
    # ?? may leave the argument unbound; @ leaves it unchanged (the manual's
    # Modes page: "the call does not instantiate any variables in the term")
    if mode in ("??", "@"):
        return set()
    if mode == "?":
        return named_vars(term)
    inner_mode = _inner_list_mode(type_)
    if inner_mode == "?" and isinstance(term, A.ListTerm):
        return set().union(*(named_vars(i) for i in term.items)) if term.items else set()
    # a ! argument is ground when the call is made (or the call is in error)
    return named_vars(term)


def _inner_list_mode(type_: Optional[A.TypeExpr]) -> Optional[str]:
    if isinstance(type_, A.ModedType):
        type_ = type_.type
    if isinstance(type_, A.TypeName) and type_.name == "list" and len(type_.args) == 1:
        inner = type_.args[0]
        if isinstance(inner, A.ModedType) and inner.mode is not None:
            return inner.mode
    return None


# ----------------------------------------------------------------- TeleoR rules


def procedure_parameters(info: ProcedureInfo) -> frozenset[str]:
    """The variables of a procedure's parameters: bound in every rule, since a
    procedure is only ever called with ground arguments."""
    if info.definition is None:
        return frozenset()
    out: set[str] = set()
    for p in info.definition.params:
        out |= named_vars(p)
    return frozenset(out)


def action_terms(rule: A.TelRule) -> list[A.Term]:
    """The terms of a rule's action that must be ground when it fires: the
    action items (or the timed sequence's actions and durations) and the
    ``min_time`` duration."""
    out: list[A.Term] = []
    if rule.action is not None:
        out.extend(rule.action.items)
        for item, duration in rule.action.timed or ():
            out.append(item)
            if duration is not None:
                out.append(duration)
    if rule.min_time is not None:
        out.append(rule.min_time)
    return out


def guard_bindings(program: Program, info: ProcedureInfo, rule: A.TelRule,
                   analysis: Optional[ModeAnalysis] = None) -> frozenset[str]:
    """The variables bound when ``rule``'s guard has succeeded: the procedure's
    parameters and what the guard binds."""
    analysis = analysis or ModeAnalysis(program)
    return analysis.condition(rule.guard, procedure_parameters(info))


def ground_action_violations(program: Program, info: ProcedureInfo) -> list[UngroundedActionVariable]:
    """The paper's guarantee of ground actions for one procedure.

    Returns one :class:`UngroundedActionVariable` per rule and variable (its
    first occurrence) that breaks the guarantee, in rule order; an empty list
    means every action of the procedure is ground whenever its rule fires.
    Problems inside the guards themselves (an input argument reached unbound)
    are not included: :func:`guard_mode_problems` reports those.

    The analysis trusts the declarations (a ``?`` argument is ground when the
    call succeeds; :func:`tr_proofs.program.check.check_program` checks that each
    rule of a relation binds its ``?`` arguments).  A call of a name with no
    declaration at all (undefined, or defined in a file that was not given) is
    taken to bind everything it mentions: check_program reports such a call as
    an error, or as a warning when the program loads other files, so an empty
    result is a proof only for a program that checks without those."""
    out: list[UngroundedActionVariable] = []
    for index, rule in enumerate(info.rules, 1):
        bound = guard_bindings(program, info, rule)
        seen: set[str] = set()
        for term in action_terms(rule):
            for v in var_occurrences(term):
                if (not v.anonymous and v.name in bound) or v.name in seen:
                    continue
                if not v.anonymous:
                    seen.add(v.name)
                out.append(UngroundedActionVariable(info.name, index, v.name, v.span, term, rule.span))
    return out


def guard_mode_problems(program: Program, info: ProcedureInfo,
                        var_type: Optional[VarTypeLookup] = None) -> list[tuple[int, ModeProblem]]:
    """Mode problems in the guards and ``commit_while``/``or_while``
    conditions of a procedure's rules, with the rule number (from 1)."""
    out: list[tuple[int, ModeProblem]] = []
    for index, rule in enumerate(info.rules, 1):
        analysis = ModeAnalysis(program, var_type)
        bound = analysis.condition(rule.guard, procedure_parameters(info))
        analysis.condition(rule.while_cond, bound)
        out.extend((index, p) for p in analysis.problems)
    return out
