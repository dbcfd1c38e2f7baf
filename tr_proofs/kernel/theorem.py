"""Theorems: the only objects that say "proved".

A :class:`Theorem` states ``T, C ⊢ φ``: on every consistent TeleoR trace of
theory T running task C, the LTL formula φ holds at position 0 (or, with
``exists``, on some consistent trace: a witness) (``Γ ⊢_i φ``
judgements of proof scripts add hypotheses and an index, see
:mod:`tr_proofs.kernel.rules`).  It records the rule that made it, its
premises, the labels of the assumptions it rests on, the Z3 checks behind it
and where in a script it was stated.

Only code in :mod:`tr_proofs.kernel` can create one: the constructor demands
a token that the kernel's rules hold, and checks raise (never ``assert``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

from ..diagnostics import SoundnessError, Span
from ..lang import formula as L
from ..lang.printer import print_formula
from .sequent import Sequent
from .theory import Context, KernelTheory  # noqa: F401 (Context: what a theorem is about)

_KERNEL = object()  # held by the kernel's rules only


@dataclass(frozen=True)
class Check:
    """One Z3 query behind a theorem: what it established, its labels, time."""

    description: str
    labels: tuple[str, ...]
    seconds: float


class Theorem:
    __slots__ = ("origin", "sequent", "rule", "premises", "labels", "checks", "span", "exists", "admitted", "note")

    def __init__(self, token, origin: KernelTheory, formula: Optional[L.Formula] = None, *, rule: str,
                 sequent: Optional[Sequent] = None,
                 premises: tuple["Theorem", ...] = (), labels: tuple[str, ...] = (),
                 checks: tuple[Check, ...] = (), span: Optional[Span] = None,
                 exists: bool = False, admitted: bool = False, note: str = ""):
        if token is not _KERNEL:
            raise SoundnessError("theorems are created by the kernel's rules only")
        if not isinstance(origin, KernelTheory):
            raise SoundnessError(f"a theorem is about a KernelTheory, not {type(origin).__name__}")
        if (formula is None) == (sequent is None):
            raise SoundnessError("a theorem states either a closed formula or a sequent")
        if sequent is None:
            sequent = Sequent.closed(formula)
        for p in premises:
            if not isinstance(p, Theorem):
                raise SoundnessError(f"premise {p!r} is not a theorem")
            if p.origin is not origin:
                raise SoundnessError("a premise is about another theory or task (another KernelTheory)")
            if p.exists and not exists:
                raise SoundnessError("a claim about every trace cannot rest on a witness for one trace")
        self.origin = origin
        self.sequent = sequent
        self.rule = rule
        self.premises = premises
        self.labels = _union(labels, *[p.labels for p in premises])
        self.checks = checks
        self.span = span
        self.exists = exists  # ∃τ. τ ⊨ φ (a witness) rather than ∀τ
        self.admitted = admitted or any(p.admitted for p in premises)  # rests on a sorry
        self.note = note

    def __setattr__(self, name, value):
        if hasattr(self, "note") and name in Theorem.__slots__:
            raise SoundnessError("theorems are immutable")
        object.__setattr__(self, name, value)

    @property
    def context(self) -> Context:
        """The theory, task and encoding version the theorem is about."""
        return self.origin.context

    @property
    def formula(self) -> L.Formula:
        """The formula of the goal (for a closed theorem, what it states)."""
        return self.sequent.goal.formula

    @property
    def hypotheses(self) -> tuple:
        return self.sequent.hyps

    @property
    def closed(self) -> bool:
        return self.sequent.is_closed

    def __repr__(self) -> str:
        return f"Theorem({self.context.task} ⊢ {print_formula(self.formula)} at {self.sequent.goal.pos} by {self.rule})"


def _union(*groups: tuple[str, ...]) -> tuple[str, ...]:
    out: list[str] = []
    for g in groups:
        for x in g:
            if x not in out:
                out.append(x)
    return tuple(out)
