"""Reference semantics of LTL on lassos: the oracle every encoder is tested against.

A lasso ``Lasso(n, l)``, 0 ≤ l < n, is the ultimately periodic infinite word
whose positions are visited in the order

    0, 1, …, l, …, n−1, l, l+1, …, n−1, l, …

that is, position n−1 is followed by the loop start l.  Write

    succ(i)  = i + 1   for i < n−1,        succ(n−1) = l
    after(i) = i, succ(i), succ²(i), …     stopped before the first repetition

so ``after(i)`` lists every position the suffix from i ever visits, each once,
in the order of its first visit.  For a formula built from the connectives,
the temporal operators and opaque state-level *leaves* (anything else that has
no temporal operator inside, evaluated by a callback ``leaf(a, i)``):

    i ⊨ a          iff  leaf(a, i)                        a a leaf
    i ⊨ ¬φ         iff  i ⊭ φ                             (∧ ∨ ⇒ ⇔ pointwise)
    i ⊨ X φ        iff  succ(i) ⊨ φ
    i ⊨ F φ        iff  ∃ j ∈ after(i).  j ⊨ φ
    i ⊨ G φ        iff  ∀ j ∈ after(i).  j ⊨ φ
    i ⊨ φ U ψ      iff  ∃ m.  after(i)[m] ⊨ ψ  and  ∀ m′ < m.  after(i)[m′] ⊨ φ
    i ⊨ φ W ψ      iff  i ⊨ φ U ψ  or  i ⊨ G φ

This is the usual semantics on the infinite word, not an approximation: the
suffix of the word from i visits exactly the positions of ``after(i)``, so F
and G range over the right set; and a U-witness at step m of the infinite
suffix can be replaced by the first visit of the same position, which comes no
later and is preceded by a subset of the steps that preceded m.  (Equivalently:
U and F are the least, G and W the greatest solutions of the expansion laws
``φ U ψ ≡ ψ ∨ (φ ∧ X(φ U ψ))`` etc. on the finite graph of the lasso; the tests
check this evaluator against both that fixpoint reading and a textbook
evaluator over the steps of the infinite word.)

>>> from tr_proofs.lang.formula import Always, Eventually, Prop
>>> lasso = Lasso(3, 1)                      # 0 1 2 1 2 1 2 …
>>> p_at = (True, False, True)               # p holds at positions 0 and 2
>>> holds(Always(Eventually(Prop("p"))), lasso, lambda a, i: p_at[i])
True
>>> holds(Always(Prop("p")), lasso, lambda a, i: p_at[i], position=2)
False
>>> lasso.positions_after(0), lasso.positions_after(2)
((0, 1, 2), (2, 1))

Quantifiers whose body has a temporal operator are rejected (the caller
eliminates them first: quantified variables are rigid, DESIGN.md), and so is
``E |- P`` anywhere (it means G(E ⇒ P): expand it before evaluating).
"""

from __future__ import annotations

from typing import Callable

from ..diagnostics import TrProofsError
from ..lang.classcode import dataclass
from ..lang.formula import (
    QUANTIFIERS,
    Always,
    And,
    BoolConst,
    Entails,
    Eventually,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Unless,
    Until,
    is_temporal,
    subformulas,
)

__all__ = [
    "CONNECTIVES",
    "TEMPORAL",
    "LTLFormulaError",
    "Lasso",
    "evaluate",
    "holds",
    "is_leaf",
    "ltl_nodes",
    "positions_after",
]

#: Boolean connectives and constants: evaluated pointwise, never leaves.
CONNECTIVES = (BoolConst, Not, And, Or, Implies, Iff)
#: The temporal operators X G F U W.
TEMPORAL = (Next, Always, Eventually, Until, Unless)

LeafValue = Callable[[Formula, int], bool]


class LTLFormulaError(TrProofsError):
    """A formula outside the LTL fragment this layer evaluates or encodes."""

    def __init__(self, message: str, formula: Formula):
        self.formula = formula
        where = f"{formula.span}: " if getattr(formula, "span", None) is not None else ""
        super().__init__(where + message)


