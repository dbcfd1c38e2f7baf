"""Liveness to safety: the fair product of a theory and a negated property,
and its Biere–Artho–Schuppan reduction to a safety question (trusted).

The kernel's rule *fair-cycle freedom* (:mod:`tr_proofs.kernel.liveness`)
rests on this module meaning exactly what it says; it is part of the trusted
base, like :mod:`tr_proofs.encode.bmc`.

**The product.**  A TeleoR state i is the encoder's symbolic state
(:meth:`~tr_proofs.encode.bmc.TraceEncoder.add_state`: the Action formula,
the sensor and action assertions, the frame, the one-state system
assumptions), linked to state i+1 by ``add_transition`` (the window system
assumptions, the history of commit_while and or_while), state 0 by
``add_init``.  Every other assumption, and the negation of the property, is
an LTL formula φ (rigid quantifiers eliminated as the lasso search does,
:meth:`TraceEncoder.positive`), put in negation normal form and read by a
symbolic tableau: a Boolean t(ψ, p) for every temporal subformula ψ of φ and
every position p (a state; for a physics assumption, an environment position,
two per state: ε_i is 2i, ε′_i is 2i+1), with, for the value v(ψ, p) of a
subformula (a leaf: its encoding at p; ∧, ∨: of the values; temporal: t)::

    t(X a, p)   ⇒ v(a, p+1)
    t(G a, p)   ⇒ v(a, p) ∧ t(G a, p+1)
    t(F a, p)   ⇒ v(a, p) ∨ t(F a, p+1)                 fair: ¬t(F a, p) ∨ v(a, p)
    t(a U b, p) ⇒ v(b, p) ∨ (v(a, p) ∧ t(a U b, p+1))   fair: ¬t(a U b, p) ∨ v(b, p)
    t(a W b, p) ⇒ v(b, p) ∨ (v(a, p) ∧ t(a W b, p+1))

and v(φ, 0) at the start.  A run of the product is fair when each fairness
condition holds at infinitely many states.  Then (by induction on ψ, using
fairness for F and U) a fair run whose t's meet these constraints satisfies
each φ, and conversely a trace satisfying φ gives a fair run with
t(ψ, p) = "ψ holds at p".  So: the consistent traces of the theory violating
the property are exactly the projections of the fair runs of the product.
The physics assumptions' eventualities (their F, and the F of W ⇒ F) are
fairness conditions here, as are those of the system assumptions and of
the negated property.

**As a transition system.**  The state vector is every constant of one
state's constraints whose name ends in the state's index (``@i``,
``@e i``); constants without an index (a rigid ∃ of a negated property, the
choice to save below) are chosen afresh at each step, which admits more runs
and so keeps a proof sound.  So is a constant that no step reads from its
current state (a percept or do fact, a call's depth in the chain, which only
its own state's constraints mention, however the next state depends on the
current one through the others): it is left out of the vector
(:attr:`Reduction.local`), which keeps the vector to what links two states.  ``init`` is the constraints of state 0 and the
starts v(φ, 0); ``step`` relates state 1 to state 2: the transition, the
constraints of state 2, and the tableau constraints of the positions of state
1 (each reads its position and the next).

**The reduction** (Biere, Artho, Schuppan, "Liveness checking as safety
checking", FMICS 2002): a copy c of the state vector, a flag ``saved`` and a
flag ``seen_j`` per fairness condition f_j.  At any step the run may save its
current state (once); afterwards seen_j records that f_j held at a state
since the saved one, inclusive.  ``bad`` = saved ∧ state = c ∧ ⋀ seen_j: the
run is back at the saved state with every fairness condition met on the way,
that is, a fair lasso.  When the state vector ranges over a finite set, every
fair run has such a lasso (some state repeats with every condition met in
between), so a ``bad`` state is reachable iff a fair run exists; with an
infinite sort in the vector that is not so, and :attr:`Reduction.infinite`
names the constants that keep the rule from applying.  An Int constant of
the vector (a block's position, an ``int`` range's value) is finite when
every state of the product bounds it: :attr:`Reduction.integers` lists them,
and the kernel proves a bound on each in the first state and in the state a
step reaches before it applies the rule.
"""

