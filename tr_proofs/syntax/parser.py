"""Parsing TeleoR programs, theories, formulas and terms into the AST.

The grammar lives in ``teleor.lark`` (package data); this module builds one LALR
parser for it, turns lark's trees into :mod:`tr_proofs.lang.ast` and
:mod:`tr_proofs.lang.formula` nodes with source spans, and turns lark's errors
into :class:`~tr_proofs.diagnostics.InputError` diagnostics a person can read.
"""

from __future__ import annotations

import functools
import re
from dataclasses import dataclass
from fractions import Fraction
from importlib import resources
from typing import Optional

from lark import Lark, Token, Transformer, Tree, v_args
from lark.exceptions import UnexpectedCharacters, UnexpectedEOF, UnexpectedInput, UnexpectedToken, VisitError

from ..diagnostics import Diagnostic, InputError, Source, Span
from ..lang import ast as A
from ..lang.arithmetic import COMPUTED_FUNCTIONS, UNSUPPORTED_FUNCTIONS
from ..lang import formula as L
from .sources import MAX_SOURCE_BYTES, SOURCE_SUFFIXES, START_SYMBOLS, read_module_source, read_source  # noqa: F401
from .tables import lalr_parser, lexer_patterns

#: the source name of the language's builtin declarations (lang/builtins.py)
BUILTINS_PATH = "<builtins>"


@functools.lru_cache(maxsize=None)
def grammar_text(name: str = "teleor.lark") -> str:
    return resources.files(__package__).joinpath(name).read_text(encoding="utf-8")


@functools.lru_cache(maxsize=None)
def _parser(extra: str = "", starts: tuple[str, ...] = START_SYMBOLS) -> Lark:
    text = grammar_text()
    if extra:
        text = text + "\n" + grammar_text(extra)
    # tables.py keeps the built tables on disk, keyed by the grammar's hash
    return lalr_parser(
        text,
        lexer="contextual",
        start=list(starts),
        propagate_positions=True,
        maybe_placeholders=False,
    )


def lark_parser(extra: str = "", starts: tuple[str, ...] = START_SYMBOLS) -> Lark:
    """The shared LALR parser (made once per process, its tables read from
    the user's cache when a valid copy is there: :mod:`.tables`)."""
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


_MAX_EXPONENT = 400
_MAX_DIGITS = 1000


def _small_int(tok, span: Optional[Span], what: str) -> int:
    """An integer that counts something (a range bound, a rule number):
    at most :data:`_MAX_DIGITS` digits, never Python's int-string limit error."""
    text = str(tok)
    if len(text.lstrip("+-")) > _MAX_DIGITS:
        raise _Reject(span, f"{what} {text[:20]}... has {len(text)} digits: at most {_MAX_DIGITS} are read")
    return int(text)


def _number(tok: Token, negative: bool = False, span: Optional[Span] = None) -> A.Num:
    """A number literal, exact.  Absurd literals (``1e99999999``, thousands of
    digits) are rejected rather than computed."""
    text = str(tok)
    mantissa, _, exponent = text.lower().partition("e")
    if len(mantissa) > _MAX_DIGITS or (exponent and (len(exponent) > 12 or abs(int(exponent)) > _MAX_EXPONENT)):
        raise _Reject(span, f"the number {text[:20]}{'...' if len(text) > 20 else ''} is out of range")
    value = Fraction(text)
    if negative:
        value, text = -value, "-" + text
    return A.Num(value, tok.type == "INT", text, span=span)


@functools.lru_cache(maxsize=None)
def reserved_words(extra: str = "") -> frozenset[str]:
    """The words the grammar reserves (``true``, ``until``, ``or``, ``bel``, ...):
    every keyword of teleor.lark (and of ``extra``, appended to it) spelled like
    a name that the parser accepts in some state where it also accepts a name.
    There the contextual lexer reads the word as the keyword, so a declaration
    ``env true : bool`` would parse and its uses would be read as the constant;
    declaring such a name is an error."""
    parser = lark_parser(extra, START_SYMBOLS + (("proof_script",) if extra else ()))
    keywords = _keywords(extra)
    table = parser.parser.parser.parser.parse_table
    reserved: set[str] = set()
    for actions in table.states.values():
        if "NAME" in actions:
            reserved.update(keywords[k] for k in actions if k in keywords)
    # the words that open an item (def, rel, task, ...) are keywords only at
    # an item's start, where a name is a rule head, never a use
    item_start = table.states[table.start_states["theory"]]
    return frozenset(reserved - {keywords[k] for k in item_start if k in keywords})


@functools.lru_cache(maxsize=None)
def _keywords(extra: str = "") -> dict[str, str]:
    """terminal -> word, for every keyword spelled like a name (a superset of
    :func:`reserved_words`, read from the terminals alone)."""
    parser = lark_parser(extra, START_SYMBOLS + (("proof_script",) if extra else ()))
    return {t.name: t.pattern.value for t in parser.terminals
            if t.pattern.type == "str" and re.fullmatch(r"[a-z][A-Za-z0-9_]*", t.pattern.value)}


def check_not_reserved(name: str, span: Optional[Span], what: str, extra: str = "") -> None:
    """Raise the located error for a declared ``name`` that is a reserved word
    (the parse table is read only for a name that is some keyword's word)."""
    if name in _keywords(extra).values() and name in reserved_words(extra):
        raise _Reject(span, f"'{name}' is a reserved word and cannot name {what}",
                      f"rename it, e.g. {name}_1; reserved words are the keywords of the language")