def is_leaf(f: Formula) -> bool:
    """A leaf is any formula that is neither a connective nor a temporal
    operator and has no temporal operator inside (``bel``, ``do``, ``active``,
    comparisons, props, quantified state formulas)."""
    return not isinstance(f, CONNECTIVES + TEMPORAL) and not is_temporal(f)


def ltl_nodes(formula: Formula) -> tuple[Formula, ...]:
    """The distinct nodes of ``formula`` down to its leaves, children before
    parents (equal subformulas, spans aside, appear once).  Raises
    :class:`LTLFormulaError` on ``E |- P`` and on quantifiers over temporal
    bodies."""
    if not isinstance(formula, Formula):
        raise TypeError(f"expected a Formula, found {type(formula).__name__}: {formula!r}")
    out: list[Formula] = []
    seen: set[Formula] = set()
    # Iterative post-order (conjunctions of many assumptions nest deeply).
    stack: list[tuple[Formula, bool]] = [(formula, False)]
    while stack:
        f, expanded = stack.pop()
        if f in seen:
            continue
        if expanded or not isinstance(f, CONNECTIVES + TEMPORAL):
            if not expanded:
                _check_leaf(f)
            seen.add(f)
            out.append(f)
            continue
        stack.append((f, True))
        for c in reversed(_ltl_children(f)):
            if not isinstance(c, Formula):
                raise TypeError(f"expected a Formula, found {type(c).__name__}: {c!r}")
            if c not in seen:
                stack.append((c, False))
    return tuple(out)


def _check_leaf(f: Formula) -> None:
    if isinstance(f, Entails):
        raise LTLFormulaError(
            "'E |- P' is an assertion, not an LTL formula here: expand it to G(E => P) first", f)
    if isinstance(f, QUANTIFIERS) and is_temporal(f):
        raise LTLFormulaError(
            "a quantifier with a temporal operator inside must be eliminated before "
            "LTL evaluation or encoding (quantified variables are rigid: instantiate "
            "or apply the one-point rule first)", f)
    for g in subformulas(f):
        if not isinstance(g, Formula):
            raise TypeError(f"expected a Formula, found {type(g).__name__}: {g!r}")
        if isinstance(g, Entails):
            raise LTLFormulaError("'E |- P' may not occur inside a state formula", g)
    if is_temporal(f):
        raise LTLFormulaError(f"{type(f).__name__} with a temporal operator inside is not an LTL node", f)


def _ltl_children(f: Formula) -> tuple[Formula, ...]:
    if isinstance(f, (Not, Next, Always, Eventually)):
        return (f.arg,)
    if isinstance(f, (And, Or, Implies, Iff, Until, Unless)):
        return (f.left, f.right)
    return ()


@dataclass(frozen=True)
class Lasso:
    """Positions 0..length−1; position length−1 is followed by ``loop_start``."""

    length: int
    loop_start: int

    def __post_init__(self) -> None:
        for name in ("length", "loop_start"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool):
                raise ValueError(f"Lasso {name} must be an int, found {v!r}")
        if self.length < 1:
            raise ValueError(f"a lasso has at least one position, found length {self.length}")
        if not 0 <= self.loop_start < self.length:
            raise ValueError(
                f"loop start {self.loop_start} is not a position of a lasso of length {self.length}")

    @property
    def loop(self) -> range:
        """The positions on the loop, l..n−1."""
        return range(self.loop_start, self.length)

    def successor(self, i: int) -> int:
        """succ(i): i+1, except that the last position is followed by the loop start."""
        self._check_position(i)
        return i + 1 if i + 1 < self.length else self.loop_start

    def positions_after(self, i: int) -> tuple[int, ...]:
        """after(i): the positions the suffix from i visits, each once, in the
        order of first visit (i..n−1, then l..i−1 when i is on the loop)."""
        self._check_position(i)
        first = tuple(range(i, self.length))
        if i > self.loop_start:
            return first + tuple(range(self.loop_start, i))
        return first

    def stretched(self, factor: int) -> "Lasso":
        """Each position split into ``factor`` consecutive ones, the loop going
        back to the first of them: the environment sequence ε0 ε′0 ε1 ε′1 … of
        a lasso of TeleoR states is ``states.stretched(2)``."""
        if not isinstance(factor, int) or isinstance(factor, bool) or factor < 1:
            raise ValueError(f"stretch factor must be a positive int, found {factor!r}")
        return Lasso(self.length * factor, self.loop_start * factor)

    def _check_position(self, i: int) -> None:
        if not isinstance(i, int) or isinstance(i, bool) or not 0 <= i < self.length:
            raise ValueError(f"{i!r} is not a position of {self}")


