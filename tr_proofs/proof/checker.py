"""The replaying checker: a proof script, step by step, through the kernel.

The checker recomputes every goal from the script and the theory and never
takes a step's claim on faith: each step proposes an application of a kernel
rule (:mod:`tr_proofs.kernel.proof_rules`), and only what the kernel accepts
becomes a theorem.  Steps work on the first open goal:

=================  =====================================================
``fix j``          G introduction: the goal G φ at p becomes φ at j, j ≥ p
                   (over the environment sequence: φ at e(j) and e'(j),
                   or at e'(j) and e(j+1))
``assume h: ψ``    ⇒ introduction: the goal ψ ⇒ φ at p becomes φ, with h
``have h: f …``    a lemma f, proved by its justification or its own
                   ``proof … qed`` block, then available as h (cut)
``show f …``       closes the goal, which must be f
``cases P at p``   excluded middle: the goal is proved twice, with F P at p
                   and with G ¬P at p; ``case h:`` starts each case
``obtain j, h: …`` F elimination: from F P at p, a fresh j ≥ p with P there
``induction``      the goal G φ at p becomes φ at p and G(φ ⇒ X φ) at p
``contradiction``  from F P and G ¬P (the goal follows)
``sorry``          admits the goal: counted, and the check fails on it
``auto``           the automatic strategies (obligations) on the goal
``ranked …``       the kernel's ranked progress on a closed goal
                   G(R ⇒ F ¬R): modes (each with its progress theorem:
                   ``from NAME``, else physics progress or never done)
                   and a measure
=================  =====================================================

Justifications: ``by (1), (2)`` is a local Z3 step on one or two symbolic
states using exactly the cited assumptions ((Action) and (frame) included)
and the hypotheses (all usable ones, or those after ``from``);
``by (4) from h`` instantiates a temporal system or physics assumption
G(A ⇒ B) at the goal's position and applies it to h; ``from h`` alone is a
structural step (G elimination, F introduction, W from G, modus ponens, a
hypothesis, a theorem proved earlier in the script).
"""

from __future__ import annotations

import os
import re
import time
from dataclasses import field
from typing import Callable, Optional, Union

from ..diagnostics import Diagnostic, InputError, RuleError, Span, UnsupportedError
from ..encode.state import INIT
from ..kernel import proof_rules as K
from ..kernel.oracle import kept_solvers
from ..lang.classcode import dataclass
from ..solver import SolverSettings, z3_version
from ..kernel.sequent import ENV, STATE, Fact, OrFact, Pos, Sequent, check_fact
from ..kernel.theorem import Theorem
from ..kernel.theory import KernelTheory
from ..lang import ast as A
from ..lang.printer import print_formula, print_term
from ..lang import formula as L
from ..logic.shapes import window_assumption
from ..logic.theory import ACTION, FRAME, Theory, load_theory, word_span
from ..strategies import Outcome, auto_closed, theory_vacuity
from .names import hint_for, token_span
from .script import Definition, FactSpec, Justification, PosSpec, ProofScript, Step, TheoremSpec, parse_script_file


@dataclass
class StepRecord:
    line: int
    column: int
    kind: str
    status: str  # ok | failed | sorry | skipped
    depth: int
    text: str = ""  # the script line
    fact: Optional[object] = None  # Fact / OrFact established or assumed
    fact_text: str = ""
    rule: str = ""
    cited: list[str] = field(default_factory=list)
    labels_used: list[str] = field(default_factory=list)
    hyps_used: list[str] = field(default_factory=list)
    name: Optional[str] = None
    goal_before: str = ""
    goal_after: str = ""
    seconds: float = 0.0
    message: str = ""
    counterexample: Optional[str] = None
    warning: Optional[str] = None
    span: Optional[Span] = None  # where the error points: the bad token, or the step
    hint: Optional[str] = None
    index: Optional[object] = None  # obtain: the index it introduces (kernel Index)
    half: Optional[str] = None  # the first step on one half of an environment G introduction: which half
    shared: bool = False  # a have whose fact serves the other half too
    subgoals: list = field(default_factory=list)  # induction: the base and the step it leaves
    before: Optional[dict] = None  # the first open goal and its context when the step starts (goals_at)
    after: Optional[dict] = None  # ... and when it has run (None: no goal is left)

    def row_text(self) -> str:
        """The step as the step table prints it: its kind, name and fact, or,
        when it established nothing, its script line as written."""
        if self.fact_text:
            named = f"{self.name}: " if self.name and self.kind in ("have", "assume", "case", "obtain") else ""
            return f"{self.kind} {named}{self.fact_text}"
        return self.text or self.kind

    def to_json(self) -> dict:
        return {"line": self.line, "kind": self.kind, "status": self.status, "rule": self.rule,
                "fact": self.fact_text, "assumptions_used": self.labels_used, "assumptions_cited": self.cited,
                "hypotheses_used": self.hyps_used, "goal_before": self.goal_before, "goal_after": self.goal_after,
                "seconds": round(self.seconds, 3), "message": self.message or None, "warning": self.warning,
                "hint": self.hint}


@dataclass
class TheoremRecord:
    name: str
    kind: str
    statement: L.Formula
    line: int
    status: str = "failed"  # proved | failed | sorry
    theorem: Optional[Theorem] = None
    steps: list[StepRecord] = field(default_factory=list)
    seconds: float = 0.0

    def to_json(self) -> dict:
        return {"name": self.name, "kind": self.kind, "statement": print_formula(self.statement), "line": self.line,
                "status": self.status, "assumptions_used": list(self.theorem.labels) if self.theorem else [],
                "seconds": round(self.seconds, 3), "steps": [s.to_json() for s in self.steps]}


@dataclass
class CheckResult:
    path: str
    theory_path: str
    task: str
    theorems: list[TheoremRecord]
    errors: list[Diagnostic]
    definitions: dict[str, L.Formula]
    seconds: float
    z3_version: str = field(default_factory=z3_version)
    warnings: list[Diagnostic] = field(default_factory=list)
    vacuity: Optional[Outcome] = None  # the theory's vacuity obligation
    script: Optional[ProofScript] = None  # what was checked

    @property
    def vacuous(self) -> bool:
        """The assumptions admit no trace: every theorem holds vacuously."""
        return self.vacuity is not None and self.vacuity.status == "refuted"

    @property
    def sorries(self) -> int:
        return sum(1 for t in self.theorems for s in t.steps if s.status == "sorry")

    def ok(self, allow_sorry: bool = False) -> bool:
        """Every theorem proved (and at least one: a script that proves nothing
        does not pass)."""
        if self.errors or not self.theorems or self.vacuous:
            return False
        return all(t.status == "proved" or (allow_sorry and t.status == "sorry") for t in self.theorems)


class StepFailure(Exception):
    """A step the checker cannot accept: the message, a countermodel, the
    span of the bad token (the step's start otherwise), a hint (a near name,
    the labels that would do), and how many of the steps after it belong to
    it and are not checked (``skip``)."""

    def __init__(self, message: str, counterexample: Optional[str] = None, *, span: Optional[Span] = None,
                 hint: Optional[str] = None, skip: int = 0, token: Optional[str] = None):
        super().__init__(message)
        self.token = token  # the bad name as written in the step: the caret goes there when span is None
        self.message = message
        self.counterexample = counterexample
        self.span = span
        self.hint = hint
        self.skip = skip


# --------------------------------------------------------------- the goals


class Open:
    """An open goal: a sequent still to prove, and what to do with its theorem.
    ``lacking``: the names (hypotheses, indices) that a failed step in scope
    should have introduced; a step that uses one, or a Z3 step that fails
    without them, is not checked (it is not a second error)."""

    def __init__(self, seq: Sequent, done: Callable[[Theorem], None], lacking: frozenset = frozenset()):
        self.seq = seq
        self.done = done
        self.lacking = frozenset(lacking)
        # G introduction over the environment sequence: the other half's goal,
        # which a `have` in this half, before anything else changes the
        # context, serves as well; and which half this is, for explain
        self.sibling: Optional["Open"] = None
        self.half: Optional[str] = None
        self.shared: frozenset = frozenset()  # hypotheses the first half proved for this one


class CaseSlot:
    """One case of ``cases``, waiting for its ``case name:`` line."""

    def __init__(self, group: "CaseGroup", which: int):
        self.group = group
        self.which = which
        self.seq = group.parent.seq


