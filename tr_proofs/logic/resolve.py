"""Name resolution, type inference and well-formedness of theory formulas.

After :func:`resolve_theory`:

* an unprimed name in a comparison that is a declared environment variable is an
  :class:`~tr_proofs.lang.formula.EnvRef`; a bare name in formula position
  (:class:`~tr_proofs.lang.formula.Prop`) is a declared ``bool`` env variable;
* every quantified variable has a type (given, or inferred from where it is used,
  with int ⊂ num);
* each assumption has the parts its kind allows:

  ========  ==============================================================
  sensor    ``E |- P``: E over the environment ε, P over beliefs (``bel``)
  action    ``Q |- E``: Q over ``do``/``bel``, E over the environment ε′
  physics   an LTL formula over environment positions only (no primes;
            an X there is a half-step and is warned about)
  system    an LTL formula over TeleoR states
  ========  ==============================================================

The same checks serve properties (``tr-prove verify --ltl``) through
:func:`resolve_property`.
"""

from __future__ import annotations

from dataclasses import field, replace
from typing import Iterator, Optional

from ..diagnostics import DiagnosticSink, InputError, Span
from ..lang import ast as A
from ..lang import formula as L
from ..lang.classcode import dataclass
from ..lang.printer import print_type
from ..program.builtins import builtin_relation
from ..program.check import check_ground_call, primitive_action_signature, reachable_procedures, term_fits_type
from ..program.model import ActionInfo

@dataclass(frozen=True)
class Assumption:
    """One ``assume (label) kind: formula`` after resolution."""

    label: str
    kind: str  # sensor | action | physics | system
    formula: L.Formula
    span: Optional[Span] = field(default=None, compare=False)

    @property
    def tag(self) -> str:
        return f"({self.label})"



NUM = A.TypeName("num")
INT = A.TypeName("int")
BOOL = A.TypeName("bool")
RESERVED_VARIABLE_NAMES = ("G", "F", "X", "U", "W")


def resolve_theory(theory, sink: DiagnosticSink) -> None:
    for name, var in theory.env.items():
        _check_env_type(theory, var, sink)
        if theory.program.kind_of(name) is not None:
            sink.warning(var.span, f"environment variable {name} has the name of a {theory.program.kind_of(name)}")
    resolved = []
    for a in theory.assumptions:
        if a.kind not in A.ASSUMPTION_KINDS:
            sink.error(a.span, f"unknown assumption kind {a.kind!r}", "the kinds are sensor, action, physics and system")
            continue
        f = Resolver(theory, sink).formula(a.formula, a.kind)
        if f is not None:
            resolved.append(Assumption(a.label, a.kind, f, a.span))
    theory.assumptions = resolved
    theory.init = [f for f in (Resolver(theory, sink).formula(f, "init") for f in theory.init) if f is not None]
    if theory.goal is not None:
        theory.goal = Resolver(theory, sink).formula(theory.goal, "property")
    theory.invariants = [Assumption(a.label, a.kind, f, a.span) for a in theory.invariants
                         for f in [Resolver(theory, sink).formula(a.formula, "property")] if f is not None]
    _check_actuated(theory, sink)
    if theory.task is not None:
        _check_task(theory, sink)


def resolve_property(theory, formula: L.Formula) -> L.Formula:
    """Resolve a property to prove; bad formulas raise :class:`InputError`."""
    sink = DiagnosticSink()
    f = Resolver(theory, sink).formula(formula, "property")
    sink.raise_if_errors()
    if f is None:
        raise InputError.at(formula.span, "the formula could not be resolved")
    return f


def _check_env_type(theory, var: A.EnvVar, sink: DiagnosticSink) -> None:
    t = var.type
    if isinstance(t, A.TypeName) and not t.args:
        if t.name in ("bool", "num", "int") or t.name in theory.program.types:
            return
    sink.error(var.span, f"environment variable {var.name} has type {_show_type(t)}, which is not bool, num, int or a type of the program")