def positions_after(lasso: Lasso, i: int) -> tuple[int, ...]:
    """Module-level spelling of :meth:`Lasso.positions_after`."""
    return lasso.positions_after(i)


def evaluate(formula: Formula, lasso: Lasso, leaf: LeafValue) -> dict[Formula, tuple[bool, ...]]:
    """The truth value of every node of ``formula`` (see :func:`ltl_nodes`) at
    every position of ``lasso``; ``leaf(a, i)`` is called once per distinct
    leaf a and position i and must return a ``bool``."""
    if not isinstance(lasso, Lasso):
        raise TypeError(f"expected a Lasso, found {type(lasso).__name__}")
    n = lasso.length
    succ = tuple(lasso.successor(i) for i in range(n))
    after = tuple(lasso.positions_after(i) for i in range(n))
    table: dict[Formula, tuple[bool, ...]] = {}

    for node in ltl_nodes(formula):
        if isinstance(node, BoolConst):
            vals = (bool(node.value),) * n
        elif isinstance(node, Not):
            vals = tuple(not v for v in table[node.arg])
        elif isinstance(node, And):
            vals = tuple(a and b for a, b in zip(table[node.left], table[node.right]))
        elif isinstance(node, Or):
            vals = tuple(a or b for a, b in zip(table[node.left], table[node.right]))
        elif isinstance(node, Implies):
            vals = tuple((not a) or b for a, b in zip(table[node.left], table[node.right]))
        elif isinstance(node, Iff):
            vals = tuple(a == b for a, b in zip(table[node.left], table[node.right]))
        elif isinstance(node, Next):
            a = table[node.arg]
            vals = tuple(a[succ[i]] for i in range(n))
        elif isinstance(node, Eventually):
            a = table[node.arg]
            vals = tuple(any(a[j] for j in after[i]) for i in range(n))
        elif isinstance(node, Always):
            a = table[node.arg]
            vals = tuple(all(a[j] for j in after[i]) for i in range(n))
        elif isinstance(node, (Until, Unless)):
            a, b = table[node.left], table[node.right]
            # Walk the first visits: ψ ends it true, ¬φ ends it false; running
            # out of positions means φ ∧ ¬ψ forever: U false, W true (G φ).
            exhausted = isinstance(node, Unless)
            vals = tuple(_until_walk(a, b, after[i], exhausted) for i in range(n))
        else:
            vals = tuple(_leaf_value(leaf, node, i) for i in range(n))
        table[node] = vals
    return table


def _until_walk(a: tuple[bool, ...], b: tuple[bool, ...], path: tuple[int, ...], exhausted: bool) -> bool:
    for j in path:
        if b[j]:
            return True
        if not a[j]:
            return False
    return exhausted


def _leaf_value(leaf: LeafValue, node: Formula, i: int) -> bool:
    v = leaf(node, i)
    if not isinstance(v, bool):
        raise TypeError(
            f"leaf callback returned {type(v).__name__} {v!r} for {node!r} at position {i}; "
            "expected a bool")
    return v


def holds(formula: Formula, lasso: Lasso, leaf: LeafValue, position: int = 0) -> bool:
    """position ⊨ formula on the infinite word of ``lasso`` (module docstring)."""
    if not isinstance(position, int) or isinstance(position, bool) or not 0 <= position < lasso.length:
        raise ValueError(f"{position!r} is not a position of {lasso}")
    return evaluate(formula, lasso, leaf)[formula][position]
