"""Printing the AST back to TeleoR source.

Terms print as TeleoR writes them, ``turn(right, 0.5)``; numbers keep the text
they were written with (``3.0`` stays ``3.0``), and solver values print as
decimals or ``p/q``.  For everything the parser builds,

    parse(print(x)) == x        (up to source spans)

which ``tests/syntax/test_roundtrip.py`` checks on generated programs, theories
and formulas and on every corpus file.

The public functions, one per syntactic category:

* :func:`print_term`, :func:`print_number`, :func:`print_type`: terms, rationals, types;
* :func:`print_condition`: QuLog conditions (rule guards, ``bel`` queries);
* :func:`print_tel_action`, :func:`print_qactions`: the action of a TeleoR rule,
  and a ``;`` sequence of QuLog actions;
* :func:`print_formula`: formulas, ASCII or (``unicode=True``) with ∧ ∨ ¬ ⇒ ⇔ ∀ ∃ ⊢;
* :func:`print_item`, :func:`print_module`: one program or theory item, a whole file.

Each printer writes the fewest parentheses that the grammar needs to read the
text back as the same tree.
"""

from __future__ import annotations

import re
from fractions import Fraction
from typing import Iterable, Optional, Sequence, Union

from . import formula as L
from . import ast as A


def print_number(value: Fraction) -> str:
    """A rational as TeleoR source: an integer, a finite decimal, or ``p/q``.

    >>> print_number(Fraction(1, 2)), print_number(Fraction(-3)), print_number(Fraction(1, 3))
    ('0.5', '-3', '1/3')
    """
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
    """An atom, quoted when it is not a plain lower-case name: ``'Hello world'``."""
    if name and name[0] in _ATOM_START and all(c in _ATOM_CHARS for c in name):
        return name
    escaped = name.replace("\\", "\\\\").replace("'", "\\'").replace("\n", "\\n")
    return f"'{escaped}'"


def print_string(value: str) -> str:
    escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    return f'"{escaped}"'


def print_args(args) -> str:
    return "(" + ", ".join(print_term(a) for a in args) + ")"


# ------------------------------------------------------------------------ terms

# Binding strength of the term grammar's levels, loosest first (teleor.lark's
# concat_term ... primary; the manual's operator table, Section 8).
_P_CONCAT, _P_ADD, _P_MUL, _P_NEG, _P_POW, _P_HASH, _P_HANDLE, _P_PRIMARY = range(1, 9)

_TERM_PREC = {
    "<>": _P_CONCAT, "++": _P_CONCAT,
    "+": _P_ADD, "-": _P_ADD, "union": _P_ADD, "diff": _P_ADD, "/\\": _P_ADD, "\\/": _P_ADD,
    "*": _P_MUL, "/": _P_MUL, "//": _P_MUL, "mod": _P_MUL, "rem": _P_MUL, ">>": _P_MUL,
    "<<": _P_MUL, "inter": _P_MUL,
    "**": _P_POW,
}


def _operand_levels(op: str) -> tuple[int, int]:
    """The least binding strength each operand of ``op`` may have unbracketed."""
    p = _TERM_PREC.get(op, _P_ADD)
    if p == _P_CONCAT:  # <> and ++ associate to the right
        return p + 1, p
    if p == _P_POW:  # hash_term ** unary_term
        return _P_HASH, _P_NEG
    return p, p + 1


