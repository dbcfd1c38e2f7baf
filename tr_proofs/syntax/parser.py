"""Parsing TeleoR programs, theories, formulas and terms into the AST.

The grammar lives in ``teleor.lark`` (package data); this module builds one LALR
parser for it, turns lark's trees into :mod:`tr_proofs.lang.ast` and
:mod:`tr_proofs.logic.formula` nodes with source spans, and turns lark's errors
into :class:`~tr_proofs.diagnostics.InputError` diagnostics a person can read.
"""

from __future__ import annotations

import functools
from fractions import Fraction
from importlib import resources
from typing import Optional

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from ..diagnostics import Diagnostic, InputError, Source, Span
from ..lang import ast as A
from ..logic import formula as L

START_SYMBOLS = ("program", "theory", "formula_top", "term_top")


@functools.lru_cache(maxsize=None)
def grammar_text(name: str = "teleor.lark") -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


@functools.lru_cache(maxsize=None)
def _parser(extra: str = "", starts: tuple[str, ...] = START_SYMBOLS) -> Lark:
    text = grammar_text()
    if extra:
        text = text + "\n" + grammar_text(extra)
    return Lark(
        text,
        parser="lalr",
        lexer="contextual",
        start=list(starts),
        propagate_positions=True,
        maybe_placeholders=False,
        cache=False,
    )


def lark_parser(extra: str = "", starts: tuple[str, ...] = START_SYMBOLS) -> Lark:
    """The shared LALR parser (built once per process)."""
    return _parser(extra, starts)


# ----------------------------------------------------------------- transformer


def _span_of(source: Source, meta) -> Optional[Span]:
    if meta is None or getattr(meta, "empty", True):
        return None
    return Span(source, meta.line, meta.column, meta.end_line, meta.end_column)


def _tok_span(source: Source, tok: Token) -> Span:
    end_line = tok.end_line if tok.end_line is not None else tok.line
    end_col = tok.end_column if tok.end_column is not None else tok.column + len(tok)
    return Span(source, tok.line, tok.column, end_line, end_col)


def atom_name(tok: Token) -> str:
    text = str(tok)
    if text.startswith("'") and text.endswith("'") and len(text) >= 2:
        return _unescape(text[1:-1])
    return text


def _unescape(text: str) -> str:
    if "\\" not in text:
        return text
    out, i = [], 0
    simple = {"n": "\n", "t": "\t", "\\": "\\", "'": "'", '"': '"'}
    while i < len(text):
        c = text[i]
        if c == "\\" and i + 1 < len(text):
            out.append(simple.get(text[i + 1], text[i + 1]))
            i += 2
        else:
            out.append(c)
            i += 1
    return "".join(out)


def _number(tok: Token, negative: bool = False) -> A.Num:
    text = str(tok)
    is_int = tok.type == "INT"
    value = Fraction(text)
    if negative:
        value, text = -value, "-" + text
    return A.Num(value, is_int, text)


class _Reactive:
    """The rules of a ``>>> ... <<<`` block while a procedure is being built."""

    def __init__(self, rules, span):
        self.rules = rules
        self.span = span


class _Reject(Exception):
    """Raised inside the transformer for input that parses but is not valid."""

    def __init__(self, span: Optional[Span], message: str, hint: Optional[str] = None):
        super().__init__(message)
        self.span = span
        self.message = message
        self.hint = hint


