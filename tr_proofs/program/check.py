"""Static checks of TeleoR programs: names, arities, types and modes.

:func:`check_program` reports, with the span of the offending node:

* references: every call in a guard names a percept, a relation or a QuLog
  built-in; every item of a rule's action a primitive action or a procedure;
  every type a declaration mentions is defined; a procedure is declared and
  defined, a relation, function or action declared when it has rules;
* arities and argument types of every call, against the declarations: the
  values of a closed enumeration (an open one, ``thing ::= bottle | ...``,
  admits others), ``int`` within ``num`` (``0.5`` is not an int), ranges
  ``(1 .. 16)``, constructor types, lists; a variable used at two
  incompatible types within one rule;
* the shape of an action: ``()``, one procedure call, or primitive actions run
  in parallel (never a procedure call among them, never one functor twice);
* modes (:mod:`tr_proofs.program.modes`): every ``!`` argument is bound where the
  call is reached, and every variable of a rule's action is a parameter or
  bound by the guard (the paper's guarantee of ground actions).

A name that the program does not define is an error, unless the program loads
another file that tr-proofs was not given (``?- consult(f)``,
``?- pconsult(f)``, ``?- [f]``): it may be defined there, so it is a warning.
"""

from __future__ import annotations

from typing import Iterable, Optional

from ..diagnostics import DiagnosticSink, Span
from ..lang import ast as A
from . import builtins as B
from ..lang.classcode import dataclass
from .model import Program, ProcedureInfo, constructor_arg_type, robotic_action_signatures
from .modes import (
    ModeAnalysis,
    UngroundedActionVariable,
    ground_action_violations,
    is_function_call,
    param_mode,
    procedure_parameters,
    relation_callee,
    var_occurrences,
)
from ..lang.printer import print_term, print_type, print_type_body

__all__ = [
    "check_program",
    "called_procedures",
    "reachable_procedures",
    "check_ground_call",
    "term_fits_type",
    "ground_action_violations",
    "UngroundedActionVariable",
    "external_sources",
    "primitive_action_signature",
    "robotic_action_signatures",
]

LOADING_DIRECTIVES = ("consult", "pconsult", "ensure_loaded", "load")


# ----------------------------------------------------------------- entry points


def check_program(program: Program, sink: DiagnosticSink) -> None:
    """Reference, arity, type and mode checks of a whole program; errors and
    warnings go to ``sink``."""
    TypeChecker(program, sink).run()


def external_sources(program: Program) -> list[str]:
    """The files a program loads by a directive (``?- consult(ev3)``,
    ``?- pconsult(lib)``, ``?- [graphPath]``): names it uses may be defined
    there."""
    out: list[str] = []
    for d in program.directives:
        goal = d.goal
        names: list[A.Term] = []
        if isinstance(goal, A.Compound) and goal.functor in LOADING_DIRECTIVES:
            names = list(goal.args)
            if len(names) == 1 and isinstance(names[0], A.ListTerm):
                names = list(names[0].items)
        elif isinstance(goal, A.ListTerm):
            names = list(goal.items)
        for n in names:
            text = n.name if isinstance(n, A.Atom) else n.value if isinstance(n, A.Str) else _show(n)
            if text not in out:
                out.append(text)
    return out


def term_fits_type(program: Program, term: A.Term, type_: Optional[A.TypeExpr]) -> Optional[str]:
    """None when ``term`` can have type ``type_`` (its variables may take any
    value), otherwise a message saying why not.

    >>> from tr_proofs.syntax.parser import parse_program, parse_term
    >>> from tr_proofs.program.model import build_program
    >>> prog = build_program([parse_program("def dir ::= left | right")], DiagnosticSink())
    >>> term_fits_type(prog, parse_term("up"), A.TypeName("dir"))
    'up is not a value of type dir (left | right)'
    >>> term_fits_type(prog, parse_term("0.5"), A.TypeName("int"))
    '0.5 is not an int'
    """
    return Types(program).problem(term, type_)


def check_ground_call(program: Program, term: A.Term, sink: DiagnosticSink, what: str = "call") -> None:
    """A task (or ``--task``) call: a declared and defined procedure, called with
    ground arguments of its declared types."""
    if not isinstance(term, (A.Compound, A.Atom)):
        sink.error(term.span, f"the {what} must be a procedure call such as get_close_to(bottle)")
        return
    name, arity = A.call_key(term)
    info = program.procedures.get(name)
    if info is None or info.definition is None:
        kind = program.kind_of(name)
        found = f"; {name} is a{'n' if kind and kind[0] in 'aeiou' else ''} {kind}" if kind and kind != "procedure" else ""
        sink.error(term.span, f"the {what} {name} is not a defined TeleoR procedure{found}",
                   _procedures_hint(program))
        return
    if info.arity != arity:
        sink.error(term.span, f"{name} takes {_args(info.arity)}, not {arity}")
        return
    variable = next(A.term_vars(term), None)
    if variable is not None:
        sink.error(term.span, f"the {what} must be ground, but {variable} is a variable")
        return
    if not A.is_ground(term):
        sink.error(term.span, f"the {what} must be ground, but it has an anonymous variable _")
        return
    if info.sig is not None:
        types = Types(program)
        for i, (arg, param) in enumerate(zip(A.head_args(term), info.sig.params), 1):
            problem = types.problem(arg, param.base_type)
            if problem:
                sink.error(arg.span or term.span, f"argument {i} of {name}: {problem}")


def primitive_action_signature(program: Program, name: str) -> Optional[A.Signature]:
    """The declaration of primitive action ``name`` (``durative``, ``discrete``,
    ``tel_action`` or a ``robotic_action`` constructor), or None."""
    info = program.actions.get(name)
    if info is not None:
        return info.sig
    return robotic_action_signatures(program).get(name)


def called_procedures(program: Program, name: str) -> list[str]:
    """The procedures that the rules of procedure ``name`` call in their actions
    (in a rule's action or a timed sequence), in order, each once."""
    info = program.procedures.get(name)
    out: list[str] = []
    for rule in info.rules if info is not None else ():
        if rule.action is None:
            continue
        items = list(rule.action.items) + [item for item, _ in rule.action.timed or ()]
        for item in items:
            if isinstance(item, (A.Compound, A.Atom)):
                callee = A.call_key(item)[0]
                if callee in program.procedures and callee not in out:
                    out.append(callee)
    return out


def reachable_procedures(program: Program, root: str) -> list[str]:
    """The procedures a call of ``root`` may reach, ``root`` first, in
    breadth-first order of the call graph."""
    order = [root]
    for name in order:
        for callee in called_procedures(program, name):
            if callee not in order:
                order.append(callee)
    return order


def _procedures_hint(program: Program) -> Optional[str]:
    names = [n for n, p in program.procedures.items() if p.definition is not None]
    if not names:
        return None
    return "the procedures are " + ", ".join(names)


# ----------------------------------------------------------------- types


def _strip(t: Optional[A.TypeExpr]) -> Optional[A.TypeExpr]:
    while isinstance(t, A.ModedType):
        t = t.type
    return t