def print_term(t: A.Term, prec: int = 0) -> str:
    """A term as TeleoR source; ``prec`` is the binding strength the context
    needs (0: any term), and the term is bracketed when it binds more loosely.

    >>> print_term(A.Compound("turn", (A.Atom("right"), A.Num.of("0.5"))))
    'turn(right, 0.5)'
    """
    if isinstance(t, A.Var):
        return t.name
    if isinstance(t, A.Atom):
        return print_atom(t.name)
    if isinstance(t, A.Num):
        text = _num(t)
        # a negative number as an operand of an operator needs parentheses
        return f"({text})" if prec > 0 and text.startswith("-") else text
    if isinstance(t, A.Str):
        return print_string(t.value)
    if isinstance(t, A.Compound):
        return print_atom(t.functor) + print_args(t.args)
    if isinstance(t, A.Apply):
        return print_term(t.fn, _P_PRIMARY) + print_args(t.args)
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
            return print_term(t.items[0], prec)
        return "(" + ", ".join(print_term(a) for a in t.items) + ")"
    if isinstance(t, A.BinOp):
        p = _TERM_PREC.get(t.op, _P_ADD)
        lp, rp = _operand_levels(t.op)
        text = f"{print_term(t.left, lp)} {t.op} {print_term(t.right, rp)}"
        return f"({text})" if p < prec else text
    if isinstance(t, A.UnOp):
        if t.op == "$":
            return "$" + print_term(t.arg, _P_PRIMARY)
        p = _P_HASH if t.op == "#" else _P_NEG
        text = t.op + print_term(t.arg, p)
        return f"({text})" if p < prec else text
    if isinstance(t, A.SetTerm):
        return "{" + ", ".join(print_term(a) for a in t.items) + "}"
    if isinstance(t, A.AgentHandle):
        text = print_term(t.name, _P_PRIMARY)
        if t.thread is not None:
            text += ":" + print_term(t.thread, _P_PRIMARY)
        if t.host is not None:
            text += "@" + print_term(t.host, _P_PRIMARY)
        return f"({text})" if _P_HANDLE < prec else text
    if isinstance(t, A.Comprehension):
        open_, close = ("{", "}") if t.kind == "set" else ("[", "]")
        return f"{open_}{print_term(t.elem)} :: {_cond(t.cond, _C_EXISTS)}{close}"
    if isinstance(t, L.EnvRef):
        return print_atom(t.name) + ("'" if t.primed else "")
    raise TypeError(f"cannot print term {t!r}")


# ------------------------------------------------------------------------ types


def print_type(t: A.TypeExpr) -> str:
    """A type expression: ``num``, ``list(block)``, ``?int``, ``fun(num) -> num``."""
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


_MODES = ("!", "?", "??")


def _constructor_arg(t: A.Term) -> str:
    """An argument type of an enumeration constructor, which the parser keeps as
    a term (``list(T)``, a mode ``?t`` as ``'?'(t)``, ``fun(A) -> R`` as
    ``'->'(fun(A), R)``)."""
    if isinstance(t, A.Atom):
        return print_atom(t.name)
    if isinstance(t, A.Var):
        return t.name
    if isinstance(t, A.TupleTerm):
        return "(" + ", ".join(_constructor_arg(a) for a in t.items) + ")"
    if isinstance(t, A.Compound):
        if t.functor in _MODES and len(t.args) == 1:
            return t.functor + _constructor_arg(t.args[0])
        if t.functor == "->" and len(t.args) == 2:
            return _constructor_arg(t.args[0]) + " -> " + _constructor_arg(t.args[1])
        return print_atom(t.functor) + "(" + ", ".join(_constructor_arg(a) for a in t.args) + ")"
    return print_term(t)


#: an operator naming a constructor, written bare before its bracket (teleor.lark's OPNAME)
_OPERATOR_NAME = re.compile(r"[~#&*+\-/<=>?@^\\:!]+")


def _enum_value(t: A.Term) -> str:
    if isinstance(t, A.Compound):
        name = t.functor if _OPERATOR_NAME.fullmatch(t.functor) else print_atom(t.functor)
        return name + "(" + ", ".join(_constructor_arg(a) for a in t.args) + ")"
    return print_term(t)


def print_type_body(body: Union[A.EnumType, A.RangeType, A.MacroType]) -> str:
    """The right-hand side of a ``def``, with its ``::=`` or ``==``."""
    if isinstance(body, A.RangeType):
        text = f"{body.low} .. {body.high}"
        return "::= " + (f"({text})" if body.parenthesized else text)
    if isinstance(body, A.EnumType):
        parts = [_enum_value(v) for v in body.values]
        if body.open:
            parts.append("...")
        text = " | ".join(parts)
        return "::= " + (f"({text})" if body.parenthesized else text)
    if isinstance(body, A.MacroType):
        return "== " + " || ".join(print_type(a) for a in body.alternatives)
    raise TypeError(f"cannot print type definition body {body!r}")