from __future__ import annotations

import re
from dataclasses import field
from typing import Callable, Optional

import z3

from ..diagnostics import InternalError
from ..lang import formula as L
from ..lang.classcode import dataclass
from ..solver import SolverQuery, free_constants
from .bmc import TraceEncoder
from .state import TheoryEncoding
from .symbolic import conj, disj, neg

_INDEXED = re.compile(r"^(.*)@(e?)(\d+)$")

# negation normal form: (op, children...) with op one of
#   "leaf" (formula, positive), "true", "false", "and", "or", "X", "G", "F", "U", "W"
Node = tuple


def nnf(f: L.Formula, positive: bool = True) -> Node:
    """``f`` (or ¬f when not ``positive``) in negation normal form; a
    temporal-free subformula is one leaf."""
    if not L.is_temporal(f):
        return ("leaf", f, positive)
    if isinstance(f, L.Not):
        return nnf(f.arg, not positive)
    if isinstance(f, (L.And, L.Or)):
        op = ("and" if isinstance(f, L.And) else "or") if positive else ("or" if isinstance(f, L.And) else "and")
        return (op, nnf(f.left, positive), nnf(f.right, positive))
    if isinstance(f, L.Implies):
        if positive:
            return ("or", nnf(f.left, False), nnf(f.right, True))
        return ("and", nnf(f.left, True), nnf(f.right, False))
    if isinstance(f, L.Iff):
        a, b = f.left, f.right
        if positive:
            return ("or", ("and", nnf(a), nnf(b)), ("and", nnf(a, False), nnf(b, False)))
        return ("or", ("and", nnf(a), nnf(b, False)), ("and", nnf(a, False), nnf(b)))
    if isinstance(f, L.Next):
        return ("X", nnf(f.arg, positive))
    if isinstance(f, L.Always):
        return ("G", nnf(f.arg, True)) if positive else ("F", nnf(f.arg, False))
    if isinstance(f, L.Eventually):
        return ("F", nnf(f.arg, True)) if positive else ("G", nnf(f.arg, False))
    if isinstance(f, (L.Until, L.Unless)):
        a, b = f.left, f.right
        strong = isinstance(f, L.Until)
        if positive:
            return ("U" if strong else "W", nnf(a), nnf(b))
        # ¬(a U b) = ¬b W (¬a ∧ ¬b);  ¬(a W b) = ¬b U (¬a ∧ ¬b)
        return ("W" if strong else "U", nnf(b, False), ("and", nnf(a, False), nnf(b, False)))
    raise InternalError(f"{type(f).__name__} inside a temporal formula reached the tableau")


class Tableau:
    """The tableau of one NNF formula over positions (the module docstring).
    ``per_state``: positions per state (1 over states, 2 over the
    environment sequence)."""

    def __init__(self, root: Node, leaf: Callable[[L.Formula, int], z3.BoolRef], name: str, per_state: int):
        self.root = root
        self.leaf = leaf
        self.name = name
        self.per_state = per_state
        self.temporal: list[Node] = []
        self._collect(root)

    def _collect(self, n: Node) -> None:
        if n[0] in ("X", "G", "F", "U", "W") and n not in self.temporal:
            self.temporal.append(n)
        if n[0] != "leaf":
            for c in n[1:]:
                self._collect(c)

    def var(self, n: Node, p: int) -> z3.BoolRef:
        k = self.temporal.index(n)
        state, half = divmod(p, self.per_state)
        where = f".{half}" if self.per_state > 1 else ""
        return z3.Bool(f"{self.name}:{k}{where}@{state}")

    def value(self, n: Node, p: int) -> z3.BoolRef:
        op = n[0]
        if op == "leaf":
            v = self.leaf(n[1], p)
            return v if n[2] else neg(v)
        if op == "and":
            return conj(self.value(n[1], p), self.value(n[2], p))
        if op == "or":
            return disj([self.value(n[1], p), self.value(n[2], p)])
        return self.var(n, p)

    def law(self, n: Node, p: int) -> z3.BoolRef:
        """The constraint of temporal node n at position p (reads p and p+1)."""
        op, t = n[0], self.var(n, p)
        if op == "X":
            return z3.Implies(t, self.value(n[1], p + 1))
        if op == "G":
            return z3.Implies(t, conj(self.value(n[1], p), self.var(n, p + 1)))
        if op == "F":
            return z3.Implies(t, disj([self.value(n[1], p), self.var(n, p + 1)]))
        a, b = n[1], n[2]
        return z3.Implies(t, disj([self.value(b, p), conj(self.value(a, p), self.var(n, p + 1))]))

    def laws_of_state(self, i: int) -> list[z3.BoolRef]:
        return [self.law(n, p) for p in range(i * self.per_state, (i + 1) * self.per_state) for n in self.temporal]

    def fairness(self, i: int) -> list[z3.BoolRef]:
        """One condition per F and U node: it is met at state i (at one of the
        state's positions)."""
        out = []
        for n in self.temporal:
            if n[0] in ("F", "U"):
                goal = n[1] if n[0] == "F" else n[2]
                out.append(disj([disj([neg(self.var(n, p)), self.value(goal, p)])
                                 for p in range(i * self.per_state, (i + 1) * self.per_state)]))
        return out