@v_args(meta=True, inline=True)
class ToAst(Transformer):
    """lark tree -> AST.  One method per grammar alternative."""

    def __init__(self, source: Source):
        super().__init__()
        self.source = source

    def _s(self, meta) -> Optional[Span]:
        return _span_of(self.source, meta)

    def _text(self, meta) -> str:
        if meta is None or getattr(meta, "empty", True):
            return ""
        return self.source.text[meta.start_pos : meta.end_pos]

    # ---- starts
    def program(self, meta, *items):
        return tuple(items)

    def theory(self, meta, *items):
        return tuple(items)

    def formula_top(self, meta, f):
        return f

    def term_top(self, meta, t):
        return t

    # ---- terms
    def var(self, meta, tok):
        return A.Var(str(tok), span=self._s(meta))

    def atom(self, meta, tok):
        return A.Atom(atom_name(tok), span=self._s(meta))

    def int(self, meta, tok):
        return A.Num(Fraction(str(tok)), True, str(tok), span=self._s(meta))

    def float(self, meta, tok):
        return A.Num(Fraction(str(tok)), False, str(tok), span=self._s(meta))

    def string(self, meta, tok):
        return A.Str(_unescape(str(tok)[1:-1]), span=self._s(meta))

    def compound(self, meta, name, *args):
        return A.Compound(atom_name(name), tuple(args), span=self._s(meta))

    def curried(self, meta, fn, *args):
        return A.Apply(fn, tuple(args), span=self._s(meta))

    def var_apply(self, meta, name, *args):
        fn = A.Var(str(name), span=_tok_span(self.source, name))
        return A.Apply(fn, tuple(args), span=self._s(meta))

    def tuple(self, meta, *items):
        return A.TupleTerm(tuple(items), span=self._s(meta))

    def empty_tuple(self, meta):
        return A.TupleTerm((), span=self._s(meta))

    def global_ref(self, meta, name):
        return A.UnOp("$", A.Atom(atom_name(name), span=_tok_span(self.source, name)), span=self._s(meta))

    def empty_list(self, meta):
        return A.ListTerm((), None, span=self._s(meta))

    def closed_list(self, meta, *items):
        return A.ListTerm(tuple(items), None, span=self._s(meta))

    def open_list(self, meta, *items):
        # [a, b,..T] has T as the last child; [a, b,..] has an anonymous tail
        text = self._text(meta)
        if text.rstrip().endswith(",..]") or _ends_with_open_dots(text):
            return A.ListTerm(tuple(items), A.Var("_"), span=self._s(meta))
        return A.ListTerm(tuple(items[:-1]), items[-1], span=self._s(meta))

    def bar_list(self, meta, *items):
        return A.ListTerm(tuple(items[:-1]), items[-1], bar=True, span=self._s(meta))

    def list_comprehension(self, meta, elem, cond):
        return A.Comprehension("list", elem, cond, span=self._s(meta))

    def binop(self, meta, left, op, right):
        return A.BinOp(str(op), left, right, span=self._s(meta))

    def neg(self, meta, arg):
        if isinstance(arg, A.Num) and arg.value >= 0 and not arg.text.startswith("-"):
            return A.Num(-arg.value, arg.is_int, "-" + arg.text, span=self._s(meta))
        return A.UnOp("-", arg, span=self._s(meta))

    def length(self, meta, arg):
        return A.UnOp("#", arg, span=self._s(meta))

    def agent_handle(self, meta, name, host):
        return A.AgentHandle(name, None, host, span=self._s(meta))

    # operator rules kept with their token
    def _op(self, meta, *toks):
        return " ".join(str(t) for t in toks)

    concat_op = add_op = mul_op = pow_op = test_op = qeq_op = f_add_op = f_mul_op = send_op = assign_op = _op
    decl_kw = fun_kw = while_kw = mode = _op

    def f_cmp(self, meta, tok):
        return {"!=": "\\=", "≠": "\\=", "≤": "=<", "≥": ">="}.get(str(tok), str(tok))

    def signed_number(self, meta, *toks):
        negative = len(toks) == 2
        num = _number(toks[-1], negative)
        return A.Num(num.value, num.is_int, num.text, span=self._s(meta))

    # ---- conditions
    def conditions(self, meta, *items):
        if len(items) == 1:
            return items[0]
        return A.Conj(tuple(items), span=self._s(meta))

    def paren_cond(self, meta, cond):
        return cond

    def true_cond(self, meta):
        return A.Truth(True, span=self._s(meta))

    def false_cond(self, meta):
        return A.Truth(False, span=self._s(meta))

    def term_cond(self, meta, term):
        return _term_as_condition(term, self._s(meta))

    def comparison(self, meta, left, op, right):
        return A.Comparison(op, left, right, span=self._s(meta))

    def in_comparison(self, meta, left, right):
        return A.Comparison("in", left, right, span=self._s(meta))

    def qeq_cond(self, meta, *_):
        return A.OpaqueCondition("=? pattern match", self._text(meta), span=self._s(meta))

    def qeq_rhs(self, meta, *_):
        return None

    def qeq_part(self, meta, *_):
        return None

    def not_cond(self, meta, body):
        return A.Negation(body, span=self._s(meta))

    def once_cond(self, meta, body):
        return A.Once(body, span=self._s(meta))

    def exists_cond(self, meta, vars_, body):
        return A.ExistsCond(vars_, body, span=self._s(meta))

    def forall_cond(self, meta, vars_, ante, cons):
        return A.ForallCond(vars_, ante, cons, span=self._s(meta))

    def var_seq(self, meta, *toks):
        return tuple(str(t) for t in toks)

    # ---- types
    def type_name(self, meta, name):
        return A.TypeName(atom_name(name), (), span=self._s(meta))

    def type_app(self, meta, name, args):
        return A.TypeName(atom_name(name), args, span=self._s(meta))

    def type_var(self, meta, name):
        return A.TypeVar(str(name), span=self._s(meta))

    def tuple_type(self, meta, *items):
        return A.TupleType(tuple(items), span=self._s(meta))

    def type_list(self, meta, *items):
        return tuple(items)

    def ann_type(self, meta, *parts):
        if len(parts) == 1 and isinstance(parts[0], A.TypeExpr):
            return parts[0]
        mode = parts[0]
        inner = parts[1] if len(parts) > 1 else None
        return A.ModedType(mode, inner, span=self._s(meta))

    def _code(kind):  # noqa: N805 - a small factory used in the class body
        def build(self, meta, *parts):
            args = parts[0] if parts else ()
            return A.CodeType(kind, args, span=self._s(meta))

        return build

    rel_type = _code("rel")
    act_type = _code("act")
    dyn_type = _code("dyn")
    tel_type = _code("tel")

    def fun_type(self, meta, *parts):
        args = parts[0] if len(parts) == 2 else ()
        return A.CodeType("fun", args, parts[-1], span=self._s(meta))

    # ---- type definitions
    def def_head(self, meta, name, *params):
        return (atom_name(name), tuple(str(p) for p in params))

    def enum_def(self, meta, head, body, doc=None):
        return A.TypeDef(head[0], head[1], body, doc, span=self._s(meta))

    def macro_def(self, meta, head, body, doc=None):
        return A.TypeDef(head[0], head[1], body, doc, span=self._s(meta))

    def range_body(self, meta, low, high):
        return A.RangeType(int(low), int(high), span=self._s(meta))

    def range_body_paren(self, meta, low, high):
        return A.RangeType(int(low), int(high), parenthesized=True, span=self._s(meta))

    def enum_alts(self, meta, *alts):
        is_open = bool(alts) and alts[-1] == "..."
        values = tuple(a for a in alts if a != "...")
        return A.EnumType(values, is_open, span=self._s(meta))

    def enum_alts_paren(self, meta, *alts):
        e = self.enum_alts(meta, *alts)
        return A.EnumType(e.values, e.open, parenthesized=True, span=e.span)

    def open_tail(self, meta):
        return "..."

    def enum_atom(self, meta, name):
        return A.Atom(atom_name(name), span=self._s(meta))

    def enum_constructor(self, meta, name, types):
        return A.Compound(atom_name(name), tuple(_type_as_term(t) for t in types), span=self._s(meta))

    def enum_constructor0(self, meta, name):
        return A.Compound(atom_name(name), (), span=self._s(meta))

    def enum_string(self, meta, tok):
        return A.Str(_unescape(str(tok)[1:-1]), span=self._s(meta))

    def enum_number(self, meta, num):
        return num

    def macro_body(self, meta, *alts):
        return A.MacroType(tuple(alts), span=self._s(meta))

    # ---- declarations
    def doc(self, meta, tok):
        return _unescape(str(tok)[1:-1])

    def sig(self, meta, name, *params):
        return A.Signature(atom_name(name), tuple(params), span=self._s(meta))

    def fun_sig(self, meta, sig, result):
        return A.Signature(sig.name, sig.params, result, span=self._s(meta))

    def param(self, meta, *parts):
        name = None
        parts = list(parts)
        if parts and isinstance(parts[0], Token) and parts[0].type == "VAR":
            name = str(parts.pop(0))
        type_ = parts.pop(0)
        default = parts.pop(0) if parts else None
        return A.Param(type_, name, default, span=self._s(meta))

    def declaration(self, meta, kind, *rest):
        doc = rest[-1] if rest and isinstance(rest[-1], str) else None
        sigs = tuple(r for r in rest if isinstance(r, A.Signature))
        return A.Declaration(kind, sigs, doc, span=self._s(meta))

    def global_int(self, meta, name, value):
        return A.GlobalNum("int", atom_name(name), value, span=self._s(meta))

    def global_num(self, meta, name, value):
        return A.GlobalNum("num", atom_name(name), value, span=self._s(meta))

    def directive(self, meta, goal):
        return A.Directive(goal, span=self._s(meta))

    # ---- rules
    def compound_head(self, meta, name, *args):
        return A.Compound(atom_name(name), tuple(args), span=self._s(meta))

    def curried_head(self, meta, head, *args):
        return A.Apply(head, tuple(args), span=self._s(meta))

    def atom_head(self, meta, name):
        return A.Atom(atom_name(name), span=self._s(meta))

    def rel_fact(self, meta, head):
        return A.RelRule(head, None, None, span=self._s(meta))

    def rel_guarded(self, meta, head, guard):
        return A.RelRule(head, guard, None, span=self._s(meta))

    def rel_body(self, meta, head, body):
        return A.RelRule(head, None, body, span=self._s(meta))

    def rel_full(self, meta, head, guard, body):
        return A.RelRule(head, guard, body, span=self._s(meta))

    def fun_rule(self, meta, head, *parts):
        guard = parts[0] if len(parts) == 2 else None
        return A.FunRule(head, guard, parts[-1], span=self._s(meta))

    def act_rule(self, meta, head, *parts):
        guard = parts[0] if len(parts) == 2 else None
        return A.ActRule(head, guard, parts[-1], span=self._s(meta))

    def procedure(self, meta, head, *parts):
        if not isinstance(head, A.Compound):
            raise _Reject(head.span, "a TeleoR procedure head is name(Params)", "write name(P1, ..., Pk) { ... } or name() { ... }")
        rules: list[A.TelRule] = []
        reactive = None
        for part in parts:
            if isinstance(part, _Reactive):
                if reactive is not None:
                    raise _Reject(part.span, "a procedure may have only one >>> ... <<< block of reactive rules")
                reactive = (len(rules), len(rules) + len(part.rules))
                rules.extend(part.rules)
            else:
                rules.append(part)
        return A.Procedure(head.functor, head.args, tuple(rules), reactive, span=self._s(meta))

    def reactive_block(self, meta, *rules):
        return _Reactive(tuple(rules), self._s(meta))

    def q_query(self, meta, cond):
        return A.QQuery(cond, span=self._s(meta))

    # ---- TeleoR rules
    def tr_rule(self, meta, guard, *rest):
        while_part = rest[0] if len(rest) == 2 else None
        action, pp = rest[-1]
        kind, cond, min_time = while_part if while_part else (None, None, None)
        return A.TelRule(guard, action, kind, cond, min_time, pp, False, span=self._s(meta))

    def tr_pp_rule(self, meta, guard, *rest):
        while_part = rest[0] if len(rest) == 2 else None
        kind, cond, min_time = while_part if while_part else (None, None, None)
        return A.TelRule(guard, None, kind, cond, min_time, rest[-1], True, span=self._s(meta))

    def while_cond(self, meta, kind, cond):
        return (kind, cond, None)

    def while_min_time(self, meta, kind, t):
        return (kind, None, t)

    def while_cond_min_time(self, meta, kind, cond, t):
        return (kind, cond, t)

    def tr_rhs(self, meta, action, pp=None):
        return (action, pp)

    def tr_empty(self, meta):
        return A.TelAction((), span=self._s(meta))

    def tr_tuple(self, meta, *items):
        return A.TelAction(tuple(items), span=self._s(meta))

    def tr_tuple_paren(self, meta, *items):
        return A.TelAction(tuple(items), parenthesized=True, span=self._s(meta))

    def tr_timed(self, meta, *items):
        return A.TelAction((), tuple(items), span=self._s(meta))

    def timed_item(self, meta, action, duration=None):
        return (action, duration)

    def pp_block(self, meta, seq):
        return (A.QBlock(seq, span=self._s(meta)),)

    def pp_actions(self, meta, *actions):
        return tuple(actions)

    def q_call(self, meta, term):
        if isinstance(term, (A.Compound, A.Atom, A.Apply, A.Var)):
            return A.QCall(term, span=self._s(meta))
        raise _Reject(self._s(meta), "expected an action call here")

    def q_send(self, meta, message, op, target):
        return A.QSend(message, op, target, span=self._s(meta))

    def send_target(self, meta, name, *rest):
        if not rest:
            return name
        thread = rest[0] if len(rest) == 2 or _has_colon(self._text(meta)) else None
        host = rest[-1] if (len(rest) == 2 or thread is None) else None
        return A.AgentHandle(name, thread, host, span=self._s(meta))

    def q_assign(self, meta, name, op, value):
        return A.QAssign(atom_name(name), op, value, span=self._s(meta))

    def action_seq(self, meta, *actions):
        return A.ActionSeq(tuple(actions), span=self._s(meta))

    def q_empty_block(self, meta):
        return A.QBlock(None, span=self._s(meta))

    def q_block(self, meta, seq):
        return A.QBlock(seq, span=self._s(meta))

    def q_forall(self, meta, vars_, cond, body):
        return A.QForall(vars_, cond, body, span=self._s(meta))

    def q_case(self, meta, *alts):
        return A.QCase("case", tuple(alts), span=self._s(meta))

    def case_alt(self, meta, cond, seq):
        return (cond, seq)

    # ---- theory items
    def import_item(self, meta, tok):
        return A.Import(_unescape(str(tok)[1:-1]), span=self._s(meta))

    def env_var(self, meta, name, type_):
        return A.EnvVar(atom_name(name), type_, span=self._s(meta))

    def env_item(self, meta, *vars_):
        return A.EnvDecl(tuple(vars_), span=self._s(meta))

    def actuated_item(self, meta, *names):
        return A.Actuated(tuple(atom_name(n) for n in names), span=self._s(meta))

    def init_item(self, meta, f):
        return A.Init(f, span=self._s(meta))

    def label(self, meta, tok):
        return str(tok)

    def assume_item(self, meta, label, kind, f):
        return A.Assume(label, atom_name(kind), f, span=self._s(meta))

    def task_item(self, meta, term):
        return A.Task(term, span=self._s(meta))

    # ---- formulas
    def f_entails(self, meta, left, right):
        return L.Entails(left, right, span=self._s(meta))

    def f_iff(self, meta, left, right):
        return L.Iff(left, right, span=self._s(meta))

    def f_implies(self, meta, left, right):
        return L.Implies(left, right, span=self._s(meta))

    def f_or(self, meta, left, right):
        return L.Or(left, right, span=self._s(meta))

    def f_and(self, meta, left, right):
        return L.And(left, right, span=self._s(meta))

    def f_until(self, meta, left, right):
        return L.Until(left, right, span=self._s(meta))

    def f_unless(self, meta, left, right):
        return L.Unless(left, right, span=self._s(meta))

    def f_not(self, meta, arg):
        return L.Not(arg, span=self._s(meta))

    def f_always(self, meta, arg):
        return L.Always(arg, span=self._s(meta))

    def f_eventually(self, meta, arg):
        return L.Eventually(arg, span=self._s(meta))

    def f_next(self, meta, arg):
        return L.Next(arg, span=self._s(meta))

    def f_forall(self, meta, qvars, body):
        return L.Forall(qvars, body, span=self._s(meta))

    def f_exists(self, meta, qvars, body):
        return L.Exists(qvars, body, span=self._s(meta))

    def qvars(self, meta, *vs):
        return tuple(vs)

    def qvar(self, meta, name, type_=None):
        return L.QVar(str(name), type_, span=self._s(meta))

    def f_true(self, meta):
        return L.BoolConst(True, span=self._s(meta))

    def f_false(self, meta):
        return L.BoolConst(False, span=self._s(meta))

    def f_bel(self, meta, query):
        return L.Bel(query, span=self._s(meta))

    def bel_term(self, meta, term):
        return A.Query(term, span=self._s(meta))

    def bel_atom(self, meta, tok):
        return A.Query(A.Atom(atom_name(tok), span=self._s(meta)), span=self._s(meta))

    def bel_conds(self, meta, cond):
        return cond

    def f_do(self, meta, action):
        return L.Do(action, span=self._s(meta))

    def f_active(self, meta, call, index):
        return L.Active(call, int(index), span=self._s(meta))

    def f_compare(self, meta, left, op, right):
        return L.Compare(op, left, right, span=self._s(meta))

    def f_bare(self, meta, expr):
        # a lone expression is a formula only when it names a boolean env variable
        if isinstance(expr, A.Atom):
            return L.Prop(expr.name, False, span=self._s(meta))
        if isinstance(expr, L.EnvRef):
            return L.Prop(expr.name, expr.primed, span=self._s(meta))
        if isinstance(expr, A.Var):
            raise _Reject(self._s(meta), f"the variable {expr.name} is not a formula", "compare it, e.g. " + expr.name + " = 0.5, or quantify over a condition with bel")
        raise _Reject(self._s(meta), "an arithmetic expression is not a formula", "compare it with =, \\=, <, >, =< or >=")

    def env_primed(self, meta, tok):
        return L.EnvRef(str(tok)[:-1], True, span=self._s(meta))


