"""Judgements of proof scripts: positions, facts and sequents.

A *position* names a point of one of the two sequences of a TeleoR trace:

* state positions ``i + c`` (state τ_{i+c} = (ε, β, ε′)), or absolute ``c``;
* environment positions ``ε(i + c)`` and ``ε′(i + c)``, which are positions
  2(i+c) and 2(i+c)+1 of π_e(τ) = ε_0 ε′_0 ε_1 ε′_1 …

where i is an *index variable*: an arbitrary natural number, possibly with a
lower bound ``i ≥ j + d`` recorded in the sequent.

A *fact* is a formula at a position, ``φ @ p``: on the state sequence from
state p (for state positions), or on the environment sequence from p (for
environment positions, where the formula may mention only the environment).
An *alternative* (:class:`OrFact`) holds when one of its facts does; it is what
eliminating F over the environment sequence gives (the hit is at some ε_j or ε′_j).

A *sequent* ``x̄ ≥ b̄; Γ ⊢ f`` says: for every consistent trace of the theory and
task, and every value of the index variables x̄ meeting their bounds, if every
hypothesis in Γ holds then f holds.  A closed theorem ``T, C ⊢ φ`` is the
sequent with no index, no hypothesis and φ at state 0.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Union

from ..diagnostics import RuleError, SoundnessError
from ..lang import formula as L
from ..lang.printer import print_formula

STATE, ENV = "state", "env"


@dataclass(frozen=True)
class Pos:
    seq: str  # "state" | "env"
    index: Optional[str]  # None: absolute
    offset: int = 0
    half: int = 0  # env only: 0 = ε, 1 = ε′

    def __post_init__(self):
        if self.seq not in (STATE, ENV):
            raise SoundnessError(f"unknown sequence {self.seq!r}")
        if self.offset < 0 or self.half not in (0, 1) or (self.seq == STATE and self.half):
            raise SoundnessError(f"malformed position {self!r}")

    @staticmethod
    def zero(seq: str = STATE) -> "Pos":
        return Pos(seq, None, 0, 0)

    @property
    def state_offset(self) -> int:
        return self.offset

    def env_value(self) -> int:
        """The position in π_e relative to the index: 2·offset + half."""
        return 2 * self.offset + self.half

    def succ(self) -> "Pos":
        """The next position of the same sequence."""
        if self.seq == STATE:
            return Pos(STATE, self.index, self.offset + 1)
        if self.half == 0:
            return Pos(ENV, self.index, self.offset, 1)
        return Pos(ENV, self.index, self.offset + 1, 0)

    def __str__(self) -> str:
        base = self.index if self.index is not None else ""
        if self.index is not None and self.offset:
            base += f"+{self.offset}"
        elif self.index is None:
            base = str(self.offset)
        if self.seq == STATE:
            return base
        return ("e'" if self.half else "e") + f"({base})"

    def paper(self) -> str:
        """ε_i, ε′_{i+1}, i+1 in the paper's notation (subscripts as _)."""
        base = str(self) if self.seq == STATE else (self.index or "") + (f"+{self.offset}" if self.index and self.offset else "")
        if self.seq == ENV and self.index is None:
            base = str(self.offset)
        if self.seq == STATE:
            return base
        sub = base if len(base) == 1 else "{" + base + "}"
        return ("ε′_" if self.half else "ε_") + sub

    def indices(self) -> set[str]:
        return {self.index} if self.index is not None else set()


@dataclass(frozen=True)
class Fact:
    formula: L.Formula
    pos: Pos

    def indices(self) -> set[str]:
        return self.pos.indices()

    def __str__(self) -> str:
        return f"{print_formula(self.formula)} at {self.pos}"


@dataclass(frozen=True)
class OrFact:
    """One of the facts holds (the same sequence for all)."""

    facts: tuple[Fact, ...]

    def indices(self) -> set[str]:
        out: set[str] = set()
        for f in self.facts:
            out |= f.indices()
        return out

    def __str__(self) -> str:
        return " | ".join(str(f) for f in self.facts)


AnyFact = Union[Fact, OrFact]


@dataclass(frozen=True)
class Index:
    """An index variable and its lower bound (``name ≥ bound``; None: ≥ 0)."""

    name: str
    bound: Optional[Pos] = None  # a state position