@dataclass
class Reduction:
    """The safety question of the reduction: no ``bad`` state is reachable
    from ``init`` by ``step``.  ``first``, ``current``, ``after``: the state
    vector at indices 0, 1 and 2 (with the copy, ``saved`` and the ``seen``
    flags), for an invariant over ``current`` to be moved to 0 and 2."""

    init: SolverQuery
    step: SolverQuery
    bad: z3.BoolRef
    first: list[z3.ExprRef]
    current: list[z3.ExprRef]
    after: list[z3.ExprRef]
    fairness: int
    infinite: list[str] = field(default_factory=list)  # state constants of an infinite sort other than Int
    # positions in ``first``/``current``/``after`` of the product's Int
    # constants: the rule applies only with a bound on each in every state
    integers: list[int] = field(default_factory=list)
    local: list[str] = field(default_factory=list)  # left out of the vector: read within their own state only

    def at(self, f: z3.BoolRef, index: int) -> z3.BoolRef:
        """A formula over ``current`` moved to index 0 or 2."""
        target = self.first if index == 0 else self.after
        return z3.substitute(f, *zip(self.current, target))


def _finite(s: z3.SortRef) -> bool:
    if s.kind() == z3.Z3_BOOL_SORT:
        return True
    if s.kind() == z3.Z3_DATATYPE_SORT:
        return all(s.constructor(i).arity() == 0 for i in range(s.num_constructors()))
    return False


def _query_exprs(q: SolverQuery) -> list[z3.ExprRef]:
    return list(q.background) + list(q.goal) + [c for _, c in q.labelled]