class _Reactive:
    """The rules of a ``>>> ... <<<`` block while a procedure is being built."""

    def __init__(self, rules, span):
        self.rules = rules
        self.span = span


@dataclass(frozen=True)
class _Timeout:
    """``timeout T ~> As`` while a wait_case or receive is being built."""

    term: A.Term
    body: A.ActionSeq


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

    #: the grammar appended to teleor.lark whose keywords are reserved too
    extra_grammar = ""

    def _declares(self, tok: Token, what: str, extra: Optional[str] = None) -> None:
        """``tok`` declares a name: a reserved word is an error at it.  The
        language's own declarations (``rel task(...)`` among the builtins) are
        exempt: a program's ``task(N, C)`` is that builtin."""
        if self.source.path != BUILTINS_PATH:
            check_not_reserved(atom_name(tok), _tok_span(self.source, tok), what,
                               self.extra_grammar if extra is None else extra)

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
        return _number(tok, span=self._s(meta))

    float = int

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
        return A.ListTerm(tuple(items[:-1]), items[-1], span=self._s(meta))

    def open_list_anonymous(self, meta, *items):
        # [a, b,..] has an anonymous rest
        return A.ListTerm(tuple(items), A.Var("_"), span=self._s(meta))

    def bar_list(self, meta, *items):
        return A.ListTerm(tuple(items[:-1]), items[-1], bar=True, span=self._s(meta))

    def list_comprehension(self, meta, elem, cond):
        return A.Comprehension("list", elem, cond, span=self._s(meta))

    def empty_set(self, meta):
        return A.SetTerm((), span=self._s(meta))

    def set_term(self, meta, *items):
        return A.SetTerm(tuple(items), span=self._s(meta))

    def set_comprehension(self, meta, elem, cond):
        return A.Comprehension("set", elem, cond, span=self._s(meta))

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

    concat_op = add_op = mul_op = pow_op = test_op = qeq_op = f_add_op = f_mul_op = send_op = assign_op = from_op = _op
    decl_kw = fun_kw = while_kw = mode = _op

    def f_cmp(self, meta, tok):
        return {"!=": "\\=", "≠": "\\=", "≤": "=<", "≥": ">="}.get(str(tok), str(tok))

    def signed_number(self, meta, *toks):
        return _number(toks[-1], len(toks) == 2, self._s(meta))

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

    def listof_cond(self, meta, *_):
        return A.OpaqueCondition("listof", self._text(meta), span=self._s(meta))

    def query_at_cond(self, meta, *_):
        return A.OpaqueCondition("query_at (a query answered by another agent)", self._text(meta), span=self._s(meta))

    remote_query = query_at_cond

    def var_type_seq(self, meta, *_):
        return None

    def pedro_handle(self, meta, *_):
        return None

    def n_of_vars(self, meta, count, vars_, body):
        return A.NOf(_number(count, span=_tok_span(self.source, count)), vars_, body, span=self._s(meta))

    def n_of_exists(self, meta, count, vars_, body):
        inner = A.ExistsCond(vars_, body, span=self._s(meta))
        return A.NOf(_number(count, span=_tok_span(self.source, count)), (), inner, span=self._s(meta))

    def n_of_plain(self, meta, count, body):
        return A.NOf(_number(count, span=_tok_span(self.source, count)), (), body, span=self._s(meta))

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
        self._declares(name, "a type")
        return (atom_name(name), tuple(str(p) for p in params))

    def enum_def(self, meta, head, body, doc=None):
        return A.TypeDef(head[0], head[1], body, doc, span=self._s(meta))

    def macro_def(self, meta, head, body, doc=None):
        return A.TypeDef(head[0], head[1], body, doc, span=self._s(meta))

    def range_body(self, meta, low, high):
        return A.RangeType(self._bound(low, meta), self._bound(high, meta), span=self._s(meta))

    def range_body_paren(self, meta, low, high):
        return A.RangeType(self._bound(low, meta), self._bound(high, meta), parenthesized=True, span=self._s(meta))

    def _bound(self, signed: tuple, meta) -> int:
        """A range bound, ``12`` or ``-10``."""
        return (-1 if len(signed) == 2 else 1) * _small_int(signed[-1], self._s(meta), "the range bound")

    def signed_int(self, meta, *toks):
        return toks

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
        self._declares(name, "an enumeration value")
        return A.Atom(atom_name(name), span=self._s(meta))

    def enum_constructor(self, meta, name, types):
        self._declares(name, "an enumeration constructor")
        return A.Compound(atom_name(name), tuple(_type_as_term(t) for t in types), span=self._s(meta))

    def enum_constructor0(self, meta, name):
        self._declares(name, "an enumeration constructor")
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
        self._declares(name, "a declared percept, action, procedure, relation or function")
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

    def colon_declaration(self, meta, name, code, doc=None):
        # the older form `name : act(string, nat)`: a declaration of kind act
        self._declares(name, "a declared percept, action, procedure, relation or function")
        params = tuple(t if isinstance(t, A.Param) else A.Param(t, span=t.span) for t in code.args)
        sig = A.Signature(atom_name(name), params, code.result, span=self._s(meta))
        return A.Declaration(code.kind, (sig,), doc, colon=True, span=self._s(meta))

    def declaration(self, meta, kind, *rest):
        doc = rest[-1] if rest and isinstance(rest[-1], str) else None
        sigs = tuple(r for r in rest if isinstance(r, A.Signature))
        return A.Declaration(kind, sigs, doc, span=self._s(meta))

    def global_int(self, meta, name, value):
        self._declares(name, "a global number")
        return A.GlobalNum("int", atom_name(name), value, span=self._s(meta))

    def global_num(self, meta, name, value):
        self._declares(name, "a global number")
        return A.GlobalNum("num", atom_name(name), value, span=self._s(meta))

    def directive(self, meta, goal):
        return A.Directive(goal, span=self._s(meta))

    # ---- rules
    def compound_head(self, meta, name, *args):
        self._declares(name, "a rule's head (a relation, function, action or procedure)")
        return A.Compound(atom_name(name), tuple(args), span=self._s(meta))

    def curried_head(self, meta, head, *args):
        return A.Apply(head, tuple(args), span=self._s(meta))

    def atom_head(self, meta, name):
        self._declares(name, "a rule's head (a relation, function, action or procedure)")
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
        if isinstance(term, A.SetTerm) and len(term.items) <= 1:
            # `{}` and `{a}` in action position are blocks (the grammar reads
            # them as set terms first: a set is never an action)
            if not term.items:
                return A.QBlock(None, span=self._s(meta))
            return A.QBlock(A.ActionSeq((self.q_call(meta, term.items[0]),), span=self._s(meta)), span=self._s(meta))
        if isinstance(term, A.SetTerm):
            raise _Reject(self._s(meta), "a set is not an action", "a block of actions is written {A1 ; A2}, with ';'")
        raise _Reject(self._s(meta), "expected an action call here")

    def q_send(self, meta, message, op, target):
        return A.QSend(message, op, target, span=self._s(meta))

    def thread_target(self, meta, name, thread):
        return A.AgentHandle(name, thread, None, span=self._s(meta))

    def thread_host_target(self, meta, name, thread, host):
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

    def q_wait(self, meta, cond):
        return A.QWait(cond, span=self._s(meta))

    def q_wait_case(self, meta, *parts):
        timeout = parts[-1] if parts and isinstance(parts[-1], _Timeout) else None
        alts = parts[:-1] if timeout is not None else parts
        return A.QCase("wait_case", tuple(alts), (timeout.term, timeout.body) if timeout else None, span=self._s(meta))

    def timeout_alt(self, meta, term, seq):
        return _Timeout(term, seq)

    def q_receive(self, meta, *parts):
        timeout = parts[-1] if parts and isinstance(parts[-1], _Timeout) else None
        alts = parts[:-1] if timeout is not None else parts
        return A.QReceive(tuple(alts), (timeout.term, timeout.body) if timeout else None, span=self._s(meta))

    def receive_alt(self, meta, message, op, source, *rest):
        guard = rest[0] if len(rest) == 2 else None
        return A.ReceiveAlt(op, message, source, guard, rest[-1], span=self._s(meta))

    def receive_query(self, meta, message, source, *rest):
        guard = rest[0] if len(rest) == 2 else None
        return A.ReceiveAlt("query", message, source, guard, rest[-1], span=self._s(meta))

    def q_from(self, meta, message, op, source, guard=None):
        return A.QFrom(message, op, source, guard, span=self._s(meta))

    def q_try(self, meta, body, *handlers):
        return A.QTry(body, tuple(handlers), span=self._s(meta))

    def except_alt(self, meta, pattern, *rest):
        guard = rest[0] if len(rest) == 2 else None
        return A.ExceptAlt(pattern, guard, rest[-1], span=self._s(meta))

    def q_repeat(self, meta, body, until=None):
        return A.QRepeat(body, until, span=self._s(meta))

    def q_atomic(self, meta, body):
        return A.QAtomic(body, span=self._s(meta))

    # ---- theory items
    def import_item(self, meta, tok):
        return A.Import(_unescape(str(tok)[1:-1]), span=self._s(meta))

    def env_var(self, meta, name, type_):
        self._declares(name, "an env variable")
        return A.EnvVar(atom_name(name), type_, span=self._s(meta))

    def env_item(self, meta, *vars_):
        return A.EnvDecl(tuple(vars_), span=self._s(meta))

    def actuated_item(self, meta, *names):
        return A.Actuated(tuple(atom_name(n) for n in names), span=self._s(meta))

    def init_item(self, meta, f):
        return A.Init(f, span=self._s(meta))

    def label(self, meta, tok):
        # a label is always written in brackets, `(always)`, and cited so
        # (`by (always)`): it is never read as a formula, so any word may be one
        return str(tok)

    def assume_item(self, meta, label, kind, f):
        return A.Assume(label, atom_name(kind), f, span=self._s(meta))

    def task_item(self, meta, term):
        return A.Task(term, span=self._s(meta))

    def goal_item(self, meta, f):
        return A.Goal(f, span=self._s(meta))

    def invariant_item(self, meta, label, f):
        return A.Invariant(label, f, span=self._s(meta))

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
        return L.Active(call, _small_int(index, self._s(meta), "the rule number"), span=self._s(meta))

    def f_compare(self, meta, left, op, right):
        return L.Compare(op, left, right, span=self._s(meta))

    def f_tolerance(self, meta, left, op, centre, radius):
        """``A = B ± C``, the paper's tolerance (Section 4.1): A lies between
        B − C and B + C, whichever of them is the larger, so a negative C means
        the same as its absolute value::

            A = B ± C   ≡   (B − C =< A ∧ A =< B + C) ∨ (B + C =< A ∧ A =< B − C)
        """
        span = self._s(meta)
        if str(op) != "=":
            raise _Reject(span, f"a tolerance ± goes with =, not {op}", "write A = B ± C: A lies between B - C and B + C")
        low = A.BinOp("-", centre, radius, span=span)
        high = A.BinOp("+", centre, radius, span=span)

        def between(lo, hi):
            return L.And(L.Compare("=<", lo, left, span=span), L.Compare("=<", left, hi, span=span), span=span)

        return L.Or(between(low, high), between(high, low), span=span)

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
#
# A syntax error becomes one Diagnostic at the offending token, in TeleoR words.
# The usual mistakes are recognised with lark's match_examples: each mistake
# lists small texts that fail in the same parser state as the mistake does, and
# says what is wrong ({found} is the offending token) and how to write it.