# ------------------------------------------------------------------- conditions

# Where a condition stands decides what it may be unbracketed (teleor.lark):
#   _C_CONJ    `conditions`: a conjunction or any a_condition
#   _C_EXISTS  `exists_conditions`: also `exists Vs a_condition`
#   _C_NOT     after `not`: `exists Vs simple_condition` or an a_condition
#   _C_A       `a_condition`: not, once, forall, or a simple condition
#   _C_SIMPLE  `simple_condition`: a call, a comparison, true/false, (...)
_C_CONJ, _C_EXISTS, _C_NOT, _C_A, _C_SIMPLE = range(5)


def print_condition(c: A.Condition) -> str:
    """A QuLog condition, as it stands in a rule guard.

    >>> g = A.Conj((A.Query(A.Compound("see", (A.Var("Th"), A.Atom("near"), A.Var("_")))),
    ...             A.Negation(A.Query(A.Atom("holding")))))
    >>> print_condition(g)
    'see(Th, near, _) & not holding'
    """
    return _cond(c, _C_CONJ)


def _vars(names: Sequence[str]) -> str:
    return ", ".join(names)


_ANYWHERE = frozenset((_C_CONJ, _C_EXISTS, _C_NOT, _C_A, _C_SIMPLE))
_STANDS_IN = {
    "conj": frozenset((_C_CONJ, _C_EXISTS)),
    "exists": frozenset((_C_EXISTS, _C_NOT)),
    "a": frozenset((_C_CONJ, _C_EXISTS, _C_NOT, _C_A)),
    "simple": _ANYWHERE,
    "n_of": frozenset((_C_EXISTS,)),  # `N of ...` is an exists_conditions
}


def _cond_kind(c: A.Condition) -> str:
    if isinstance(c, A.Conj) and len(c.items) != 1:
        return "conj"
    if isinstance(c, A.Conj):
        return _cond_kind(c.items[0])
    if isinstance(c, A.ExistsCond):
        return "exists"
    if isinstance(c, (A.Negation, A.Once, A.ForallCond)):
        return "a"
    if isinstance(c, A.NOf):
        return "n_of"
    return "simple"


def _cond(c: A.Condition, where: int) -> str:
    """``c`` standing in position ``where``, bracketed when the grammar needs it
    (a bracketed condition is a simple condition holding exists_conditions)."""
    if where not in _STANDS_IN[_cond_kind(c)]:
        return "(" + _cond(c, _C_EXISTS) + ")"
    if isinstance(c, A.Conj):
        if not c.items:
            return "true"
        if len(c.items) == 1:
            return _cond(c.items[0], where)
        return " & ".join(_cond(item, _C_A) for item in c.items)
    if isinstance(c, A.ExistsCond):
        body = _cond(c.body, _C_SIMPLE if where == _C_NOT else _C_A)
        return f"exists {_vars(c.vars)} {body}"
    if isinstance(c, A.Negation):
        return "not " + _cond(c.body, _C_NOT)
    if isinstance(c, A.Once):
        return "once " + _cond(c.body, _C_A)
    if isinstance(c, A.ForallCond):
        ante = _cond(c.antecedent, _C_EXISTS)
        cons = _cond(c.consequent, _C_EXISTS)
        return f"forall {_vars(c.vars)} ({ante} => {cons})"
    if isinstance(c, A.NOf):
        if c.vars:
            return f"{print_term(c.count)} of {_vars(c.vars)} :: {_cond(c.body, _C_EXISTS)}"
        if isinstance(c.body, A.ExistsCond):
            return f"{print_term(c.count)} of exists {_vars(c.body.vars)} {_cond(c.body.body, _C_CONJ)}"
        return f"{print_term(c.count)} of {_cond(c.body, _C_CONJ)}"
    if isinstance(c, A.Truth):
        return "true" if c.value else "false"
    if isinstance(c, A.Query):
        return print_term(c.term)
    if isinstance(c, A.Comparison):
        return f"{print_term(c.left)} {c.op} {print_term(c.right)}"
    if isinstance(c, A.TypeTest):
        return f"type({print_term(c.term)}, {print_type(c.type)})"
    if isinstance(c, A.OpaqueCondition):
        return c.text
    raise TypeError(f"cannot print condition {c!r}")


