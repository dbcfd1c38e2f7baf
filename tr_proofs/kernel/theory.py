"""What the kernel proves things about: a :class:`KernelTheory`.

A kernel theory is one theory and one task, loaded by the kernel, together
with what the kernel derives from them itself: the :class:`Context` that its
theorems carry (a fingerprint of every source file, the task and the encoding
version) and the Z3 encoding its rules decide queries in.  Both are built here
from the same theory, so no caller can pair the context of one theory with the
encoding of another; every rule takes a kernel theory instead of a context, an
encoding and a theory, and a premise must come from the same kernel theory as
the rule's conclusion (:class:`~tr_proofs.kernel.theorem.Theorem` checks it).

The encoding is built on first use (building it may raise the
``UnsupportedError`` of a construct it cannot encode, as often as it is asked
for), from the theory's own formulas and those the caller names with
:meth:`KernelTheory.encode`: more formulas give an encoding of the same traces
(their constants join the open enumerations, their ``bel`` queries are
surveyed), so theorems made before and after belong to the one kernel theory.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import Iterable, Optional

from ..diagnostics import SoundnessError, UnsupportedError
from ..encode.state import TheoryEncoding
from ..lang import ast as A
from ..lang.printer import print_term
from ..lang import formula as L
_LOADER = object()  # held by KernelTheory.load only


@dataclass(frozen=True)
class Context:
    """What a theorem is about: a theory (by fingerprint), a task, and the
    encoding version (so that a cached verdict of an older encoding is never
    reused).  Built by :class:`KernelTheory` only."""

    theory_path: str
    fingerprint: str
    task: str


class KernelTheory:
    __slots__ = ("theory", "task", "context", "_formulas", "_encoding", "_problem", "_sealed")

    def __init__(self, token, theory, task: A.Term, formulas: tuple[L.Formula, ...]):
        if token is not _LOADER:
            raise SoundnessError("a kernel theory is loaded by KernelTheory.load only")
        self.theory = theory
        self.task = task
        self.context = _context_of(theory, task, TheoryEncoding.VERSION)
        self._formulas = formulas
        self._encoding = None
        self._problem: Optional[UnsupportedError] = None
        self._sealed = True

    def __setattr__(self, name, value):
        if getattr(self, "_sealed", False) and name in ("theory", "task", "context", "_sealed"):
            raise SoundnessError("a kernel theory's theory, task and context are fixed")
        object.__setattr__(self, name, value)

    @staticmethod
    def load(theory, task: Optional[A.Term] = None, *, formulas: Iterable[L.Formula] = ()) -> "KernelTheory":
        """The kernel theory of ``theory`` running ``task`` (the theory's own
        task when None), encoding also ``formulas``.  Without any task the
        encoding's located error is raised here."""
        formulas = tuple(formulas)
        if task is None:
            task = theory.task
        if task is None:
            TheoryEncoding(theory, None, formulas=list(formulas))  # raises: a theory without a task
            raise SoundnessError("the encoding accepted a theory without a task")
        return KernelTheory(_LOADER, theory, task, formulas)

    def encode(self, formulas: Iterable[L.Formula]) -> "KernelTheory":
        """Encode ``formulas`` too (the same list, in its order, as before is a
        no-op; another list rebuilds the encoding from the same theory)."""
        formulas = tuple(formulas)
        if formulas != self._formulas:
            self._formulas = formulas
            self._encoding = None
            self._problem = None
        return self

    @property
    def formulas(self) -> tuple[L.Formula, ...]:
        """The formulas encoded besides the theory's own (:meth:`encode`)."""
        return self._formulas

    def encoding(self):
        """The encoding of this theory and task; raises the UnsupportedError
        that keeps it from being built."""
        if self._encoding is None and self._problem is None:
            try:
                self._encoding = TheoryEncoding(self.theory, self.task, formulas=list(self._formulas))
            except UnsupportedError as exc:
                self._problem = exc
        if self._problem is not None:
            raise self._problem
        return self._encoding

    def __repr__(self) -> str:
        return f"KernelTheory({self.context.theory_path}, task {self.context.task})"


def kernel_theory(kt) -> "KernelTheory":
    """``kt``, checked to be a kernel theory (a rule given anything else, such
    as a bare context or encoding, is called wrongly)."""
    if not isinstance(kt, KernelTheory):
        raise SoundnessError(f"a kernel rule takes a KernelTheory, not {type(kt).__name__}")
    return kt


def _context_of(theory, task: A.Term, encoding_version: str) -> Context:
    h = hashlib.sha256()
    for module in theory.modules:
        src = module.span.source.text if module.span is not None else ""
        h.update(module.path.encode())
        h.update(b"\0")
        h.update(src.encode())
        h.update(b"\0")
    h.update(print_term(task).encode())
    h.update(encoding_version.encode())
    return Context(theory.path, h.hexdigest()[:16], print_term(task))
