"""Which values a type holds, at run time.

Used to validate percept facts against the percept declarations and by the
``type(T, Ty)`` and ``isa(T, Ty)`` built-ins.  The built-in types follow the
manual's subtype chain (Built In Types): ``nat < int < num < atomic < term``,
``atom < atomic``, ``string < atomic``, ``list(T)``, ``set(T)``, tuples.
``int`` and ``nat`` hold the numbers written or computed as integers (``3``,
not ``3.0``), as the static type check has it.  An enumeration holds its
values; an open one (``def thing ::= bottle | drop | ...``) also holds any
atom it does not name.  A range ``1 .. 16`` holds those integers.

>>> from tr_proofs.lang.ast import Num, TypeName
>>> from tr_proofs.program.model import Program
>>> value_has_type(Program(), Num.of(3), TypeName("nat")) is None
True
>>> value_has_type(Program(), Num.of("3.0"), TypeName("int"))
'3.0 is not an int'
"""

from __future__ import annotations

from typing import Optional

from ..lang import ast as A
from ..program.model import Program
from ..lang.printer import print_term

_ANY = ("term", "any", "atomic")


def type_from_term(t: A.Term) -> Optional[A.TypeExpr]:
    """A type written as a term (the second argument of ``type/2``, or an
    enumeration constructor's argument types): ``list(block)`` ->
    ``TypeName('list', (TypeName('block'),))``."""
    if isinstance(t, A.Atom):
        return A.TypeName(t.name)
    if isinstance(t, A.Compound):
        if t.functor in ("!", "?", "??") and len(t.args) == 1:
            return A.ModedType(t.functor, type_from_term(t.args[0]))
        if not t.args:
            return A.TypeName(t.functor)
        args = tuple(type_from_term(a) for a in t.args)
        if any(a is None for a in args):
            return None
        return A.TypeName(t.functor, args)  # type: ignore[arg-type]
    if isinstance(t, A.Var):
        return A.TypeVar(t.name)
    if isinstance(t, A.TupleTerm):
        items = tuple(type_from_term(a) for a in t.items)
        if any(a is None for a in items):
            return None
        return A.TupleType(items)  # type: ignore[arg-type]
    return None


def value_has_type(program: Program, term: A.Term, type_: Optional[A.TypeExpr]) -> Optional[str]:
    """None when the ground ``term`` is a value of ``type_``, otherwise a
    message that says why not."""
    return _check(program, term, type_, {}, frozenset())


