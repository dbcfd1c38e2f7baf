"""The TeleoR/QuLog program model: frozen dataclasses with source spans.

Every node keeps the span it was parsed from (``span``), which takes no part in
equality, so ``parse(print(x)) == x`` compares structure only.  Sequences are
tuples, so nodes hash and can key dictionaries (the runtime uses ground terms as
belief-store facts).

Three families:

* terms (:class:`Var`, :class:`Atom`, :class:`Num`, :class:`Compound`, ...),
* QuLog conditions, the guards of rules (:class:`Conj`, :class:`Negation`,
  :class:`Query`, :class:`Comparison`, ...),
* program items (:class:`TypeDef`, :class:`Declaration`, :class:`RelRule`,
  :class:`Procedure`, ...) and the theory items that a ``.tr`` file adds
  (:class:`EnvDecl`, :class:`Assume`, :class:`Task`, ...).
"""

from __future__ import annotations

from dataclasses import field
from fractions import Fraction
from typing import Iterator, Optional, Union

from ..diagnostics import Span
from .classcode import ClassCode

#: the compiled methods of this module's dataclasses (lang/classcode.py)
_classes = ClassCode(__name__)
dataclass = _classes.dataclass

#: How deep a structure may nest (terms in terms, formulas in formulas, proof
#: blocks in proof blocks, a right-nested chain of => or U, definitions used in
#: definitions, imports of imports): one limit for every command.  The walks
#: over the syntax tree (checks, printing, the encoding) recurse, and stay well
#: inside Python's recursion limit below it.
MAX_NESTING = 100


def _span() -> Optional[Span]:
    return field(default=None, compare=False, repr=False, kw_only=True)


@dataclass(frozen=True)
class Node:
    span: Optional[Span] = _span()


# --------------------------------------------------------------------------- terms


@dataclass(frozen=True)
class Term(Node):
    pass


@dataclass(frozen=True)
class Var(Term):
    """A variable.  ``_`` is anonymous (each occurrence distinct); ``_Name`` is named
    but marked as deliberately unused."""

    name: str

    @property
    def anonymous(self) -> bool:
        return self.name == "_"


@dataclass(frozen=True)
class Atom(Term):
    name: str


@dataclass(frozen=True)
class Num(Term):
    """A number, exact.  ``is_int`` distinguishes ``3`` from ``3.0`` for typing; the
    runtime compares numbers by value (``move(3)`` then ``move(3.0)`` continues)."""

    value: Fraction
    is_int: bool
    text: str = field(default="", compare=False)

    @staticmethod
    def of(value: Union[int, float, Fraction, str], is_int: Optional[bool] = None) -> "Num":
        """``Num.of(3)`` is the int 3, ``Num.of(0.5)`` and ``Num.of("0.5")`` the num
        0.5; a Fraction is a num unless ``is_int`` says otherwise."""
        if isinstance(value, bool):
            raise TypeError("a bool is not a TeleoR number")
        if isinstance(value, int):
            return Num(Fraction(value), True if is_int is None else is_int, str(value))
        if isinstance(value, str):
            guess = _looks_int(value)
            return Num(Fraction(value), guess if is_int is None else is_int, value)
        if isinstance(value, float):
            return Num(Fraction(str(value)), bool(is_int), repr(value))
        return Num(Fraction(value), bool(is_int), "")


def _looks_int(text: str) -> bool:
    return all(c.isdigit() or c == "-" for c in text)


@dataclass(frozen=True)
class Str(Term):
    value: str


@dataclass(frozen=True)
class Compound(Term):
    """``f(a1, ..., an)``; ``functor`` is an atom name.  A call whose functor is a
    variable or a term (higher-order, ``GraphR(N, M)``, ``end(N)(M)``) is an
    :class:`Apply`."""

    functor: str
    args: tuple[Term, ...]

    @property
    def arity(self) -> int:
        return len(self.args)


@dataclass(frozen=True)
class Apply(Term):
    fn: Term
    args: tuple[Term, ...]