class CaseGroup:
    def __init__(self, checker: "Checker", parent: Open, prop: L.Formula, pos: Pos):
        self.checker = checker
        self.parent = parent
        self.prop = prop
        self.pos = pos
        self.names: list[Optional[str]] = [None, None]
        self.theorems: list[Optional[Theorem]] = [None, None]
        self.admit = False  # the cases step failed: its cases are checked, the goal is admitted
        self.line = 0  # of the cases step

    def hyp(self, which: int) -> Fact:
        if which == 0:
            return Fact(L.Eventually(self.prop), self.pos)
        return Fact(L.Always(K.negate(self.prop)), self.pos)

    def closed(self, which: int, th: Theorem) -> None:
        self.theorems[which] = th
        if all(t is not None for t in self.theorems) and self.admit:
            self.parent.done(K.sorry(self.checker.kernel, self.parent.seq))
        elif all(t is not None for t in self.theorems):
            th = K.excluded_middle(self.parent.seq, self.names[0], self.theorems[0], self.names[1], self.theorems[1], self.prop, self.pos)
            self.parent.done(th)


# ----------------------------------------------------------------- checker


@dataclass
class Imports:
    """The scripts imported in one check: each is checked once (``done``: its
    theorems by name, a Theorem when proved, else its status), and the chain
    of scripts being checked, to find a cycle."""

    done: dict[str, dict[str, object]] = field(default_factory=dict)
    chain: list[str] = field(default_factory=list)