# ---------------------------------------------------------------------- actions


def print_tel_action(a: A.TelAction) -> str:
    """The action of a TeleoR rule: ``()``, ``move(Fs), turn(Dir, Ts)``,
    ``[turn(left, 0.5):7, move(2)]``."""
    if a.timed is not None:
        steps = [print_term(act) + ("" if d is None else ":" + print_term(d)) for act, d in a.timed]
        return "[" + ", ".join(steps) + "]"
    if not a.items:
        return "()"
    text = ", ".join(print_term(item) for item in a.items)
    return f"({text})" if a.parenthesized and len(a.items) > 1 else text


def print_qactions(actions: Union[A.ActionSeq, Iterable[A.QAction]]) -> str:
    """A ``;`` sequence of QuLog actions (an act rule's body, a TeleoR rule's
    ``++`` part)."""
    items = actions.actions if isinstance(actions, A.ActionSeq) else tuple(actions)
    return " ; ".join(_qaction(q) for q in items)


def _qaction(q: A.QAction) -> str:
    if isinstance(q, A.QCall):
        return print_term(q.term)
    if isinstance(q, A.QSend):
        return f"{print_term(q.message)} {q.op} {print_term(q.target)}"
    if isinstance(q, A.QAssign):
        return f"{print_atom(q.name)} {q.op} {print_term(q.value)}"
    if isinstance(q, A.QBlock):
        if q.body is None or not q.body.actions:
            return "{}"
        return "{" + print_qactions(q.body) + "}"
    if isinstance(q, A.QForall):
        return f"forall {_vars(q.vars)} {{{_cond(q.cond, _C_EXISTS)} ~> {print_qactions(q.body)}}}"
    if isinstance(q, A.QCase):
        alts = [f"{_cond(c, _C_CONJ)} ~> {print_qactions(seq)}" for c, seq in q.alternatives]
        return f"{q.keyword} {{{'  '.join(alts + _timeout(q.timeout))}}}"
    if isinstance(q, A.QReceive):
        alts = [_receive_alt(a) for a in q.alternatives]
        return f"receive {{{'  '.join(alts + _timeout(q.timeout))}}}"
    if isinstance(q, A.QFrom):
        return f"{print_term(q.message)} {q.op} {print_term(q.source)}" + _guard(q.guard)
    if isinstance(q, A.QTry):
        handlers = "  ".join(f"{print_term(h.pattern)}{_guard(h.guard)} ~> {print_qactions(h.body)}" for h in q.handlers)
        return f"try {_qaction(q.body)} except {{{handlers}}}"
    if isinstance(q, A.QRepeat):
        body = _qaction(q.body)
        if q.until is None:
            return f"repeat {body}"
        # a repeat inside keeps its own until only in a block
        if isinstance(q.body, A.QRepeat) and q.body.until is None:
            body = "{" + body + "}"
        return f"repeat {body} until {_cond(q.until, _C_A)}"
    if isinstance(q, A.QAtomic):
        return f"atomic_action {_qaction(q.body)}"
    if isinstance(q, A.QWait):
        return f"wait({_cond(q.cond, _C_CONJ)})"
    if isinstance(q, A.QQuery):
        return f"?({_cond(q.cond, _C_EXISTS)})"
    if isinstance(q, A.QOpaque):
        return q.text
    raise TypeError(f"cannot print action {q!r}")


def _guard(c: Optional[A.Condition]) -> str:
    return "" if c is None else " :: " + _cond(c, _C_CONJ)