def _has_colon(text: str) -> bool:
    depth = 0
    for ch in text:
        if ch in "([":
            depth += 1
        elif ch in ")]":
            depth -= 1
        elif ch == ":" and depth == 0:
            return True
    return False


def _ends_with_open_dots(text: str) -> bool:
    stripped = "".join(text.split())
    return stripped.endswith(",..]")


def _term_as_condition(term: A.Term, span: Optional[Span]) -> A.Condition:
    if isinstance(term, (A.Compound, A.Atom, A.Apply, A.Var)):
        return A.Query(term, span=span)
    if isinstance(term, A.TupleTerm) and not term.items:
        raise _Reject(span, "an empty tuple is not a condition")
    raise _Reject(span, "this term is not a condition", "a condition is a call such as see(Th, near, _), a comparison, or a combination with &, not, exists, forall")


def _type_as_term(t: A.TypeExpr) -> A.Term:
    """Constructor argument types of an enumeration, kept as terms for printing."""
    if isinstance(t, A.TypeName):
        if not t.args:
            return A.Atom(t.name, span=t.span)
        return A.Compound(t.name, tuple(_type_as_term(a) for a in t.args), span=t.span)
    if isinstance(t, A.TypeVar):
        return A.Var(t.name, span=t.span)
    if isinstance(t, A.ModedType):
        inner = _type_as_term(t.type) if t.type is not None else A.Atom("term")
        return A.Compound(t.mode or "!", (inner,), span=t.span)
    if isinstance(t, A.TupleType):
        return A.TupleTerm(tuple(_type_as_term(a) for a in t.items), span=t.span)
    if isinstance(t, A.CodeType):
        code = A.Compound(t.kind, tuple(_type_as_term(a) for a in t.args), span=t.span)
        if t.result is None:
            return code
        return A.Compound("->", (code, _type_as_term(t.result)), span=t.span)
    raise _Reject(t.span, "unsupported constructor argument type")


