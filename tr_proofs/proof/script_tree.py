"""Proof scripts' syntax trees (``.trp``): the classes :mod:`.script`
parses a script into.

Kept apart from the parser (:mod:`.script_syntax`) so that a script whose
tree is read back from the cache of parsed files
(:mod:`tr_proofs.syntax.astcache`) needs neither lark nor the grammar.
"""

from __future__ import annotations

import os
from dataclasses import field
from typing import Optional, Union

from ..diagnostics import Source, Span
from ..lang import ast as A
from ..lang import formula as L
from ..lang.classcode import dataclass


@dataclass(frozen=True)
class PosSpec:
    """A position as written: ``i``, ``i+1``, ``0``, ``e(i)``, ``e'(i+1)``."""

    env: Optional[str]  # None (a state), "pre" (ε) or "post" (ε′)
    index: Optional[str]
    offset: int
    span: Optional[Span] = field(default=None, compare=False)

    def __str__(self) -> str:
        base = self.index if self.index is not None else str(self.offset)
        if self.index is not None and self.offset:
            base += f"+{self.offset}"
        if self.env is None:
            return base
        return ("e'" if self.env == "post" else "e") + f"({base})"


@dataclass(frozen=True)
class FactSpec:
    formula: L.Formula
    positions: tuple[PosSpec, ...]
    span: Optional[Span] = field(default=None, compare=False)


@dataclass(frozen=True)
class Justification:
    kind: str  # "by" | "from" | "auto"
    labels: tuple[str, ...] = ()
    names: tuple[str, ...] = ()
    span: Optional[Span] = field(default=None, compare=False)


@dataclass(frozen=True)
class RankedItem:
    """A mode or a measure item of ``ranked progress``: FORMULA, or ``for V:
    TYPE. FORMULA`` (one formula per value of TYPE); a mode may name the
    theorem that proves its progress (``from NAME``)."""

    formula: L.Formula
    binder: Optional[tuple[str, str]] = None  # (V, TYPE)
    theorem: Optional[str] = None
    span: Optional[Span] = field(default=None, compare=False)


@dataclass(frozen=True)
class Step:
    kind: str  # fix assume have show cases case obtain induction contradiction sorry auto ranked
    span: Optional[Span]
    name: Optional[str] = None  # fix: index; assume/have/case: hypothesis; obtain: index
    fact: Optional[FactSpec] = None
    justification: Optional[Justification] = None
    block: Optional[tuple["Step", ...]] = None
    block_end: Optional[Span] = None
    formula: Optional[L.Formula] = None  # cases
    position: Optional[PosSpec] = None  # cases
    names: tuple[str, ...] = ()  # obtain: (hypothesis, from); contradiction: the two facts
    modes: tuple[RankedItem, ...] = ()  # ranked: the modes, in rank order
    measure: tuple[RankedItem, ...] = ()  # ranked: the measure's items


@dataclass(frozen=True)
class Definition:
    name: str
    formula: L.Formula
    span: Optional[Span]


@dataclass(frozen=True)
class TheoremSpec:
    kind: str
    name: str
    statement: L.Formula
    steps: tuple[Step, ...]
    span: Optional[Span]
    end: Optional[Span]


@dataclass(frozen=True)
class ScriptImport:
    """``import "other.trp"``: the path as written, relative to the script."""

    path: str
    span: Optional[Span]


@dataclass(frozen=True)
class ProofScript:
    path: str
    theory_path: str  # as written
    theory_span: Optional[Span]
    task: Optional[A.Term]
    items: tuple[Union[Definition, TheoremSpec], ...]
    source: Source
    imports: tuple[ScriptImport, ...] = ()

    def import_file(self, imp: ScriptImport) -> str:
        return os.path.normpath(os.path.join(os.path.dirname(self.path), imp.path))

    @property
    def theory_file(self) -> str:
        return os.path.normpath(os.path.join(os.path.dirname(self.path), self.theory_path))


#: the most digits of a state number or offset in a proof position
MAX_POSITION_DIGITS = 18
