"""TeleoR types as Z3 sorts, and values across the boundary.

* a closed enumeration (``def dir ::= left | centre | right``) is a Z3
  enumeration sort;
* an open enumeration (``def thing ::= bottle | drop | ...``) is a Z3 enumeration
  sort of its named values plus ``extra_open`` anonymous values (``thing#1`` ...),
  room for the values nothing names; an encoding that needs more of them than it
  has is *bounded* (and then never "proved").  Its named values are those the
  type declares and every other constant that is read at that type: in the
  program, an assumption, the task, a property or a proof script
  (:func:`open_constants`), each a distinct named value (the runtime accepts
  any atom as a value of an open type, and atoms are equal only to
  themselves).  A constant of an open type that was not gathered is "not
  encoded", never read as no value (:meth:`Sorts.const`, :meth:`Sorts.fits`);
* an int range (``1 .. 16``) is a Z3 Int constrained to the range;
* ``int``/``nat`` are Int (nat with 0 =< n), ``num`` is Real, ``bool`` is Bool.

:class:`Sorts` is built once per theory and passed explicitly.
"""

from __future__ import annotations

from fractions import Fraction
from typing import Iterable, Optional

import z3

from ..diagnostics import InternalError, UnsupportedError
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..program.model import Program

NUMERIC = ("num", "int", "nat")


@dataclass(frozen=True)
class TypeInfo:
    """What the encoder knows of a type."""

    name: str
    kind: str  # "enum" | "range" | "num" | "int" | "bool"
    sort: z3.SortRef
    values: tuple[A.Term, ...] = ()  # finite domain (enum, range, bool), named values first
    named: int = 0  # how many of ``values`` the program names (open enums have more)
    open: bool = False
    low: int = 0
    high: int = 0

    @property
    def finite(self) -> bool:
        return self.kind in ("enum", "range", "bool")


#: the most values an enumeration sort of the encoding may have (a
#: 100,000-value enumeration took more than 2 GB in verify)
MAX_ENUM_VALUES = 20_000