# A value class: what kinds of values a type admits, for telling apart types
# that can share no value.  None means "anything".  Tokens: "num", "atom",
# "string", "list", "set", "tuple", ("atom", name), ("string", text),
# ("ctor", functor, arity).
_Classes = Optional[frozenset]


class Types:
    """The program's types: what a term may be, and which types share no value."""

    def __init__(self, program: Program):
        self.program = program

    # -- definitions
    def definition(self, t: A.TypeName):
        """The body of a user type applied to its arguments: an EnumType,
        RangeType or MacroType (type parameters substituted), or None."""
        td = self.program.types.get(t.name)
        if td is None:
            return None
        body = td.body
        if td.params and t.args and len(t.args) == len(td.params) and isinstance(body, A.MacroType):
            subst = dict(zip(td.params, t.args))
            return A.MacroType(tuple(_subst(a, subst) for a in body.alternatives))
        return body

    def enum_text(self, name: str, body: A.EnumType) -> str:
        return print_type_body(body)[4:]

    # -- value classes
    def classes(self, t: Optional[A.TypeExpr], depth: int = 0) -> _Classes:
        t = _strip(t)
        if t is None or depth > 20:
            return None
        if isinstance(t, A.TupleType):
            return frozenset({("tuple", len(t.items))})
        if not isinstance(t, A.TypeName):
            return None
        name = t.name
        if name in B.NUMERIC_TYPES:
            return frozenset({"num"})
        if name in ("atom", "string", "list", "set"):
            return frozenset({name})
        if name in B.BUILTIN_TYPES:
            return None
        body = self.definition(t)
        if isinstance(body, A.RangeType):
            return frozenset({"num"})
        if isinstance(body, A.EnumType):
            out: set = set()
            for v in body.values:
                if isinstance(v, A.Atom):
                    out.add(("atom", v.name))
                elif isinstance(v, A.Num):
                    out.add("num")
                elif isinstance(v, A.Str):
                    out.add(("string", v.value))
                elif isinstance(v, A.Compound):
                    out.add(("ctor", v.functor, len(v.args)))
                    if not v.args:
                        out.add(("atom", v.functor))
                else:
                    return None
            if body.open:
                out.add("atom")
            return frozenset(out)
        if isinstance(body, A.MacroType):
            out = set()
            for alt in body.alternatives:
                c = self.classes(alt, depth + 1)
                if c is None:
                    return None
                out |= c
            return frozenset(out)
        return None

    def disjoint(self, a: Optional[A.TypeExpr], b: Optional[A.TypeExpr]) -> bool:
        """True when no value has both types (only when that is certain)."""
        ca, cb = self.classes(a), self.classes(b)
        if ca is None or cb is None:
            return False
        for x in ca:
            for y in cb:
                if _overlap(x, y):
                    return False
        return True

    def is_numeric(self, t: Optional[A.TypeExpr]) -> Optional[bool]:
        c = self.classes(t)
        if c is None:
            return None
        return c == frozenset({"num"})

    # -- terms
    def problem(self, term: A.Term, type_: Optional[A.TypeExpr], depth: int = 0) -> Optional[str]:
        """Why ``term`` cannot have type ``type_`` (None when it can).  Variables
        fit any type; function calls and expressions fit unless their result
        type shares no value with ``type_``."""
        t = _strip(type_)
        if t is None or depth > 30 or isinstance(term, A.Var):
            return None
        if isinstance(t, (A.TypeVar, A.CodeType)):
            return None
        rt = self.result_type(term)
        if rt is not None:
            if self.disjoint(rt, t):
                return f"{_show(term)} is a{_an(_show_type(rt))} {_show_type(rt)}, not a{_an(_show_type(t))} {_show_type(t)}"
            return None
        if isinstance(term, (A.Apply, A.Comprehension, A.AgentHandle)) or _is_evaluated(self.program, term):
            return None
        if isinstance(t, A.TupleType):
            if isinstance(term, A.TupleTerm) and len(term.items) == len(t.items):
                for item, it in zip(term.items, t.items):
                    p = self.problem(item, it, depth + 1)
                    if p:
                        return p
                return None
            return f"{_show(term)} is not a tuple of {len(t.items)}"
        if not isinstance(t, A.TypeName):
            return None
        name = t.name
        if name == "term" or name == "typeE" or name.endswith("_naming"):
            return None
        if name == "atomic":
            if isinstance(term, (A.Num, A.Atom, A.Str)):
                return None
            return f"{_show(term)} is not atomic (a number, an atom or a string)"
        if name in B.NUMERIC_TYPES:
            return _number_problem(term, name)
        if name == "atom":
            return None if isinstance(term, A.Atom) else f"{_show(term)} is not an atom"
        if name == "string":
            return None if isinstance(term, A.Str) else f"{_show(term)} is not a string"
        if name == "agent_handle":
            if isinstance(term, (A.Atom, A.AgentHandle)):
                return None
            return f"{_show(term)} is not an agent handle (name or name@host)"
        if name == "dyn_term":
            # a fact of a dyn relation (what remember and forget take)
            if isinstance(term, (A.Compound, A.Atom)):
                info = self.program.relations.get(A.call_key(term)[0])
                if info is not None and info.keyword == "dyn":
                    return None
            return f"{_show(term)} is not a fact of a dyn relation"
        if name in ("tel_percept_term", "percept_term"):
            if isinstance(term, (A.Compound, A.Atom)):
                return None
            return f"{_show(term)} is not a percept term"
        if name == "list":
            if not isinstance(term, A.ListTerm):
                return f"{_show(term)} is not a list"
            elem = t.args[0] if t.args else None
            for item in term.items:
                p = self.problem(item, elem, depth + 1)
                if p:
                    return p
            if term.tail is not None:
                return self.problem(term.tail, t, depth + 1)
            return None
        if name == "set":
            if not isinstance(term, A.SetTerm):
                return f"{_show(term)} is not a set"
            elem = t.args[0] if t.args else None
            for item in term.items:
                p = self.problem(item, elem, depth + 1)
                if p:
                    return p
            return None
        body = self.definition(t)
        if body is None:
            return None  # an undefined type is reported where it is written
        if isinstance(body, A.RangeType):
            if isinstance(term, A.Num) and term.is_int and body.low <= term.value <= body.high:
                return None
            return f"{_show(term)} is not in the range {body.low} .. {body.high} of type {name}"
        if isinstance(body, A.EnumType):
            return self._enum_problem(term, name, body, depth)
        if isinstance(body, A.MacroType):
            problems = [self.problem(term, alt, depth + 1) for alt in body.alternatives]
            if any(p is None for p in problems):
                return None
            if len(problems) == 1:
                return problems[0]
            return f"{_show(term)} is not of type {name} ({' || '.join(_show_type(a) for a in body.alternatives)})"
        return None

    def _enum_problem(self, term: A.Term, name: str, body: A.EnumType, depth: int) -> Optional[str]:
        for v in body.values:
            if isinstance(v, A.Compound) and isinstance(term, (A.Compound, A.Atom)):
                fn, arity = A.call_key(term)
                if fn == v.functor and arity == len(v.args):
                    for arg, at in zip(A.head_args(term), v.args):
                        p = self.problem(arg, constructor_arg_type(at), depth + 1)
                        if p:
                            return p
                    return None
            elif isinstance(v, A.Atom) and isinstance(term, A.Atom) and v.name == term.name:
                return None
            elif isinstance(v, A.Num) and isinstance(term, A.Num) and v.value == term.value:
                return None
            elif isinstance(v, A.Str) and isinstance(term, A.Str) and v.value == term.value:
                return None
        if body.open and isinstance(term, A.Atom):
            return None
        return f"{_show(term)} is not a value of type {name} ({self.enum_text(name, body)})"

    def result_type(self, term: A.Term) -> Optional[A.TypeExpr]:
        """The type of an evaluated term (a function call or an expression), or
        None for data and for calls whose type is unknown."""
        if isinstance(term, A.BinOp):
            if term.op in ("<>",):
                return None
            if term.op == "++":
                return A.TypeName("string")
            if term.op in ("union", "diff", "inter"):
                return A.TypeName("set")
            return A.TypeName("num")
        if isinstance(term, A.UnOp):
            if term.op == "#":
                return A.TypeName("nat")
            if term.op == "-":
                return A.TypeName("num")
            if term.op == "$" and isinstance(term.arg, A.Atom):
                g = self.program.globals.get(term.arg.name)
                if g is not None:
                    return A.TypeName(g.kind)
            return None
        if isinstance(term, A.Compound) and is_function_call(self.program, term):
            info = self.program.functions.get(term.functor)
            if info is not None:
                return _strip(info.sig.result) if info.sig is not None else None
            b = B.builtin_function(term.functor, len(term.args))
            if b is not None:
                sig = b.overloads(len(term.args))[0]
                return _strip(sig.result)
        return None