def _timeout(t: Optional[tuple[A.Term, A.ActionSeq]]) -> list[str]:
    return [] if t is None else [f"timeout {print_term(t[0])} ~> {print_qactions(t[1])}"]


def _receive_alt(a: A.ReceiveAlt) -> str:
    if a.kind == "query":
        head = f"query {print_term(a.message)} from_thread {print_term(a.source)}"
    else:
        head = f"{print_term(a.message)} {a.kind} {print_term(a.source)}"
    return f"{head}{_guard(a.guard)} ~> {print_qactions(a.body)}"


def print_tel_rule(r: A.TelRule) -> str:
    """``guard [commit_while C] [min_time T] ~> action [++ pp]`` or ``guard ~+> pp``."""
    text = print_condition(r.guard)
    if r.while_kind is not None:
        text += " " + r.while_kind
        if r.while_cond is not None:
            text += " " + print_condition(r.while_cond)
        if r.min_time is not None:
            text += " min_time " + print_term(r.min_time)
    if r.pp_only:
        return text + " ~+> " + print_qactions(r.pp or ())
    action = print_tel_action(r.action) if r.action is not None else "()"
    text += " ~> " + action
    if r.pp is not None:
        text += " ++ " + print_qactions(r.pp)
    return text


# ------------------------------------------------------------------------ items


def _signature(s: A.Signature) -> str:
    text = print_atom(s.name) + "(" + ", ".join(_param(p) for p in s.params) + ")"
    if s.result is not None:
        text += " -> " + print_type(s.result)
    return text


def _param(p: A.Param) -> str:
    text = print_type(p.type)
    if p.name is not None:
        text = f"{p.name}: {text}"
    if p.default is not None:
        text += " default " + print_term(p.default)
    return text


def _doc(doc: Optional[str]) -> str:
    return "" if doc is None else " " + print_string(doc)


def print_item(item: A.Item) -> str:
    """One program or theory item as source text (a procedure spans several
    lines; nothing else does)."""
    if isinstance(item, A.TypeDef):
        head = print_atom(item.name)
        if item.params:
            head += "(" + _vars(item.params) + ")"
        return f"def {head} {print_type_body(item.body)}{_doc(item.doc)}"
    if isinstance(item, A.Declaration) and item.colon and len(item.signatures) == 1 and item.kind in _CODE_KINDS:
        s = item.signatures[0]
        text = f"{print_atom(s.name)} : {item.kind}(" + ", ".join(_param(p) for p in s.params) + ")"
        if s.result is not None:
            text += " -> " + print_type(s.result)
        return text + _doc(item.doc)
    if isinstance(item, A.Declaration):
        sigs = ", ".join(_signature(s) for s in item.signatures)
        return f"{item.kind} {sigs}{_doc(item.doc)}"
    if isinstance(item, A.GlobalNum):
        return f"{item.kind} {print_atom(item.name)} := {print_term(item.value)}"
    if isinstance(item, A.Directive):
        return "?- " + print_term(item.goal)
    if isinstance(item, A.RelRule):
        text = print_term(item.head)
        if item.guard is not None:
            text += " :: " + print_condition(item.guard)
        if item.body is not None:
            text += " <= " + print_condition(item.body)
        return text
    if isinstance(item, A.FunRule):
        text = print_term(item.head)
        if item.guard is not None:
            text += " :: " + print_condition(item.guard)
        return text + " -> " + print_term(item.result)
    if isinstance(item, A.ActRule):
        text = print_term(item.head)
        if item.guard is not None:
            text += " :: " + print_condition(item.guard)
        return text + " ~> " + print_qactions(item.body)
    if isinstance(item, A.Procedure):
        return _procedure(item)
    if isinstance(item, A.Import):
        return "import " + print_string(item.path)
    if isinstance(item, A.EnvDecl):
        return "env " + ", ".join(f"{print_atom(v.name)} : {print_type(v.type)}" for v in item.vars)
    if isinstance(item, A.Actuated):
        return "actuated " + ", ".join(print_atom(n) for n in item.names)
    if isinstance(item, A.Init):
        return "init " + print_formula(item.formula)
    if isinstance(item, A.Assume):
        return f"assume ({item.label}) {print_atom(item.kind)}: {print_formula(item.formula)}"
    if isinstance(item, A.Task):
        return "task " + print_term(item.call)
    raise TypeError(f"cannot print item {item!r}")