@dataclass(frozen=True)
class _Mistake:
    message: str
    hint: Optional[str]
    examples: tuple[str, ...]
    theory_only: bool = False


_MISTAKES: dict[str, _Mistake] = {
    "missing_arrow": _Mistake(
        "missing '~>' in this TeleoR rule before {found}",
        "a TeleoR rule is written Guard ~> Action, e.g. see(Th, near, _) ~> move(3.0)",
        ("p() {\n a(X) b(X)\n}", "p() {\n a b\n}", "p() {\n X > 1 b(X)\n}", "p() {\n X > Y b\n}",
         "p() {\n a(X)\n}", "p() {\n a\n}", "p() {\n a(X) & b(Y) c\n}", "p() {\n true b\n}",
         "p() {\n a(X) [b:1]\n}", "p() {\n X > 1 [b:1]\n}", "p() {\n a(X) ()\n}", "p() {\n true ()\n}",
         "p() {\n not a(X) b\n}", "p() {\n a(X) commit_while b(X) c\n}", "p() {\n true\n}"),
    ),
    "prolog_arrow": _Mistake(
        "a TeleoR rule's guard and action are separated by '~>', not '->'",
        "write Guard ~> Action; '->' belongs to fun rules",
        ("p() {\n a(X) -> b\n}", "p() {\n a -> b\n}", "p() {\n true -> b\n}", "p() {\n X > 1 -> b\n}"),
    ),
    "bar_for_union": _Mistake(
        "a macro type joins its alternatives with '||', not '|'",
        "write def T == A || B; '|' separates the values of an enumeration (def T ::= a | b)",
        ("def t == a | b", "def t == a(b) | c", "def t == a || b | c", "def t == a(b) || c | d"),
    ),
    "bar_in_condition": _Mistake(
        "unexpected '|' in a condition: QuLog conditions have no 'or'",
        "join conditions with '&'; write alternatives as separate rules (or separate TeleoR rules)",
        ("r(X) <= a(X) | b(X)", "r(X) <= a | b", "r(X) <= X > 1 | b", "p() {\n a(X) | b ~> c\n}",
         "p() {\n a | b ~> c\n}", "r(X) :: a(X) | b"),
    ),
    "or_in_condition": _Mistake(
        "unexpected {found} in a condition: QuLog conditions have no 'or'",
        "join conditions with '&'; write alternatives as separate rules",
        ("r(X) <= a(X) or b(X)", "p() {\n a(X) or b ~> c\n}"),
    ),
    "semicolon_in_guard": _Mistake(
        "unexpected ';' in a condition",
        "conditions are joined with '&'; ';' separates actions",
        ("r(X) <= a(X) ; b(X)", "p() {\n a(X) ; b ~> c\n}"),
    ),
    "prolog_neck": _Mistake(
        "QuLog writes a rule as Head <= Body, not Head :- Body", None,
        ("r(X) :- a(X)", "r :- a"),
    ),
    "def_operator": _Mistake(
        "unexpected {found} in a type definition",
        "write def T ::= a | b for an enumeration or range, def T == A || B for a macro type",
        ("def t = a | b", "def t := a", "def t ::== a", "def t(T) = a"),
    ),
    "assume_colon": _Mistake(
        "expected ':' after the assumption kind, found {found}",
        "write assume (label) kind: formula, the kind being sensor, action, physics or system",
        ("assume (1) sensor p |- bel q", "assume (1) action do a |- p", "assume (a) system G p"),
        theory_only=True,
    ),
    "assume_label": _Mistake(
        "an assumption needs a label in parentheses before its kind, found {found}",
        "write assume (label) kind: formula, e.g. assume (5) sensor: bot_in_front |- bel see(bottle, near, centre)",
        ("assume sensor: p |- bel q", "assume 1 sensor: p |- bel q"),
        theory_only=True,
    ),
    "env_colon": _Mistake(
        "expected ':' between an env variable and its type, found {found}",
        "write env rot_spd : num, bot_in_front : bool",
        ("env x num", "env x num, y : bool", "env x : num, y bool"),
        theory_only=True,
    ),
}