def _check_actuated(theory, sink: DiagnosticSink) -> None:
    if theory.actuated_declared:
        for module in theory.modules:
            for item in module.items:
                if isinstance(item, A.Actuated):
                    for name in item.names:
                        if name not in theory.env:
                            sink.error(word_span(item.span, name), f"actuated names {name}, which is not a declared environment variable",
                                       f"the environment variables are {', '.join(theory.env)}" if theory.env else "declare it with env NAME : TYPE")
        return
    inferred: list[str] = []
    for a in theory.assumptions:
        if a.kind == "action":
            body = _strip_foralls(a.formula)
            if isinstance(body, L.Entails):
                for ref in env_refs(body.right):
                    if ref not in inferred:
                        inferred.append(ref)
    theory.actuated = tuple(inferred)


def _check_task(theory, sink: DiagnosticSink) -> None:
    check_ground_call(theory.program, theory.task, sink, what="task")


def _strip_foralls(f: L.Formula) -> L.Formula:
    while isinstance(f, L.Forall):
        f = f.body
    return f


def env_refs(f: L.Formula) -> Iterator[str]:
    """The environment variables a formula mentions (primed or not), in order."""
    for g in L.subformulas(f):
        if isinstance(g, L.Prop):
            yield g.name
        elif isinstance(g, L.Compare):
            for t in (g.left, g.right):
                yield from _term_env_refs(t)


def _term_env_refs(t: A.Term) -> Iterator[str]:
    if isinstance(t, L.EnvRef):
        yield t.name
    elif isinstance(t, A.BinOp):
        yield from _term_env_refs(t.left)
        yield from _term_env_refs(t.right)
    elif isinstance(t, A.UnOp):
        yield from _term_env_refs(t.arg)


def _show_type(t: Optional[A.TypeExpr]) -> str:
    return print_type(t) if t is not None else "?"


# ----------------------------------------------------------------- the resolver

# Which parts each position may hold:
#   "env"     environment comparisons and props, no primes (sensor antecedents,
#             physics, the consequent of an action assertion)
#   "belief"  bel only (sensor consequents)
#   "control" do, bel and active (action antecedents)
#   "state"   everything, primes included (system assumptions, properties)
_PARTS = {
    "env": {"env"},
    "belief": {"bel"},
    "control": {"do", "bel", "active"},
    "state": {"env", "primed", "bel", "do", "active"},
}