def _is_evaluated(program: Program, term: A.Term) -> bool:
    return isinstance(term, (A.BinOp, A.UnOp)) or is_function_call(program, term)


def _overlap(x, y) -> bool:
    if x == y:
        return True
    for a, b in ((x, y), (y, x)):
        if a == "atom" and isinstance(b, tuple) and b[0] == "atom":
            return True
        if a == "string" and isinstance(b, tuple) and b[0] == "string":
            return True
    return False


def _number_problem(term: A.Term, name: str) -> Optional[str]:
    if not isinstance(term, A.Num):
        return f"{_show(term)} is not a number ({name} expected)"
    if name in ("int", "nat") and not term.is_int:
        return f"{_show(term)} is not an int"
    if name == "nat" and term.value < 0:
        return f"{_show(term)} is not a nat (a natural number)"
    return None


def _subst(t: A.TypeExpr, subst: dict) -> A.TypeExpr:
    if isinstance(t, A.TypeName):
        if not t.args and t.name in subst:
            return subst[t.name]
        return A.TypeName(t.name, tuple(_subst(a, subst) for a in t.args), span=t.span)
    if isinstance(t, A.TypeVar):
        return subst.get(t.name, t)
    if isinstance(t, A.ModedType):
        return A.ModedType(t.mode, _subst(t.type, subst) if t.type is not None else None, span=t.span)
    if isinstance(t, A.TupleType):
        return A.TupleType(tuple(_subst(a, subst) for a in t.items), span=t.span)
    return t


# ----------------------------------------------------------------- the checker


@dataclass
class _VarType:
    type: A.TypeExpr
    origin: str


class _Scope:
    """The types given to the variables of one rule, with where each came from."""

    def __init__(self):
        self.vars: dict[str, _VarType] = {}

    def get(self, name: str) -> Optional[A.TypeExpr]:
        vt = self.vars.get(name)
        return vt.type if vt is not None else None

    def hide(self, names: Iterable[str]) -> dict[str, _VarType]:
        saved = {n: self.vars.pop(n) for n in list(names) if n in self.vars}
        return saved

    def restore(self, names: Iterable[str], saved: dict[str, _VarType]) -> None:
        for n in names:
            self.vars.pop(n, None)
        self.vars.update(saved)