# The start symbols whose usual mistakes are known, and their examples.
_ERROR_EXAMPLES: dict[str, dict[str, tuple[str, ...]]] = {
    "program": {label: m.examples for label, m in _MISTAKES.items() if not m.theory_only},
    "theory": {label: m.examples for label, m in _MISTAKES.items()},
    "formula_top": {},
}

_ITEM_KEYWORDS = frozenset(
    "DEF TEL TEL_START TEL_ATOMIC REL MREL DYN ACT FUN MFUN PERCEPT TEL_PERCEPT DURATIVE DISCRETE "
    "TEL_ACTION TELEOR IMPORT ENV ACTUATED INIT ASSUME TASK GOAL INVARIANT".split()
)
_TEMPORAL_NAMES = {"G": "always", "F": "eventually", "X": "next", "U": "until", "W": "unless"}
_CLOSER = {"(": ")", "[": "]", "{": "}"}
_ASCII_FOR = {"∧": "&", "∨": "or", "¬": "not", "⇒": "=>", "→": "->", "⇔": "<=>", "≤": "=<", "≥": ">=", "≠": "\\=", "’": "'", "“": '"', "”": '"'}
_TERMINAL_WORDS = {
    "VAR": "a variable",
    "NAME": "a name",
    "INT": "a number",
    "FLOAT": "a number",
    "STRING": "a string",
    "PRIMED": "a primed env variable",
    "$END": "the end of the file",
}


