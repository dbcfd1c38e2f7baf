"""The belief store β: ground, well-typed percept facts in arrival order, the
program's fixed knowledge, and the ``do`` facts.

DESIGN.md (Semantics, belief store): β is a finite set of ground percept facts
plus the program's ``rel``/``fun`` rules and facts plus ``do`` facts.  The rules
stay in the :class:`~tr_proofs.program.model.Program`; this class holds the facts
that change from one step to the next.  Facts keep the order in which they
arrived: that is the order in which the solver tries them, so it decides the
*first inferable instance* of a guard.  A fact that arrives twice is kept once,
at its first position (β is a set).

Every percept fact is checked when the store is built: its name must be a
declared percept, with the declared number of arguments, ground, and each
argument of its declared type (an open enumeration also accepts atoms it does
not name).  A fact that fails is an :class:`~tr_proofs.diagnostics.InputError`
that names it.
"""

from __future__ import annotations

from typing import Iterable, Optional

from ..diagnostics import Diagnostic, InputError
from ..lang import ast as A
from ..program.model import Program
from ..lang.printer import print_term
from .terms import is_ground, term_key
from .types import value_has_type


class BeliefStore:
    """``BeliefStore(program, percepts, do_facts=())``.

    >>> from tr_proofs.syntax.parser import parse_program, parse_term
    >>> from tr_proofs.program.model import build_program
    >>> from tr_proofs.diagnostics import DiagnosticSink
    >>> prog = build_program([parse_program("def d ::= near | far\\npercept see(d)")], DiagnosticSink())
    >>> store = BeliefStore(prog, [parse_term("see(far)"), parse_term("see(near)")])
    >>> [print_term(f) for f in store.facts("see", 1)]
    ['see(far)', 'see(near)']
    """

    def __init__(self, program: Program, percepts: Iterable[A.Term], do_facts: Iterable[A.Term] = ()):
        self.program = program
        facts: list[A.Term] = []
        seen: set = set()
        problems: list[Diagnostic] = []
        for fact in percepts:
            checked, problem = check_percept_fact(program, fact)
            if problem is not None:
                problems.append(problem)
                continue
            key = term_key(checked)
            if key not in seen:
                seen.add(key)
                facts.append(checked)
        if problems:
            raise InputError(problems)
        self._facts = tuple(facts)
        self._index: dict[tuple[str, int], list[A.Term]] = {}
        for fact in self._facts:
            self._index.setdefault(_key(fact), []).append(fact)
        self._do = frozenset(do_facts)
        self._do_keys = frozenset(term_key(t) for t in self._do)

    # ---- percepts
    @property
    def percepts(self) -> tuple[A.Term, ...]:
        """The percept facts in arrival order."""
        return self._facts

    def facts(self, name: str, arity: int) -> tuple[A.Term, ...]:
        """The facts of percept ``name/arity`` in arrival order."""
        return tuple(self._index.get((name, arity), ()))

    def has_fact(self, fact: A.Term) -> bool:
        key = term_key(fact)
        return any(term_key(f) == key for f in self._index.get(_key(fact), ()))

    # ---- do facts
    @property
    def do_facts(self) -> frozenset[A.Term]:
        return self._do

    def does(self, action: A.Term) -> bool:
        """Whether ``do action`` holds, numbers compared by value."""
        return term_key(action) in self._do_keys

    def with_do(self, do_facts: Iterable[A.Term]) -> "BeliefStore":
        """The same percepts with these ``do`` facts (the closed world: only these)."""
        new = object.__new__(BeliefStore)
        new.program = self.program
        new._facts = self._facts
        new._index = self._index
        new._do = frozenset(do_facts)
        new._do_keys = frozenset(term_key(t) for t in new._do)
        return new

    # ---- display
    def show(self) -> str:
        """One line per fact, for error messages."""
        lines = [print_term(f) for f in self._facts] or ["(no percept facts)"]
        if self._do:
            lines += ["do " + s for s in sorted(print_term(t) for t in self._do)]
        return "\n".join(lines)

    def __str__(self) -> str:
        return "[" + ", ".join(print_term(f) for f in self._facts) + "]"

    def __repr__(self) -> str:
        return f"BeliefStore({self})"

    def __len__(self) -> int:
        return len(self._facts)


def _key(fact: A.Term) -> tuple[str, int]:
    return A.call_key(fact)


def check_percept_fact(program: Program, fact: A.Term) -> tuple[A.Term, Optional[Diagnostic]]:
    """``(fact, None)`` for a good percept fact (a bare atom ``p`` of a
    zero-argument percept becomes ``p()``), or ``(fact, diagnostic)``."""
    span = fact.span
    if not isinstance(fact, (A.Compound, A.Atom)):
        return fact, Diagnostic("error", f"{_show(fact)} is not a percept fact", span, "a percept fact is written like see(bottle, near, centre)")
    name, arity = A.call_key(fact)
    info = program.percepts.get(name)
    if info is None:
        kind = program.kind_of(name)
        hint = None
        if kind is not None:
            hint = f"{name} is a {kind} of the program; only declared percepts come from the sensors"
        elif program.percepts:
            hint = "the declared percepts are " + ", ".join(f"{p}/{i.arity}" for p, i in program.percepts.items())
        return fact, Diagnostic("error", f"{_show(fact)}: {name} is not a declared percept", span, hint)
    if info.arity != arity:
        return fact, Diagnostic(
            "error", f"{_show(fact)}: percept {name} takes {info.arity} argument{'s' if info.arity != 1 else ''}, not {arity}", span
        )
    if not is_ground(fact):
        return fact, Diagnostic("error", f"{_show(fact)} is not ground: a percept fact has no variables", span)
    if isinstance(fact, A.Atom):
        fact = A.Compound(name, (), span=span)
    for arg, param in zip(fact.args, info.sig.params):
        problem = value_has_type(program, arg, param.base_type)
        if problem:
            return fact, Diagnostic("error", f"{_show(fact)}: {problem}", arg.span or span)
    return fact, None


def _show(t: A.Term) -> str:
    try:
        return print_term(t)
    except TypeError:
        return repr(t)
