"""The program model: the symbol tables of a TeleoR program.

:func:`build_program` collects the items of one or more parsed modules into a
:class:`Program`: its types, percepts, primitive actions, TeleoR procedures,
relations and functions, each with its declaration and its rules in source
order.  It reports duplicate definitions; the type, mode and reference checks
are in :mod:`tr_proofs.program.check`.
"""

from __future__ import annotations

from dataclasses import field
from typing import Iterable, Optional

from ..diagnostics import DiagnosticSink, Span
from ..lang import ast as A
from ..lang.classcode import dataclass


@dataclass
class PerceptInfo:
    sig: A.Signature
    keyword: str  # "percept" or "tel_percept"

    @property
    def name(self) -> str:
        return self.sig.name

    @property
    def arity(self) -> int:
        return self.sig.arity


@dataclass
class ActionInfo:
    """A primitive robotic action.  ``durative`` actions run until stopped; a
    ``discrete`` one is sent once when started.  TeleoR 1.0's ``tel_action``
    declares durative actions."""

    sig: A.Signature
    keyword: str

    @property
    def name(self) -> str:
        return self.sig.name

    @property
    def arity(self) -> int:
        return self.sig.arity

    @property
    def durative(self) -> bool:
        return self.keyword != "discrete"


@dataclass
class ProcedureInfo:
    name: str
    sig: Optional[A.Signature] = None
    keyword: str = "tel"
    definition: Optional[A.Procedure] = None

    @property
    def arity(self) -> int:
        if self.sig is not None:
            return self.sig.arity
        if self.definition is not None:
            return self.definition.arity
        return 0

    @property
    def rules(self) -> tuple[A.TelRule, ...]:
        return self.definition.rules if self.definition is not None else ()


@dataclass
class RelationInfo:
    """A ``rel``/``dyn``/``mrel`` relation: its declaration and its rules and facts
    in source order (which is the order the solver tries them)."""

    name: str
    sig: Optional[A.Signature] = None
    keyword: str = "rel"
    rules: list[A.RelRule] = field(default_factory=list)

    @property
    def arity(self) -> Optional[int]:
        if self.sig is not None:
            return self.sig.arity
        if self.rules:
            return len(A.head_args(self.rules[0].head))
        return None


@dataclass
class FunctionInfo:
    name: str
    sig: Optional[A.Signature] = None
    keyword: str = "fun"
    rules: list[A.FunRule] = field(default_factory=list)


@dataclass
class ActInfo:
    """A QuLog ``act`` action procedure (not interpreted by verification)."""

    name: str
    sig: Optional[A.Signature] = None
    rules: list[A.ActRule] = field(default_factory=list)


@dataclass
class Program:
    types: dict[str, A.TypeDef] = field(default_factory=dict)
    percepts: dict[str, PerceptInfo] = field(default_factory=dict)
    actions: dict[str, ActionInfo] = field(default_factory=dict)
    procedures: dict[str, ProcedureInfo] = field(default_factory=dict)
    relations: dict[str, RelationInfo] = field(default_factory=dict)
    functions: dict[str, FunctionInfo] = field(default_factory=dict)
    acts: dict[str, ActInfo] = field(default_factory=dict)
    globals: dict[str, A.GlobalNum] = field(default_factory=dict)
    directives: list[A.Directive] = field(default_factory=list)

    def kind_of(self, name: str) -> Optional[str]:
        """What a name denotes: "percept", "action", "procedure", "relation",
        "function", "act", or None when it is not defined here."""
        for kind, table in (
            ("percept", self.percepts),
            ("action", self.actions),
            ("procedure", self.procedures),
            ("relation", self.relations),
            ("function", self.functions),
            ("act", self.acts),
        ):
            if name in table:
                return kind
        return None

    def procedure(self, name: str) -> ProcedureInfo:
        return self.procedures[name]

    def enum_values(self, type_name: str) -> Optional[tuple[A.Term, ...]]:
        td = self.types.get(type_name)
        if td is not None and isinstance(td.body, A.EnumType):
            return td.body.values
        return None