def _terminal_texts(parser) -> dict[str, str]:
    """Terminal name -> how a person writes it: ``'~>'`` for ``__ANON_36``.
    ``parser`` is the Lark instance or the terminal definitions themselves."""
    terminals = parser.terminals if isinstance(parser, Lark) else parser
    out = {}
    for t in terminals:
        if t.name in _TERMINAL_WORDS:
            out[t.name] = _TERMINAL_WORDS[t.name]
        elif t.pattern.type == "str":
            out[t.name] = f"'{t.pattern.value}'"
    out.update({k: v for k, v in _TERMINAL_WORDS.items() if k not in out})
    return out


def _terminals_of(error: UnexpectedInput, parser: Optional[Lark]):
    """The terminals of the parser that raised ``error`` (grammars appended to
    teleor.lark number their anonymous terminals differently)."""
    if parser is not None:
        return parser.terminals
    lexer = getattr(getattr(getattr(error, "interactive_parser", None), "lexer_thread", None), "lexer", None)
    root = getattr(lexer, "root_lexer", lexer)
    terminals = getattr(root, "terminals", None)
    return terminals if terminals is not None else lark_parser().terminals


# What a long list of expected terminals amounts to, by terminals only it has.
_EXPECTED_KINDS = (
    ({"BEL", "DO", "ACTIVE"}, "a formula"),
    ({"NOT", "FORALL", "ONCE", "TRUE"}, "a condition"),
    ({"VAR", "NAME", "LSQB", "INT"}, "a term"),
    ({"DEF", "TEL", "REL", "PERCEPT"}, "a declaration, definition or rule"),
)


def _expected_text(parser, expected, limit: int = 6) -> str:
    texts = _terminal_texts(parser)
    words = sorted({texts[e] for e in expected if e in texts}, key=lambda w: (not w.startswith("'"), w))
    if len(words) > limit:
        for needed, kind in _EXPECTED_KINDS:
            if needed <= set(expected):
                return f"; expected {kind}"
        return ""
    if not words:
        return ""
    if len(words) == 1:
        return f"; expected {words[0]}"
    return "; expected " + ", ".join(words[:-1]) + " or " + words[-1]


def _describe(tok: Token) -> str:
    if tok.type == "$END":
        return "end of file"
    if tok.type in ("VAR", "NAME", "INT", "FLOAT", "STRING", "PRIMED"):
        word = _TERMINAL_WORDS[tok.type].split(" ", 1)[1]
        return f"{word} {str(tok)!r}"
    return f"'{tok}'"


def _explain(error: UnexpectedInput, source: Source, start: str, parser: Optional[Lark] = None) -> Diagnostic:
    """A lark error as a Diagnostic a TeleoR programmer can act on.

    ``parser`` is the Lark instance that raised it; without it the usual
    mistakes of ``program``, ``theory`` and ``formula_top`` are matched against
    the shared TeleoR parser, and other start symbols get the plain message."""
    unclosed = _unclosed_block_comment(error, source)
    if unclosed is not None:
        return unclosed
    terminals = _terminals_of(error, parser)
    if parser is None and start in _ERROR_EXAMPLES:
        parser = lark_parser()
    if isinstance(error, UnexpectedCharacters):
        return _bad_character(error, source)
    if isinstance(error, UnexpectedEOF) or (isinstance(error, UnexpectedToken) and error.token.type == "$END"):
        return _early_end(error, source, terminals)
    if not isinstance(error, UnexpectedToken):
        return Diagnostic("error", "syntax error", _error_span(source, error))
    return _unexpected_token(error, source, start, parser, terminals)


def _unclosed_block_comment(error: UnexpectedInput, source: Source) -> Optional[Diagnostic]:
    """A ``/*`` that no ``*/`` closes is not a comment, so the parser stops at
    or just after its ``/``: name the opening instead of the operator."""
    token = getattr(error, "token", None)
    pos = getattr(token, "start_pos", None) if token is not None else None
    if not isinstance(pos, int):
        pos = getattr(error, "pos_in_stream", None)
    if not isinstance(pos, int):
        return None
    text = source.text
    at = text.rfind("/*", 0, pos + 2)
    if at < 0 or "*/" in text[at + 2:]:
        return None
    line_start = text.rfind("\n", 0, at) + 1
    if "%" in text[line_start:at]:
        return None
    line = text.count("\n", 0, at) + 1
    return Diagnostic("error", "unterminated block comment: this `/*` is never closed by `*/`",
                      Span(source, line, at - line_start + 1, line, at - line_start + 3),
                      "close the comment with */, or use % for a line comment")