@dataclass(frozen=True)
class ListTerm(Term):
    """``[a, b, ..T]`` (QuLog) or ``[a, b | T]`` (Prolog); ``tail`` None for a closed
    list; ``open_tail`` for ``[a,..]`` (an anonymous rest)."""

    items: tuple[Term, ...]
    tail: Optional[Term] = None
    bar: bool = field(default=False, compare=False)


@dataclass(frozen=True)
class TupleTerm(Term):
    items: tuple[Term, ...]


@dataclass(frozen=True)
class BinOp(Term):
    """Arithmetic and the other infix term operators (``<>``, ``++``, ``union`` ...)."""

    op: str
    left: Term
    right: Term


@dataclass(frozen=True)
class UnOp(Term):
    """Unary ``-``, ``#`` (length) and ``$`` (global value)."""

    op: str
    arg: Term


@dataclass(frozen=True)
class SetTerm(Term):
    items: tuple[Term, ...]


@dataclass(frozen=True)
class Comprehension(Term):
    """``[T :: Cond]`` or ``{T :: Cond}``."""

    kind: str  # "list" | "set"
    elem: Term
    cond: "Condition"


@dataclass(frozen=True)
class AgentHandle(Term):
    """``name@host`` (and pedro's ``name:thread@host``)."""

    name: Term
    thread: Optional[Term]
    host: Optional[Term]


# ------------------------------------------------------------------- conditions


@dataclass(frozen=True)
class Condition(Node):
    pass


@dataclass(frozen=True)
class Truth(Condition):
    value: bool


@dataclass(frozen=True)
class Query(Condition):
    """An atomic condition: a percept, relation, ``dyn`` or built-in call."""

    term: Term  # Compound, Atom or Apply


@dataclass(frozen=True)
class Comparison(Condition):
    """``L op R`` with op one of ``= == \\= =@ < > =< >= @< @> @=< @>= in``."""

    op: str
    left: Term
    right: Term


@dataclass(frozen=True)
class Conj(Condition):
    items: tuple[Condition, ...]


@dataclass(frozen=True)
class Negation(Condition):
    """``not C``: negation as failure, on a goal that is ground when reached."""

    body: Condition


@dataclass(frozen=True)
class ExistsCond(Condition):
    """``exists X, Y C``: X and Y are local to C."""

    vars: tuple[str, ...]
    body: Condition


@dataclass(frozen=True)
class ForallCond(Condition):
    """``forall X (A => B)``."""

    vars: tuple[str, ...]
    antecedent: Condition
    consequent: Condition


@dataclass(frozen=True)
class Once(Condition):
    body: Condition


@dataclass(frozen=True)
class NOf(Condition):
    """``N of Vars :: C``, ``N of C`` (no ``vars``) and ``N of exists Vs C``
    (``body`` an :class:`ExistsCond`): commits to N solutions."""

    count: Term
    vars: tuple[str, ...]
    body: Condition


@dataclass(frozen=True)
class TypeTest(Condition):
    """``type(T, Type)``."""

    term: Term
    type: "TypeExpr"


@dataclass(frozen=True)
class OpaqueCondition(Condition):
    """A condition that verification does not interpret (``=?`` string and list
    matching, ``listof``, remote queries).  It keeps its source text and prints it
    back unchanged."""

    construct: str
    text: str


# ------------------------------------------------------------------------ types


@dataclass(frozen=True)
class TypeExpr(Node):
    pass


@dataclass(frozen=True)
class TypeName(TypeExpr):
    """A named type, possibly applied: ``num``, ``dir``, ``list(block)``."""

    name: str
    args: tuple[TypeExpr, ...] = ()


@dataclass(frozen=True)
class TypeVar(TypeExpr):
    name: str


@dataclass(frozen=True)
class TupleType(TypeExpr):
    items: tuple[TypeExpr, ...]


