"""Static checks of TeleoR programs (being completed: issue 2, item 5)."""

from __future__ import annotations

from typing import Optional

from ..diagnostics import DiagnosticSink
from . import ast as A
from .model import Program


def check_program(program: Program, sink: DiagnosticSink) -> None:
    """Type, mode and reference checks of a whole program; errors go to ``sink``."""


def term_fits_type(program: Program, term: A.Term, type_: A.TypeExpr) -> Optional[str]:
    """None when the ground or partly ground ``term`` can have type ``type_``,
    otherwise a message saying why not."""
    if isinstance(type_, A.ModedType):
        type_ = type_.type
    if not isinstance(type_, A.TypeName) or isinstance(term, A.Var):
        return None
    name = type_.name
    if name in ("num", "int", "nat"):
        if not isinstance(term, A.Num):
            return f"{_show(term)} is not a number ({name} expected)"
        if name in ("int", "nat") and not term.is_int:
            return f"{_show(term)} is not an int"
        return None
    values = program.enum_values(name)
    if values is not None and isinstance(term, A.Atom):
        td = program.types[name]
        if term not in values and not td.body.open:
            shown = " | ".join(_show(v) for v in values)
            return f"{term.name} is not a value of type {name} ({shown})"
    return None


def check_ground_call(program: Program, term: A.Term, sink: DiagnosticSink, what: str = "call") -> None:
    if not isinstance(term, (A.Compound, A.Atom)):
        sink.error(term.span, f"the {what} must be a procedure call such as get_close_to(bottle)")
        return
    name, arity = A.call_key(term)
    info = program.procedures.get(name)
    if info is None or info.definition is None:
        sink.error(term.span, f"the {what} {name} is not a defined TeleoR procedure")
        return
    if info.arity != arity:
        sink.error(term.span, f"{name} takes {info.arity} argument{'s' if info.arity != 1 else ''}, not {arity}")
        return
    if not A.is_ground(term):
        sink.error(term.span, f"the {what} must be ground")
        return
    if info.sig is not None:
        for arg, param in zip(A.head_args(term), info.sig.params):
            problem = term_fits_type(program, arg, param.base_type)
            if problem:
                sink.error(arg.span or term.span, problem)


def _show(t: A.Term) -> str:
    from .printer import print_term

    return print_term(t)