class Resolver:
    """One pass over a formula: resolves names, infers the types of quantified
    variables, checks the parts allowed at each position."""

    def __init__(self, theory, sink: DiagnosticSink):
        self.theory = theory
        self.program = theory.program
        self.sink = sink
        self.scope: list[dict[str, L.QVar]] = []
        self.inferred: dict[int, list[tuple[A.TypeExpr, Optional[Span]]]] = {}
        self.ok = True

    # -- entry
    def formula(self, f: L.Formula, kind: str) -> Optional[L.Formula]:
        errors_before = len(self.sink.errors)
        if kind in ("sensor", "action"):
            out = self._assertion(f, kind)
        elif kind == "physics":
            out = self._walk(f, "env", temporal=True, kind=kind)
            for g in L.subformulas(f):
                if isinstance(g, L.Next):
                    self.sink.warning(g.span, "X in a physics assumption is a half-step: physics runs over ε0 ε′0 ε1 ε′1 …, so X moves from ε to ε′ or from ε′ to the next ε")
        elif kind == "system" or kind == "property":
            out = self._walk(f, "state", temporal=True, kind=kind)
        elif kind == "init":
            out = self._walk(f, "state", temporal=False, kind=kind)
        else:
            raise ValueError(kind)
        if len(self.sink.errors) > errors_before:
            return None
        return out

    def _assertion(self, f: L.Formula, kind: str) -> Optional[L.Formula]:
        # A leading quantifier covers both sides of |-.
        if isinstance(f, L.Forall):
            return self._quantified(f, lambda body: self._assertion(body, kind))
        if not isinstance(f, L.Entails):
            self.sink.error(f.span, f"a {kind} assumption has the form {'E |- P' if kind == 'sensor' else 'Q |- E'}",
                            "sensor: an environment condition |- a belief; action: do/bel |- an environment condition")
            return None
        if kind == "sensor":
            left = self._walk(f.left, "env", temporal=False, kind="the left of a sensor assertion (the environment ε)")
            right = self._walk(f.right, "belief", temporal=False, kind="the right of a sensor assertion (beliefs)")
        else:
            left = self._walk(f.left, "control", temporal=False, kind="the left of an action assertion (do and bel)")
            right = self._walk(f.right, "env", temporal=False, kind="the right of an action assertion (the environment ε′)")
        if left is None or right is None:
            return None
        return replace(f, left=left, right=right)

    def _quantified(self, f, inner):
        names = {}
        for v in f.vars:
            if v.name in RESERVED_VARIABLE_NAMES:
                self.sink.error(v.span or f.span, f"a quantified variable may not be named {v.name}: in formulas {v.name} is a temporal operator",
                                f"rename it, e.g. {v.name}1 or {v.name.lower()}{v.name}")
            names[v.name] = v
        errors_before = len(self.sink.errors)
        self.scope.append(names)
        try:
            body = inner(f.body)
        finally:
            self.scope.pop()
        if body is None or len(self.sink.errors) > errors_before:
            return None  # the body's errors are reported; inferring would only add noise
        new_vars = []
        for v in f.vars:
            t = v.type if v.type is not None else self._infer(v, f.span)
            if t is None:
                return None
            new_vars.append(replace(v, type=t))
        return replace(f, vars=tuple(new_vars), body=body)

    def _infer(self, v: L.QVar, span) -> Optional[A.TypeExpr]:
        seen = self.inferred.get(id(v), [])
        types = []
        for t, _ in seen:
            if t not in types:
                types.append(t)
        if not types:
            self.sink.error(v.span or span, f"cannot infer the type of {v.name}", f"write it with a type, e.g. {v.name}: num")
            return None
        if all(t in (NUM, INT) for t in types):
            return NUM if NUM in types else INT
        named = [t for t in types if t not in (NUM, INT)]
        first = named[0]
        if any(t != first for t in named) or (len(named) != len(types)):
            shown = ", ".join(_show_type(t) for t in types)
            self.sink.error(v.span or span, f"{v.name} is used at different types: {shown}")
            return None
        return first

    def _lookup(self, name: str) -> Optional[L.QVar]:
        for frame in reversed(self.scope):
            if name in frame:
                return frame[name]
        return None

    def _note_type(self, name: str, t: Optional[A.TypeExpr], span) -> None:
        if t is None:
            return
        if isinstance(t, A.ModedType):
            t = t.type
        if t is None:
            return
        v = self._lookup(name)
        if v is not None and isinstance(t, A.TypeName):
            self.inferred.setdefault(id(v), []).append((t, span))

    # -- the walk
    def _walk(self, f: L.Formula, position: str, *, temporal: bool, kind: str) -> Optional[L.Formula]:
        parts = _PARTS[position]
        w = lambda g: self._walk(g, position, temporal=temporal, kind=kind)  # noqa: E731
        if isinstance(f, L.BoolConst):
            return f
        if isinstance(f, (L.Forall, L.Exists)):
            return self._quantified(f, w)
        if isinstance(f, L.Not):
            a = w(f.arg)
            return None if a is None else replace(f, arg=a)
        if isinstance(f, (L.And, L.Or, L.Implies, L.Iff)):
            a, b = w(f.left), w(f.right)
            return None if a is None or b is None else replace(f, left=a, right=b)
        if isinstance(f, L.Entails):
            self.sink.error(f.span, "|- belongs to sensor and action assumptions only", "in other formulas write G(E => P)")
            return None
        if isinstance(f, (L.Next, L.Always, L.Eventually, L.Until, L.Unless)):
            if not temporal:
                self.sink.error(f.span, f"a temporal operator is not allowed in {kind}", "sensor and action assertions and init are about one state")
                return None
            if isinstance(f, (L.Until, L.Unless)):
                a, b = w(f.left), w(f.right)
                return None if a is None or b is None else replace(f, left=a, right=b)
            a = w(f.arg)
            return None if a is None else replace(f, arg=a)
        if isinstance(f, L.Prop):
            return self._prop(f, parts, kind)
        if isinstance(f, L.Compare):
            return self._compare(f, parts, kind)
        if isinstance(f, L.Bel):
            if "bel" not in parts:
                self.sink.error(f.span, f"bel is not allowed in {kind}")
                return None
            self._bel(f)
            return f
        if isinstance(f, L.Do):
            if "do" not in parts:
                self.sink.error(f.span, f"do is not allowed in {kind}")
                return None
            self._do(f)
            return f
        if isinstance(f, L.Active):
            if "active" not in parts:
                self.sink.error(f.span, f"active is not allowed in {kind}")
                return None
            self._active(f)
            return f
        raise TypeError(f"unexpected formula node {f!r}")

    def _prop(self, f: L.Prop, parts, kind) -> Optional[L.Formula]:
        var = self.theory.env.get(f.name)
        if var is None:
            hint = "declare it with env NAME : bool" if not self.theory.env else f"the environment variables are {', '.join(self.theory.env)}"
            self.sink.error(f.span, f"undeclared environment variable {f.name}", hint)
            return None
        if not (isinstance(var.type, A.TypeName) and var.type.name == "bool"):
            self.sink.error(f.span, f"{f.name} has type {_show_type(var.type)}; only a bool env variable can stand alone as a formula", f"compare it, e.g. {f.name} = 0")
            return None
        if "env" not in parts:
            self.sink.error(f.span, f"the environment variable {f.name} is not allowed in {kind}")
            return None
        if f.primed and "primed" not in parts:
            self.sink.error(f.span, f"a primed variable ({f.name}') is not allowed in {kind}")
            return None
        return f

    def _compare(self, f: L.Compare, parts, kind) -> Optional[L.Formula]:
        # an atom that no enumeration declares is a value of every open one
        # (``obj = cup`` with obj of type thing ::= bottle | ...), read at that type
        lo, ro = (self._open_typed(f.right) if self._undeclared_atom(f.left) else None,
                  self._open_typed(f.left) if self._undeclared_atom(f.right) else None)
        left = f.left if lo is not None else self._expr(f.left, parts, kind)
        right = f.right if ro is not None else self._expr(f.right, parts, kind)
        if left is None or right is None:
            return None
        if lo is not None or ro is not None:
            return replace(f, left=left, right=right) if f.op in ("=", "\\=") else self._order_error(f)
        lt, rt = self._expr_type(left), self._expr_type(right)
        for side, other, t in ((left, right, rt), (right, left, lt)):
            if isinstance(side, A.Var) and t is not None:
                self._note_type(side.name, t, f.span)
        if lt is not None and rt is not None and not _compatible(lt, rt) and not _both_numeric(self.program, lt, rt):
            self.sink.error(f.span, f"comparison of {_show_type(lt)} with {_show_type(rt)}")
            return None
        if f.op in ("<", ">", "=<", ">=") and any(t is not None and t not in (NUM, INT) and _type_values(self.program, t) != ("number", None)
                                                  for t in (lt, rt)):
            self.sink.error(f.span, f"{f.op} compares numbers")
            return None
        return replace(f, left=left, right=right)

    def _undeclared_atom(self, t: A.Term) -> bool:
        return (isinstance(t, A.Atom) and t.name not in self.theory.env and t.name not in ("true", "false")
                and self._enum_of(t) is None)

    def _open_typed(self, t: A.Term) -> Optional[str]:
        """The open enumeration that ``t`` (an env variable or a typed quantified
        variable) ranges over, or None."""
        ty = None
        if isinstance(t, (L.EnvRef, A.Atom)) and t.name in self.theory.env:
            ty = self.theory.env[t.name].type
        elif isinstance(t, A.Var):
            v = self._lookup(t.name)
            ty = v.type if v is not None else None
        if isinstance(ty, A.TypeName) and not ty.args:
            td = self.program.types.get(ty.name)
            if td is not None and isinstance(td.body, A.EnumType) and td.body.open:
                return ty.name
        return None

    def _order_error(self, f: L.Compare) -> None:
        self.sink.error(f.span, f"{f.op} compares numbers")
        return None

    def _expr(self, t: A.Term, parts, kind) -> Optional[A.Term]:
        if isinstance(t, A.Atom):
            if t.name in self.theory.env:
                if "env" not in parts:
                    self.sink.error(t.span, f"the environment variable {t.name} is not allowed in {kind}")
                    return None
                return L.EnvRef(t.name, False, span=t.span)
            if self._enum_of(t) is None and t.name not in ("true", "false"):
                self.sink.error(t.span, f"undeclared environment variable or value {t.name}",
                                f"the environment variables are {', '.join(self.theory.env) or '(none)'}")
                return None
            return t
        if isinstance(t, L.EnvRef):
            if t.name not in self.theory.env:
                self.sink.error(t.span, f"undeclared environment variable {t.name}")
                return None
            if t.primed and "primed" not in parts:
                self.sink.error(t.span, f"a primed variable ({t.name}') is not allowed in {kind}",
                                "primes are for system assumptions and properties; the right of an action assertion is read in ε′ already")
                return None
            if "env" not in parts:
                self.sink.error(t.span, f"the environment variable {t.name} is not allowed in {kind}")
                return None
            return t
        if isinstance(t, A.Var):
            if self._lookup(t.name) is None:
                self.sink.error(t.span, f"free variable {t.name}", f"bind it with forall {t.name}. or exists {t.name}.")
                return None
            return t
        if isinstance(t, A.Num):
            return t
        if isinstance(t, A.BinOp):
            a, b = self._expr(t.left, parts, kind), self._expr(t.right, parts, kind)
            if a is None or b is None:
                return None
            for side in (a, b):
                if isinstance(side, A.Var):
                    self._note_type(side.name, NUM, t.span)
            if not self._numeric(a, t) or not self._numeric(b, t):
                return None
            return replace(t, left=a, right=b)
        if isinstance(t, A.UnOp) and t.op == "-":
            a = self._expr(t.arg, parts, kind)
            return None if a is None or not self._numeric(a, t) else replace(t, arg=a)
        self.sink.error(t.span, "unexpected term in a comparison")
        return None

    def _numeric(self, operand: A.Term, op: A.Term) -> bool:
        """An operand of + - * / is a number (an error otherwise: the solver has
        no arithmetic on a bool or an enumeration value)."""
        t = self._expr_type(operand)
        if t is None or t in (NUM, INT) or (isinstance(t, A.TypeName) and t.name == "nat"):
            return True
        td = self.program.types.get(t.name) if isinstance(t, A.TypeName) else None
        if td is not None and isinstance(td.body, A.RangeType):
            return True
        what = getattr(operand, "name", "the operand")
        self.sink.error(op.span, f"arithmetic on {_show_type(t)}: {what} is not a number", "+ - * / take numbers (num or int)")
        return False

    def _expr_type(self, t: A.Term) -> Optional[A.TypeExpr]:
        if isinstance(t, L.EnvRef):
            var = self.theory.env.get(t.name)
            return var.type if var is not None else None
        if isinstance(t, A.Num):
            return INT if t.is_int else NUM
        if isinstance(t, A.BinOp):
            return NUM
        if isinstance(t, A.UnOp):
            return self._expr_type(t.arg)
        if isinstance(t, A.Atom):
            e = self._enum_of(t)
            if e is not None:
                return A.TypeName(e)
            if t.name in ("true", "false"):
                return BOOL
            return None
        if isinstance(t, A.Var):
            v = self._lookup(t.name)
            if v is not None and v.type is not None:
                return v.type
        return None

    def _enum_of(self, atom: A.Atom) -> Optional[str]:
        for name, td in self.program.types.items():
            if isinstance(td.body, A.EnumType) and any(isinstance(v, A.Atom) and v.name == atom.name for v in td.body.values):
                return name
        return None

    # -- bel / do / active: QuLog terms, typed by the program's declarations
    def _bel(self, f: L.Bel) -> None:
        for q in _queries(f.query):
            self._typed_call(q.term, ("percept", "relation"), f.span, local_ok=True)

    def _do(self, f: L.Do) -> None:
        term = f.action
        if isinstance(term, A.TupleTerm) and not term.items:
            return
        info = self._typed_call(term, ("action", "procedure"), f.span, local_ok=False)
        if info is not None and A.head_name(term) in self.program.procedures:
            self._reachable(term, f.span)

    def _active(self, f: L.Active) -> None:
        call = f.call
        info = self._typed_call(call, ("procedure",), f.span, local_ok=False)
        if info is None:
            return
        n = len(info.rules)
        if not 1 <= f.rule <= n:
            self.sink.error(f.span, f"{A.head_name(call)} has {n} rule{'s' if n != 1 else ''}; there is no rule {f.rule}")
            return
        self._reachable(call, f.span)

    def _reachable(self, call: A.Term, span) -> None:
        """A procedure call that the task can never reach makes active(C, N) and
        do C false: worth a warning, since it is likely a mistake."""
        task = self.theory.task
        if not isinstance(task, (A.Compound, A.Atom)):
            return
        root = A.call_key(task)[0]
        if root not in self.program.procedures:
            return
        name = A.head_name(call)
        if name not in reachable_procedures(self.program, root):
            self.sink.warning(call.span or span, f"{name} is not reachable from the task {root}, so this is always false")

    def _typed_call(self, term: A.Term, kinds, span, *, local_ok: bool):
        if not isinstance(term, (A.Compound, A.Atom)):
            self.sink.error(span, "expected a call here")
            return None
        name, arity = A.call_key(term)
        kind = self.program.kind_of(name)
        if kind is None and "action" in kinds:
            legacy = primitive_action_signature(self.program, name)
            if legacy is not None:
                return self._typed_args(term, ActionInfo(legacy, "tel_action"), span, local_ok)
        if kind not in kinds:
            what = " or ".join(kinds)
            builtin = builtin_relation(name) if "relation" in kinds and kind is None else None
            if builtin is not None:
                if arity not in builtin.arities:
                    shown = " or ".join(str(a) for a in builtin.arities)
                    self.sink.error(term.span or span, f"built-in relation {name} takes {shown} arguments, not {arity}")
                return None
            if kind is None:
                self.sink.error(term.span or span, f"undefined {what} {name}/{arity}", self._names_hint(kinds))
            else:
                self.sink.error(term.span or span, f"{name} is a{'n' if kind[0] in 'aeiou' else ''} {kind}; expected a {what}")
            return None
        table = {"percept": self.program.percepts, "relation": self.program.relations, "action": self.program.actions,
                 "procedure": self.program.procedures}[kind]
        return self._typed_args(term, table[name], span, local_ok)

    def _typed_args(self, term: A.Term, info, span, local_ok: bool):
        name, arity = A.call_key(term)
        sig = info.sig
        params = sig.params if sig is not None else None
        if params is not None and len(params) != arity:
            self.sink.error(term.span or span, f"{name} takes {len(params)} argument{'s' if len(params) != 1 else ''}, not {arity}")
            return None
        args = term.args if isinstance(term, A.Compound) else ()
        for i, arg in enumerate(args):
            ptype = params[i].base_type if params is not None else None
            for var in A.term_vars(arg):
                if self._lookup(var) is None and not local_ok:
                    self.sink.error(arg.span or span, f"free variable {var}", f"bind it with exists {var}. or forall {var}.")
            if isinstance(arg, A.Var) and ptype is not None:
                self._note_type(arg.name, ptype, arg.span)
                self._declared_fits(arg, ptype, name, span)
            elif ptype is not None and not isinstance(arg, A.Var):
                problem = term_fits_type(self.program, arg, ptype)
                if problem:
                    self.sink.error(arg.span or span, problem)
        return info

    def _declared_fits(self, arg: A.Var, ptype: A.TypeExpr, name: str, span) -> None:
        """A quantified variable declared with a type that shares no value with
        the parameter type where it is used (``forall S: dir. do move(S)``,
        move taking a num) matches nothing there: the formula is then about no
        fact, certainly not what was meant."""
        v = self._lookup(arg.name)
        if v is None or v.type is None or isinstance(ptype, A.TypeVar):
            return
        declared = v.type.type if isinstance(v.type, A.ModedType) else v.type
        if isinstance(ptype, A.ModedType):
            ptype = ptype.type
        if not _may_share_values(self.program, declared, ptype):
            self.sink.error(arg.span or span, f"{arg.name} is declared {_show_type(declared)}, but {name} takes {_show_type(ptype)} there: "
                            f"no value of {_show_type(declared)} is one", f"declare {arg.name}: {_show_type(ptype)}, or leave the type out")

    def _names_hint(self, kinds) -> Optional[str]:
        tables = {"percept": self.program.percepts, "relation": self.program.relations,
                  "action": self.program.actions, "procedure": self.program.procedures}
        names = [n for k in kinds for n in tables[k]]
        if not names:
            return None
        return f"the {' and '.join(k + 's' for k in kinds)} are {', '.join(names)}"