def _error_span(source: Source, error) -> Span:
    line = getattr(error, "line", None) or 1
    column = getattr(error, "column", None) or 1
    if line < 1 or column < 1:
        line, column = 1, 1
    return Span.point(source, line, column)


def _bad_character(error: UnexpectedCharacters, source: Source) -> Diagnostic:
    pos = error.pos_in_stream
    char = source.text[pos] if pos < len(source.text) else ""
    span = _error_span(source, error)
    if char in _ASCII_FOR:
        return Diagnostic("error", f"unexpected character {char!r} here", span, f"write {_ASCII_FOR[char]!r}")
    if char in "\"'":
        return Diagnostic("error", "unterminated " + ("string" if char == '"' else "quoted atom"), span,
                          "close it on the same line" if char == "'" else f"close it with {char}")
    shown = char if char.isprintable() and not char.isspace() else f"U+{ord(char):04X}" if char else "end of file"
    return Diagnostic("error", f"unexpected character {shown!r}", span)


def _early_end(error, source: Source, terminals) -> Diagnostic:
    # text from the command line (--ltl, --task) is not a file
    what = "the text" if source.path.startswith(("-", "<")) else "the file"
    opener = _open_brackets(source.text, len(source.text))
    if opener:
        line, col, ch = opener[-1]
        return Diagnostic("error", f"unclosed '{ch}': {what} ends before its closing '{_CLOSER[ch]}'",
                          Span.point(source, line, col))
    expected = getattr(error, "expected", None) or getattr(error, "accepts", None) or ()
    return Diagnostic("error", f"unexpected end of {what[4:]}" + _expected_text(terminals, expected), _end_span(source))


def _unexpected_token(error: UnexpectedToken, source: Source, start: str, parser: Optional[Lark], terminals) -> Diagnostic:
    tok = error.token
    width = max(1, len(str(tok))) if tok.end_line in (None, tok.line) else 1
    span = Span(source, tok.line, tok.column, tok.line, tok.column + width)
    accepts = set(error.accepts or error.expected or ())
    texts = _terminal_texts(terminals)
    shown = _describe(tok)

    previous = _previous_token(error)
    if previous is not None and previous.type in _TEMPORAL_NAMES and str(previous) in _TEMPORAL_NAMES:
        letter = str(previous)
        return Diagnostic(
            "error",
            f"'{letter}' is the temporal operator {_TEMPORAL_NAMES[letter]} here, so it cannot name a variable",
            Span(source, previous.line, previous.column, previous.line, previous.column + 1),
            "in formulas G, F, X, U and W are temporal operators; rename the variable, e.g. " + letter + "1",
        )

    if (tok.type == "LPAR" and previous is not None and previous.type == "NAME" and accepts & {"U", "UNLESS"}
            and previous.end_pos == tok.start_pos):
        # formula position (U and W could follow): a call is not a formula
        name = str(previous)
        if name in UNSUPPORTED_FUNCTIONS or any(n == name for n, _ in COMPUTED_FUNCTIONS):
            hint = (f"formula terms have arithmetic (+ - * /) but no function calls; "
                    f"compare inside a belief instead, e.g. bel (see(D) & {name}(D) < 1)")
        else:
            hint = f"write bel {name}(...) for a belief (a percept or relation), do {name}(...) for an action or a call being done"
        return Diagnostic(
            "error", f"{name}(...) is a call, and a formula cannot use one directly",
            Span(source, previous.line, previous.column, previous.line, previous.column + len(name)), hint,
        )

    word = _previous_name(error)
    if word is not None and str(word) == "exists":
        return Diagnostic(
            "error", "'exists' cannot start a condition here",
            Span(source, word.line, word.column, word.line, word.column + 6),
            "a guard or rule body may use exists only in parentheses, after not, or inside forall: "
            "write (exists D see(Th, D, _)) or not exists D see(Th, D, _)",
        )

    ascii_form = _ASCII_FOR.get(str(tok))
    if ascii_form is not None and any(texts.get(a) == f"'{ascii_form}'" for a in accepts):
        return Diagnostic("error", f"unexpected {shown}", span, f"write {ascii_form!r} here")

    label = _match_example(error, start, parser) if parser is not None else None
    if label is not None:
        mistake = _MISTAKES[label]
        return Diagnostic("error", mistake.message.format(found=shown), span, mistake.hint)

    opener = _innermost_open(source, tok)
    if opener is not None:
        line, col, ch = opener
        closer = _CLOSER[ch]
        closer_names = {n for n, t in texts.items() if t == f"'{closer}'"}
        if ch == "{" and (tok.type in _ITEM_KEYWORDS or str(tok) in ("<=", "?-")) and not (accepts & _ITEM_KEYWORDS):
            return Diagnostic("error", f"unclosed '{{' (opened at line {line}, column {col}): expected '}}' before {shown}",
                              span, "end each procedure's rules with '}'")
        if accepts & closer_names:
            return Diagnostic("error", f"unexpected {shown}: the '{ch}' at line {line}, column {col} is not closed"
                              + _expected_text(terminals, accepts), span, _glued_call_hint(source, line, col, ch))
    return Diagnostic("error", f"unexpected {shown}" + _expected_text(terminals, accepts), span)