# ------------------------------------------------------------ error messages

# Hints for the usual mistakes, keyed by what the parser expected and found.
def _explain(error: UnexpectedInput, source: Source, start: str) -> Diagnostic:
    line = getattr(error, "line", 1) or 1
    column = getattr(error, "column", 1) or 1
    span = Span.point(source, line, column)
    if isinstance(error, UnexpectedCharacters):
        char = source.text[error.pos_in_stream] if error.pos_in_stream < len(source.text) else ""
        if char == "|" and source.text[error.pos_in_stream : error.pos_in_stream + 2] != "||":
            return Diagnostic("error", "unexpected '|'", span, "a union of types is written with '||' in a `def T == A || B` macro type; '|' separates enumeration values and, in formulas, means 'or'")
        return Diagnostic("error", f"unexpected character {char!r}", span)
    if isinstance(error, UnexpectedEOF) or (isinstance(error, UnexpectedToken) and error.token.type == "$END"):
        expected = set(getattr(error, "expected", ()) or ())
        opener = _unclosed_bracket(source.text)
        if opener is not None:
            oline, ocol, ch = opener
            return Diagnostic("error", f"unclosed '{ch}': the file ends before its closing '{_CLOSER[ch]}'", Span.point(source, oline, ocol))
        span = _end_span(source)
        return Diagnostic("error", "unexpected end of file" + _expected_text(expected), span)
    assert isinstance(error, UnexpectedToken)
    tok = error.token
    expected = set(error.expected or ())
    shown = str(tok)
    width = max(1, len(shown))
    span = Span(source, tok.line, tok.column, tok.line, tok.column + width)
    accepted = getattr(error, "accepts", None) or expected
    if _missing_arrow(error, accepted):
        return Diagnostic("error", f"expected '~>' before {shown!r}", span, "each TeleoR rule is written Guard ~> Action")
    if tok.type == "VBAR" and "__ANON_2" not in expected:
        return Diagnostic("error", "unexpected '|'", span, "a union of types is written with '||' (def T == A || B); '|' separates enumeration values and, in formulas, means 'or'")
    if tok.type == "RBRACE":
        return Diagnostic("error", "unexpected '}'" + _expected_text(expected), span)
    if shown in ("G", "F", "X", "U", "W") and tok.type in ("G", "F", "X", "U", "W") and start != "formula_top":
        return Diagnostic("error", f"'{shown}' is a temporal operator here and cannot name a variable", span, "choose another name for the variable")
    return Diagnostic("error", f"unexpected {_describe(tok)}" + _expected_text(expected), span)