def _queries(cond: A.Condition) -> Iterator[A.Query]:
    if isinstance(cond, A.Query):
        yield cond
    elif isinstance(cond, A.Conj):
        for c in cond.items:
            yield from _queries(c)
    elif isinstance(cond, (A.Negation, A.Once)):
        yield from _queries(cond.body)
    elif isinstance(cond, A.ExistsCond):
        yield from _queries(cond.body)
    elif isinstance(cond, A.ForallCond):
        yield from _queries(cond.antecedent)
        yield from _queries(cond.consequent)


def _type_values(program, t) -> Optional[tuple[str, object]]:
    """What :func:`_may_share_values` knows of a type: ("number", None),
    ("atoms", (named atoms, open)) or None (another kind: not judged)."""
    if not isinstance(t, A.TypeName) or t.args:
        return None
    if t.name in ("num", "int", "nat"):
        return ("number", None)
    if t.name == "bool":
        return ("atoms", ({"true", "false"}, False))
    td = program.types.get(t.name)
    if td is None:
        return None
    body = td.body
    if isinstance(body, A.RangeType):
        return ("number", None)
    if isinstance(body, A.EnumType):
        if all(isinstance(x, A.Num) for x in body.values):
            return ("number", None)
        if all(isinstance(x, A.Atom) for x in body.values):
            return ("atoms", ({x.name for x in body.values}, body.open))
    return None