class TypeChecker:
    """One pass over a program's items; each kind of node has its method."""

    def __init__(self, program: Program, sink: DiagnosticSink):
        self.program = program
        self.sink = sink
        self.types = Types(program)
        self.external = external_sources(program)
        self.robotic_actions = robotic_action_signatures(program)

    # -- reporting
    def error(self, span: Optional[Span], message: str, hint: Optional[str] = None) -> None:
        self.sink.error(span, message, hint)

    def warning(self, span: Optional[Span], message: str, hint: Optional[str] = None) -> None:
        self.sink.warning(span, message, hint)

    def unknown(self, span: Optional[Span], message: str, hint: Optional[str] = None) -> None:
        """A name the program does not define: an error, or a warning when it may
        be defined in a file the program loads but tr-proofs was not given."""
        if self.external:
            files = ", ".join(self.external)
            self.warning(span, message, f"it may be defined in {files}, which this program loads (tr-proofs was not given it)")
        else:
            self.error(span, message, hint)

    # -- the whole program
    def run(self) -> None:
        self.check_type_definitions()
        self.check_declarations()
        self.check_definitions()
        self.check_globals()
        for info in self.program.relations.values():
            sig = info.sig
            if sig is None:
                hook = B.system_hook(info.name)
                sig = hook.signatures[0] if hook is not None and hook.kind == "relation" else None
            for rule in info.rules:
                self.rel_rule(rule, sig, info.keyword)
        for finfo in self.program.functions.values():
            for frule in finfo.rules:
                self.fun_rule(frule, finfo.sig)
        for ainfo in self.program.acts.values():
            sig = ainfo.sig
            if sig is None:
                hook = B.system_hook(ainfo.name)
                sig = hook.signatures[0] if hook is not None and hook.kind == "action" else None
            for arule in ainfo.rules:
                self.act_rule(arule, sig)
        for pinfo in self.program.procedures.values():
            if pinfo.definition is not None:
                self.procedure(pinfo)

    # -- types and declarations
    def type_exists(self, t: Optional[A.TypeExpr], params: Iterable[str] = (), where: str = "") -> None:
        t = _strip(t)
        if t is None:
            return
        params = tuple(params)
        if isinstance(t, A.TypeName):
            if t.name in params and not t.args:
                return
            if t.name in B.BUILTIN_TYPES:
                want = B.BUILTIN_TYPES[t.name]
                if t.args and len(t.args) != want:
                    self.error(t.span, f"type {t.name} takes {want} type argument{'s' if want != 1 else ''}, not {len(t.args)}")
            elif t.name in self.program.types:
                td = self.program.types[t.name]
                if len(t.args) != len(td.params) and t.args:
                    self.error(t.span, f"type {t.name} takes {len(td.params)} type argument{'s' if len(td.params) != 1 else ''}, not {len(t.args)}")
            else:
                self.unknown(t.span, f"undefined type {t.name}{where}", _types_hint(self.program))
            for a in t.args:
                self.type_exists(a, params, where)
        elif isinstance(t, A.TupleType):
            for a in t.items:
                self.type_exists(a, params, where)
        elif isinstance(t, A.CodeType):
            for a in t.args:
                self.type_exists(a, params, where)
            if t.result is not None:
                self.type_exists(t.result, params, where)

    def check_type_definitions(self) -> None:
        for td in self.program.types.values():
            body = td.body
            if isinstance(body, A.RangeType):
                if body.low > body.high:
                    self.error(td.span, f"the range {body.low} .. {body.high} of type {td.name} is empty")
            elif isinstance(body, A.MacroType):
                for alt in body.alternatives:
                    if isinstance(alt, A.TypeName) and alt.name == td.name:
                        self.error(alt.span or td.span, f"type {td.name} is defined in terms of itself")
                    else:
                        self.type_exists(alt, td.params)
            elif isinstance(body, A.EnumType):
                seen: dict = {}
                for v in body.values:
                    key = (type(v).__name__, A.call_key(v) if isinstance(v, (A.Compound, A.Atom)) else getattr(v, "value", None))
                    if key in seen:
                        self.warning(v.span or td.span, f"{_show(v)} appears twice in type {td.name}")
                    seen[key] = v
                    if isinstance(v, A.Compound):
                        for a in v.args:
                            self.type_exists(constructor_arg_type(a), td.params)

    def check_declarations(self) -> None:
        p = self.program
        sigs: list[tuple[str, A.Signature]] = []
        sigs += [("percept", i.sig) for i in p.percepts.values()]
        sigs += [("action", i.sig) for i in p.actions.values()]
        sigs += [(k, i.sig) for k, table in (("procedure", p.procedures), ("relation", p.relations),
                                               ("function", p.functions), ("act", p.acts))
                 for i in table.values() if i.sig is not None]
        for kind, sig in sigs:
            for param in sig.params:
                self.type_exists(param.type)
                if param.default is not None:
                    problem = self.types.problem(param.default, param.base_type)
                    if problem:
                        self.error(param.default.span or sig.span, f"the default of an argument of {sig.name}: {problem}")
                if kind in ("percept", "action", "procedure") and isinstance(param.type, A.ModedType) and param.type.mode:
                    self.warning(param.type.span or sig.span, f"a mode annotation ({param.type.mode}) means nothing in a {kind} declaration",
                                 "modes belong to rel and act declarations")
            if sig.result is not None:
                self.type_exists(sig.result)
        # one name, one kind
        # (rules f(X)(Y) <= ... of a function returning a relation sit in the
        # relation table under the function's name)
        relations = {n: i for n, i in p.relations.items()
                     if not (n in p.functions and i.sig is None and all(isinstance(r.head, A.Apply) for r in i.rules))}
        tables = (("percept", p.percepts), ("primitive action", p.actions), ("procedure", p.procedures),
                  ("relation", relations), ("function", p.functions), ("act", p.acts))
        for i, (k1, t1) in enumerate(tables):
            for k2, t2 in tables[i + 1:]:
                for name in t1:
                    if name in t2:
                        self.error(_info_span(t2[name]) or _info_span(t1[name]), f"{name} is both a {k1} and a {k2}")

    def check_definitions(self) -> None:
        p = self.program
        for info in p.procedures.values():
            if info.definition is None and info.sig is not None:
                self.unknown(info.sig.span, f"procedure {info.name} is declared but not defined",
                             f"define it: {info.name}({', '.join('X' + str(i) for i in range(1, info.sig.arity + 1))}) {{ Guard ~> Action ... }}")
            elif info.definition is not None and info.sig is None:
                self.error(info.definition.span, f"procedure {info.name} is defined but not declared",
                           f"declare it before its definition: tel {info.name}(...), giving the types of its {_args(info.definition.arity)}")
            elif info.definition is not None and info.sig is not None and info.sig.arity != info.definition.arity:
                self.error(info.definition.span, f"procedure {info.name} is declared with {_args(info.sig.arity)} but defined with {info.definition.arity}")
            if info.definition is not None and not info.definition.rules:
                self.error(info.definition.span, f"procedure {info.name} has no rules")
        for rinfo in p.relations.values():
            if rinfo.sig is None:
                if B.system_hook(rinfo.name) is not None:
                    self._hook_arity(rinfo.name, rinfo.rules)
                elif rinfo.name in p.functions:
                    for r in rinfo.rules:
                        if not isinstance(r.head, A.Apply):
                            self.error(r.span, f"{rinfo.name} is a function; its rules are written {rinfo.name}(Args) -> Result")
                elif rinfo.name in p.procedures or rinfo.name in p.actions or rinfo.name in p.acts:
                    pass  # reported as "both a ... and a relation"
                else:
                    self.unknown(rinfo.rules[0].span, f"relation {rinfo.name} is defined but not declared",
                                 f"declare it: rel {rinfo.name}({', '.join(['?term'] * (rinfo.arity or 0))}) with its argument types and modes")
            else:
                for r in rinfo.rules:
                    n = len(A.head_args(r.head))
                    if not isinstance(r.head, A.Apply) and n != rinfo.sig.arity:
                        self.error(r.head.span or r.span, f"{rinfo.name} is declared with {_args(rinfo.sig.arity)}; this rule has {n}")
                if not rinfo.rules and rinfo.keyword != "dyn" and not self.external:
                    self.warning(rinfo.sig.span, f"relation {rinfo.name} is declared but has no rules, so every query of it fails",
                                 "declare it dyn if its facts are remembered at run time")
        for finfo in p.functions.values():
            if finfo.sig is None:
                if finfo.rules:
                    self.unknown(finfo.rules[0].span, f"function {finfo.name} is defined but not declared",
                                 f"declare it: fun {finfo.name}(...) -> ResultType")
            else:
                for r in finfo.rules:
                    n = len(A.head_args(r.head))
                    if n != finfo.sig.arity and not isinstance(r.head, A.Apply):
                        self.error(r.head.span or r.span, f"{finfo.name} is declared with {_args(finfo.sig.arity)}; this rule has {n}")
                if not finfo.rules and not self.external and finfo.name not in p.relations:
                    self.warning(finfo.sig.span, f"function {finfo.name} is declared but has no rules")
        for ainfo in p.acts.values():
            if ainfo.sig is None:
                if B.system_hook(ainfo.name) is not None:
                    self._hook_arity(ainfo.name, ainfo.rules)
                elif ainfo.name in p.actions or ainfo.name in p.procedures:
                    self.error(ainfo.rules[0].span, f"{ainfo.name} is a {'primitive action' if ainfo.name in p.actions else 'procedure'}; it cannot be defined by ~> action rules")
                else:
                    self.unknown(ainfo.rules[0].span, f"action {ainfo.name} is defined but not declared",
                                 f"declare it: act {ainfo.name}(...)")
            else:
                for r in ainfo.rules:
                    n = len(A.head_args(r.head))
                    if n != ainfo.sig.arity:
                        self.error(r.head.span or r.span, f"{ainfo.name} is declared with {_args(ainfo.sig.arity)}; this rule has {n}")
                if not ainfo.rules and not self.external:
                    self.warning(ainfo.sig.span, f"action {ainfo.name} is declared but has no rules")

    def _hook_arity(self, name: str, rules) -> None:
        hook = B.system_hook(name)
        for r in rules:
            n = len(A.head_args(r.head))
            if n not in hook.arities:
                self.error(r.head.span or r.span, f"{name} is declared by the system with {_args(hook.arities[0])}; this rule has {n}")

    def check_globals(self) -> None:
        for g in self.program.globals.values():
            problem = self.types.problem(g.value, A.TypeName(g.kind))
            if problem:
                self.error(g.value.span or g.span, f"global {g.name}: {problem}")

    # -- rules
    def _head(self, scope: _Scope, head: A.Term, sig: Optional[A.Signature], default: str) -> frozenset[str]:
        """Type a rule head's arguments; the variables bound on entry (those in
        input positions)."""
        args = A.head_args(head) if not isinstance(head, A.Apply) else A.head_args(head.fn)
        bound: set[str] = set()
        if isinstance(head, A.Apply):
            # f(X)(Y) <= ...: a rule of a function returning a relation
            for a in A.head_args(head):
                bound |= _names(a)
        if sig is None or len(sig.params) != len(args):
            for a in args:
                bound |= _names(a)
            return frozenset(bound)
        for i, (a, p) in enumerate(zip(args, sig.params), 1):
            self.arg(scope, a, p.base_type, f"argument {i} of {sig.name}")
            if param_mode(p, default) == "!":
                bound |= _names(a)
        return frozenset(bound)

    def rel_rule(self, rule: A.RelRule, sig: Optional[A.Signature], keyword: str) -> None:
        scope = _Scope()
        default = "?" if keyword == "dyn" else "!"
        bound = self._head(scope, rule.head, sig, default)
        self.condition(scope, rule.guard)
        self.condition(scope, rule.body)
        modes = ModeAnalysis(self.program, scope.get)
        after = modes.condition(rule.guard, bound)
        after = modes.condition(rule.body, after)
        self._mode_problems(modes)
        if sig is not None and not isinstance(rule.head, A.Apply) and len(sig.params) == len(A.head_args(rule.head)):
            for i, (a, p) in enumerate(zip(A.head_args(rule.head), sig.params), 1):
                if param_mode(p, default) == "?" and keyword != "dyn":
                    for v in _var_nodes(a):
                        if v.name not in after:
                            self.error(v.span or rule.span, f"{v.name} is not bound when this rule of {sig.name} succeeds, "
                                       f"but argument {i} of {sig.name} is an output (mode ?)",
                                       "bind it in the rule body, or declare the argument ?? if it may stay unbound")
                            break

    def fun_rule(self, rule: A.FunRule, sig: Optional[A.Signature]) -> None:
        scope = _Scope()
        bound = self._head(scope, rule.head, sig, "!")
        self.condition(scope, rule.guard)
        if sig is not None:
            self.arg(scope, rule.result, sig.result, f"the result of {sig.name}")
        else:
            self.term_calls(scope, rule.result)
        modes = ModeAnalysis(self.program, scope.get)
        after = modes.condition(rule.guard, bound)
        modes.require(rule.result, after, f"the result {_show(rule.result)}")
        self._mode_problems(modes)

    def act_rule(self, rule: A.ActRule, sig: Optional[A.Signature]) -> None:
        scope = _Scope()
        bound = self._head(scope, rule.head, sig, "!")
        self.condition(scope, rule.guard)
        self.qactions(scope, rule.body.actions)
        modes = ModeAnalysis(self.program, scope.get)
        modes.condition(rule.guard, bound)
        self._mode_problems(modes)

    def _mode_problems(self, modes: ModeAnalysis, rule_text: str = "") -> None:
        for p in modes.problems:
            self.error(p.span, p.message + rule_text,
                       "bind it earlier, left to right: in a ? argument of a percept or relation, or by X = ground term")

    # -- TeleoR procedures
    def procedure(self, info: ProcedureInfo) -> None:
        proc = info.definition
        for index, rule in enumerate(proc.rules, 1):
            scope = _Scope()
            if info.sig is not None and info.sig.arity == proc.arity:
                for i, (param, p) in enumerate(zip(proc.params, info.sig.params), 1):
                    self.arg(scope, param, p.base_type, f"parameter {i} of {proc.name}")
            where = f" (rule {index} of {proc.name})"
            self.condition(scope, rule.guard, where)
            if rule.while_cond is not None:
                self.condition(scope, rule.while_cond, where)
            if rule.min_time is not None:
                self.arg(scope, rule.min_time, A.TypeName("num"), f"the min_time of rule {index} of {proc.name}")
            if rule.action is not None:
                self.tel_action(scope, rule.action, info, index)
            if rule.pp:
                self.qactions(scope, rule.pp)
            modes = ModeAnalysis(self.program, scope.get)
            bound = modes.condition(rule.guard, procedure_parameters(info))
            modes.condition(rule.while_cond, bound)
            self._mode_problems(modes, where)
        for v in ground_action_violations(self.program, info):
            self.error(v.span or v.rule_span, v.message,
                       f"bind {v.variable} in the guard, e.g. in a ? argument of a percept or relation" if v.variable != "_"
                       else "an action must be ground: write a value or a bound variable")

    def tel_action(self, scope: _Scope, action: A.TelAction, info: ProcedureInfo, index: int) -> None:
        rule_name = f"rule {index} of {info.name}"
        if action.timed is not None:
            for item, duration in action.timed:
                self.action_item(scope, item, rule_name, alone=True)
                if duration is not None:
                    self.arg(scope, duration, A.TypeName("num"), f"the duration of {_show(item)} in {rule_name}")
            return
        items = action.items
        kinds = [self.action_item(scope, item, rule_name, alone=len(items) == 1) for item in items]
        if len(items) > 1:
            for item, kind in zip(items, kinds):
                if kind == "procedure":
                    self.error(item.span or action.span,
                               f"the action of {rule_name} mixes the procedure call {_show(item)} with other actions",
                               "a rule's action is one procedure call, or a tuple of primitive actions run in parallel")
            seen: dict[str, A.Term] = {}
            for item, kind in zip(items, kinds):
                if kind != "action":
                    continue
                name = A.call_key(item)[0]
                if name in seen:
                    self.error(item.span or action.span,
                               f"the action of {rule_name} has {name} twice ({_show(seen[name])} and {_show(item)})",
                               "an action tuple holds each primitive action at most once")
                else:
                    seen[name] = item

    def action_item(self, scope: _Scope, item: A.Term, rule_name: str, alone: bool) -> Optional[str]:
        """Check one item of a rule's action; its kind ("procedure", "action") or None."""
        if isinstance(item, A.Var):
            return None
        if not isinstance(item, (A.Compound, A.Atom)):
            self.error(item.span, f"{_show(item)} is not an action (in {rule_name})")
            return None
        name, arity = A.call_key(item)
        p = self.program
        if name in p.procedures:
            info = p.procedures[name]
            self._call_args(scope, item, info.sig, "procedure", info.arity if info.definition or info.sig else None)
            return "procedure"
        if name in p.actions or name in self.robotic_actions:
            sig = p.actions[name].sig if name in p.actions else self.robotic_actions[name]
            self._call_args(scope, item, sig, "action", None)
            return "action"
        kind = p.kind_of(name)
        if kind is not None:
            self.error(item.span, f"{name} is a{_an(kind)} {kind}, not a primitive action or a TeleoR procedure (in {rule_name})",
                       "a rule's action is (), a procedure call, or primitive actions declared with durative, discrete or tel_action")
            return None
        if B.builtin_named(name) is not None or name in p.globals:
            self.error(item.span, f"{name} is a QuLog built-in, not a primitive action or a TeleoR procedure (in {rule_name})",
                       "QuLog actions go after ++ (or ~+>), not in the TeleoR action")
            return None
        self.unknown(item.span, f"undefined action or procedure {name}/{arity} (in {rule_name})", _actions_hint(p))
        return None

    def _fitting(self, call: A.Term, sigs: tuple[A.Signature, ...]) -> A.Signature:
        """The first overload whose argument types the call's arguments fit
        (the first one when none does, to report against)."""
        args = A.head_args(call)
        for sig in sigs:
            if all(self.types.problem(a, p.base_type) is None for a, p in zip(args, sig.params)):
                return sig
        return sigs[0]

    def _call_args(self, scope: _Scope, call: A.Term, sig: Optional[A.Signature], kind: str,
                   arity: Optional[int]) -> None:
        name, n = A.call_key(call)
        args = A.head_args(call)
        want = sig.arity if sig is not None else arity
        if want is not None and want != n:
            self.error(call.span, f"{kind} {name} takes {_args(want)}, not {n}")
            for a in args:
                self.term_calls(scope, a)
            return
        if sig is None:
            for a in args:
                self.term_calls(scope, a)
            return
        for i, (a, p) in enumerate(zip(args, sig.params), 1):
            self.arg(scope, a, p.base_type, f"argument {i} of {name}")

    # -- conditions
    def condition(self, scope: _Scope, cond: Optional[A.Condition], where: str = "") -> None:
        if cond is None:
            return
        if isinstance(cond, A.Conj):
            for c in cond.items:
                self.condition(scope, c, where)
        elif isinstance(cond, (A.Negation, A.Once)):
            self.condition(scope, cond.body, where)
        elif isinstance(cond, A.ExistsCond):
            saved = scope.hide(cond.vars)
            self.condition(scope, cond.body, where)
            scope.restore(cond.vars, saved)
        elif isinstance(cond, A.ForallCond):
            saved = scope.hide(cond.vars)
            self.condition(scope, cond.antecedent, where)
            self.condition(scope, cond.consequent, where)
            scope.restore(cond.vars, saved)
        elif isinstance(cond, A.NOf):
            self.arg(scope, cond.count, A.TypeName("nat"), "the count of an `of` condition")
            saved = scope.hide(cond.vars)
            self.condition(scope, cond.body, where)
            scope.restore(cond.vars, saved)
        elif isinstance(cond, A.Query):
            self.query(scope, cond.term, where)
        elif isinstance(cond, A.Comparison):
            self.comparison(scope, cond)
        elif isinstance(cond, A.TypeTest):
            self.term_calls(scope, cond.term)
            self.type_exists(cond.type)
        elif isinstance(cond, (A.Truth, A.OpaqueCondition)):
            pass
        else:
            raise TypeError(f"check: unexpected condition {cond!r}")

    def query(self, scope: _Scope, term: A.Term, where: str = "") -> None:
        if isinstance(term, A.Var):
            return
        if isinstance(term, A.Apply):
            self.term_calls(scope, term.fn)
            for a in term.args:
                self.term_calls(scope, a)
            return
        if not isinstance(term, (A.Compound, A.Atom)):
            self.error(term.span, f"{_show(term)} is not a condition")
            return
        name, arity = A.call_key(term)
        callee = relation_callee(self.program, name, arity)
        if callee is None:
            kind = self.program.kind_of(name)
            if kind is not None:
                self.error(term.span, f"{name} is a{_an(kind)} {kind}, not a percept or a relation{where}",
                           "a guard queries percepts, relations and QuLog built-ins")
            elif B.builtin_named(name) is not None:
                b = B.builtin_named(name)
                self.error(term.span, f"{name} is a QuLog built-in {b.kind}, not a relation{where}")
            else:
                self.unknown(term.span, f"undefined percept or relation {name}/{arity}{where}", _queries_hint(self.program))
            for a in A.head_args(term):
                self.term_calls(scope, a)
            return
        args = A.head_args(term)
        if callee.kind == "defined":
            info = self.program.relations[name]
            if info.arity is not None and info.arity != arity and not any(isinstance(r.head, A.Apply) for r in info.rules):
                self.error(term.span, f"relation {name} takes {_args(info.arity)}, not {arity}{where}")
            for a in args:
                self.term_calls(scope, a)
            return
        if callee.kind == "global":
            self.arg(scope, args[0], A.TypeName(self.program.globals[name].kind), f"the value of global {name}")
            return
        sigs = callee.overloads(arity)
        if not sigs:
            arities = sorted({s.arity for s in callee.signatures})
            shown = " or ".join(str(a) for a in arities)
            what = {"percept": "percept", "dyn": "relation", "relation": "relation"}.get(callee.kind, "built-in relation")
            self.error(term.span, f"{what} {name} takes {shown} argument{'s' if arities != [1] else ''}, not {arity}{where}")
            for a in args:
                self.term_calls(scope, a)
            return
        sig = self._fitting(term, sigs)
        for i, (a, p) in enumerate(zip(args, sig.params), 1):
            self.arg(scope, a, p.base_type, f"argument {i} of {name}")

    def comparison(self, scope: _Scope, c: A.Comparison) -> None:
        left, right = c.left, c.right
        self.term_calls(scope, left)
        self.term_calls(scope, right)
        if c.op in ("=", "\\=", "==", "\\=="):
            for a, b in ((left, right), (right, left)):
                t = self._type_of(scope, a)
                if t is not None:
                    problem = self.types.problem(b, t)
                    if problem:
                        self.error(b.span or c.span, f"{_show(a)} = {_show(b)} can never hold: {problem}" if c.op in ("=", "==")
                                   else f"{_show(a)} {c.op} {_show(b)} always holds: {problem}")
                        return
            if c.op == "=":
                for a, b in ((left, right), (right, left)):
                    t = self._type_of(scope, a)
                    if t is not None:
                        self.assign(scope, b, t, f"{_show(a)} = {_show(b)}")
        elif c.op == "in":
            t = _strip(self._type_of(scope, right))
            if isinstance(t, A.TypeName) and t.name == "list" and t.args:
                self.arg(scope, left, t.args[0], f"an element of {_show(right)}")
            elif isinstance(right, A.ListTerm):
                lt = self._type_of(scope, left)
                if lt is not None:
                    for item in right.items:
                        problem = self.types.problem(item, lt)
                        if problem:
                            self.error(item.span or c.span, f"{_show(left)} in {_show(right)}: {problem}")
                            break
            elif not isinstance(right, A.Var) and t is None and self.types.result_type(right) is None \
                    and not isinstance(right, (A.Comprehension, A.SetTerm, A.Compound, A.Apply, A.BinOp)):
                self.error(right.span or c.span, f"{_show(right)} is not a list; `in` tests membership of a list")
        elif c.op in ("<", ">", "=<", ">="):
            for side in (left, right):
                t = self._type_of(scope, side)
                if t is not None and self.types.is_numeric(t) is False and self.types.disjoint(t, A.TypeName("num")):
                    self.error(side.span or c.span, f"{_show(side)} is a{_an(_show_type(t))} {_show_type(t)}; {c.op} compares numbers",
                               "@< @> @=< @>= compare terms in the standard order")
                    return
                if isinstance(side, (A.Atom, A.Str, A.ListTerm)):
                    self.error(side.span or c.span, f"{_show(side)} is not a number; {c.op} compares numbers",
                               "@< @> @=< @>= compare terms in the standard order")
                    return
                if isinstance(side, A.Var) and not side.anonymous and scope.get(side.name) is None:
                    scope.vars[side.name] = _VarType(A.TypeName("num"), f"the comparison with {c.op}")

    def _type_of(self, scope: _Scope, term: A.Term) -> Optional[A.TypeExpr]:
        if isinstance(term, A.Var):
            return None if term.anonymous else scope.get(term.name)
        return self.types.result_type(term)

    # -- terms
    def arg(self, scope: _Scope, term: A.Term, type_: Optional[A.TypeExpr], where: str) -> None:
        """An argument ``term`` at a position of type ``type_``: check its
        constants and function calls, and give its variables that type."""
        self.term_calls(scope, term)
        problem = self.types.problem(term, type_)
        if problem:
            self.error(term.span, f"{where}: {problem}")
            return
        self.assign(scope, term, type_, where)

    def assign(self, scope: _Scope, term: A.Term, type_: Optional[A.TypeExpr], where: str) -> None:
        t = _strip(type_)
        if t is None:
            return
        if isinstance(term, A.Var):
            if term.anonymous:
                return
            known = scope.vars.get(term.name)
            if known is None:
                if not isinstance(t, A.TypeVar):
                    scope.vars[term.name] = _VarType(t, where)
            elif self.types.disjoint(known.type, t):
                self.error(term.span, f"{term.name} is used at two types: {_show_type(known.type)} ({known.origin}) and "
                           f"{_show_type(t)} ({where})")
            return
        if _is_evaluated(self.program, term):
            return
        if isinstance(t, A.TypeName):
            if t.name == "list" and isinstance(term, A.ListTerm) and t.args:
                for item in term.items:
                    self.assign(scope, item, t.args[0], where)
                if term.tail is not None:
                    self.assign(scope, term.tail, t, where)
                return
            body = self.types.definition(t)
            if isinstance(body, A.MacroType) and len(body.alternatives) == 1:
                self.assign(scope, term, body.alternatives[0], where)
            elif isinstance(body, A.EnumType) and isinstance(term, A.Compound):
                for v in body.values:
                    if isinstance(v, A.Compound) and v.functor == term.functor and len(v.args) == len(term.args):
                        for a, at in zip(term.args, v.args):
                            self.assign(scope, a, constructor_arg_type(at), f"{where}, in {term.functor}(...)")
                        return
        elif isinstance(t, A.TupleType) and isinstance(term, A.TupleTerm) and len(term.items) == len(t.items):
            for item, it in zip(term.items, t.items):
                self.assign(scope, item, it, where)

    def term_calls(self, scope: _Scope, term: A.Term) -> None:
        """Check the function calls, expressions and globals inside a term."""
        if isinstance(term, A.Compound):
            if is_function_call(self.program, term):
                self.function_call(scope, term)
                return
            for a in term.args:
                self.term_calls(scope, a)
        elif isinstance(term, A.BinOp):
            self.term_calls(scope, term.left)
            self.term_calls(scope, term.right)
            if term.op in ("+", "-", "*", "/", "//", "mod", "rem", "**", ">>", "<<", "/\\", "\\/"):
                for side in (term.left, term.right):
                    self._numeric_operand(scope, side, term)
        elif isinstance(term, A.UnOp):
            if term.op == "$":
                if isinstance(term.arg, A.Atom) and term.arg.name not in self.program.globals:
                    self.unknown(term.span, f"undefined global {term.arg.name}", "declare it with int NAME := value or num NAME := value")
                return
            self.term_calls(scope, term.arg)
            if term.op == "-":
                self._numeric_operand(scope, term.arg, term)
        elif isinstance(term, (A.TupleTerm, A.SetTerm)):
            for a in term.items:
                self.term_calls(scope, a)
        elif isinstance(term, A.ListTerm):
            for a in term.items:
                self.term_calls(scope, a)
            if term.tail is not None:
                self.term_calls(scope, term.tail)
        elif isinstance(term, A.Apply):
            self.term_calls(scope, term.fn)
            for a in term.args:
                self.term_calls(scope, a)
        elif isinstance(term, A.Comprehension):
            local = _names(term.elem)
            saved = scope.hide(local)
            self.condition(scope, term.cond)
            self.term_calls(scope, term.elem)
            scope.restore(local, saved)

    def _numeric_operand(self, scope: _Scope, side: A.Term, expr: A.Term) -> None:
        if isinstance(side, (A.Atom, A.Str, A.ListTerm)):
            self.error(side.span or expr.span, f"{_show(side)} is not a number, in {_show(expr)}")
            return
        t = self._type_of(scope, side)
        if t is not None and self.types.disjoint(t, A.TypeName("num")):
            self.error(side.span or expr.span, f"{_show(side)} is a{_an(_show_type(t))} {_show_type(t)}, not a number, in {_show(expr)}")
        elif isinstance(side, A.Var) and not side.anonymous and t is None:
            scope.vars[side.name] = _VarType(A.TypeName("num"), f"an operand of {_show(expr)}")

    def function_call(self, scope: _Scope, term: A.Compound) -> None:
        info = self.program.functions.get(term.functor)
        sig = None
        if info is not None:
            sig = info.sig
            if sig is None:
                for a in term.args:
                    self.term_calls(scope, a)
                return
        else:
            b = B.builtin_function(term.functor, len(term.args))
            sig = b.overloads(len(term.args))[0] if b is not None else None
        if sig is None:
            return
        if sig.arity != len(term.args):
            # a function returning a relation is applied to its first arguments only
            if not (isinstance(_strip(sig.result), A.CodeType) and len(term.args) < sig.arity):
                self.error(term.span, f"function {term.functor} takes {_args(sig.arity)}, not {len(term.args)}")
            for a in term.args:
                self.term_calls(scope, a)
            return
        for i, (a, p) in enumerate(zip(term.args, sig.params), 1):
            self.arg(scope, a, p.base_type, f"argument {i} of {term.functor}")

    # -- QuLog actions (act rule bodies, ++ parts)
    def qactions(self, scope: _Scope, actions: Iterable[A.QAction]) -> None:
        for q in actions:
            self.qaction(scope, q)

    def qaction(self, scope: _Scope, q: A.QAction) -> None:
        if isinstance(q, A.QCall):
            self.qcall(scope, q.term)
        elif isinstance(q, A.QSend):
            self.term_calls(scope, q.message)
        elif isinstance(q, A.QAssign):
            g = self.program.globals.get(q.name)
            if g is None:
                self.unknown(q.span, f"undefined global {q.name}", "declare it with int NAME := value or num NAME := value")
                self.term_calls(scope, q.value)
            else:
                self.arg(scope, q.value, A.TypeName(g.kind), f"the value assigned to {q.name}")
        elif isinstance(q, A.QBlock):
            if q.body is not None:
                self.qactions(scope, q.body.actions)
        elif isinstance(q, A.QForall):
            saved = scope.hide(q.vars)
            self.condition(scope, q.cond)
            self.qactions(scope, q.body.actions)
            scope.restore(q.vars, saved)
        elif isinstance(q, A.QCase):
            for cond, seq in q.alternatives:
                self.condition(scope, cond)
                self.qactions(scope, seq.actions)
            self._timeout(scope, q.timeout)
        elif isinstance(q, A.QReceive):
            for alt in q.alternatives:
                self.term_calls(scope, alt.message)
                if alt.guard is not None:
                    self.condition(scope, alt.guard)
                self.qactions(scope, alt.body.actions)
            self._timeout(scope, q.timeout)
        elif isinstance(q, A.QFrom):
            self.term_calls(scope, q.message)
            if q.guard is not None:
                self.condition(scope, q.guard)
        elif isinstance(q, A.QTry):
            self.qaction(scope, q.body)
            for h in q.handlers:
                self.term_calls(scope, h.pattern)
                if h.guard is not None:
                    self.condition(scope, h.guard)
                self.qactions(scope, h.body.actions)
        elif isinstance(q, A.QRepeat):
            self.qaction(scope, q.body)
            if q.until is not None:
                self.condition(scope, q.until)
        elif isinstance(q, A.QAtomic):
            self.qaction(scope, q.body)
        elif isinstance(q, (A.QWait, A.QQuery)):
            self.condition(scope, q.cond)
        elif isinstance(q, A.QOpaque):
            pass
        else:
            raise TypeError(f"check: unexpected action {q!r}")

    def _timeout(self, scope: _Scope, timeout) -> None:
        """``timeout T ~> As`` of a wait_case or receive: T is a number of seconds."""
        if timeout is not None:
            self.arg(scope, timeout[0], A.TypeName("num"), "the timeout")
            self.qactions(scope, timeout[1].actions)

    def qcall(self, scope: _Scope, term: A.Term) -> None:
        if isinstance(term, (A.Var, A.Apply)):
            return
        if not isinstance(term, (A.Compound, A.Atom)):
            self.error(term.span, f"{_show(term)} is not an action")
            return
        name, arity = A.call_key(term)
        p = self.program
        if name in p.acts:
            info = p.acts[name]
            sig = info.sig
            if sig is None:
                hook = B.system_hook(name)
                sig = hook.signatures[0] if hook is not None else None
            self._call_args(scope, term, sig, "action", None)
            return
        b = B.builtin_action(name)
        if b is None:
            hook = B.system_hook(name)
            b = hook if hook is not None and hook.kind == "action" else None
        if b is not None:
            sigs = b.overloads(arity)
            if not sigs:
                shown = " or ".join(str(a) for a in b.arities)
                self.error(term.span, f"built-in action {name} takes {shown} argument{'s' if b.arities != (1,) else ''}, not {arity}")
                return
            self._call_args(scope, term, self._fitting(term, sigs), "action", None)
            if name in ("remember", "forget", "remember_for", "forget_remember"):
                for a in A.head_args(term)[:2 if name == "forget_remember" else 1]:
                    self._belief_facts(scope, a, name)
            return
        kind = p.kind_of(name)
        if kind in ("percept", "relation", "function"):
            self.error(term.span, f"{name} is a {kind}, not an action", "query it with ?(Condition), or remember facts with remember([...])")
            return
        if kind in ("procedure", "action"):
            self.error(term.span, f"{name} is a TeleoR {'procedure' if kind == 'procedure' else 'primitive action'}; a QuLog action cannot run it",
                       "start a task with start_task(Call, Name), or put it in a TeleoR rule's action")
            return
        self.unknown(term.span, f"undefined action {name}/{arity}", "declare it with act, or use a QuLog built-in action")

    def _belief_facts(self, scope: _Scope, facts: A.Term, action: str) -> None:
        if not isinstance(facts, A.ListTerm):
            return
        for item in facts.items:
            if not isinstance(item, (A.Compound, A.Atom)):
                continue
            name, arity = A.call_key(item)
            # the belief store holds dyn facts and percepts (an agent may
            # remember percept facts to initialise its beliefs)
            info = self.program.relations.get(name)
            if name in self.program.percepts:
                sig = self.program.percepts[name].sig
                kind = "percept"
            elif info is not None and info.keyword == "dyn":
                sig, kind = info.sig, "dyn relation"
            else:
                msg = f"{name} is not a dyn relation; {action} changes the facts of dyn relations and percepts"
                if info is None and self.program.kind_of(name) is None:
                    self.unknown(item.span, msg, "declare it with dyn")
                else:
                    self.error(item.span, msg, "declare it with dyn")
                continue
            if sig is not None:
                if sig.arity != arity:
                    self.error(item.span, f"{kind} {name} takes {_args(sig.arity)}, not {arity}")
                    continue
                for i, (a, p) in enumerate(zip(A.head_args(item), sig.params), 1):
                    self.arg(scope, a, p.base_type, f"argument {i} of {name}")