def _check(program: Program, term: A.Term, type_, env: dict, seen: frozenset) -> Optional[str]:
    if type_ is None:
        return None
    if isinstance(type_, A.ModedType):
        return _check(program, term, type_.type, env, seen)
    if isinstance(type_, A.TypeVar):
        bound = env.get(type_.name)
        return None if bound is None else _check(program, term, bound, env, seen)
    if isinstance(type_, A.CodeType):
        return None
    if isinstance(type_, A.TupleType):
        if not isinstance(term, A.TupleTerm) or len(term.items) != len(type_.items):
            return f"{_show(term)} is not a tuple of {len(type_.items)} items"
        for item, ty in zip(term.items, type_.items):
            problem = _check(program, item, ty, env, seen)
            if problem:
                return problem
        return None
    if not isinstance(type_, A.TypeName):
        return None
    name = type_.name
    if name in _ANY:
        if name == "atomic" and not isinstance(term, (A.Num, A.Atom, A.Str)):
            return f"{_show(term)} is not atomic (a number, atom or string)"
        return None
    if name in ("num", "int", "nat"):
        if not isinstance(term, A.Num):
            return f"{_show(term)} is not a number ({name} expected)"
        if name in ("int", "nat") and not term.is_int:
            return f"{_show(term)} is not an int"
        if name == "nat" and term.value < 0:
            return f"{_show(term)} is not a nat (a natural number)"
        return None
    if name == "atom":
        if isinstance(term, A.Atom) or (isinstance(term, A.Compound) and not term.args):
            return None
        return f"{_show(term)} is not an atom"
    if name == "string":
        return None if isinstance(term, A.Str) else f"{_show(term)} is not a string"
    if name in ("list", "set") and len(type_.args) <= 1:
        if name == "list":
            if not isinstance(term, A.ListTerm):
                return f"{_show(term)} is not a list"
            items = _list_items(term)
            if items is None:
                return f"{_show(term)} is not a closed list"
        else:
            if not isinstance(term, A.SetTerm):
                return f"{_show(term)} is not a set"
            items = list(term.items)
        if type_.args:
            for item in items:
                problem = _check(program, item, type_.args[0], env, seen)
                if problem:
                    return problem
        return None
    td = program.types.get(name)
    if td is None:
        # a type this version does not know (agent_handle, ...): accept; the
        # static checks report unknown type names
        return None
    local_env = dict(env)
    for param, arg in zip(td.params, type_.args):
        local_env[param] = arg
    body = td.body
    if isinstance(body, A.RangeType):
        if not isinstance(term, A.Num) or not term.is_int:
            return f"{_show(term)} is not an integer in {name} ({body.low} .. {body.high})"
        if not (body.low <= term.value <= body.high):
            return f"{_show(term)} is not in {name} ({body.low} .. {body.high})"
        return None
    if isinstance(body, A.MacroType):
        if name in seen:
            return f"type {name} is defined in terms of itself"
        for alt in body.alternatives:
            if _check(program, term, alt, local_env, seen | {name}) is None:
                return None
        return f"{_show(term)} is not a value of type {name}"
    if isinstance(body, A.EnumType):
        for value in body.values:
            if _matches_enum_value(program, term, value, local_env, seen):
                return None
        if body.open and (isinstance(term, A.Atom) or (isinstance(term, A.Compound) and not term.args)):
            return None
        shown = " | ".join(_show(v) for v in body.values) + (" | ..." if body.open else "")
        return f"{_show(term)} is not a value of type {name} ({shown})"
    return None


def _matches_enum_value(program: Program, term: A.Term, value: A.Term, env: dict, seen: frozenset) -> bool:
    if isinstance(value, A.Compound) and value.args:
        # a constructor: its arguments are types
        if not isinstance(term, A.Compound) or term.functor != value.functor or len(term.args) != len(value.args):
            return False
        for arg, arg_type in zip(term.args, value.args):
            if _check(program, arg, type_from_term(arg_type), env, seen) is not None:
                return False
        return True
    from .terms import same_value

    return same_value(term, value)


def _list_items(t: A.ListTerm) -> Optional[list[A.Term]]:
    items: list[A.Term] = []
    cur: A.Term = t
    while isinstance(cur, A.ListTerm):
        items.extend(cur.items)
        if cur.tail is None:
            return items
        cur = cur.tail
    return None


def values_of_type(program: Program, type_: Optional[A.TypeExpr]) -> Optional[list[A.Term]]:
    """The values of a finite type in declaration order (an enumeration of
    constants, a range, a union of those), or None when the type is infinite,
    open or not known."""
    return _values(program, type_, frozenset())


def _values(program: Program, type_, seen: frozenset) -> Optional[list[A.Term]]:
    if isinstance(type_, A.ModedType):
        return _values(program, type_.type, seen)
    if not isinstance(type_, A.TypeName) or type_.args:
        return None
    td = program.types.get(type_.name)
    if td is None or td.params or type_.name in seen:
        return None
    body = td.body
    if isinstance(body, A.RangeType):
        return [A.Num.of(i) for i in range(body.low, body.high + 1)]
    if isinstance(body, A.EnumType):
        if body.open or any(isinstance(v, A.Compound) and v.args for v in body.values):
            return None
        return list(body.values)
    if isinstance(body, A.MacroType):
        out: list[A.Term] = []
        for alt in body.alternatives:
            vals = _values(program, alt, seen | {type_.name})
            if vals is None:
                return None
            out.extend(v for v in vals if v not in out)
        return out
    return None


def _show(t: A.Term) -> str:
    try:
        return print_term(t)
    except TypeError:
        return repr(t)