def _may_share_values(program, a: A.TypeExpr, b: A.TypeExpr) -> bool:
    """Can some value be of both types?  Numbers of every numeric type may
    (int ⊂ num); two enumerations when they name a common atom, or both are
    open (their unnamed values are any atoms no closed enumeration names);
    a number is never an atom.  Types of other kinds: assumed yes."""
    if a == b:
        return True
    x, y = _type_values(program, a), _type_values(program, b)
    if x is None or y is None:
        return True
    if x[0] != y[0]:
        return False
    if x[0] == "number":
        return True
    (xs, x_open), (ys, y_open) = x[1], y[1]
    return bool(xs & ys) or (x_open and y_open)


def _both_numeric(program, a: A.TypeExpr, b: A.TypeExpr) -> bool:
    """nat and int ranges compare with num and int: numbers by value."""
    x, y = _type_values(program, a), _type_values(program, b)
    return x is not None and y is not None and x[0] == y[0] == "number"


def _compatible(a: A.TypeExpr, b: A.TypeExpr) -> bool:
    if a in (NUM, INT) and b in (NUM, INT):
        return True
    return a == b


def word_span(span: Optional[Span], word: str) -> Optional[Span]:
    """The span of the first occurrence of ``word`` inside ``span`` (for items
    whose parts keep no span of their own, such as labels and actuated names);
    ``span`` itself when it is not found."""
    if span is None:
        return None
    lines = span.source.text.splitlines()
    for number in range(span.line, min(span.end_line, len(lines)) + 1):
        text = lines[number - 1]
        start = span.column - 1 if number == span.line else 0
        end = span.end_column - 1 if number == span.end_line else len(text)
        at = _find_word(text, word, start, end)
        if at >= 0:
            return Span(span.source, number, at + 1, number, at + 1 + len(word))
    return span


def _find_word(text: str, word: str, start: int, end: int) -> int:
    at = text.find(word, start, end)
    while at >= 0:
        before = text[at - 1] if at > 0 else " "
        after = text[at + len(word)] if at + len(word) < len(text) else " "
        if not (word[0].isalnum() and (before.isalnum() or before == "_")) and \
                not (word[-1].isalnum() and (after.isalnum() or after in "_'")):
            return at
        at = text.find(word, at + 1, end)
    return -1