class Checker:
    def __init__(self, script: ProofScript, theory: Theory, task: A.Term, settings: SolverSettings,
                 kernel: Optional[KernelTheory] = None, imports: Optional["Imports"] = None):
        self.script = script
        self.theory = theory
        self.task = task
        self.settings = settings
        # an imported script shares the importer's kernel theory, so that its
        # theorems are premises the kernel accepts here
        self.kernel = kernel if kernel is not None else KernelTheory.load(theory, task)
        self.imports = imports if imports is not None else Imports()
        self.imported: dict[str, tuple[object, str]] = {}  # name -> (Theorem, or the status of one not proved; file)
        self.import_warnings: list[Diagnostic] = []
        self.context = self.kernel.context
        self.definitions: dict[str, L.Formula] = {}
        self.raw_definitions: dict[str, L.Formula] = {}
        self.proved: dict[str, Theorem] = {}
        self._encoding = None
        self._encoded: dict[L.Formula, None] = {}  # the script formulas the encoding is built from, in order
        self.records: list[StepRecord] = []
        self.depth = 0
        self._lacking: frozenset = frozenset()  # of the goal the current step works on
        self._rest: list[Step] = []  # the steps after it in its block
        self._pending_skip = 0
        self._modes: dict[L.Formula, Theorem] = {}  # ranked progress: each mode's progress theorem, once

    # ---------------------------------------------------------- formulas
    def prepare(self, f: L.Formula, span: Optional[Span], definitions: Optional[dict[str, L.Formula]] = None) -> L.Formula:
        """Expand definitions (those read so far, without capture), then resolve
        names and infer types as the theory's formulas are.  A formula that the
        encoding was not built from makes it be rebuilt at the next Z3 step."""
        from ..logic.resolve import resolve_property

        defs = self.raw_definitions if definitions is None else definitions
        later = {d.name: d for d in self.script.items if isinstance(d, Definition) and d.name not in defs and d.name not in self.theory.env}
        for name in L.definitions_used(f, later):
            where = later[name].span
            raise InputError.at(f.span or span, f"{name} is defined further down (line {where.line if where else '?'})",
                                "a formula may use only the definitions above it")
        out = resolve_property(self.theory, self._expand(f, defs))
        if definitions is None and self._encoding is not None and out not in self._encoded:
            self._encoded[out] = None
            self._encoding = None
        return out

    @staticmethod
    def _expand(f: L.Formula, definitions: dict[str, L.Formula]) -> L.Formula:
        if L.expanded_size(f, definitions) > L.MAX_EXPANDED_SUBFORMULAS:
            raise InputError(Checker._too_large(f, definitions, f.span))
        try:
            return L.expand_definitions(f, definitions)
        except L.DefinitionCycle as exc:
            raise InputError.at(f.span, f"the definitions form a cycle: {exc}") from None

    def encoding(self):
        """The encoding of the theory with every formula of the script: its
        constants reach the numeric regions and the open enumerations, its
        ``bel`` queries are surveyed (DESIGN: the encoding is built from what
        is encoded, or it means something else)."""
        if self._encoding is None:
            self._encoded.update(dict.fromkeys(self._all_formulas()))
            self._encoding = self.kernel.encode(list(self._encoded)).encoding()
        return self._encoding

    def encoded(self) -> KernelTheory:
        """The kernel theory, encoding every formula of the script read so far."""
        self.encoding()
        return self.kernel

    def _all_formulas(self) -> list[L.Formula]:
        """Every formula of the script, each with the definitions above it (as
        :meth:`check` reads them): definitions, statements, and the formulas of
        every step.  A formula that does not resolve is not encoded: its own
        step fails on it before any Z3 step could use it, and a formula first
        resolved later rebuilds the encoding (:meth:`prepare`)."""
        out: list[L.Formula] = []
        defs: dict[str, L.Formula] = {}

        def add(f: L.Formula, span) -> None:
            try:
                out.append(self.prepare(f, span, defs))
            except InputError:
                pass

        def walk(steps):
            for st in steps or ():
                for f in (st.fact.formula if st.fact else None, st.formula):
                    if f is not None:
                        add(f, st.span)
                for item in st.modes + st.measure:
                    try:
                        for f in self.ground_items((item,)):
                            add(f, item.span)
                    except InputError:
                        pass
                walk(st.block)

        for item in self.script.items:
            if isinstance(item, Definition):
                if item.name not in defs and item.name not in self.theory.env:
                    add(item.formula, item.span)
                    defs[item.name] = item.formula
            elif isinstance(item, TheoremSpec):
                add(item.statement, item.span)
                walk(item.steps)
        return out

    def static_errors(self) -> list[Diagnostic]:
        """What is wrong with the script as a whole, before any step runs (bad
        input, exit 2): a theorem name or a definition given twice, a
        definition named like an environment variable, definitions that refer
        to each other in a cycle (reported once, at the first of them) or to
        one further down, a formula that its definitions expand past
        ``L.MAX_EXPANDED_SUBFORMULAS`` (once, at the first)."""
        errors: list[Diagnostic] = []
        theorems: dict[str, TheoremSpec] = {}
        defined: dict[str, Definition] = {}
        all_defs = {}
        for item in self.script.items:
            if isinstance(item, Definition) and item.name not in all_defs:
                all_defs[item.name] = item
        in_cycle: set[str] = set()
        above: dict[str, L.Formula] = {}  # the definitions above, checked
        sizes: dict[str, int] = {}
        too_large = False  # reported once, at the first formula past the limit

        def check_size(f: L.Formula, span) -> None:
            nonlocal too_large
            if not too_large and L.expanded_size(f, above, sizes) > L.MAX_EXPANDED_SUBFORMULAS:
                too_large = True
                errors.append(self._too_large(f, above, span))

        for item in self.script.items:
            if isinstance(item, TheoremSpec):
                check_size(item.statement, item.statement.span or item.span)
                first = theorems.get(item.name)
                if first is not None:
                    errors.append(Diagnostic("error", f"a theorem named {item.name} is already stated at line {first.span.line if first.span else '?'}",
                                             word_span(item.span, item.name), "give each theorem of a script its own name"))
                else:
                    theorems[item.name] = item
                continue
            if item.name in defined:
                first = defined[item.name]
                errors.append(Diagnostic("error", f"{item.name} is defined twice (first at line {first.span.line if first.span else '?'})",
                                         word_span(item.span, item.name)))
                continue
            defined[item.name] = item
            if item.name in self.theory.env:
                errors.append(Diagnostic("error", f"{item.name} is an environment variable of the theory", word_span(item.span, item.name),
                                         "choose another name for the definition"))
                continue
            if item.name in in_cycle:
                continue  # reported at the first definition of its cycle
            for used in L.definitions_used(item.formula, all_defs):
                if used in defined and used != item.name:
                    continue  # defined above: fine
                cycle = self._cycle_through(item.name, used, all_defs)
                if cycle is not None:
                    in_cycle.update(cycle)
                    errors.append(Diagnostic("error", "the definitions form a cycle: " + " -> ".join(cycle),
                                             word_span(item.span, item.name), "a definition may use only the definitions above it"))
                    break
                later = all_defs[used]
                errors.append(Diagnostic("error", f"{item.name} uses {used}, which is defined further down (line {later.span.line if later.span else '?'})",
                                         word_span(item.span, item.name), "a definition may use only the definitions above it"))
                break
            else:
                check_size(item.formula, item.formula.span or item.span)
                above[item.name] = item.formula
        return errors or self._unresolved()

    def _unresolved(self) -> list[Diagnostic]:
        """The formulas of the script (definitions, theorem statements, the
        formulas of steps) that do not resolve against the theory (an
        undefined percept, a variable of no type): bad input, each reported
        once at its place; what uses a definition in error is not reported
        again, nor the steps of a statement in error."""
        errors: list[Diagnostic] = []
        above: dict[str, L.Formula] = {}
        failed: set[str] = set()

        def resolves(f: L.Formula, span) -> bool:
            if L.definitions_used(f, failed):
                return False
            try:
                self.prepare(f, span, dict(above))
            except InputError as exc:
                for d in exc.diagnostics:  # with a near name for the bad word, as a failed step has
                    where, hint = self._bad_token(d)
                    errors.append(Diagnostic(d.severity, d.message, where, hint))
                return False
            return True

        def walk(steps) -> None:  # the formulas of the steps, as the steps read them
            for st in steps or ():
                for f in (st.fact.formula if st.fact else None, st.formula):
                    if f is not None:
                        resolves(f, st.span)
                for item in st.modes + st.measure:
                    try:
                        ground = self.ground_items((item,))
                    except InputError as exc:
                        errors.extend(exc.diagnostics)
                        continue
                    for f in ground:  # each instance, up to the first that does not resolve
                        if not resolves(f, item.span):
                            break
                walk(st.block)

        for item in self.script.items:
            if isinstance(item, Definition):
                ok = resolves(item.formula, item.span)
                above[item.name] = item.formula
                if not ok:
                    failed.add(item.name)
            elif resolves(item.statement, item.span):
                walk(item.steps)
        return errors

    @staticmethod
    def _too_large(f: L.Formula, definitions: dict[str, L.Formula], span) -> Diagnostic:
        size = L.expanded_size(f, definitions)
        return Diagnostic("error", f"with its definitions expanded this formula has {size:,} subformulas, "
                          f"more than {L.MAX_EXPANDED_SUBFORMULAS:,}", span,
                          "a definition used twice in another is copied twice: a chain of them doubles at each link")

    @staticmethod
    def _cycle_through(start: str, first: str, definitions: dict[str, Definition]) -> Optional[tuple[str, ...]]:
        """A chain start -> first -> ... -> start of definitions using each other, or None."""
        stack = [(first, (start, first))]
        seen = set()
        while stack:
            name, chain = stack.pop()
            if name == start:
                return chain
            if name in seen:
                continue
            seen.add(name)
            for nxt in reversed(L.definitions_used(definitions[name].formula, definitions)):
                stack.append((nxt, chain + (nxt,)))
        return None

    # ---------------------------------------------------------- positions
    def position(self, spec: PosSpec, seq: Sequent, *, allow_new: Optional[str] = None) -> Pos:
        if spec.index is not None and spec.index not in seq.index_names() and spec.index != allow_new:
            known = ", ".join(sorted(seq.index_names())) or "none"
            span = token_span(self.script.source, spec.span, spec.index) if spec.span is not None else None
            raise StepFailure(f"unknown index {spec.index} (the indices here: {known})", span=span, token=spec.index,
                              hint=hint_for(spec.index, seq.index_names()))
        if spec.env is None:
            return Pos(STATE, spec.index, spec.offset)
        return Pos(ENV, spec.index, spec.offset, 1 if spec.env == "post" else 0)

    def fact(self, spec: FactSpec, seq: Sequent, *, allow_new: Optional[str] = None) -> Union[Fact, OrFact]:
        formula = self.prepare(spec.formula, spec.span)
        facts = tuple(Fact(formula, self.position(p, seq, allow_new=allow_new)) for p in spec.positions)
        for f in facts:
            try:
                check_fact(f)
            except RuleError as exc:
                raise StepFailure(str(exc)) from None
        return facts[0] if len(facts) == 1 else OrFact(facts)

    # ------------------------------------------------------------ scripts
    def check(self) -> tuple[list[TheoremRecord], list[Diagnostic]]:
        theorems: list[TheoremRecord] = []
        errors: list[Diagnostic] = []
        self.imports.chain.append(os.path.realpath(self.script.path))
        try:
            self._load_imports()
        finally:
            self.imports.chain.pop()
        static = self.static_errors()
        for item in self.script.items:
            if isinstance(item, TheoremSpec) and item.name in self.imported:
                static.append(Diagnostic("error", f"a theorem named {item.name} is imported from {self.imported[item.name][1]}",
                                         word_span(item.span, item.name), "give the theorem another name"))
        if static:
            raise InputError(static)
        failed: set[str] = set()  # definitions in error: one message for them, not one per later use
        for item in self.script.items:
            if isinstance(item, Definition):
                self.raw_definitions[item.name] = item.formula
                if L.definitions_used(item.formula, failed):
                    failed.add(item.name)
                    continue
                try:
                    self.definitions[item.name] = self.prepare(item.formula, item.span)
                except InputError as exc:
                    failed.add(item.name)
                    for d in exc.diagnostics:
                        span, hint = self._bad_token(d)
                        errors.append(Diagnostic(d.severity, d.message, span, hint))
            else:
                rec = self.check_theorem(item)
                theorems.append(rec)
                errors.extend(self._errors_of(rec))
        return theorems, errors

    def _load_imports(self) -> None:
        """Check each imported script (once per check) against this theory
        and task, with this kernel theory, and make its proved theorems
        citable by name.  A script about another theory or task, a cycle of
        imports and a file that does not parse are bad input at the import."""
        for imp in self.script.imports:
            path = self.script.import_file(imp)
            real = os.path.realpath(path)
            if real in self.imports.chain:
                cycle = self.imports.chain[self.imports.chain.index(real):] + [real]
                raise InputError.at(imp.span, "the imports form a cycle: " + " -> ".join(os.path.basename(c) for c in cycle),
                                    "a script may import only scripts that do not import it")
            if real not in self.imports.done:
                self.imports.done[real] = self._check_import(imp, path)
            theorems = self.imports.done[real]
            for name, th in theorems.items():
                self.imported.setdefault(name, (th, imp.path))
                if isinstance(th, Theorem):
                    self.proved.setdefault(name, th)
            unproved = [f"{n} ({st})" for n, st in theorems.items() if not isinstance(st, Theorem)]
            if unproved:
                self.import_warnings.append(Diagnostic("warning", f"{imp.path} does not prove {', '.join(unproved)}: "
                                                       "those theorems cannot be cited", imp.span,
                                                       f"run tr-prove check {imp.path}"))

    def _check_import(self, imp, path: str) -> dict[str, object]:
        try:
            other = parse_script_file(path)
        except InputError as exc:
            raise InputError([Diagnostic(d.severity, d.message, d.span or imp.span, d.hint) for d in exc.diagnostics]) from None
        task = other.task if other.task is not None else self.theory.task
        if os.path.realpath(other.theory_file) != os.path.realpath(self.theory.path) or task is None \
                or print_term(task) != print_term(self.task):
            raise InputError.at(imp.span, f"{imp.path} is about {other.theory_path}"
                                + (f", task {print_term(task)}" if task is not None else "")
                                + f"; this script is about {self.script.theory_path}, task {print_term(self.task)}",
                                "a script imports theorems about its own theory and task only")
        sub = Checker(other, self.theory, self.task, self.settings, kernel=self.kernel, imports=self.imports)
        records, _errors = sub.check()
        out: dict[str, object] = dict((n, th) for n, (th, _) in sub.imported.items())
        for r in records:
            out[r.name] = r.theorem if r.status == "proved" and r.theorem is not None else r.status
        return out

    def _errors_of(self, rec: TheoremRecord) -> list[Diagnostic]:
        out = []
        for s in rec.steps:
            if s.status == "failed":
                span = s.span or Span.point(self.script.source, s.line, s.column)
                out.append(Diagnostic("error", s.message, span, s.hint))
        return out

    def warnings_of(self, theorems: list[TheoremRecord]) -> list[Diagnostic]:
        return self.import_warnings + [Diagnostic("warning", s.warning, Span.point(self.script.source, s.line, s.column))
                for rec in theorems for s in rec.steps if s.warning]

    def check_theorem(self, spec: TheoremSpec) -> TheoremRecord:
        start = time.perf_counter()
        rec = TheoremRecord(spec.name, spec.kind, spec.statement, spec.span.line if spec.span else 0)
        self.records = rec.steps
        self.depth = 0
        try:
            statement = self.prepare(spec.statement, spec.span)
        except InputError as exc:
            d = exc.diagnostics[0]
            rec.steps.append(StepRecord(d.span.line if d.span else rec.line, d.span.column if d.span else 1, "theorem", "failed", 0,
                                        message=d.message))
            return rec
        result: list[Theorem] = []
        root = Open(Sequent.closed(statement), lambda th: result.append(K.at_span(th, spec.span)))
        with kept_solvers():  # the labels of its steps depend on this theorem alone
            self.run_block(list(spec.steps), root, spec.end)
        rec.seconds = time.perf_counter() - start
        failed = any(s.status == "failed" for s in rec.steps)
        if result and not failed:
            th = result[0]
            problem = self._states_the_statement(th, statement)
            if problem is not None:
                line, col = (spec.span.line, spec.span.column) if spec.span else (rec.line, 1)
                rec.steps.append(StepRecord(line, col, "theorem", "failed", 0, message=problem))
                rec.status = "failed"
                self.proved[spec.name] = K.sorry(self.kernel, Sequent.closed(statement))
                return rec
            rec.theorem = th
            rec.status = "sorry" if th.admitted else "proved"
            self.proved[spec.name] = th
        else:
            rec.status = "failed"
            # later theorems may still use it; they rest on an admitted step then
            self.proved[spec.name] = K.sorry(self.kernel, Sequent.closed(statement))
        return rec

    def _states_the_statement(self, th: Theorem, statement: L.Formula) -> Optional[str]:
        """None when the kernel's theorem is the theorem as stated: closed, about
        this theory and task, for every trace, and of exactly the statement
        (syntactically, spans aside; an equivalent formula is not enough).
        Otherwise why not."""
        if th.origin is not self.kernel:
            return "the kernel's theorem is about another theory or task"
        if th.exists:
            return "the kernel's theorem is about one trace (a witness), not every trace"
        if th.sequent != Sequent.closed(statement):
            return (f"the kernel's theorem states {self.show_formula(th.sequent.goal.formula)} at {th.sequent.goal.pos}"
                    + (" under hypotheses" if th.sequent.hyps or th.sequent.indices else "")
                    + f", not the statement {self.show_formula(statement)}")
        return None

    # ------------------------------------------------------------ blocks
    def run_block(self, steps: list[Step], goal: Open, end: Optional[Span]) -> None:
        goals: list[Union[Open, CaseSlot]] = [goal]
        skip = 0  # steps that belong to a failed step and are not checked
        for n, step in enumerate(steps):
            if skip:
                skip -= 1
                self.records.append(self._record(step, "skipped", message="not checked: it belongs to the failed step above"))
                continue
            if not goals:
                self._fail_record(step, "the proof is already complete: nothing is left to prove here")
                continue
            head = goals[0]
            lacking = head.group.parent.lacking if isinstance(head, CaseSlot) else head.lacking
            self._lacking = lacking
            self._rest = steps[n + 1:]
            started = time.perf_counter()
            record = self._record(step, "ok", goal_before=self._goal_text(head), before=self.context_of(head))
            if isinstance(head, Open) and head.half is not None:
                record.half, head.half = head.half, None  # announced once, at the half's first step
            self.records.append(record)
            unusable = [x for x in self._names_used(step) if x in lacking]
            self._pending_skip = 0
            try:
                if unusable:
                    raise StepFailure(f"not checked: it uses {', '.join(unusable)}, which a failed step above did not introduce")
                self.apply(step, goals, record)
            except (StepFailure, RuleError, UnsupportedError, InputError) as exc:
                record.status = "failed"
                if isinstance(exc, StepFailure):
                    record.message = exc.message
                    record.counterexample = exc.counterexample
                    record.span, record.hint, skip = exc.span, exc.hint, exc.skip
                    if record.span is None and exc.token is not None:
                        record.span = token_span(self.script.source, step.span, exc.token)
                    self._pending_skip = skip
                elif isinstance(exc, RuleError):
                    record.message = f"the kernel refuses this step: {exc}"
                elif isinstance(exc, UnsupportedError):
                    record.message = exc.message
                    record.span = exc.span
                else:
                    record.message = "; ".join(d.message for d in exc.diagnostics)
                    record.span, record.hint = self._bad_token(exc.diagnostics[0])
                if unusable or (lacking and record.counterexample is not None):
                    # a consequence of the failure above, not a mistake of its own
                    record.status = "skipped"
                    if not unusable:
                        record.message = (f"not checked: the step's context lacks {', '.join(sorted(lacking))}, "
                                          f"which a failed step above did not introduce ({record.message})")
                record.message += self._context_text(goals)
                if record.counterexample:
                    record.message += "\n    countermodel (Z3):\n      " + record.counterexample.replace("\n", "\n      ")
                self._recover(step, goals, record)
            record.seconds = time.perf_counter() - started
            record.goal_after = self._goal_text(goals[0]) if goals else "no goals"
            record.after = self.context_of(goals[0]) if goals else None
        if goals:
            line, col = (end.line, end.column) if end is not None else (0, 1)
            rec = StepRecord(line, col, "qed", "failed", self.depth, text="qed",
                             message="the proof ends with the goal still open: " + self._goal_text(goals[0]) + self._context_text(goals))
            self.records.append(rec)
            while goals:
                self._skip(goals, rec)

    def _record(self, step: Step, status: str, **kw) -> StepRecord:
        return StepRecord(step.span.line if step.span else 0, step.span.column if step.span else 1, step.kind, status, self.depth,
                          text=self.script.source.line(step.span.line).strip() if step.span else step.kind, name=step.name, **kw)

    @staticmethod
    def _names_used(step: Step) -> list[str]:
        """The hypotheses and indices a step names (not those it introduces)."""
        out: list[str] = []
        if step.justification is not None:
            out += list(step.justification.names)
        if step.kind == "obtain":
            out.append(step.names[1])
        if step.kind == "contradiction":
            out += list(step.names)
        positions = list(step.fact.positions) if step.fact is not None else []
        if step.position is not None:
            positions.append(step.position)
        fresh = step.name if step.kind == "obtain" else None
        out += [p.index for p in positions if p.index is not None and p.index != fresh]
        return list(dict.fromkeys(out))

    def _bad_token(self, d: Diagnostic) -> tuple[Optional[Span], Optional[str]]:
        """Where a formula's error points, and a near name of the theory or
        the script for the word there when the diagnostic has no hint."""
        if d.span is None:
            return None, d.hint
        hint = d.hint
        word = d.span.source.line(d.span.line)[d.span.column - 1:]
        m = re.match(r"[A-Za-z_][A-Za-z0-9_]*", word)
        if m and not (hint or "").startswith("did you mean"):
            near = hint_for(m.group(0), self._known_names())
            if near is not None:
                hint = near + (f" ({hint})" if hint else "")
        return d.span, hint

    def _known_names(self) -> list[str]:
        """The names a formula of the script may use: environment variables,
        definitions, procedures, percepts, actions, relations, constants."""
        program = self.theory.program
        names = list(self.theory.env) + list(self.raw_definitions)
        for attr in ("procedures", "percepts", "actions", "relations", "functions"):
            table = getattr(program, attr, None)
            if isinstance(table, dict):
                names += [k if isinstance(k, str) else k[0] for k in table]
        for t in (getattr(program, "types", None) or {}).values():
            names += [str(c) for c in getattr(t, "constants", ()) or ()]
        return names

    def _recover(self, step: Step, goals, record: StepRecord) -> None:
        """Go on after a failed step, admitting the failed step's own work and
        never an enclosing goal: a failed ``have``, ``assume`` or ``obtain`` is
        admitted with the fact as written (so the steps after it are still
        checked in the context they expect), and when that fact cannot be
        read its name is *lacking* (steps using it are not checked); a failed
        ``fix`` leaves its index lacking; a failed ``cases`` still opens its
        two cases; a failed ``show`` (or any closing step) admits its goal.
        The theorem has failed either way."""
        head = goals[0] if goals else None
        if not isinstance(head, Open):
            if isinstance(head, CaseSlot) and step.kind != "case":
                self._skip(goals, record)
            return
        seq = head.seq
        admit_parent = lambda th: head.done(K.sorry(self.kernel, seq))  # noqa: E731
        kind = step.kind
        if kind == "have" and isinstance(record.fact, Fact) and seq.hyp(step.name) is None:
            lemma = K.sorry(self.kernel, seq.with_goal(record.fact))
            name = step.name
            goals[0] = Open(seq.with_hyp(name, record.fact), lambda th: head.done(K.cut(lemma, th, name)), head.lacking)
        elif kind == "have":
            goals[0] = Open(seq, head.done, head.lacking | {step.name})
        elif kind == "assume":
            goal = seq.goal
            inner = seq.with_goal(Fact(goal.formula.right, goal.pos)) if isinstance(goal.formula, L.Implies) else seq
            if isinstance(record.fact, Fact) and seq.hyp(step.name) is None:
                goals[0] = Open(inner.with_hyp(step.name, record.fact), admit_parent, head.lacking)
            else:
                goals[0] = Open(inner, admit_parent, head.lacking | {step.name})
        elif kind == "obtain":
            j, (name, _source) = step.name, step.names
            fresh = j not in seq.index_names() and j not in seq.mentioned_indices() and seq.hyp(name) is None
            if fresh and isinstance(record.fact, (Fact, OrFact)) and record.index is not None:
                goals[0] = Open(seq.with_index(record.index).with_hyp(name, record.fact), admit_parent, head.lacking)
            else:
                goals[0] = Open(seq, admit_parent, head.lacking | {j, name})
        elif kind == "fix":
            goals[0] = Open(seq, admit_parent, head.lacking | {step.name})
        elif kind == "cases" and not self._pending_skip:
            group = CaseGroup(self, head, L.BoolConst(True), seq.goal.pos)
            group.admit = True
            goals[0:1] = [CaseSlot(group, 0), CaseSlot(group, 1)]
        elif kind == "case":
            pass  # a `case` out of place: the goal is the one it was
        else:
            self._skip(goals, record)

    def _skip(self, goals, record: StepRecord) -> None:
        """Admit the first open goal, so that the rest of the script is still
        checked (the theorem has failed anyway)."""
        if not goals:
            return
        g = goals.pop(0)
        if isinstance(g, CaseSlot):
            g.group.names[g.which] = g.group.names[g.which] or f"case{g.which + 1}"
            g.group.closed(g.which, K.sorry(self.kernel, g.seq.with_hyp(g.group.names[g.which], g.group.hyp(g.which))))
            return
        g.done(K.sorry(self.kernel, g.seq))

    def _fail_record(self, step: Step, message: str) -> None:
        self.records.append(self._record(step, "failed", message=message))

    def _goal_text(self, g) -> str:
        if isinstance(g, CaseSlot):
            return f"{self.show_fact(g.group.parent.seq.goal)} (case {g.which + 1}: {self.show_fact(g.group.hyp(g.which))})"
        return self.show_fact(g.seq.goal)

    def context_of(self, g) -> dict:
        """A goal as an infoview shows it: the goal, the indices with their
        bounds, the hypotheses in force (and, before ``case NAME:``, which
        case comes next)."""
        if isinstance(g, CaseSlot):
            seq = g.group.parent.seq
            case = f"case {g.which + 1} of the cases on line {g.group.line}: {self.show_fact(g.group.hyp(g.which))}" \
                if not g.group.admit else f"case {g.which + 1} of the failed cases on line {g.group.line}"
        else:
            seq, case = g.seq, None
        return {"goal": self.show_fact(seq.goal),
                "indices": [f"{ix.name} ≥ {ix.bound if ix.bound is not None else 0}" for ix in seq.indices],
                "hypotheses": [{"name": name, "fact": self.show_fact(h)} for name, h in seq.hyps],
                "next_case": case}

    def _context_text(self, goals) -> str:
        if not goals or isinstance(goals[0], CaseSlot):
            return ""
        seq = goals[0].seq
        lines = [f"\n    goal: {self.show_fact(seq.goal)}"]
        for ix in seq.indices:
            lines.append(f"\n    index: {ix.name} ≥ {ix.bound if ix.bound is not None else 0}")
        for name, h in seq.hyps:
            lines.append(f"\n    {name}: {self.show_fact(h)}")
        return "".join(lines)

    def show_fact(self, f) -> str:
        if isinstance(f, OrFact):
            return " | ".join(self.show_fact(x) for x in f.facts)
        return f"{self.show_formula(f.formula)} at {f.pos}"

    def show_formula(self, f: L.Formula) -> str:
        return print_formula(self.abbreviate(f))

    def abbreviate(self, f: L.Formula) -> L.Formula:
        return L.abbreviate(f, self.definitions)

    # ------------------------------------------------------------- steps
    def apply(self, step: Step, goals: list, record: StepRecord) -> None:
        head = goals[0]
        if isinstance(head, CaseSlot):
            if step.kind != "case":
                where = head.group.line
                raise StepFailure(f"expected `case NAME:` to start case {head.which + 1} of the `cases` on line {where}"
                                  + (": the case above is already proved" if head.which else ""))
            group = head.group
            name = step.name
            if head.seq.hyp(name) is not None:
                raise StepFailure(f"the name {name} is already in use")
            group.names[head.which] = name
            which = head.which
            if group.admit:
                # the cases step failed: its hypotheses cannot be stated
                goals[0] = Open(head.seq, lambda th, w=which: group.closed(w, th), group.parent.lacking | {name})
                record.rule = f"case {which + 1} (of a failed cases step)"
                return
            fact = group.hyp(head.which)
            goals[0] = Open(head.seq.with_hyp(name, fact), lambda th, w=which: group.closed(w, th), group.parent.lacking)
            record.fact, record.fact_text, record.rule = fact, self.show_fact(fact), f"case {which + 1} of the excluded middle"
            return
        if step.kind == "case":
            raise StepFailure("`case` without `cases`")
        method = getattr(self, "_step_" + step.kind)
        method(step, goals, head, record)

    def _step_fix(self, step, goals, head: Open, record) -> None:
        goal = head.seq.goal
        if not isinstance(goal.formula, L.Always):
            raise StepFailure(f"fix introduces an index for a goal G φ; the goal is {self.show_fact(goal)}")
        j = step.name
        if j in head.seq.index_names() or j in head.seq.mentioned_indices():
            raise StepFailure(f"the index {j} is already in use")
        positions, ix = K.intro_positions(goal.pos, j)
        inner = head.seq.with_index(ix)
        premises: list[Optional[Theorem]] = [None] * len(positions)

        def closed(n, th):
            premises[n] = th
            if all(p is not None for p in premises):
                head.done(K.g_intro(head.seq, j, premises))

        halves = [Open(inner.with_goal(Fact(goal.formula.arg, pos)), lambda th, n=n: closed(n, th), head.lacking)
                  for n, pos in enumerate(positions)]
        if len(halves) == 2:
            halves[0].sibling = halves[1]
            for n, (h, pos) in enumerate(zip(halves, positions)):
                h.half = f"{'first' if n == 0 else 'second'} half, at {pos.paper()}"
        goals[0:1] = halves
        record.rule = "G introduction"
        record.fact_text = f"{j} ≥ {ix.bound}"

    def _step_assume(self, step, goals, head: Open, record) -> None:
        goal = head.seq.goal
        fact = self.fact(step.fact, head.seq)
        record.fact = fact
        if not isinstance(goal.formula, L.Implies):
            raise StepFailure(f"assume needs a goal ψ ⇒ φ; the goal is {self.show_fact(goal)}")
        if fact != Fact(goal.formula.left, goal.pos):
            raise StepFailure(f"the goal's hypothesis is {self.show_fact(Fact(goal.formula.left, goal.pos))}, not {self.show_fact(fact)}")
        name = step.name
        if head.seq.hyp(name) is not None:
            raise StepFailure(f"the name {name} is already in use")
        child = head.seq.with_hyp(name, fact).with_goal(Fact(goal.formula.right, goal.pos))
        goals[0] = Open(child, lambda th: head.done(K.imp_intro(th, name)), head.lacking)
        record.fact, record.fact_text, record.rule = fact, self.show_fact(fact), "⇒ introduction (assumption)"

    def _step_have(self, step, goals, head: Open, record) -> None:
        fact = self.fact(step.fact, head.seq)
        if isinstance(fact, OrFact):
            raise StepFailure("have states one fact (an alternative is what obtain gives)")
        name = step.name
        if head.seq.hyp(name) == fact and name in head.shared:
            # proved in the first half before the split's second goal began
            record.fact, record.fact_text, record.rule = fact, self.show_fact(fact), "hypothesis (shared from the first half)"
            record.hyps_used = [name]
            return
        if head.seq.hyp(name) is not None or name in self.proved:
            raise StepFailure(f"the name {name} is already in use")
        record.fact, record.fact_text = fact, self.show_fact(fact)
        lemma = self.prove(head.seq.with_goal(fact), step, record)
        new_head = Open(head.seq.with_hyp(name, fact), lambda th: head.done(K.cut(lemma, th, name)), head.lacking)
        sib = head.sibling
        if sib is not None and any(g is sib for g in goals) and sib.seq.indices == head.seq.indices \
                and sib.seq.hyps == head.seq.hyps:
            # the other half has the same context: the lemma holds there too
            new_sib = Open(sib.seq.with_hyp(name, fact), lambda th: sib.done(K.cut(lemma, th, name)), sib.lacking)
            new_sib.half, new_sib.sibling, new_sib.shared = sib.half, None, sib.shared | {name}
            goals[[i for i, g in enumerate(goals) if g is sib][0]] = new_sib
            new_head.sibling = new_sib
            record.shared = True
        new_head.shared = head.shared
        goals[0] = new_head

    def _step_show(self, step, goals, head: Open, record) -> None:
        fact = self.fact(step.fact, head.seq)
        if fact != head.seq.goal:
            raise StepFailure(f"the goal is {self.show_fact(head.seq.goal)}, not {self.show_fact(fact)}")
        record.fact, record.fact_text = fact, self.show_fact(fact)
        th = self.prove(head.seq, step, record)
        goals.pop(0)
        head.done(th)

    def _step_cases(self, step, goals, head: Open, record) -> None:
        prop = self.prepare(step.formula, step.span)
        pos = self.position(step.position, head.seq)
        group = CaseGroup(self, head, prop, pos)
        group.line = step.span.line if step.span else 0
        self._count_cases(step, group)
        goals[0:1] = [CaseSlot(group, 0), CaseSlot(group, 1)]
        record.rule = "excluded middle"
        record.fact = OrFact((group.hyp(0), group.hyp(1)))
        record.fact_text = f"F {self.show_formula(prop)} or {self.show_formula(group.hyp(1).formula)} at {pos}"

    def _count_cases(self, step: Step, group: CaseGroup) -> None:
        """A ``cases`` has two cases, each opened by ``case NAME:`` at the
        column of the ``cases`` line (the steps after it in its block, up to
        one written further left, are its own).  With fewer, which case a
        lone ``case`` line means cannot be told: the step fails here, naming
        the missing one, and the steps of its cases are not checked (a case
        checked with the other case's hypothesis gives only misleading
        errors).  Scripts that indent ``case`` lines differently are left to
        the step-by-step check."""
        column = step.span.column if step.span else 1
        own = []
        for st in self._rest:
            if st.span is not None and st.span.column < column:
                break
            own.append(st)
        lines = [st for st in own if st.kind == "case" and st.span is not None and st.span.column == column]
        if len(lines) >= 2 or (not lines and any(st.kind == "case" for st in own)):
            return
        what = f"case 1 is {self.show_fact(group.hyp(0))}, case 2 is {self.show_fact(group.hyp(1))}"
        line = step.span.line if step.span else 0
        if not lines:
            message = f"the `cases` on line {line} has 2 cases; neither has a `case NAME:` ({what})"
        else:
            missing = 2 if own and own[0] is lines[0] else 1
            message = (f"the `cases` on line {line} has 2 cases; case {missing} has no `case NAME:` "
                       f"(only `case {lines[0].name}:` on line {lines[0].span.line} follows; {what})")
        raise StepFailure(message, span=step.span, skip=len(own),
                          hint="start each case with `case NAME:` at the column of `cases`, case 1 (the F case) first; "
                               "the steps of these cases are not checked until then")

    def _step_obtain(self, step, goals, head: Open, record) -> None:
        j = step.name
        name, source = step.names
        src = head.seq.hyp(source)
        if src is None:
            raise StepFailure(f"no fact named {source} here", token=source, hint=hint_for(source, [n for n, _ in head.seq.hyps]))
        if not isinstance(src, Fact) or not isinstance(src.formula, L.Eventually):
            raise StepFailure(f"{source} is {self.show_fact(src)}, not F P")
        if j in head.seq.index_names() or j in head.seq.mentioned_indices():
            raise StepFailure(f"the index {j} is already in use")
        positions, ix = K.f_elim_positions(src.pos, j)
        expected = tuple(Fact(src.formula.arg, p) for p in positions)
        expected_fact = expected[0] if len(expected) == 1 else OrFact(expected)
        given = self.fact(step.fact, head.seq.with_index(ix), allow_new=j)
        record.fact, record.index = given, ix
        if given != expected_fact:
            raise StepFailure(f"from {source} the hit is {self.show_fact(expected_fact)}, not {self.show_fact(given)}")
        if head.seq.hyp(name) is not None:
            raise StepFailure(f"the name {name} is already in use")
        ev = K.hypothesis(self.kernel, head.seq.with_goal(src), source)
        child = head.seq.with_index(ix).with_hyp(name, expected_fact)
        goals[0] = Open(child, lambda th: head.done(K.f_elim(head.seq, ev, j, name, th)), head.lacking)
        record.fact, record.fact_text, record.rule = expected_fact, f"{j} ≥ {ix.bound}: " + self.show_fact(expected_fact), "F elimination"
        record.name, record.hyps_used = name, [source]

    def _step_induction(self, step, goals, head: Open, record) -> None:
        goal = head.seq.goal
        if not isinstance(goal.formula, L.Always):
            raise StepFailure(f"induction proves G φ; the goal is {self.show_fact(goal)}")
        phi = goal.formula.arg
        base = Fact(phi, goal.pos)
        stepf = Fact(L.Always(L.Implies(phi, L.Next(phi))), goal.pos)
        ths: list[Optional[Theorem]] = [None, None]

        def closed(n, th):
            ths[n] = th
            if all(t is not None for t in ths):
                head.done(K.induction(head.seq, ths[0], ths[1]))

        goals[0:1] = [Open(head.seq.with_goal(base), lambda th: closed(0, th), head.lacking),
                       Open(head.seq.with_goal(stepf), lambda th: closed(1, th), head.lacking)]
        record.rule = "induction"
        record.subgoals = [base, stepf]
        record.fact_text = f"{self.show_fact(base)}; {self.show_fact(stepf)}"

    def _step_contradiction(self, step, goals, head: Open, record) -> None:
        a, b = step.names
        ths = [self._named(x, head.seq) for x in (a, b)]
        th = K.contradiction(head.seq, ths[0], ths[1])
        record.rule, record.hyps_used = th.rule, [a, b]
        record.fact_text = self.show_fact(head.seq.goal)
        goals.pop(0)
        head.done(th)

    def _step_sorry(self, step, goals, head: Open, record) -> None:
        record.status = "sorry"
        record.rule = "sorry"
        record.fact, record.fact_text = head.seq.goal, self.show_fact(head.seq.goal)
        goals.pop(0)
        head.done(K.sorry(self.kernel, head.seq))

    def _step_auto(self, step, goals, head: Open, record) -> None:
        record.fact, record.fact_text = head.seq.goal, self.show_fact(head.seq.goal)
        th = self.auto(head.seq, record)
        goals.pop(0)
        head.done(th)

    def ground_items(self, items) -> list[L.Formula]:
        """The formulas of ranked-progress items, unresolved: an item's own
        formula, or for ``for V: TYPE. F`` F with V replaced by each value of
        TYPE in turn (bad input: a TYPE that is not a finite type of the
        program, a V that F binds again or does not use)."""
        from ..encode.sorts import Sorts

        out: list[L.Formula] = []
        for item in items:
            if item.binder is None:
                out.append(item.formula)
                continue
            var, type_name = item.binder
            if type_name not in self.theory.program.types:
                raise InputError.at(item.span, f"{type_name} is not a type of the program",
                                    hint_for(type_name, list(self.theory.program.types)))
            values = Sorts(self.theory.program).info(type_name).values
            if not values:
                raise InputError.at(item.span, f"{type_name} has no finite list of values to run {var} over")
            free = L.variable_names(item.formula)
            if var not in free:
                raise InputError.at(item.span, f"the item does not use {var}")
            rebinds = []

            def note(node):
                if isinstance(node, L.QVar) and node.name == var:
                    rebinds.append(node)
                elif var in L._binder_names(node):
                    rebinds.append(node)
                return node

            L._map_nodes(item.formula, note)
            if rebinds:
                raise InputError.at(item.span, f"the formula binds {var} again", "name the `for` variable differently")
            for v in values:
                out.append(L._map_nodes(item.formula,
                                        lambda node, v=v: v if isinstance(node, A.Var) and node.name == var else node))
        return out

    def _step_ranked(self, step, goals, head: Open, record) -> None:
        """Ranked progress (``tr_proofs.kernel.ranking``) on a closed goal
        G(R ⇒ F ¬R): each mode's progress theorem is the named one (``from
        NAME``), else physics progress, else the mode is never done (state
        validity); the kernel checks the cover and the rank."""
        from ..kernel.ranking import progress_mode, ranked_progress
        from ..kernel.rules import dead_rule_regression, state_validity

        goal = head.seq.goal
        record.fact, record.fact_text = goal, self.show_fact(goal)
        record.rule = "ranked progress"
        f = goal.formula
        if not (head.seq.is_closed and isinstance(f, L.Always) and isinstance(f.arg, L.Implies)
                and isinstance(f.arg.right, L.Eventually) and not L.is_temporal(f.arg.left)):
            raise StepFailure(f"ranked progress proves a closed goal G(R => F not R); the goal is {self.show_fact(goal)}")
        region = f.arg.left
        premises: list[Theorem] = []
        used: list[str] = []
        for item in step.modes:
            for raw in self.ground_items((item,)):
                q = self.prepare(raw, item.span)
                if item.theorem is not None:
                    th = self._named(item.theorem, head.seq)
                    if not isinstance(th, Theorem) or not th.sequent.is_closed or th.admitted:
                        raise StepFailure(f"{item.theorem} is not a proved closed theorem", token=item.theorem)
                    try:
                        shown = progress_mode(th)
                    except RuleError as exc:
                        raise StepFailure(f"{item.theorem} is no progress theorem G(Q => F not Q): {exc}", token=item.theorem) from None
                    if shown != q:
                        raise StepFailure(f"{item.theorem} is the progress of {self.show_formula(shown)}, not of the mode "
                                          f"{self.show_formula(q)}", token=item.theorem)
                    used.append(item.theorem)
                else:
                    th = self._mode_progress(q, state_validity, dead_rule_regression)
                premises.append(th)
        measure = [self.prepare(raw, item.span) for item in step.measure for raw in self.ground_items((item,))]
        th = ranked_progress(self.encoded(), region, premises, measure, self.settings)
        if not isinstance(th, Theorem):
            model = None
            if th.countermodel and th.verdict.model is not None:
                model = self._countermodel(th.verdict.model, 2 if "(rank)" in th.reason else 1)
            raise StepFailure(f"ranked progress: {th.reason}", counterexample=model)
        record.labels_used = list(th.labels)
        record.hyps_used = used
        if th.sequent != head.seq:
            raise StepFailure(f"ranked progress proves {self.show_formula(th.sequent.goal.formula)}, which is not the goal as "
                              f"stated ({self.show_formula(f)}): state the theorem as the kernel's rule gives it")
        goals.pop(0)
        head.done(th)

    def _mode_progress(self, q: L.Formula, state_validity, dead_rule_regression) -> Theorem:
        """G(Q ⇒ F ¬Q) for a mode without a named theorem: physics progress
        (as ``auto``), else Q is never the case (state validity of ¬Q); kept
        for the script's other steps."""
        cache = self._modes
        if q in cache:
            return cache[q]
        kt = self.encoded()
        statement = L.Always(L.Implies(q, L.Eventually(L.Not(q))))
        th, tried = auto_closed(kt, statement, self.settings, max_k=0)
        if th is None:
            never = state_validity(kt, L.Not(q), self.settings)
            if not isinstance(never, Theorem):
                raise StepFailure(f"the mode {self.show_formula(q)} has no progress theorem: physics progress does not prove "
                                  f"that it ends ({'; '.join(tried) or 'no physics assumption applies'}) and it can hold "
                                  f"({never.reason}); prove G(Q => F not Q) above and write `from NAME`")
            th = dead_rule_regression(never, q)
        cache[q] = th
        return th

    # ------------------------------------------------------------ proving
    def _named(self, name: str, seq: Sequent) -> Theorem:
        h = seq.hyp(name)
        if h is not None:
            if isinstance(h, OrFact):
                raise StepFailure(f"{name} is an alternative; use it in a local step")
            return K.hypothesis(self.kernel, seq.with_goal(h), name)
        if name in self.proved:
            return self.proved[name]
        if name in self.imported:
            raise StepFailure(f"{name}, imported from {self.imported[name][1]}, is {self.imported[name][0]} there, not proved", token=name)
        raise StepFailure(f"no fact or theorem named {name} here", token=name,
                          hint=hint_for(name, [n for n, _ in seq.hyps] + list(self.proved)))

    def prove(self, target: Sequent, step: Step, record: StepRecord) -> Theorem:
        return K.at_span(self._prove(target, step, record), step.span)

    def _prove(self, target: Sequent, step: Step, record: StepRecord) -> Theorem:
        if step.block is not None:
            if step.justification is not None:
                raise StepFailure("give either a justification or a proof block, not both")
            result: list[Theorem] = []
            self.depth += 1
            try:
                self.run_block(list(step.block), Open(target, result.append, self._lacking), step.block_end)
            finally:
                self.depth -= 1
            record.rule = "proof block"
            if not result:
                raise StepFailure("the proof block did not prove it")
            return result[0]
        just = step.justification
        if just is None:
            for name, h in target.hyps:
                if h == target.goal:
                    record.rule, record.hyps_used = "hypothesis", [name]
                    return K.hypothesis(self.kernel, target, name)
            raise StepFailure("this needs a justification: `by (labels)`, `from facts`, `by auto` or a proof block")
        if just.kind == "auto":
            return self.auto(target, record)
        record.cited = list(just.labels)
        if just.labels:
            temporal = [lab for lab in just.labels if self._temporal_assumption(lab)]
            if temporal:
                return self._instantiate(target, just, temporal, record)
            return self._local(target, just, record)
        return self._structural(target, just.names, record)

    def citable_labels(self) -> list[str]:
        """The labels a local step may cite: the theory's assumptions, (Action),
        (frame), and (init) when the theory has an init."""
        return self.theory.labels() + [ACTION, FRAME] + ([INIT] if self.theory.init else [])

    def _local_labels(self, goal: Fact) -> list[str]:
        """Every label a local step on ``goal`` may cite: no temporal
        assumption, and (init) only for a goal about state 0 itself."""
        first = goal.pos.index is None and goal.pos.offset == 0 and goal.pos.half == 0
        return [lab for lab in self.citable_labels() if not self._temporal_assumption(lab) and (lab != INIT or first)]

    def _temporal_assumption(self, label: str) -> bool:
        a = self.theory.assumption(label)
        if a is None:
            return False
        return a.kind == "physics" or (a.kind == "system" and window_assumption(a.formula) is None)

    def _instantiate(self, target: Sequent, just: Justification, temporal: list[str], record) -> Theorem:
        if len(temporal) != 1 or len(just.labels) != 1:
            raise StepFailure(f"instantiate one temporal assumption at a time ({', '.join(temporal)}); local steps take the others")
        label = temporal[0]
        a = self.theory.assumption(label)
        f = a.formula
        start = Pos.zero(STATE if a.kind == "system" else ENV)
        if target.goal == Fact(f, start) and not just.names:
            # the assumption itself, where it holds: at state 0 (system) or ε_0 (physics)
            record.rule, record.labels_used = f"assumption {a.tag}", [a.tag]
            return K.assumption(self.kernel, target, label)
        if not (isinstance(f, L.Always) and isinstance(f.arg, L.Implies)):
            raise StepFailure(f"{a.tag} is not of the form G(A => B); it cannot be instantiated and applied",
                              hint=f"state it where it holds, `have NAME: {print_formula(f)} at {start} by {a.tag}`, and use it from there")
        goal = target.goal
        if f.arg.right != goal.formula:
            raise StepFailure(f"{a.tag} gives {self.show_formula(f.arg.right)}, not {self.show_formula(goal.formula)}")
        base = Pos.zero(STATE if a.kind == "system" else ENV)
        if goal.pos.seq != base.seq:
            raise StepFailure(f"{a.tag} is about the {'state' if base.seq == STATE else 'environment'} sequence; the goal is at {goal.pos}")
        th_a = K.assumption(self.kernel, target.with_goal(Fact(f, base)), label)
        th_imp = K.g_elim(target.with_goal(Fact(f.arg, goal.pos)), th_a)
        if len(just.names) != 1:
            raise StepFailure(f"name the fact that gives {a.tag}'s antecedent {self.show_formula(f.arg.left)} at {goal.pos}: `by {a.tag} from NAME`")
        th_x = self._named(just.names[0], target)
        if th_x.sequent.goal != Fact(f.arg.left, goal.pos):
            raise StepFailure(f"{just.names[0]} is {self.show_fact(th_x.sequent.goal)}, but {a.tag} needs {self.show_fact(Fact(f.arg.left, goal.pos))}")
        th = K.modus_ponens(target, th_imp, th_x)
        record.rule = f"{a.tag} instantiated at {goal.pos.paper()}, then modus ponens"
        record.labels_used, record.hyps_used = [a.tag], list(just.names)
        return th

    def _local(self, target: Sequent, just: Justification, record) -> Theorem:
        missing = [lab for lab in just.labels if lab not in self.citable_labels()]
        if missing:
            span = token_span(self.script.source, just.span, missing[0])
            if missing == [INIT]:
                raise StepFailure("the theory has no init: (init) states nothing", span=span)
            have = ", ".join(self.citable_labels())
            raise StepFailure(f"the theory has no assumption {', '.join(missing)} (it has {have})", span=span,
                              hint=hint_for(missing[0], self.citable_labels()))
        step = K.local(self.encoded(), target, list(just.labels), settings=self.settings,
                       hyp_names=list(just.names) if just.names else None)
        record.rule = "local (Z3)"
        record.labels_used = step.labels_used
        record.hyps_used = step.hyps_used
        self._warn_context(record, step)
        if step.theorem is None:
            v = step.verdict
            if step.bounded:
                raise StepFailure("the encoding is bounded: " + "; ".join(step.bounded))
            if v.status == "sat":
                raise StepFailure(f"{self.show_fact(target.goal)} does not follow from " + (", ".join(just.labels) or "nothing")
                                  + " and the hypotheses", self._countermodel(v.model, step.states, target.goal.pos.index, step.first),
                                  span=just.span, hint=self._more_labels(target, just))
            raise StepFailure(f"Z3 could not decide this step ({v.status}: {v.reason})")
        return step.theorem

    @staticmethod
    def _warn_context(record, step) -> None:
        """A local step whose context is unsatisfiable without its goal proves
        anything: a case that cannot happen, or assumptions that contradict
        each other (DESIGN.md: a warning, not a failure)."""
        if step.conflict is None:
            return
        labels, hyps = step.conflict
        parts = ([", ".join(labels)] if labels else []) + ([f"hypothesis {', '.join(hyps)}"] if hyps else [])
        record.warning = ("the step's context alone is unsatisfiable (" + (" and ".join(parts) or "the state constraints")
                          + "), so it proves anything: " + ("a case that cannot happen, or assumptions that contradict each other"
                                                             if hyps else "the assumptions cited contradict each other"))

    def _more_labels(self, target: Sequent, just: Justification) -> str:
        """What would make a failed local step follow: the labels to cite as
        well (Z3 with every assumption that a local step may cite, and every
        usable hypothesis, reports those it needed), or that even all of them
        do not give it."""
        try:
            step = K.local(self.encoded(), target, self._local_labels(target.goal), settings=self.settings)
        except RuleError as exc:
            return f"with every assumption the step is not a local one either: {exc}"
        if step.theorem is not None:
            extra = [lab for lab in step.labels_used if lab not in just.labels]
            hyps = [h for h in step.hyps_used if just.names and h not in just.names]
            parts = ([", ".join(extra)] if extra else []) + ([f"the hypothesis {', '.join(hyps)}"] if hyps else [])
            if parts:
                return "it follows if you also cite " + " and ".join(parts)
            return "it follows with these labels on a larger encoding; cite them again"
        if step.verdict.status != "sat":
            return f"with every assumption Z3 does not decide it either ({step.verdict.status})"
        temporal = [lab for lab in self.citable_labels() if self._temporal_assumption(lab)]
        g_facts = [n for n, h in target.hyps if isinstance(h, Fact) and isinstance(h.formula, L.Always)]
        advice = []
        if g_facts:
            advice.append(f"{', '.join(g_facts)} {'is a G fact' if len(g_facts) == 1 else 'are G facts'}: "
                          f"instantiate at {target.goal.pos} with `have NAME: ... at {target.goal.pos} from {g_facts[0]}`")
        if temporal:
            advice.append(f"the temporal assumptions ({', '.join(temporal)}) are used with `by LABEL from FACT`")
        return "it does not follow even with all assumptions: check your hypotheses" + ("; " + "; ".join(advice) if advice else "")

    @staticmethod
    def _state_name(index: Optional[str], offset: int) -> str:
        if index is None:
            return str(offset)
        return index if offset == 0 else f"{index}+{offset}"

    def _countermodel(self, model, n: int, index: Optional[str] = None, first: int = 0) -> str:
        from ..search.decode import decode_states

        try:
            states, firings = decode_states(self.encoding(), model, n)
        except Exception as exc:  # the countermodel is a courtesy; the failure stands without it
            return f"(no countermodel: {exc})"
        lines = []
        for k, (st, fired) in enumerate(zip(states, firings)):
            env = ", ".join(f"{a} = {print_term(b)}" for a, b in st.env.items())
            post = ", ".join(f"{a} = {print_term(b)}" for a, b in st.post.items())
            percepts = ", ".join(print_term(p) for p in st.percepts) or "none"
            chain = " > ".join(f"{c}#{r}" for c, r in fired) or "nothing"
            lines.append(f"state {self._state_name(index, first + k)}: ε: {env or '-'}; percepts: {percepts}; fires {chain}; ε′: {post or '-'}")
        return "\n".join(lines)

    def _structural(self, target: Sequent, names: tuple[str, ...], record) -> Theorem:
        goal = target.goal
        ths = [self._named(n, target) for n in names]
        record.hyps_used = list(names)
        facts = [th.sequent.goal for th in ths]
        candidates = []
        if len(ths) == 1:
            th, f = ths[0], facts[0]
            if f == goal:
                candidates.append(("the fact itself", lambda: self._weaken(target, th)))
            if isinstance(f.formula, L.Always) and f.formula.arg == goal.formula:
                candidates.append(("G elimination", lambda: K.g_elim(target, th)))
            if isinstance(goal.formula, L.Eventually) and goal.formula.arg == f.formula:
                candidates.append(("F introduction", lambda: K.f_intro(target, th)))
            if isinstance(goal.formula, L.Unless) and f.formula == L.Always(goal.formula.left):
                candidates.append(("W from G", lambda: K.w_from_g(target, th)))
            if th.closed and not th.exists:
                candidates.append(("a theorem proved above", lambda: K.suffix(target, th)))
            if f.formula == L.BoolConst(False):
                candidates.append(("ex falso", lambda: K.ex_falso(target, th)))
        elif len(ths) == 2:
            a, b = ths
            for x, y in ((a, b), (b, a)):
                fx = x.sequent.goal
                if isinstance(fx.formula, L.Implies):
                    candidates.append(("modus ponens", lambda x=x, y=y: K.modus_ponens(target, x, y)))
                if isinstance(fx.formula, L.Eventually):
                    candidates.append(("contradiction (F P and G ¬P)", lambda x=x, y=y: K.contradiction(target, x, y)))
        errors = []
        for rule, make in candidates:
            try:
                th = make()
                record.rule = rule
                return th
            except RuleError as exc:
                errors.append(f"{rule}: {exc}")
        shown = ", ".join(f"{n}: {self.show_fact(f)}" for n, f in zip(names, facts))
        raise StepFailure(f"{self.show_fact(goal)} does not follow structurally from {shown}" + (" (" + "; ".join(errors) + ")" if errors else ""))

    def _weaken(self, target: Sequent, th: Theorem) -> Theorem:
        if th.sequent.goal != target.goal:
            raise RuleError("the fact itself", "not the same fact")
        # a hypothesis or a theorem with a smaller context: restate it here
        for name, h in target.hyps:
            if h == target.goal:
                return K.hypothesis(self.kernel, target, name)
        return K.suffix(target, th)

    def auto(self, target: Sequent, record) -> Theorem:
        record.rule = "auto"
        goal = target.goal
        if target.is_closed and L.is_temporal(goal.formula):
            th = self._auto_closed(target, record)
            if th.sequent != target:
                raise StepFailure(f"auto proves {self.show_formula(th.sequent.goal.formula)}, which is not the goal as stated "
                                  f"({self.show_formula(goal.formula)}): state the theorem as the kernel's rule gives it")
            return th
        # a local goal: Z3 with every assumption, reporting what it used
        step = K.local(self.encoded(), target, self._local_labels(goal), settings=self.settings)
        record.labels_used, record.hyps_used = step.labels_used, step.hyps_used
        self._warn_context(record, step)
        if step.theorem is None:
            raise StepFailure("auto: Z3 with every assumption does not prove this" + (f" ({step.verdict.status})" if step.verdict.status != "sat" else ""))
        record.rule = "auto: local (Z3)"
        return step.theorem

    def _auto_closed(self, target: Sequent, record) -> Theorem:
        """The automatic strategies on a closed goal; the theorem they give may
        state an equivalent formula (``F ¬¬P`` as ``F P``): the caller checks."""
        th, tried = auto_closed(self.encoded(), target.goal.formula, self.settings)
        if th is not None:
            record.rule = f"auto: {th.rule}"
            record.labels_used = list(th.labels)
            return th
        raise StepFailure("auto found no proof (" + ("; ".join(tried) or "no strategy applies to this formula") + ")")


def check_script(path: str, settings: SolverSettings = SolverSettings()) -> CheckResult:
    start = time.perf_counter()
    script = parse_script_file(path)
    try:
        theory = load_theory(script.theory_file)
    except InputError as exc:
        if any(d.span is None for d in exc.diagnostics):
            raise InputError([Diagnostic(d.severity, d.message, d.span or script.theory_span, d.hint) for d in exc.diagnostics]) from None
        raise
    task = script.task if script.task is not None else theory.task
    if task is None:
        raise InputError.at(script.theory_span, f"{script.theory_path} has no task", "add `task CALL` after the theory line")
    checker = Checker(script, theory, task, settings)
    theorems, errors = checker.check()
    # inconsistent assumptions make every theorem vacuous: the summary says so
    vacuity = theory_vacuity(theory, task, settings=settings) if theorems else None
    return CheckResult(path, theory.path, print_term(task), theorems, errors, dict(checker.definitions), time.perf_counter() - start,
                       warnings=checker.warnings_of(theorems), vacuity=vacuity, script=script)