def _glued_call_hint(source: Source, line: int, col: int, bracket: str) -> Optional[str]:
    """Rules have no separator: a '(' opening a line right after a name ending
    the line before reads as that name's arguments."""
    if bracket != "(" or source.line(line)[: col - 1].strip():
        return None
    before = "\n".join(source.text.splitlines()[: line - 1]).rstrip()
    if before and (before[-1].isalnum() or before[-1] in "_')"):
        return ("the '(' starting this line is read as continuing the line before (a call's arguments); "
                "if it starts a new rule's guard, begin the guard another way, e.g. with 'true &'")
    return None


def _previous_token(error: UnexpectedToken) -> Optional[Token]:
    """The token just shifted before the error, when it is still on the stack."""
    interactive = getattr(error, "interactive_parser", None)
    stack = getattr(getattr(interactive, "parser_state", None), "value_stack", None)
    if stack and isinstance(stack[-1], Token):
        return stack[-1]
    return None


def _state_key(state) -> int:
    """A parser state by its LALR state alone.  lark compares parser states by
    stack depth too, which differs between the first rule of a procedure and a
    later one; the mistake is the same."""
    return getattr(state, "position", state)


@functools.lru_cache(maxsize=None)
def _example_error(parser: Lark, start: str, text: str) -> Optional[UnexpectedInput]:
    """How an example of a mistake fails (parsed once per process)."""
    try:
        parser.parse(text, start=start)
    except UnexpectedInput as exc:
        exc.state = _state_key(exc.state)
        return exc
    return None


def _previous_name(error: UnexpectedToken) -> Optional[Token]:
    """The name read just before the error, whether the parser still holds it
    as a token or has already made it an atom."""
    interactive = getattr(error, "interactive_parser", None)
    stack = getattr(getattr(interactive, "parser_state", None), "value_stack", None)
    if not stack:
        return None
    last = stack[-1]
    # the parser may already have reduced the name to a condition (a QuLog
    # action may end with conditions, `M from A :: C`, so a condition can be
    # followed by almost anything in LALR's merged states)
    while isinstance(last, Tree) and last.data in ("conditions", "term_cond", "atom") and last.children:
        last = last.children[-1]
    return last if isinstance(last, Token) and last.type == "NAME" else None


def _match_example(error: UnexpectedToken, start: str, parser: Lark) -> Optional[str]:
    examples = _ERROR_EXAMPLES.get(start)
    if not examples or error.state is None:
        return None

    def parse_example(text: str):
        failure = _example_error(parser, start, text)
        if failure is not None:
            raise failure

    state = error.state
    error.state = _state_key(state)
    try:
        return error.match_examples(parse_example, examples, use_accepts=True)
    finally:
        error.state = state


def _innermost_open(source: Source, tok: Token) -> Optional[tuple[int, int, str]]:
    pos = tok.start_pos if tok.start_pos is not None else len(source.text)
    stack = _open_brackets(source.text, pos)
    return stack[-1] if stack else None


def _open_brackets(text: str, end: int, stop_at_depth: Optional[int] = None) -> list[tuple[int, int, str]]:
    """The brackets still open at offset ``end`` of ``text``, outermost first,
    as (line, column, bracket); comments, strings and quoted atoms skipped.
    With ``stop_at_depth``, stop as soon as that many are open."""
    stack: list[tuple[int, int, str]] = []
    line, line_start, i = 1, 0, 0
    end = min(end, len(text))
    while i < end:
        c = text[i]
        if c == "\n":
            line, line_start = line + 1, i + 1
        elif c == "%":
            j = text.find("\n", i)
            i = end if j < 0 else j
            continue
        elif c == "/" and text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = end if j < 0 else j + 2
            line += text.count("\n", i, j)
            k = text.rfind("\n", i, j)
            if k >= 0:
                line_start = k + 1
            i = j
            continue
        elif c in "\"'" and not (c == "'" and i > 0 and (text[i - 1].isalnum() or text[i - 1] == "_")):
            # a string or quoted atom (a quote after a name is a prime: rot_spd')
            j = i + 1
            while j < end and text[j] != c and not (c == "'" and text[j] == "\n"):
                j += 2 if text[j] == "\\" else 1
            line += text.count("\n", i, min(j, end))
            k = text.rfind("\n", i, min(j, end))
            if k >= 0:
                line_start = k + 1
            i = j + 1
            continue
        elif c in "([{":
            stack.append((line, i - line_start + 1, c))
            if stop_at_depth is not None and len(stack) >= stop_at_depth:
                return stack
        elif c in ")]}" and stack and _CLOSER[stack[-1][2]] == c:
            stack.pop()
        i += 1
    return stack


def _end_span(source: Source) -> Span:
    lines = source.text.splitlines() or [""]
    return Span.point(source, len(lines), len(lines[-1]) + 1)


# ----------------------------------------------------------------- entry points


def run_parser(parser: Lark, text: str, start: str) -> Tree:
    """``parser.parse(text, start=start)``; then the regular expressions its
    lexers compiled for the first time are added to their table on disk
    (:mod:`.patterns`), so that the next process need not compile them."""
    try:
        return parser.parse(text, start=start)
    finally:
        patterns = lexer_patterns(parser)
        if patterns is not None:
            patterns.flush()