class Sorts:
    """``sources``: the formulas and terms besides the program whose constants
    join the open enumerations (assumptions, init, properties, the task)."""

    def __init__(self, program: Program, *, extra_open: int = 2, sources: Iterable = ()):
        self.program = program
        self.extra_open = extra_open
        self._types: dict[str, TypeInfo] = {}
        self._consts: dict[tuple[str, A.Term], z3.ExprRef] = {}
        self.open_constants = open_constants(program, sources)

    # -------------------------------------------------------------- types
    def info(self, t: A.TypeExpr | str | None) -> TypeInfo:
        name = self._type_name(t)
        cached = self._types.get(name)
        if cached is not None:
            return cached
        info = self._build(name, t)
        self._types[name] = info
        return info

    def _type_name(self, t) -> str:
        if isinstance(t, str):
            return t
        if isinstance(t, A.ModedType):
            t = t.type
        if isinstance(t, A.TypeName) and not t.args:
            return t.name
        from ..lang.printer import print_type

        raise UnsupportedError(f"values of type {print_type(t) if t is not None else '?'} in the Z3 encoding",
                               getattr(t, "span", None), "the encoding handles enumerations, ranges, num, int and bool")

    def _build(self, name: str, t) -> TypeInfo:
        if name == "num":
            return TypeInfo(name, "num", z3.RealSort())
        if name in ("int", "nat"):
            return TypeInfo(name, "int", z3.IntSort())
        if name == "bool":
            return TypeInfo(name, "bool", z3.BoolSort(), (A.Atom("true"), A.Atom("false")), 2)
        td = self.program.types.get(name)
        if td is None:
            raise UnsupportedError(f"type {name} in the Z3 encoding", getattr(t, "span", None), "it is not an enumeration or range of the program")
        body = td.body
        if isinstance(body, A.RangeType):
            values = tuple(A.Num.of(v) for v in range(body.low, body.high + 1))
            return TypeInfo(name, "range", z3.IntSort(), values, len(values), low=body.low, high=body.high)
        if isinstance(body, A.EnumType):
            if not all(isinstance(v, A.Atom) for v in body.values):
                if all(isinstance(v, A.Num) and v.is_int for v in body.values):
                    values = tuple(body.values)
                    return TypeInfo(name, "range", z3.IntSort(), values, len(values),
                                    low=min(int(v.value) for v in values), high=max(int(v.value) for v in values))
                raise UnsupportedError(f"enumeration {name} with non-atom values in the Z3 encoding", td.span)
            declared = tuple(body.values)
            if body.open:
                declared += tuple(a for a in self.open_constants.get(name, ()) if a not in declared)
            names = [v.name for v in declared]
            extras = [f"{name}#{i}" for i in range(1, self.extra_open + 1)] if body.open else []
            if len(names) + len(extras) > MAX_ENUM_VALUES:
                raise UnsupportedError(f"the enumeration {name} with {len(names) + len(extras):,} values (more than {MAX_ENUM_VALUES:,})",
                                       td.span, "Z3 declares every value of an enumeration sort: past this it takes gigabytes")
            sort = enum_sort(name, tuple(names + extras))
            values = declared + tuple(A.Atom(e) for e in extras)
            return TypeInfo(name, "enum", sort, values, len(names), open=body.open)
        if isinstance(body, A.MacroType) and len(body.alternatives) == 1:
            alias = body.alternatives[0]
            if isinstance(alias, A.TypeName) and not alias.args:
                return self._build(alias.name, alias)
        raise UnsupportedError(f"type {name} in the Z3 encoding", td.span, "macro and constructor types are not encoded yet")

    def domain(self, t) -> Optional[tuple[A.Term, ...]]:
        """The values of a finite type (named values first), None for num/int."""
        info = self.info(t)
        return info.values if info.finite else None

    # ------------------------------------------------------------- values
    def const(self, value: A.Term, t) -> z3.ExprRef:
        """The Z3 value of a concrete TeleoR value of type ``t``."""
        info = self.info(t)
        if info.kind == "bool":
            if isinstance(value, A.Atom) and value.name in ("true", "false"):
                return z3.BoolVal(value.name == "true")
        elif info.kind == "num":
            if isinstance(value, A.Num):
                return z3.RealVal(f"{value.value.numerator}/{value.value.denominator}")
        elif info.kind in ("int", "range"):
            if isinstance(value, A.Num) and value.value.denominator == 1:
                return z3.IntVal(value.value.numerator)
        elif info.kind == "enum":
            if isinstance(value, A.Atom):
                for i, v in enumerate(info.values):
                    if v == value:
                        return info.sort.constructor(i)()  # type: ignore[attr-defined]
                self.require_value(value, info.name)
        from ..lang.printer import print_term

        raise InternalError(f"{print_term(value)} is not a value of type {info.name}")

    def require_value(self, value: A.Term, t, span=None) -> None:
        """Raise "not encoded" for an atom that is a value of the open
        enumeration ``t`` at run time but not one of the encoding's values (a
        constant that was not gathered): reading it as no value would make a
        formula about it false."""
        info = self.info(t)
        if info.open and isinstance(value, A.Atom) and value not in info.values:
            raise UnsupportedError(f"the constant {value.name} of the open enumeration {info.name}", span or value.span,
                                   "it is not among the constants the encoding gathered from the program, the assumptions, "
                                   "the task and the formulas")

    def fits(self, value: A.Term, t) -> bool:
        info = self.info(t)
        if info.finite:
            if value in info.values:
                return True
            self.require_value(value, t)
            return False
        if info.kind == "num":
            return isinstance(value, A.Num)
        return isinstance(value, A.Num) and value.value.denominator == 1

    def var(self, name: str, t) -> z3.ExprRef:
        info = self.info(t)
        return z3.Const(name, info.sort)

    def range_constraint(self, x: z3.ExprRef, t) -> Optional[z3.BoolRef]:
        info = self.info(t)
        if info.kind == "range":
            return z3.And(x >= info.low, x <= info.high)
        if info.name == "nat":
            return x >= 0
        return None

    def decode(self, value: z3.ExprRef, t) -> A.Term:
        """A model value back to a TeleoR term."""
        info = self.info(t)
        if info.kind == "bool":
            return A.Atom("true" if z3.is_true(value) else "false")
        if info.kind == "enum":
            text = str(value)
            for v in info.values:
                if isinstance(v, A.Atom) and v.name == text:
                    return v
            raise InternalError(f"model value {text} is not in {info.name}")
        return decode_number(value, is_int=info.kind in ("int", "range"))


# Z3 declares enumeration sorts once per context: the same definition is the
# same sort, so they are memoised (immutable values, not configuration); another
# program's different type of the same name gets a distinct sort name.
_ENUM_SORTS: dict[tuple[str, tuple[str, ...]], z3.SortRef] = {}
_ENUM_NAMES: dict[str, int] = {}


def enum_sort(name: str, values: tuple[str, ...]) -> z3.SortRef:
    key = (name, values)
    sort = _ENUM_SORTS.get(key)
    if sort is None:
        n = _ENUM_NAMES.get(name, 0)
        _ENUM_NAMES[name] = n + 1
        sort_name = name if n == 0 else f"{name}~{n}"
        sort, _ = z3.EnumSort(sort_name, list(values))
        _ENUM_SORTS[key] = sort
    return sort


