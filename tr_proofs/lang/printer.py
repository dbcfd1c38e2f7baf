"""Printing the AST back to TeleoR source.

Terms print as TeleoR writes them, ``turn(right, 0.5)``; numbers keep the text
they were written with (``3.0`` stays ``3.0``), and solver values print as
decimals or ``p/q``.  ``parse(print(x)) == x`` up to source spans.
"""

from __future__ import annotations

from fractions import Fraction

from . import ast as A


def print_number(value: Fraction) -> str:
    """A rational as TeleoR source: an integer, a finite decimal, or ``p/q``."""
    if value.denominator == 1:
        return str(value.numerator)
    d = value.denominator
    twos = fives = 0
    while d % 2 == 0:
        d //= 2
        twos += 1
    while d % 5 == 0:
        d //= 5
        fives += 1
    if d == 1:
        digits = max(twos, fives)
        scaled = value * 10**digits
        sign = "-" if scaled < 0 else ""
        n = abs(scaled.numerator)
        whole, frac = divmod(n, 10**digits)
        return f"{sign}{whole}.{str(frac).rjust(digits, '0')}"
    return f"{value.numerator}/{value.denominator}"


def _num(t: A.Num) -> str:
    if t.text:
        return t.text
    text = print_number(t.value)
    if not t.is_int and "." not in text and "/" not in text:
        text += ".0"
    return text


_ATOM_START = set("abcdefghijklmnopqrstuvwxyz")
_ATOM_CHARS = _ATOM_START | set("ABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_")


def print_atom(name: str) -> str:
    if name and name[0] in _ATOM_START and all(c in _ATOM_CHARS for c in name):
        return name
    escaped = name.replace("\\", "\\\\").replace("'", "\\'").replace("\n", "\\n")
    return f"'{escaped}'"


def print_string(value: str) -> str:
    escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


def print_args(args) -> str:
    return "(" + ", ".join(print_term(a) for a in args) + ")"


# Binding strength of term operators: higher binds tighter.
_TERM_PREC = {
    "<>": 1, "++": 1, "union": 1, "diff": 1, "inter": 1,
    "+": 2, "-": 2,
    "*": 3, "/": 3, "//": 3, "mod": 3, "rem": 3, ">>": 3, "<<": 3, "/\\": 3, "\\/": 3,
    "**": 4,
}
_RIGHT_ASSOC = {"**"}


def print_term(t: A.Term, prec: int = 0) -> str:
    """A term as TeleoR source."""
    if isinstance(t, A.Var):
        return t.name
    if isinstance(t, A.Atom):
        return print_atom(t.name)
    if isinstance(t, A.Num):
        text = _num(t)
        # a negative number as the right operand of an operator needs parentheses
        return f"({text})" if prec > 0 and text.startswith("-") else text
    if isinstance(t, A.Str):
        return print_string(t.value)
    if isinstance(t, A.Compound):
        return print_atom(t.functor) + print_args(t.args)
    if isinstance(t, A.Apply):
        return print_term(t.fn, 5) + print_args(t.args)
    if isinstance(t, A.ListTerm):
        inner = ", ".join(print_term(a) for a in t.items)
        if t.tail is None:
            return f"[{inner}]"
        if t.bar:
            return f"[{inner} | {print_term(t.tail)}]"
        if isinstance(t.tail, A.Var) and t.tail.anonymous:
            return f"[{inner},..]"
        return f"[{inner},..{print_term(t.tail)}]"
    if isinstance(t, A.TupleTerm):
        if len(t.items) == 1:
            return print_term(t.items[0])
        return "(" + ", ".join(print_term(a) for a in t.items) + ")"
    if isinstance(t, A.BinOp):
        p = _TERM_PREC.get(t.op, 2)
        lp, rp = (p + 1, p) if t.op in _RIGHT_ASSOC else (p, p + 1)
        text = f"{print_term(t.left, lp)} {t.op} {print_term(t.right, rp)}"
        return f"({text})" if p < prec else text
    if isinstance(t, A.UnOp):
        if t.op == "$":
            return "$" + print_term(t.arg)
        text = t.op + print_term(t.arg, 5)
        return f"({text})" if prec > 4 else text
    if isinstance(t, A.SetTerm):
        return "{" + ", ".join(print_term(a) for a in t.items) + "}"
    if isinstance(t, A.AgentHandle):
        text = print_term(t.name, 5)
        if t.thread is not None:
            text += ":" + print_term(t.thread, 5)
        if t.host is not None:
            text += "@" + print_term(t.host, 5)
        return text
    if isinstance(t, A.Comprehension):
        return f"[{print_term(t.elem)} :: {print_condition(t.cond)}]"
    # terms introduced by the logic layer (EnvRef) print through their own printer
    name = getattr(t, "name", None)
    if name is not None:
        return name + ("'" if getattr(t, "primed", False) else "")
    raise TypeError(f"cannot print term {t!r}")


def print_type(t: A.TypeExpr) -> str:
    if isinstance(t, A.TypeName):
        if not t.args:
            return print_atom(t.name)
        return print_atom(t.name) + "(" + ", ".join(print_type(a) for a in t.args) + ")"
    if isinstance(t, A.TypeVar):
        return t.name
    if isinstance(t, A.TupleType):
        return "(" + ", ".join(print_type(a) for a in t.items) + ")"
    if isinstance(t, A.ModedType):
        return (t.mode or "") + (print_type(t.type) if t.type is not None else "")
    if isinstance(t, A.CodeType):
        text = t.kind + "(" + ", ".join(print_type(a) for a in t.args) + ")"
        if t.result is not None:
            text += " -> " + print_type(t.result)
        return text
    raise TypeError(f"cannot print type {t!r}")


def print_condition(c: A.Condition) -> str:
    raise NotImplementedError("print_condition: being written (issue 2, printer)")