def parse_source(source: Source, start: str, extra_grammar: str = "", starts: tuple[str, ...] = START_SYMBOLS):
    """Parse ``source`` from the start symbol ``start`` and build the AST; any
    syntax error is an :class:`InputError` with a line and column."""
    parser = lark_parser(extra_grammar, starts)
    try:
        tree = run_parser(parser, source.text, start)
    except UnexpectedInput as exc:
        raise InputError(_explain(exc, source, start, parser)) from None
    return transform(tree, source)


def transform(tree: Tree, source: Source, transformer_cls=ToAst):
    tree = _shallow(tree, source)
    try:
        return transformer_cls(source).transform(tree)
    except VisitError as exc:
        inner = exc.orig_exc
        if isinstance(inner, _Reject):
            span = inner.span if inner.span is not None else Span.point(source, 1, 1)
            raise InputError(Diagnostic("error", inner.message, span, inner.hint)) from None
        if isinstance(inner, InputError):
            raise inner from None
        raise


#: How deep a parsed structure may nest: the one limit of every command
#: (lang/ast.py states it), checked right after parsing.
MAX_NESTING = A.MAX_NESTING

#: Associative connectives whose flat chains (``c1 & c2 & ... & cn``) are
#: rebuilt as balanced trees, so that a chain of any length nests only about
#: log2(n) deep; short chains keep the parser's left-nested shape.
_BALANCED_CHAINS = frozenset({"f_and", "f_or"})
_SHORT_CHAIN = 16

# Parser rules that add a level to lark's tree but not to what a person
# nests: a rule body or a proof block is one level with its parent.
_FLAT_RULES = frozenset({"conditions", "p_block", "p_fact", "term_cond", "f_bare", "tr_rhs", "action_seq",
                         "pp_actions", "bel_term", "qvars", "qvar", "var_seq", "type_list", "p_labels", "p_names"})


def _shallow(tree: Tree, source: Source) -> Tree:
    """``tree`` with its long ``&`` and ``or`` chains balanced, once it is known
    to nest at most :data:`MAX_NESTING` deep (otherwise a located error at the
    first construct past the limit).  Iterative: any depth is measured."""
    stack: list[tuple[object, int]] = [(tree, 0)]
    while stack:
        node, depth = stack.pop()
        if not isinstance(node, Tree):
            continue
        if node.data in _BALANCED_CHAINS:
            _balance(node)
        if node.data not in _FLAT_RULES:
            depth += 1
        if depth > MAX_NESTING:
            raise InputError(_too_deep(source, node))
        stack.extend((child, depth) for child in node.children)
    return tree


def _balance(node: Tree) -> None:
    """Rebuild the left-nested chain under ``node`` (``((a & b) & c) & d``) as
    a balanced tree of the same connective, in place, when it is long."""
    operands = []
    spine = node
    while isinstance(spine, Tree) and spine.data == node.data and len(spine.children) == 2:
        operands.append(spine.children[1])
        spine = spine.children[0]
    operands.append(spine)
    if len(operands) <= _SHORT_CHAIN:
        return
    operands.reverse()

    def build(lo: int, hi: int):
        if hi - lo == 1:
            return operands[lo]
        mid = (lo + hi) // 2
        left, right = build(lo, mid), build(mid, hi)
        return Tree(node.data, [left, right], _joined_meta(left, right))

    balanced = build(0, len(operands))  # recursion depth log2(n)
    node.children = balanced.children


def _joined_meta(left, right):
    meta = Tree("_", []).meta
    first, last = getattr(left, "meta", left), getattr(right, "meta", right)
    for name in ("line", "column", "start_pos"):
        setattr(meta, name, getattr(first, name, None))
    for name in ("end_line", "end_column", "end_pos"):
        setattr(meta, name, getattr(last, name, None))
    meta.empty = getattr(first, "line", None) is None or getattr(last, "end_line", None) is None
    return meta


def _too_deep(source: Source, node: Tree) -> Diagnostic:
    """A structure nested past :data:`MAX_NESTING`: at the first construct past it."""
    meta = node.meta
    line, col = (1, 1) if getattr(meta, "empty", True) else (meta.line, meta.column)
    return Diagnostic("error", f"nested more than {MAX_NESTING} deep", Span.point(source, line, col),
                      "name the inner parts (with a definition, a relation or a function), or split the proof into lemmas")


def parse_program(text: str, path: str = "<program>") -> A.Module:
    source = Source(path, text)
    items = parse_source(source, "program")
    return A.Module(path, items, span=Span(source, 1, 1, 1, 1))


def parse_theory_text(text: str, path: str = "<theory>") -> A.Module:
    source = Source(path, text)
    items = parse_source(source, "theory")
    return A.Module(path, items, span=Span(source, 1, 1, 1, 1))


def module_of(source: Source, start: str) -> A.Module:
    """The module parsed from ``source`` (``start``: "theory" or "program")."""
    return A.Module(source.path, parse_source(source, start), span=Span(source, 1, 1, 1, 1))


def parse_module_file(path: str) -> A.Module:
    """A ``.qlg`` program or a ``.tr`` theory (which may also hold program
    items), parsed (:func:`tr_proofs.syntax.astcache.parse_module_file` reads
    an unchanged file's tree back instead)."""
    return module_of(*read_module_source(path))


def parse_formula(text: str, path: str = "<formula>") -> L.Formula:
    return parse_source(Source(path, text), "formula_top")


def parse_term(text: str, path: str = "<term>") -> A.Term:
    return parse_source(Source(path, text), "term_top")