# ----------------------------------------------------------------- helpers


def _names(term: A.Term) -> set[str]:
    return {v for v in A.term_vars(term)}


def _var_nodes(term: A.Term) -> list[A.Var]:
    return [v for v in var_occurrences(term) if not v.anonymous]


def _info_span(info) -> Optional[Span]:
    sig = getattr(info, "sig", None)
    if sig is not None:
        return sig.span
    rules = getattr(info, "rules", None)
    if rules:
        return rules[0].span
    definition = getattr(info, "definition", None)
    return definition.span if definition is not None else None


def _args(n: int) -> str:
    return f"{n} argument{'s' if n != 1 else ''}"


def _an(word: str) -> str:
    return "n" if word[:1] in "aeiou" else ""


def _show(t: A.Term) -> str:
    return print_term(t)


def _show_type(t: Optional[A.TypeExpr]) -> str:
    return print_type(t) if t is not None else "?"


def _types_hint(program: Program) -> Optional[str]:
    names = list(program.types)
    builtin = "num, int, nat, atom, string, term, list(T)"
    if names:
        return f"the program's types are {', '.join(names)}; built-in types include {builtin}"
    return f"built-in types include {builtin}"


def _queries_hint(program: Program) -> Optional[str]:
    names = list(program.percepts) + [n for n in program.relations]
    if not names:
        return "declare it with percept (or tel_percept), or rel"
    shown = ", ".join(names[:12]) + (", ..." if len(names) > 12 else "")
    return f"the percepts and relations are {shown}"


def _actions_hint(program: Program) -> Optional[str]:
    names = list(program.actions) + [n for n, p in program.procedures.items()]
    if not names:
        return "declare primitive actions with durative, discrete or tel_action, and procedures with tel"
    return "the actions and procedures are " + ", ".join(names)