@dataclass(frozen=True)
class ModedType(TypeExpr):
    """A type with a mode annotation ``!``, ``?`` or ``??``; ``type`` may be None
    (a bare mode) and ``mode`` None (no annotation, the default ``!``)."""

    mode: Optional[str]
    type: Optional[TypeExpr]


@dataclass(frozen=True)
class CodeType(TypeExpr):
    """``rel(...)``, ``fun(...) -> T``, ``act(...)``, ``dyn(...)``, ``tel(...)``."""

    kind: str
    args: tuple[TypeExpr, ...]
    result: Optional[TypeExpr] = None


@dataclass(frozen=True)
class Param(Node):
    """A declared argument: ``[Name:] [mode] type [default Term]``."""

    type: TypeExpr
    name: Optional[str] = None
    default: Optional[Term] = None

    @property
    def mode(self) -> str:
        if isinstance(self.type, ModedType) and self.type.mode is not None:
            return self.type.mode
        return "!"

    @property
    def base_type(self) -> Optional[TypeExpr]:
        if isinstance(self.type, ModedType):
            return self.type.type
        return self.type


# ------------------------------------------------------------------- program items


@dataclass(frozen=True)
class Item(Node):
    pass


@dataclass(frozen=True)
class EnumType(Node):
    """An enumeration: atoms, numbers, strings or constructor terms.  ``open`` for
    the paper's ``bottle | drop | ...`` (room for values not named)."""

    values: tuple[Term, ...]
    open: bool = False
    parenthesized: bool = field(default=False, compare=False)


@dataclass(frozen=True)
class RangeType(Node):
    low: int
    high: int
    parenthesized: bool = field(default=False, compare=False)


@dataclass(frozen=True)
class MacroType(Node):
    """``def t == a || b`` (a union of types) or ``def t == list(room)``."""

    alternatives: tuple[TypeExpr, ...]


@dataclass(frozen=True)
class TypeDef(Item):
    name: str
    params: tuple[str, ...]
    body: Union[EnumType, RangeType, MacroType]
    doc: Optional[str] = None


PERCEPT_KINDS = ("percept", "tel_percept")
ACTION_KINDS = ("durative", "discrete", "tel_action")
PROCEDURE_KINDS = ("tel", "tel_start", "tel_atomic")
RELATION_KINDS = ("rel", "mrel", "dyn")
FUNCTION_KINDS = ("fun", "mfun")


@dataclass(frozen=True)
class Signature(Node):
    name: str
    params: tuple[Param, ...]
    result: Optional[TypeExpr] = None  # functions only

    @property
    def arity(self) -> int:
        return len(self.params)


@dataclass(frozen=True)
class Declaration(Item):
    """``kind sig, sig, ... ["doc"]`` for every declaration keyword."""

    kind: str
    signatures: tuple[Signature, ...]
    doc: Optional[str] = None
    #: written in the older form ``name : act(string, nat)``
    colon: bool = field(default=False, compare=False)


@dataclass(frozen=True)
class GlobalNum(Item):
    """``int name := 3`` / ``num name := 0.5``."""

    kind: str
    name: str
    value: Term


@dataclass(frozen=True)
class Directive(Item):
    """``?- goal``."""

    goal: Term


@dataclass(frozen=True)
class RelRule(Item):
    """``head [:: guard] [<= body]``; a fact when both are absent."""

    head: Term
    guard: Optional[Condition] = None
    body: Optional[Condition] = None

    @property
    def name(self) -> str:
        return head_name(self.head)


@dataclass(frozen=True)
class FunRule(Item):
    """``head [:: guard] -> result``."""

    head: Term
    guard: Optional[Condition]
    result: Term

    @property
    def name(self) -> str:
        return head_name(self.head)


@dataclass(frozen=True)
class ActRule(Item):
    """``head [:: guard] ~> actions``: QuLog action rules.  Verification does not
    interpret their bodies; they parse and print."""

    head: Term
    guard: Optional[Condition]
    body: "ActionSeq"

    @property
    def name(self) -> str:
        return head_name(self.head)