@dataclass(frozen=True)
class Sequent:
    indices: tuple[Index, ...] = ()
    hyps: tuple[tuple[str, AnyFact], ...] = ()
    goal: Fact = field(default_factory=lambda: Fact(L.BoolConst(True), Pos.zero()))

    @staticmethod
    def closed(formula: L.Formula) -> "Sequent":
        return Sequent((), (), Fact(formula, Pos.zero()))

    @property
    def is_closed(self) -> bool:
        return not self.indices and not self.hyps and self.goal.pos == Pos.zero()

    def index_names(self) -> set[str]:
        return {x.name for x in self.indices}

    def hyp(self, name: str) -> Optional[AnyFact]:
        for n, f in self.hyps:
            if n == name:
                return f
        return None

    def with_goal(self, goal: Fact) -> "Sequent":
        return Sequent(self.indices, self.hyps, goal)

    def with_index(self, ix: Index) -> "Sequent":
        if ix.name in self.index_names():
            raise RuleError("fresh index", f"index {ix.name} is already in use")
        return Sequent(self.indices + (ix,), self.hyps, self.goal)

    def with_hyp(self, name: str, fact: AnyFact) -> "Sequent":
        return Sequent(self.indices, self.hyps + ((name, fact),), self.goal)

    def context_leq(self, other: "Sequent") -> bool:
        """Is every index and hypothesis of self also in other (weakening)?"""
        return set(self.indices) <= set(other.indices) and {f for _, f in self.hyps} <= {f for _, f in other.hyps}

    def mentioned_indices(self) -> set[str]:
        out = set(self.goal.indices())
        for _, f in self.hyps:
            out |= f.indices()
        for ix in self.indices:
            if ix.bound is not None:
                out |= ix.bound.indices()
        return out


# ---------------------------------------------------------------- ordering


def lower_bound(seq: Sequent, index: str) -> tuple[Optional[str], int]:
    """The recorded bound of an index, as (other index or None, offset)."""
    for ix in seq.indices:
        if ix.name == index:
            if ix.bound is None:
                return (None, 0)
            return (ix.bound.index, ix.bound.offset)
    raise SoundnessError(f"unknown index {index}")


def state_geq(seq: Sequent, q: Pos, p: Pos) -> bool:
    """Is state offset of q ≥ that of p for every value of the indices?"""
    # walk q's index down its chain of lower bounds, accumulating offsets
    index, total = q.index, q.offset
    seen: set[str] = set()
    while True:
        if index == p.index:
            return total >= p.offset
        if index is None:
            # q is at least `total` absolutely; p needs an absolute bound
            return p.index is None and total >= p.offset
        if index in seen:
            raise SoundnessError("cyclic index bounds")
        seen.add(index)
        nxt, off = lower_bound(seq, index)
        index, total = nxt, total + off


def geq(seq: Sequent, q: Pos, p: Pos) -> bool:
    """q ≥ p in the same sequence, for every admissible value of the indices."""
    if q.seq != p.seq:
        return False
    if q.seq == STATE:
        return state_geq(seq, q, p)
    # env: compare 2·(state offset) + half along the same chain
    index, total = q.index, q.env_value()
    seen: set[str] = set()
    while True:
        if index == p.index:
            return total >= p.env_value()
        if index is None:
            return p.index is None and total >= p.env_value()
        if index in seen:
            raise SoundnessError("cyclic index bounds")
        seen.add(index)
        nxt, off = lower_bound(seq, index)
        index, total = nxt, total + 2 * off


# --------------------------------------------------------- well-formedness


def check_fact(fact: AnyFact) -> None:
    """A fact at an environment position may mention only the environment."""
    if isinstance(fact, OrFact):
        if not fact.facts:
            raise RuleError("well-formed fact", "an empty alternative")
        for f in fact.facts:
            check_fact(f)
        return
    if fact.pos.seq == ENV:
        for g in L.subformulas(fact.formula):
            if isinstance(g, (L.Bel, L.Do, L.Active)):
                raise RuleError("well-formed fact", f"{fact}: an environment position holds an environment formula only")
            if isinstance(g, L.Prop) and g.primed:
                raise RuleError("well-formed fact", f"{fact}: no primes at an environment position")
            if isinstance(g, L.Compare):
                for t in (g.left, g.right):
                    if _primed(t):
                        raise RuleError("well-formed fact", f"{fact}: no primes at an environment position")


def _primed(t) -> bool:
    if isinstance(t, L.EnvRef):
        return t.primed
    for attr in ("left", "right", "arg"):
        sub = getattr(t, attr, None)
        if sub is not None and _primed(sub):
            return True
    return False