_CLOSER = {"(": ")", "[": "]", "{": "}"}


def _unclosed_bracket(text: str) -> Optional[tuple[int, int, str]]:
    """The innermost bracket still open at the end of ``text`` (comments and
    strings skipped), or None."""
    stack: list[tuple[int, int, str]] = []
    line, col, i, n = 1, 1, 0, len(text)
    while i < n:
        c = text[i]
        if c == "%":
            while i < n and text[i] != "\n":
                i += 1
            continue
        if c == "/" and text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            for ch in text[i:j]:
                if ch == "\n":
                    line, col = line + 1, 1
                else:
                    col += 1
            i = j
            continue
        if c in "\"'":
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == "\\" else 1
            for ch in text[i : j + 1]:
                if ch == "\n":
                    line, col = line + 1, 1
                else:
                    col += 1
            i = j + 1
            continue
        if c in "([{":
            stack.append((line, col, c))
        elif c in ")]}" and stack and _CLOSER[stack[-1][2]] == c:
            stack.pop()
        if c == "\n":
            line, col = line + 1, 1
        else:
            col += 1
        i += 1
    return stack[-1] if stack else None


def _end_span(source: Source) -> Span:
    lines = source.text.splitlines() or [""]
    return Span.point(source, len(lines), len(lines[-1]) + 1)