def liveness_to_safety(enc: TheoryEncoding, prop: L.Formula) -> Reduction:
    """The reduction of "no consistent trace of the theory violates ``prop``"
    (the module docstring); raises the UnsupportedError of a formula the lasso
    encoding cannot take (a rigid ∀ over an infinite type)."""
    te = TraceEncoder(enc)
    init = SolverQuery("the fair product: its first state")
    step = SolverQuery("the fair product: a step")
    te.add_state(init, 0)
    te.add_init(init)
    te.add_transition(step, 1, 2)
    te.add_state(step, 2)
    # a constant of an infinite sort other than Int that a step reads from the
    # current state keeps the reduction from applying (tableau variables are
    # Boolean, and read no more than this): say so before building the rest
    infinite = sorted({f"{m.group(1)}@{m.group(2)}i" for c in free_constants(_query_exprs(step))
                       for m in [_INDEXED.match(c.decl().name())]
                       if m and m.group(3) == "1" and not _finite(c.sort()) and not z3.is_int(c)})
    if infinite:
        return Reduction(init, step, z3.BoolVal(False), [], [], [], 0, infinite)
    tableaux: list[Tableau] = []
    fair: list[Callable[[int], list[z3.BoolRef]]] = []

    def start(f: L.Formula, over: str, label: Optional[str]) -> None:
        def make(g: L.Formula, leaf: Callable) -> z3.BoolRef:
            tab = Tableau(nnf(g), leaf, f"tableau{len(tableaux)}", 1 if over == "states" else 2)
            tableaux.append(tab)
            for c in tab.laws_of_state(1):
                if label:
                    step.add(label, c)
                else:
                    step.background.append(c)
            fair.append(tab.fairness)
            return tab.value(tab.root, 0)

        root = te.positive(f, {}, over, make, None, label or "the property")
        if label:
            init.add(label, root)
        else:
            init.goal.append(root)

    for a in te.ltl_system:
        start(a.formula, "states", a.tag)
    for a in te.physics:
        start(a.formula, "env", a.tag)
    start(L.Not(prop), "states", None)

    # the fairness conditions, met at the current state of a step
    conditions = [c for fn in fair for c in fn(1)]
    # the state vector: the indexed constants of one state and its successor
    names: dict[tuple[str, str], z3.SortRef] = {}
    read: set[tuple[str, str]] = set()  # read by a step from its current state
    for q, wanted in ((init, ("0",)), (step, ("1", "2"))):
        for c in free_constants(_query_exprs(q) + (conditions if q is step else [])):
            name = c.decl().name()
            m = _INDEXED.match(name)
            if m and m.group(3) in wanted:
                names.setdefault((m.group(1), m.group(2)), c.sort())
                if q is step and m.group(3) == "1":
                    read.add((m.group(1), m.group(2)))
    # a constant that no step reads from its current state (a percept fact, a
    # do fact, a call's depth in the chain: constrained within its own state
    # only) is left out of the vector: chosen afresh at each step, as a
    # constant without an index is, which admits more runs and so keeps a
    # proof sound; nothing that comes after reads it, so it loses nothing
    local = [f"{b}@{e}i" for (b, e) in sorted(names) if (b, e) not in read]
    base = [k for k in sorted(names) if k in read]

    def vec(k: int) -> list[z3.ExprRef]:
        return [z3.Const(f"{b}@{e}{k}", names[(b, e)]) for b, e in base]

    first, current, after = vec(0), vec(1), vec(2)
    # an Int constant of the vector is finite only where every state bounds
    # it: the kernel proves those bounds before it applies the rule
    integers = [k for k, (b, e) in enumerate(base) if names[(b, e)] == z3.IntSort()]
    infinite = [f"{b}@{e}i" for (b, e) in base if not _finite(names[(b, e)]) and names[(b, e)] != z3.IntSort()]

    # Biere–Artho–Schuppan: the copy, saved, seen_j
    save = z3.Bool("l2s save")  # no index: chosen afresh at each step

    def flags(k: int):
        copy = [z3.Const(f"l2s copy {b}@{e}{k}", names[(b, e)]) for b, e in base]
        return copy, z3.Bool(f"l2s saved@{k}"), [z3.Bool(f"l2s seen {j}@{k}") for j in range(len(conditions))]

    (c0, s0, seen0), (c1, s1, seen1), (c2, s2, seen2) = flags(0), flags(1), flags(2)
    init.background.append(z3.Not(s0))
    init.background.extend(z3.Not(x) for x in seen0)
    fresh = z3.And(z3.Not(s1), save)
    step.background.append(s2 == z3.Or(s1, save))
    step.background.extend(b2 == z3.If(fresh, v1, b1) for v1, b1, b2 in zip(current, c1, c2))
    step.background.extend(n2 == z3.If(s1, z3.Or(n1, f), z3.And(save, f)) for n1, n2, f in zip(seen1, seen2, conditions))
    bad = conj(s1, *[v == c for v, c in zip(current, c1)], *seen1)
    return Reduction(init, step, bad, first + c0 + [s0] + seen0, current + c1 + [s1] + seen1, after + c2 + [s2] + seen2,
                     len(conditions), infinite, integers, local)