_CODE_KINDS = ("rel", "act", "dyn", "tel", "fun")


def _procedure(p: A.Procedure) -> str:
    lines = [f"{print_atom(p.name)}{print_args(p.params)} {{"]
    start, end = p.reactive if p.reactive is not None else (-1, -1)
    for i, rule in enumerate(p.rules):
        if i == start:
            lines.append("    >>>")
        if i == end:
            lines.append("    <<<")
        lines.append("    " + print_tel_rule(rule))
    if p.reactive is not None and end == len(p.rules):
        if start == end:
            lines.append("    >>>")
        lines.append("    <<<")
    lines.append("}")
    return "\n".join(lines)


def print_module(items: Union[A.Module, Iterable[A.Item]]) -> str:
    """A whole file: one item a line, each procedure (with the ``tel``
    declarations just before it) set apart by blank lines; ends with a newline."""
    if isinstance(items, A.Module):
        items = items.items
    items = list(items)
    out: list[str] = []
    for i, item in enumerate(items):
        starts_block = isinstance(item, A.Procedure) or _declares_next(items, i)
        after_block = i > 0 and isinstance(items[i - 1], A.Procedure)
        if out and (after_block or (starts_block and not _declares_next(items, i - 1))):
            out.append("")
        out.append(print_item(item))
    return "\n".join(out) + "\n" if out else ""


def _declares_next(items: Sequence[A.Item], i: int) -> bool:
    """Is ``items[i]`` a procedure declaration directly followed by a procedure?"""
    return (
        0 <= i < len(items) - 1
        and isinstance(items[i], A.Declaration)
        and items[i].kind in A.PROCEDURE_KINDS
        and isinstance(items[i + 1], A.Procedure)
    )


# --------------------------------------------------------------------- formulas

# Formula levels, loosest first (DESIGN.md): |-, <=>, =>, or, &, U/W, unary, atoms.
_F_ENTAILS, _F_IFF, _F_IMPL, _F_OR, _F_AND, _F_UNTIL, _F_UNARY, _F_ATOM = range(8)

_ASCII = {
    "not": "not ", "and": " & ", "or": " or ", "implies": " => ", "iff": " <=> ", "entails": " |- ",
    "forall": "forall ", "exists": "exists ",
}
_UNICODE = {
    "not": "¬", "and": " ∧ ", "or": " ∨ ", "implies": " ⇒ ", "iff": " ⇔ ", "entails": " ⊢ ",
    "forall": "∀", "exists": "∃",
}
_UNICODE_CMP = {"\\=": "≠", "=<": "≤", ">=": "≥"}

_BINARY_SHAPE = {
    # class: (symbol key, own level, left operand level, right operand level)
    L.Entails: ("entails", _F_ENTAILS, _F_IFF, _F_IFF),
    L.Iff: ("iff", _F_IFF, _F_IMPL, _F_IMPL),
    L.Implies: ("implies", _F_IMPL, _F_OR, _F_IMPL),
    L.Or: ("or", _F_OR, _F_OR, _F_AND),
    L.And: ("and", _F_AND, _F_AND, _F_UNTIL),
    L.Until: (" U ", _F_UNTIL, _F_UNARY, _F_UNTIL),
    L.Unless: (" W ", _F_UNTIL, _F_UNARY, _F_UNTIL),
}
_UNARY_LETTER = {L.Always: "G", L.Eventually: "F", L.Next: "X"}


