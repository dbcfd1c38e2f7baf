"""Theories: a TeleoR program plus its environment and assumptions.

A theory file (``.tr``) holds program items and ``import``, ``env``,
``actuated``, ``init``, ``assume`` and ``task`` items.  :func:`load_theory`
reads one (or a plain ``.qlg`` program, a theory without environment), follows
its imports (relative to the importing file, each file once, cycles rejected),
builds the program model, runs the static checks and resolves the formulas:
after loading, every environment variable in a formula is an
:class:`~tr_proofs.lang.formula.EnvRef` and every quantified variable has a
type.
"""

from __future__ import annotations

import os
from dataclasses import field
from typing import Optional

from ..diagnostics import Diagnostic, DiagnosticSink, InputError, Span
from ..lang import ast as A
from ..lang.classcode import dataclass
from ..program.check import check_program
from ..program.model import Program, build_program
from ..syntax.astcache import parse_module_file
from ..lang import formula as L
from .resolve import Assumption, resolve_theory, word_span  # noqa: F401 - Assumption and word_span are used through this module


FRAME = "(frame)"
ACTION = "(Action)"


@dataclass
class Theory:
    path: str
    modules: list[A.Module]
    program: Program
    env: dict[str, A.EnvVar] = field(default_factory=dict)
    actuated: tuple[str, ...] = ()
    actuated_declared: bool = False
    init: list[L.Formula] = field(default_factory=list)
    assumptions: list[Assumption] = field(default_factory=list)
    task: Optional[A.Term] = None
    task_span: Optional[Span] = None
    goal: Optional[L.Formula] = None  # `goal FORMULA`: the goal obligation instead of F active(T, 1)
    invariants: list[Assumption] = field(default_factory=list)  # `invariant (label) FORMULA` (kind "invariant")
    warnings: list[Diagnostic] = field(default_factory=list)

    def assumption(self, label: str) -> Optional[Assumption]:
        label = label.strip("()")
        for a in self.assumptions:
            if a.label == label:
                return a
        return None

    def labels(self) -> list[str]:
        return [a.tag for a in self.assumptions]

    def of_kind(self, kind: str) -> list[Assumption]:
        return [a for a in self.assumptions if a.kind == kind]

    def env_type(self, name: str) -> Optional[A.TypeExpr]:
        var = self.env.get(name)
        return var.type if var is not None else None


def load_modules(path: str) -> list[A.Module]:
    """``path`` and everything it imports, imports first, each file once."""
    order: list[A.Module] = []
    done: set[str] = set()
    active: list[str] = []

    def visit(p: str, span: Optional[Span]) -> None:
        real = os.path.realpath(p)
        if real in done:
            return
        if real in active:
            chain = " -> ".join(os.path.basename(x) for x in active + [real])
            raise InputError(Diagnostic("error", f"import cycle: {chain}", span))
        if len(active) >= A.MAX_NESTING:
            raise InputError(Diagnostic("error", f"imports nested more than {A.MAX_NESTING} deep", span,
                                        "import the files from one place instead of through a chain"))
        active.append(real)
        try:
            module = parse_module_file(p)
        except InputError as exc:
            if span is not None and any(d.span is None for d in exc.diagnostics):
                raise InputError([Diagnostic(d.severity, d.message, d.span or span, d.hint) for d in exc.diagnostics]) from None
            raise
        base = os.path.dirname(p)
        for item in module.items:
            if isinstance(item, A.Import):
                visit(os.path.join(base, item.path), item.span)
        active.pop()
        done.add(real)
        order.append(module)

    visit(path, None)
    return order


def load_theory(path: str, *, check: bool = True) -> Theory:
    """Load, check and resolve a theory or program file.  Errors (all of them
    that the checks find) raise :class:`InputError`; warnings are kept in
    ``Theory.warnings``."""
    modules = load_modules(path)
    return theory_from_modules(path, modules, check=check)