@dataclass(frozen=True)
class ActionSeq(Node):
    """A ``;`` sequence of QuLog actions kept as structured-but-uninterpreted nodes."""

    actions: tuple["QAction", ...]


@dataclass(frozen=True)
class QAction(Node):
    pass


@dataclass(frozen=True)
class QCall(QAction):
    term: Term


@dataclass(frozen=True)
class QSend(QAction):
    """``Message to Agent`` / ``to_thread``."""

    message: Term
    op: str
    target: Term


@dataclass(frozen=True)
class QAssign(QAction):
    """``name := T``, ``+:=``, ``-:=``."""

    name: str
    op: str
    value: Term


@dataclass(frozen=True)
class QBlock(QAction):
    body: Optional[ActionSeq]


@dataclass(frozen=True)
class QForall(QAction):
    vars: tuple[str, ...]
    cond: Condition
    body: ActionSeq


@dataclass(frozen=True)
class QCase(QAction):
    """``case { C ~> As ... }``, ``wait_case``, ``receive`` and ``wait``: kept as
    alternatives of (condition text, actions)."""

    keyword: str
    alternatives: tuple[tuple[Condition, ActionSeq], ...]
    timeout: Optional[tuple[Term, ActionSeq]] = None  # wait_case's ``timeout T ~> As``


@dataclass(frozen=True)
class QWait(QAction):
    cond: Condition


@dataclass(frozen=True)
class QQuery(QAction):
    """``?(Cond)``: a query run as an action."""

    cond: Condition


@dataclass(frozen=True)
class QFrom(QAction):
    """``Message from Agent [:: Cond]`` (``from_thread``): wait for a message
    that matches."""

    message: Term
    op: str
    source: Term
    guard: Optional[Condition] = None


@dataclass(frozen=True)
class ReceiveAlt(Node):
    """One alternative of ``receive``: ``Msg from Agent [:: C] ~> As``, or
    ``query Q from_thread Handle [:: C] ~> As`` (``kind`` is ``query``)."""

    kind: str  # "from" | "from_thread" | "query"
    message: Term
    source: Term
    guard: Optional[Condition]
    body: ActionSeq


@dataclass(frozen=True)
class QReceive(QAction):
    alternatives: tuple[ReceiveAlt, ...]
    timeout: Optional[tuple[Term, ActionSeq]] = None


@dataclass(frozen=True)
class ExceptAlt(Node):
    """``Pattern [:: C] ~> As``: a handler of ``try ... except { ... }``."""

    pattern: Term
    guard: Optional[Condition]
    body: ActionSeq


@dataclass(frozen=True)
class QTry(QAction):
    body: QAction
    handlers: tuple[ExceptAlt, ...]


@dataclass(frozen=True)
class QRepeat(QAction):
    """``repeat A [until C]``."""

    body: QAction
    until: Optional[Condition] = None


@dataclass(frozen=True)
class QAtomic(QAction):
    """``atomic_action A``."""

    body: QAction


@dataclass(frozen=True)
class QOpaque(QAction):
    construct: str
    text: str


# --- TeleoR procedures


@dataclass(frozen=True)
class TelAction(Node):
    """The action of a TeleoR rule.

    ``items`` is the tuple of calls: ``()`` is the empty tuple; one item may be a
    procedure call or a primitive action (the checker tells which by name);
    several items are primitive actions run in parallel.  ``timed`` holds a
    timed sequence ``[a:7, b:2]`` instead (each with its duration, the last
    possibly without)."""

    items: tuple[Term, ...] = ()
    timed: Optional[tuple[tuple[Term, Optional[Term]], ...]] = None
    parenthesized: bool = field(default=False, compare=False)

    @property
    def is_empty(self) -> bool:
        return not self.items and self.timed is None