def _missing_arrow(error: UnexpectedToken, accepted) -> bool:
    names = set(accepted)
    return ("TILDE_GT" in names or any(n.startswith("__ANON") and False for n in names)) and error.token.type not in ("TILDE_GT",)


_TOKEN_WORDS = {
    "VAR": "variable",
    "NAME": "name",
    "INT": "number",
    "FLOAT": "number",
    "STRING": "string",
    "$END": "end of file",
}


def _describe(tok: Token) -> str:
    word = _TOKEN_WORDS.get(tok.type)
    if word:
        return f"{word} {str(tok)!r}"
    return repr(str(tok))


_EXPECTED_WORDS = {
    "RPAR": "')'",
    "RSQB": "']'",
    "RBRACE": "'}'",
    "LPAR": "'('",
    "COMMA": "','",
    "TILDE_GT": "'~>'",
    "AMPERSAND": "'&'",
    "VAR": "a variable",
    "NAME": "a name",
    "INT": "a number",
}


def _expected_text(expected) -> str:
    words = sorted({_EXPECTED_WORDS[e] for e in expected if e in _EXPECTED_WORDS})
    if not words or len(words) > 5:
        return ""
    return "; expected " + " or ".join(words)


# ----------------------------------------------------------------- entry points


def _decode(path: str, data: bytes) -> Source:
    try:
        return Source(path, data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        before = data[: exc.start]
        line = before.count(b"\n") + 1
        col = exc.start - (before.rfind(b"\n") + 1) + 1
        text = data.decode("utf-8", errors="replace")
        src = Source(path, text)
        raise InputError(Diagnostic("error", f"invalid UTF-8 (byte 0x{data[exc.start]:02x})", Span.point(src, line, col))) from None


def read_source(path: str) -> Source:
    """Read a file for parsing; a missing file, a directory, unreadable bytes or
    invalid UTF-8 is an :class:`InputError` (exit 2), never a traceback."""
    import os

    if os.path.isdir(path):
        raise InputError(Diagnostic("error", f"{path}: is a directory, not a file"))
    try:
        with open(path, "rb") as fh:
            data = fh.read()
    except FileNotFoundError:
        raise InputError(Diagnostic("error", f"{path}: no such file")) from None
    except OSError as exc:
        raise InputError(Diagnostic("error", f"{path}: cannot read: {exc.strerror}")) from None
    return _decode(path, data)


def parse_source(source: Source, start: str, extra_grammar: str = "", starts: tuple[str, ...] = START_SYMBOLS):
    """Parse ``source`` from the start symbol ``start`` and build the AST."""
    parser = lark_parser(extra_grammar, starts)
    try:
        tree = parser.parse(source.text, start=start)
    except UnexpectedInput as exc:
        raise InputError(_explain(exc, source, start)) from None
    return transform(tree, source)


def transform(tree: Tree, source: Source, transformer_cls=ToAst):
    try:
        return transformer_cls(source).transform(tree)
    except VisitError as exc:
        inner = exc.orig_exc
        if isinstance(inner, _Reject):
            raise InputError(Diagnostic("error", inner.message, inner.span, inner.hint)) from None
        if isinstance(inner, InputError):
            raise inner from None
        raise


def parse_program(text: str, path: str = "<program>") -> A.Module:
    source = Source(path, text)
    items = parse_source(source, "program")
    return A.Module(path, items, span=Span(source, 1, 1, 1, 1))


def parse_theory_text(text: str, path: str = "<theory>") -> A.Module:
    source = Source(path, text)
    items = parse_source(source, "theory")
    return A.Module(path, items, span=Span(source, 1, 1, 1, 1))


def parse_module_file(path: str) -> A.Module:
    """A ``.qlg`` program or a ``.tr`` theory (which may also hold program items)."""
    source = read_source(path)
    if not source.text.strip():
        raise InputError(Diagnostic("error", "the file is empty", Span.point(source, 1, 1)))
    start = "theory" if path.endswith(".tr") else "program"
    items = parse_source(source, start)
    return A.Module(path, items, span=Span(source, 1, 1, 1, 1))


def parse_formula(text: str, path: str = "<formula>") -> L.Formula:
    return parse_source(Source(path, text), "formula_top")


def parse_term(text: str, path: str = "<term>") -> A.Term:
    return parse_source(Source(path, text), "term_top")