def decode_number(value: z3.ExprRef, *, is_int: bool) -> A.Num:
    if z3.is_int_value(value):
        return A.Num(Fraction(value.as_long()), is_int, "")
    if z3.is_rational_value(value):
        frac = Fraction(value.numerator_as_long(), value.denominator_as_long())
        return A.Num(frac, is_int and frac.denominator == 1, "")
    if z3.is_algebraic_value(value):
        raise UnsupportedError("an irrational model value", None, str(value))
    raise InternalError(f"not a number in the model: {value}")


def num_val(value: Fraction) -> z3.ArithRef:
    return z3.RealVal(f"{value.numerator}/{value.denominator}")


def open_constants(program: Program, sources: Iterable = ()) -> dict[str, tuple[A.Atom, ...]]:
    """The constants read at each open enumeration type, besides its declared
    values, in the order first met: in the program's rules and facts, then in
    ``sources`` (formulas, terms).

    An atom is read at type T where it is an argument of a percept, action,
    procedure, relation or function whose signature gives that position type
    T, or the result of a ``fun`` of result type T.  An atom compared (``=``, ``\\=``) with a
    variable, whose type is not known here, joins every open enumeration (it
    is a value of each at run time), and so does one compared with anything
    but an atom that no enumeration declares.  A constant read at an open type
    that this misses is refused by the encoding (:meth:`Sorts.require_value`).

    >>> from tr_proofs.syntax.parser import parse_program, parse_formula
    >>> from tr_proofs.program.model import build_program
    >>> from tr_proofs.diagnostics import DiagnosticSink
    >>> prog = build_program([parse_program("def thing ::= bottle | ...\\npercept see(thing)")], DiagnosticSink())
    >>> open_constants(prog, [parse_formula("G(not bel see(cup))")])
    {'thing': (Atom(name='cup'),)}
    """
    from dataclasses import fields, is_dataclass

    from ..lang import formula as L

    open_types = {name: td.body for name, td in program.types.items() if isinstance(td.body, A.EnumType) and td.body.open}
    found: dict[str, list[A.Atom]] = {name: [] for name in open_types}
    if not open_types:
        return {}
    declared_anywhere = {v.name for td in program.types.values() if isinstance(td.body, A.EnumType)
                         for v in td.body.values if isinstance(v, A.Atom)}

    def add(atom: A.Atom, type_name: str) -> None:
        body = open_types.get(type_name)
        if body is None or any(isinstance(v, A.Atom) and v.name == atom.name for v in body.values):
            return
        plain = A.Atom(atom.name)
        if plain not in found[type_name]:
            found[type_name].append(plain)

    def type_name(t) -> Optional[str]:
        if isinstance(t, A.ModedType):
            t = t.type
        if isinstance(t, A.TypeName) and not t.args:
            return t.name
        return None

    def signature(functor: str):
        for table in (program.percepts, program.actions, program.procedures, program.relations, program.functions):
            info = table.get(functor)
            if info is not None:
                return info.sig
        return None

    def typed(term, t) -> None:
        name = type_name(t)
        if isinstance(term, A.Atom) and name is not None:
            add(term, name)

    def compared(a, b) -> None:
        for atom, other in ((a, b), (b, a)):
            if not isinstance(atom, A.Atom):
                continue
            if isinstance(other, A.Var) or (atom.name not in declared_anywhere and not isinstance(other, A.Atom)):
                for name in open_types:
                    add(atom, name)

    def visit(node) -> None:
        if isinstance(node, tuple):
            for x in node:
                visit(x)
            return
        if not is_dataclass(node) or isinstance(node, type):
            return
        if isinstance(node, A.Compound):
            sig = signature(node.functor)
            if sig is not None and len(sig.params) == len(node.args):
                for arg, p in zip(node.args, sig.params):
                    typed(arg, p.base_type)
        elif isinstance(node, A.FunRule) and isinstance(node.head, (A.Compound, A.Atom)):
            sig = signature(A.call_key(node.head)[0])
            if sig is not None and sig.result is not None:
                typed(node.result, sig.result)
        elif isinstance(node, (A.Comparison, L.Compare)) and node.op in ("=", "\\="):
            compared(node.left, node.right)
        for fl in fields(node):
            if fl.name != "span":
                visit(getattr(node, fl.name))

    for info in program.procedures.values():
        if info.definition is not None:
            visit(info.definition)
    for table in (program.relations, program.functions, program.acts):
        for info in table.values():
            visit(tuple(info.rules))
    for source in sources:
        if source is not None:
            visit(source)
    return {name: tuple(atoms) for name, atoms in found.items() if atoms}