@dataclass(frozen=True)
class TelRule(Node):
    """``guard [while_kind while_cond] ~> action [++ pp]`` or ``guard ~+> pp``.

    ``while_kind`` is ``commit_while``, ``or_while`` or the older ``while``;
    ``min_time`` the term after ``min_time``.  ``pp`` are the QuLog actions run
    once when the rule fires (``++`` after a TR action, or ``~+>`` alone)."""

    guard: Condition
    action: Optional[TelAction]
    while_kind: Optional[str] = None
    while_cond: Optional[Condition] = None
    min_time: Optional[Term] = None
    pp: Optional[tuple[QAction, ...]] = None
    pp_only: bool = False


@dataclass(frozen=True)
class Procedure(Item):
    """``name(P1, ..., Pk) { rules }``."""

    name: str
    params: tuple[Term, ...]
    rules: tuple[TelRule, ...]
    reactive: Optional[tuple[int, int]] = None  # rules [i, j) inside >>> <<<

    @property
    def arity(self) -> int:
        return len(self.params)


# ------------------------------------------------------------------ theory items


@dataclass(frozen=True)
class Import(Item):
    path: str


@dataclass(frozen=True)
class EnvVar(Node):
    name: str
    type: TypeExpr


@dataclass(frozen=True)
class EnvDecl(Item):
    vars: tuple[EnvVar, ...]


@dataclass(frozen=True)
class Actuated(Item):
    names: tuple[str, ...]


@dataclass(frozen=True)
class Init(Item):
    formula: "object"  # logic.formula.Formula


@dataclass(frozen=True)
class Goal(Item):
    """``goal FORMULA``: what the task is for (its goal obligation)."""

    formula: "object"  # logic.formula.Formula


@dataclass(frozen=True)
class Invariant(Item):
    """``invariant (label) FORMULA``: a safety property with an obligation of its own."""

    label: str
    formula: "object"  # logic.formula.Formula


ASSUMPTION_KINDS = ("sensor", "action", "physics", "system")
RESERVED_LABELS = ("frame", "Action")


@dataclass(frozen=True)
class Assume(Item):
    """``assume (label) kind: formula``."""

    label: str
    kind: str
    formula: "object"  # logic.formula.Formula

    @property
    def tag(self) -> str:
        return f"({self.label})"


@dataclass(frozen=True)
class Task(Item):
    call: Term


@dataclass(frozen=True)
class Module(Node):
    """One parsed file: a program (``.qlg``) or a theory (``.tr``)."""

    path: str
    items: tuple[Item, ...]

    def of_type(self, cls: type) -> Iterator:
        return (item for item in self.items if isinstance(item, cls))


# ---------------------------------------------------------------------- helpers


def head_name(term: Term) -> str:
    if isinstance(term, Compound):
        return term.functor
    if isinstance(term, Atom):
        return term.name
    if isinstance(term, Apply):
        return head_name(term.fn)
    raise ValueError(f"not a rule head: {term!r}")


def head_args(term: Term) -> tuple[Term, ...]:
    if isinstance(term, Compound):
        return term.args
    if isinstance(term, Apply):
        return head_args(term.fn) + term.args
    return ()


def call_key(term: Term) -> tuple[str, int]:
    """The functor/arity of a call term."""
    if isinstance(term, Compound):
        return (term.functor, len(term.args))
    if isinstance(term, Atom):
        return (term.name, 0)
    raise ValueError(f"not a call: {term!r}")


def term_vars(term: Term) -> Iterator[str]:
    """Names of the variables of a term, left to right, with repeats; ``_`` skipped."""
    if isinstance(term, Var):
        if not term.anonymous:
            yield term.name
    elif isinstance(term, (Compound, TupleTerm, SetTerm)):
        for a in (term.args if isinstance(term, Compound) else term.items):
            yield from term_vars(a)
    elif isinstance(term, Apply):
        yield from term_vars(term.fn)
        for a in term.args:
            yield from term_vars(a)
    elif isinstance(term, ListTerm):
        for a in term.items:
            yield from term_vars(a)
        if term.tail is not None:
            yield from term_vars(term.tail)
    elif isinstance(term, BinOp):
        yield from term_vars(term.left)
        yield from term_vars(term.right)
    elif isinstance(term, UnOp):
        yield from term_vars(term.arg)
    elif isinstance(term, AgentHandle):
        for part in (term.name, term.thread, term.host):
            if part is not None:
                yield from term_vars(part)
    elif isinstance(term, Comprehension):
        # variables of a comprehension are local to it
        return