def print_formula(f: L.Formula, unicode: bool = False) -> str:
    """A formula with the fewest parentheses DESIGN.md's precedence allows.

    Tightest first: comparisons, unary not/G/F/X, U and W (right-associative),
    &, or, => (right-associative), <=> (non-associative), |- lowest.  A
    quantifier's body reaches as far right as possible, so a quantifier is
    bracketed unless nothing follows it.

    >>> from tr_proofs.syntax.parser import parse_formula
    >>> print_formula(parse_formula("forall S. (do turn(right, S)) |- rot_spd = S"))
    'forall S. do turn(right, S) |- rot_spd = S'
    >>> print_formula(parse_formula("G((p & q) | r) => ~X p"), unicode=True)
    'G(p ∧ q ∨ r) ⇒ ¬X p'
    """
    return _FormulaPrinter(_UNICODE if unicode else _ASCII, unicode).show(f, _F_ENTAILS, True)


class _FormulaPrinter:
    def __init__(self, symbols: dict, unicode: bool):
        self.sym = symbols
        self.unicode = unicode

    def show(self, f: L.Formula, need: int, last: bool) -> str:
        """``f`` standing where the context needs level ``need``; ``last`` when
        nothing of the enclosing formula follows it (a quantifier may then go
        unbracketed)."""
        level = self._level(f)
        if level < need or (isinstance(f, L.QUANTIFIERS) and not last):
            return "(" + self.show(f, _F_ENTAILS, True) + ")"
        return self._text(f, last)

    @staticmethod
    def _level(f: L.Formula) -> int:
        shape = _BINARY_SHAPE.get(type(f))
        if shape is not None:
            return shape[1]
        if isinstance(f, (L.Not, L.Always, L.Eventually, L.Next) + L.QUANTIFIERS):
            return _F_UNARY
        return _F_ATOM

    def _text(self, f: L.Formula, last: bool) -> str:
        shape = _BINARY_SHAPE.get(type(f))
        if shape is not None:
            key, _, left_need, right_need = shape
            op = self.sym.get(key, key)
            return self.show(f.left, left_need, False) + op + self.show(f.right, right_need, last)
        if isinstance(f, L.Not):
            return self.sym["not"] + self.show(f.arg, _F_UNARY, last)
        if isinstance(f, (L.Always, L.Eventually, L.Next)):
            arg = self.show(f.arg, _F_UNARY, last)
            return _UNARY_LETTER[type(f)] + ("" if arg.startswith("(") else " ") + arg
        if isinstance(f, L.QUANTIFIERS):
            key = "forall" if isinstance(f, L.Forall) else "exists"
            qvars = ", ".join(self._qvar(v) for v in f.vars)
            return f"{self.sym[key]}{qvars}. {self.show(f.body, _F_ENTAILS, True)}"
        return self._atom(f)

    @staticmethod
    def _qvar(v: L.QVar) -> str:
        return v.name if v.type is None else f"{v.name}: {print_type(v.type)}"

    def _atom(self, f: L.Formula) -> str:
        if isinstance(f, L.BoolConst):
            return "true" if f.value else "false"
        if isinstance(f, L.Prop):
            return print_atom(f.name) + ("'" if f.primed else "")
        if isinstance(f, L.Compare):
            op = _UNICODE_CMP.get(f.op, f.op) if self.unicode else f.op
            return f"{print_term(f.left)} {op} {print_term(f.right)}"
        if isinstance(f, L.Bel):
            return "bel " + _bel_query(f.query)
        if isinstance(f, L.Do):
            return "do " + print_term(f.action, _P_PRIMARY)
        if isinstance(f, L.Active):
            return f"active({print_term(f.call)}, {f.rule})"
        if isinstance(f, L.Raises):
            return f"raises({print_term(f.call)})"
        raise TypeError(f"cannot print formula {f!r}")


def _bel_query(q: A.Condition) -> str:
    """``bel`` takes a call (``bel see(Th, near, _)``, ``bel holding``) or a
    bracketed QuLog condition."""
    if isinstance(q, A.Query):
        t = q.term
        if isinstance(t, (A.Compound, A.Atom)) or (isinstance(t, A.Apply) and isinstance(t.fn, A.Var)):
            return print_term(t)
    return "(" + _cond(q, _C_EXISTS) + ")"