def theory_from_modules(path: str, modules: list[A.Module], *, check: bool = True,
                        sink: Optional[DiagnosticSink] = None) -> Theory:
    """Build, check and resolve a theory from parsed modules.  Without ``sink``
    errors raise :class:`InputError`; with one, every error and warning goes
    there and the theory is returned as far as it could be resolved (an
    assumption that does not resolve is left out of ``Theory.assumptions``)."""
    collect = sink is not None
    sink = sink if sink is not None else DiagnosticSink()
    program = build_program(modules, sink)
    theory = Theory(path, modules, program)
    _collect_theory_items(theory, modules, sink)
    if check:
        check_program(program, sink)
        resolve_theory(theory, sink)
    if not collect:
        sink.raise_if_errors()
    theory.warnings = sink.warnings
    return theory


@dataclass
class CheckedTheory:
    """What :func:`check_theory_file` found: the theory (None when a file does
    not parse) and every diagnostic, errors and warnings, in source order."""

    theory: Optional[Theory]
    diagnostics: list[Diagnostic]

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "error"]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity == "warning"]


def check_theory_file(path: str) -> CheckedTheory:
    """Parse and check a theory or program file without raising on bad input
    (``tr-prove lint``): all the errors and warnings the checks find."""
    try:
        modules = load_modules(path)
    except InputError as exc:
        return CheckedTheory(None, list(exc.diagnostics))
    sink = DiagnosticSink()
    theory = theory_from_modules(path, modules, sink=sink)
    return CheckedTheory(theory, sorted(sink.items, key=_position))


def _position(d: Diagnostic) -> tuple:
    if d.span is None:
        return ("", 0, 0, 0)
    return (d.span.path, d.span.line, d.span.column, 0 if d.severity == "error" else 1)


def _collect_theory_items(theory: Theory, modules: list[A.Module], sink: DiagnosticSink) -> None:
    labels: dict[str, Optional[Span]] = {}
    actuated: list[str] = []
    for module in modules:
        tasks_here = [i for i in module.items if isinstance(i, A.Task)]
        for extra in tasks_here[1:]:
            sink.error(extra.span, "a theory file has one task", f"the first is at {tasks_here[0].span}")
        for item in module.items:
            if isinstance(item, A.EnvDecl):
                for var in item.vars:
                    if var.name in theory.env:
                        sink.error(var.span, f"environment variable {var.name} is declared twice (first at {theory.env[var.name].span})")
                    else:
                        theory.env[var.name] = var
            elif isinstance(item, A.Actuated):
                theory.actuated_declared = True
                for name in item.names:
                    if name not in actuated:
                        actuated.append(name)
            elif isinstance(item, A.Init):
                theory.init.append(item.formula)
            elif isinstance(item, A.Assume):
                label_span = word_span(item.span, f"({item.label})")
                if item.label in A.RESERVED_LABELS or item.label == "init":
                    sink.error(label_span, f"({item.label}) is reserved",
                               "(frame), (Action) and (init) name the frame, the Action formula and the init lines; choose another label")
                    continue
                if item.label in labels:
                    sink.error(label_span, f"duplicate label ({item.label}) (first at {labels[item.label]})")
                    continue
                labels[item.label] = item.span
                theory.assumptions.append(Assumption(item.label, item.kind, item.formula, item.span))
            elif isinstance(item, A.Goal):
                if theory.goal is not None:
                    sink.error(item.span, "a theory states one goal", "join the properties with & in one goal")
                else:
                    theory.goal = item.formula
            elif isinstance(item, A.Invariant):
                label_span = word_span(item.span, f"({item.label})")
                if item.label in A.RESERVED_LABELS or item.label == "init":
                    sink.error(label_span, f"({item.label}) is reserved", "choose another label")
                elif item.label in labels:
                    sink.error(label_span, f"duplicate label ({item.label}) (first at {labels[item.label]})")
                else:
                    labels[item.label] = item.span
                    theory.invariants.append(Assumption(item.label, "invariant", item.formula, item.span))
            elif isinstance(item, A.Task):
                if tasks_here and item is tasks_here[0]:
                    theory.task, theory.task_span = item.call, item.span
    theory.actuated = tuple(actuated)