def is_ground(term: Term) -> bool:
    if isinstance(term, Var):
        return False
    for _ in term_vars(term):
        return False
    if isinstance(term, Comprehension):
        return False
    return _no_anonymous(term)


def _no_anonymous(term: Term) -> bool:
    if isinstance(term, Var):
        return False
    if isinstance(term, Compound):
        return all(_no_anonymous(a) for a in term.args)
    if isinstance(term, (TupleTerm, SetTerm)):
        return all(_no_anonymous(a) for a in term.items)
    if isinstance(term, ListTerm):
        return all(_no_anonymous(a) for a in term.items) and (term.tail is None or _no_anonymous(term.tail))
    if isinstance(term, BinOp):
        return _no_anonymous(term.left) and _no_anonymous(term.right)
    if isinstance(term, UnOp):
        return _no_anonymous(term.arg)
    if isinstance(term, Apply):
        return _no_anonymous(term.fn) and all(_no_anonymous(a) for a in term.args)
    return True


def conjuncts(cond: Condition) -> tuple[Condition, ...]:
    if isinstance(cond, Conj):
        return cond.items
    return (cond,)


# --------------------------------------------------------------- substitution


def substitute_term(t: Term, values: dict[str, Term]) -> Term:
    """``t`` with the variables named in ``values`` replaced; a variable renamed
    to another keeps its place in the source."""
    if isinstance(t, Var):
        if t.anonymous or t.name not in values:
            return t
        new = values[t.name]
        if isinstance(new, Var) and new.span is None:
            return Var(new.name, span=t.span)
        return new
    if isinstance(t, Compound):
        return Compound(t.functor, tuple(substitute_term(a, values) for a in t.args), span=t.span)
    if isinstance(t, ListTerm):
        return ListTerm(tuple(substitute_term(a, values) for a in t.items),
                          substitute_term(t.tail, values) if t.tail is not None else None, t.bar, span=t.span)
    if isinstance(t, TupleTerm):
        return TupleTerm(tuple(substitute_term(a, values) for a in t.items), span=t.span)
    if isinstance(t, BinOp):
        return BinOp(t.op, substitute_term(t.left, values), substitute_term(t.right, values), span=t.span)
    if isinstance(t, UnOp):
        return UnOp(t.op, substitute_term(t.arg, values), span=t.span)
    if isinstance(t, Apply):
        return Apply(substitute_term(t.fn, values), tuple(substitute_term(a, values) for a in t.args), span=t.span)
    return t


def substitute_condition(c: Condition, values: dict[str, Term]) -> Condition:
    s = lambda t: substitute_term(t, values)  # noqa: E731
    if isinstance(c, Query):
        return Query(s(c.term), span=c.span)
    if isinstance(c, Comparison):
        return Comparison(c.op, s(c.left), s(c.right), span=c.span)
    if isinstance(c, Conj):
        return Conj(tuple(substitute_condition(i, values) for i in c.items), span=c.span)
    if isinstance(c, Negation):
        return Negation(substitute_condition(c.body, values), span=c.span)
    if isinstance(c, Once):
        return Once(substitute_condition(c.body, values), span=c.span)
    if isinstance(c, (ExistsCond, ForallCond)):
        inner = {k: v for k, v in values.items() if k not in c.vars}
        if isinstance(c, ExistsCond):
            return ExistsCond(c.vars, substitute_condition(c.body, inner), span=c.span)
        return ForallCond(c.vars, substitute_condition(c.antecedent, inner), substitute_condition(c.consequent, inner), span=c.span)
    if isinstance(c, TypeTest):
        return TypeTest(s(c.term), c.type, span=c.span)
    return c


_classes.save()