def build_program(modules: Iterable[A.Module], sink: DiagnosticSink) -> Program:
    """Collect the symbol tables of ``modules`` (imports first).  Duplicate type,
    percept, action and procedure definitions are errors in ``sink``."""
    prog = Program()
    seen_decl: dict[tuple[str, str], Optional[Span]] = {}

    def duplicate(kind: str, name: str, span: Optional[Span]) -> bool:
        key = (kind, name)
        if key in seen_decl:
            first = seen_decl[key]
            where = f" (first declared at {first})" if first is not None else ""
            sink.error(span, f"{kind} {name} is declared twice{where}")
            return True
        seen_decl[key] = span
        return False

    for module in modules:
        for item in module.items:
            if isinstance(item, A.TypeDef):
                if not duplicate("type", item.name, item.span):
                    prog.types[item.name] = item
            elif isinstance(item, A.Declaration):
                _declare(prog, item, duplicate)
            elif isinstance(item, A.GlobalNum):
                if not duplicate("global", item.name, item.span):
                    prog.globals[item.name] = item
            elif isinstance(item, A.Directive):
                prog.directives.append(item)
            elif isinstance(item, A.RelRule):
                info = prog.relations.get(item.name)
                if info is None:
                    info = prog.relations[item.name] = RelationInfo(item.name)
                info.rules.append(item)
            elif isinstance(item, A.FunRule):
                finfo = prog.functions.get(item.name)
                if finfo is None:
                    finfo = prog.functions[item.name] = FunctionInfo(item.name)
                finfo.rules.append(item)
            elif isinstance(item, A.ActRule):
                ainfo = prog.acts.get(item.name)
                if ainfo is None:
                    ainfo = prog.acts[item.name] = ActInfo(item.name)
                ainfo.rules.append(item)
            elif isinstance(item, A.Procedure):
                pinfo = prog.procedures.get(item.name)
                if pinfo is None:
                    pinfo = prog.procedures[item.name] = ProcedureInfo(item.name)
                if pinfo.definition is not None:
                    sink.error(item.span, f"procedure {item.name} is defined twice (first at {pinfo.definition.span})")
                else:
                    pinfo.definition = item
    # TeleoR's older way of declaring primitive actions: the constructors of
    # `def robotic_action ::= ...` (navigateTasks.qlg); they are actions too
    for name, sig in robotic_action_signatures(prog).items():
        if name not in prog.actions and prog.kind_of(name) is None:
            prog.actions[name] = ActionInfo(sig, "tel_action")
    # A rel rule whose name is a declared act/tel/percept is really that kind's
    # clause (QuLog facts of dyn relations, for instance): leave the relation
    # table with declared-or-defined relations only.
    for name in list(prog.relations):
        info = prog.relations[name]
        if info.sig is None and name in prog.percepts:
            sink.error(info.rules[0].span, f"{name} is a percept; percepts come from the robot's sensors and cannot be defined by rules")
            del prog.relations[name]
    return prog


def _declare(prog: Program, item: A.Declaration, duplicate) -> None:
    kind = item.kind
    for sig in item.signatures:
        if kind in A.PERCEPT_KINDS:
            if not duplicate("percept", sig.name, sig.span):
                prog.percepts[sig.name] = PerceptInfo(sig, kind)
        elif kind in A.ACTION_KINDS or kind == "teleor action":
            if not duplicate("action", sig.name, sig.span):
                prog.actions[sig.name] = ActionInfo(sig, "tel_action" if kind == "teleor action" else kind)
        else:
            for what, kinds, table, make in _DECLARED:
                if kind in kinds:
                    if not duplicate(what, sig.name, sig.span):
                        # the rules may have come first: keep them, add the declaration
                        info = table(prog).get(sig.name)
                        if info is None:
                            table(prog)[sig.name] = make(sig.name)
                            info = table(prog)[sig.name]
                        info.sig = sig
                        if hasattr(info, "keyword"):
                            info.keyword = kind
                    break


# declarations whose entries may also gather rules: (what, keywords, table, new entry)
_DECLARED = (
    ("procedure", A.PROCEDURE_KINDS, lambda p: p.procedures, ProcedureInfo),
    ("relation", A.RELATION_KINDS, lambda p: p.relations, RelationInfo),
    ("function", A.FUNCTION_KINDS, lambda p: p.functions, FunctionInfo),
    ("act", ("act",), lambda p: p.acts, ActInfo),
)


#: An older TeleoR convention declares the primitive actions as the
#: constructors of a type: ``def robotic_action ::= turn_at_centre(turn_dir) | ...``.
ROBOTIC_ACTION_TYPE = "robotic_action"


def robotic_action_signatures(program: Program) -> dict[str, A.Signature]:
    """Primitive actions declared the older way, as the constructors of the type
    ``robotic_action`` (durative, like ``tel_action``), by name."""
    td = program.types.get(ROBOTIC_ACTION_TYPE)
    out: dict[str, A.Signature] = {}
    if td is None or not isinstance(td.body, A.EnumType):
        return out
    for v in td.body.values:
        if isinstance(v, A.Compound):
            params = tuple(A.Param(constructor_arg_type(a), span=a.span) for a in v.args)
            out[v.functor] = A.Signature(v.functor, params, span=v.span)
        elif isinstance(v, A.Atom):
            out[v.name] = A.Signature(v.name, (), span=v.span)
    return out


def constructor_arg_type(t: A.Term) -> A.TypeExpr:
    """The argument type of an enumeration constructor, which the parser keeps
    as a term (``list(block)``, ``'?'(int)``), as a type expression."""
    if isinstance(t, A.Atom):
        return A.TypeName(t.name, span=t.span)
    if isinstance(t, A.Var):
        return A.TypeVar(t.name, span=t.span)
    if isinstance(t, A.TupleTerm):
        return A.TupleType(tuple(constructor_arg_type(a) for a in t.items), span=t.span)
    if isinstance(t, A.Compound):
        if t.functor in ("!", "?", "??") and len(t.args) == 1:
            return A.ModedType(t.functor, constructor_arg_type(t.args[0]), span=t.span)
        if t.functor == "->" and len(t.args) == 2:
            inner = constructor_arg_type(t.args[0])
            args = inner.args if isinstance(inner, A.CodeType) else ()
            return A.CodeType("fun", args, constructor_arg_type(t.args[1]), span=t.span)
        if t.functor in ("rel", "act", "dyn", "tel", "fun"):
            return A.CodeType(t.functor, tuple(constructor_arg_type(a) for a in t.args), span=t.span)
        return A.TypeName(t.functor, tuple(constructor_arg_type(a) for a in t.args), span=t.span)
    return A.TypeName("term", span=t.span)
