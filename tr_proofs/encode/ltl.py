"""Bounded LTL on lassos as Z3 constraints, linear in bound × formula size.

After Biere, Heljanko, Junttila, Latvala and Schuppan, *Linear encodings of
bounded LTL model checking* (LMCS 2006), adapted to lassos without a copied
loop state.  A *sequence* has positions 0..n−1; some positions t are *loop
targets*, each with a literal λ_t, and exactly one λ_t is true: position n−1 is
then followed by t, which is :class:`~tr_proofs.logic.ltl.Lasso` (n, t).  The
loop structure is a parameter, so that one set of selectors l_0..l_{k−1} can
drive both the k TeleoR states (targets j, λ_j = l_j) and the 2k environment
positions ε_i = 2i, ε′_i = 2i+1 (targets 2j, λ_{2j} = l_j).

The encoding gives every node φ of the formula a value ⟦φ⟧_p at each position:

    ⟦a⟧_p = leaf(a, p)       a a leaf (the caller's Z3 term)
    ⟦¬φ⟧_p = ¬⟦φ⟧_p, ⟦φ ∧ ψ⟧_p = ⟦φ⟧_p ∧ ⟦ψ⟧_p, …       (terms, no variables)
    ⟦T⟧_p   a fresh Boolean, for each temporal node T

    ι_p    = ι_{p−1} ∨ λ_p                p is on the loop (t ≤ p); ι_{−1} = ⊥
    ⟪φ⟫_p  = ⟪φ⟫_{p−1} ∨ (λ_p ∧ ⟦φ⟧_p)    φ at the loop target, if t ≤ p
    ◇φ_p   = ◇φ_{p−1} ∨ (ι_p ∧ ⟦φ⟧_p)     φ somewhere on the loop up to p
    □φ_p   = □φ_{p−1} ∧ (ι_p ⇒ ⟦φ⟧_p)     φ everywhere on the loop up to p

(λ_p and the ⟪·⟫ term only at targets; ◇ and □ are the paper's eventuality
approximations ⟨⟨Fφ⟩⟩ and ⟨⟨Gφ⟩⟩.)  Each temporal node satisfies its expansion
law, with ``s`` the value at the successor:

    X φ:  s(φ)              F φ:  ⟦φ⟧_p ∨ s(Fφ)          G φ:  ⟦φ⟧_p ∧ s(Gφ)
    φ U ψ, φ W ψ:  ⟦ψ⟧_p ∨ (⟦φ⟧_p ∧ s(self))

    ⟦T⟧_p ⇔ law_T(p, s = ⟦·⟧_{p+1})           for p < n−1
    ⟦T⟧_{n−1} ⇔ law_T(n−1, s = ⟪·⟫_{n−1})                             (bound n)

and the *closing* constraints pick the right fixpoint on the loop:

    ⟦F φ⟧_{n−1} ⇒ ◇φ_{n−1}     ⟦φ U ψ⟧_{n−1} ⇒ ◇ψ_{n−1}        (least)
    □φ_{n−1} ⇒ ⟦G φ⟧_{n−1}     □φ_{n−1} ⇒ ⟦φ W ψ⟧_{n−1}        (greatest)

**Correctness** (by induction on the formula; the children's values are exact).
Fix the leaves and the one true λ_t.  Prefix values are determined by their
successors, so it is enough that the loop values are the reference ones.  Take
φ U ψ.  If ψ holds somewhere on the loop, at q, then ⟦φ U ψ⟧_q is true and the
laws, read backwards from q around the cycle, determine every loop value: the
system has one solution, the reference semantics is one, so they agree (the
closing constraint is then true).  If ψ holds nowhere on the loop, ◇ψ_{n−1} is
false, the closing forces ⟦φ U ψ⟧_{n−1} false, and the laws read backwards
make every loop value false, as the reference says.  F is the case φ = ⊤; G
and W are dual (a ¬φ on the loop makes the solution unique; otherwise the
closing forces true and true is what the reference says).  So under the bound-n
constraints the values are *functions* of the leaves and the loop: there is
exactly one solution, and ⟦φ⟧_p is "p ⊨ φ" of :mod:`tr_proofs.logic.ltl`.  The
tests check this against the reference semantics.

**Size.** Per temporal node and position one variable and one law; per needed
chain and position one variable and one definition; per bound a constant
number of closing constraints.  Everything is O(n · |φ|).

**What a bound covers.** Bound n means lassos of exactly n positions (any loop
start).  A lasso of m < n positions is the same infinite word as one of n
positions (unroll the loop: Lasso(m, l) is Lasso(m+1, l+1) with position m a
copy of l), so as long as every other constraint is a property of the infinite
word (per-position constraints, LTL formulas, an initial-state condition on
position 0), bound n also covers every shorter lasso.

**Incremental protocol** (:class:`LassoUnrolling`): the caller owns the
``z3.Solver``.

    unrolling = LassoUnrolling(solver)
    states = unrolling.sequence("state")                      # targets j
    env = unrolling.sequence("env", positions_per_step=2)     # targets 2j
    prop = states.formula(Not(property), state_leaf)          # or any formula
    phys = env.formula(physics, env_leaf)
    for k in 1, 2, …:
        unrolling.add_step()            # selector l_{k−1}; state k−1; env 2k−2, 2k−1
        ... assert the per-state constraints of state k−1 (once) ...
        act = unrolling.activate()      # encodes new positions, guards bound k
        if k == 1: solver.add(prop.holds); solver.assert_and_track(phys.holds, label)
        result = solver.check(act, ...) # sat / unsat / unknown: the caller decides
        model → unrolling.loop_start(model), states.lasso(model), prop.truth(model)

Everything asserted outside a bound literal is *definitional*: it has a
solution for every value of the leaves and of the selectors (at most one of
them true), because the laws of the last position, the only ones that could
conflict, are guarded.  So it never restricts the traces, and being untracked
it is never in an unsat core.  ``activate()`` asserts under a fresh literal
act_k that one of l_0..l_{k−1} is chosen ("at most one" is permanent), and for
each formula the last position's laws and the closing constraints at the
current length.  Literals of earlier bounds are simply no longer assumed, so
bound k+1 reuses every earlier assertion.  Only the current bound can be
activated.  act_k shows up in unsat cores beside the caller's labels: it is the
bound, not an assumption, and callers drop it from cores.  ``leaf(a, p)`` is
called lazily, by ``activate()`` or ``at(p)``, once per leaf and position, so
it may build position p's symbolic state on demand.  Asserting ``holds``
permanently is fine: it is a variable whose meaning at every activated bound is
the formula's truth at position 0.
"""

from __future__ import annotations

from typing import Callable, Optional, Sequence, Union

import z3

from ..diagnostics import InternalError
from ..lang.classcode import dataclass
from ..lang.formula import (
    Always,
    And,
    BoolConst,
    Eventually,
    Exists,
    Forall,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Unless,
    Until,
    is_temporal,
)
from ..logic.ltl import TEMPORAL, Lasso, is_leaf, ltl_nodes

__all__ = [
    "BoundedFormula",
    "EncodingSize",
    "LassoEncodingError",
    "LassoUnrolling",
    "LoopStructure",
    "PositionSequence",
    "UnrolledFormula",
    "encode_holds",
    "encode_lasso",
    "encode_prefix",
    "term_count",
]

LeafEncoding = Callable[[Formula, int], Union[z3.BoolRef, bool]]


class LassoEncodingError(InternalError):
    """The bounded encoding used against its protocol, or a model that does
    not decode to a lasso."""


@dataclass
class EncodingSize:
    """What an encoding asserted: ``permanent`` assertions (definitional),
    ``guarded`` ones (under bound literals, all bounds so far) and the
    auxiliary Boolean variables it created."""

    permanent: int = 0
    guarded: int = 0
    aux_vars: int = 0

    @property
    def assertions(self) -> int:
        return self.permanent + self.guarded

    def __add__(self, other: "EncodingSize") -> "EncodingSize":
        return EncodingSize(self.permanent + other.permanent, self.guarded + other.guarded,
                            self.aux_vars + other.aux_vars)


def term_count(exprs: Sequence[z3.ExprRef]) -> int:
    """Distinct Z3 terms (DAG nodes) in ``exprs``: the size of an encoding
    with sharing counted once."""
    seen: set[int] = set()
    stack = list(exprs)
    while stack:
        e = stack.pop()
        i = e.get_id()
        if i in seen:
            continue
        seen.add(i)
        if z3.is_app(e):
            stack.extend(e.children())
        elif z3.is_quantifier(e):
            stack.append(e.body())
    return len(seen)


class _Track:
    """A sequence's loop structure as far as it is built: per position its
    loop literal λ_p (None when p is not a target) and ι_p."""

    def __init__(self, ctx: z3.Context):
        self.ctx = ctx
        self.targets: list[Optional[z3.BoolRef]] = []
        self.in_loop: list[z3.BoolRef] = []

    @property
    def length(self) -> int:
        return len(self.targets)

    def append(self, target: Optional[z3.BoolRef], in_loop: z3.BoolRef) -> None:
        self.targets.append(target)
        self.in_loop.append(in_loop)


_LEAST = (Eventually, Until)
_GREATEST = (Always, Unless)


class _Unroller:
    """The encoding of one formula over one track, position by position.
    Definitions go to ``pending`` (drained by the owner); ``closing(n)`` gives
    the bound-n constraints."""

    def __init__(self, formula: Formula, track: _Track, leaf: LeafEncoding, name: str):
        if not callable(leaf):
            raise TypeError(f"leaf must be callable, found {leaf!r}")
        self.formula = formula
        self.track = track
        self.leaf = leaf
        self.name = name
        self.ctx = track.ctx
        self.nodes = ltl_nodes(formula)
        self.temporal = [f for f in self.nodes if isinstance(f, TEMPORAL)]
        self.leaves = frozenset(f for f in self.nodes if is_leaf(f))
        self.number = {f: i for i, f in enumerate(self.nodes)}
        self.values: dict[Formula, list[z3.BoolRef]] = {f: [] for f in self.nodes}
        self.loop_value: dict[Formula, list[z3.BoolRef]] = {}
        self.somewhere: dict[Formula, list[z3.BoolRef]] = {}
        self.everywhere: dict[Formula, list[z3.BoolRef]] = {}
        for f in self.temporal:
            self.loop_value.setdefault(f.arg if isinstance(f, Next) else f, [])
            if isinstance(f, Eventually):
                self.somewhere.setdefault(f.arg, [])
            elif isinstance(f, Until):
                self.somewhere.setdefault(f.right, [])
            elif isinstance(f, Always):
                self.everywhere.setdefault(f.arg, [])
            elif isinstance(f, Unless):
                self.everywhere.setdefault(f.left, [])
        self.pending: list[z3.BoolRef] = []
        self.size = EncodingSize()

    @property
    def encoded(self) -> int:
        return len(self.values[self.formula])

    def _fresh(self, what: str, node: Optional[Formula], p: int) -> z3.BoolRef:
        self.size.aux_vars += 1
        tag = f"{what}{self.number[node]}" if node is not None else what
        return z3.FreshBool(f"{self.name}.{tag}@{p}", self.ctx)

    def _define(self, c: z3.BoolRef) -> None:
        self.size.permanent += 1
        self.pending.append(c)

    def drain(self) -> list[z3.BoolRef]:
        out, self.pending = self.pending, []
        return out

    def encode_upto(self, n: int) -> None:
        if n > self.track.length:
            raise LassoEncodingError(
                f"{self.name}: position {n - 1} requested but the sequence has {self.track.length}")
        while self.encoded < n:
            self._encode_position(self.encoded)

    def value(self, node: Formula, p: int) -> z3.BoolRef:
        if node not in self.values:
            raise LassoEncodingError(f"{node!r} is not a subformula of {self.formula!r}")
        self.encode_upto(p + 1)
        return self.values[node][p]

    def _encode_position(self, p: int) -> None:
        for node in self.nodes:
            self.values[node].append(self._node_value(node, p))
        lam, iota = self.track.targets[p], self.track.in_loop[p]
        false, true = z3.BoolVal(False, self.ctx), z3.BoolVal(True, self.ctx)
        for node, chain in self.loop_value.items():
            prev = chain[-1] if chain else false
            if lam is None:
                chain.append(prev)
            else:
                x = self._fresh("loop", node, p)
                self._define(x == z3.Or(prev, z3.And(lam, self.values[node][p])))
                chain.append(x)
        for node, chain in self.somewhere.items():
            prev = chain[-1] if chain else false
            x = self._fresh("some", node, p)
            self._define(x == z3.Or(prev, z3.And(iota, self.values[node][p])))
            chain.append(x)
        for node, chain in self.everywhere.items():
            prev = chain[-1] if chain else true
            x = self._fresh("all", node, p)
            self._define(x == z3.And(prev, z3.Implies(iota, self.values[node][p])))
            chain.append(x)
        if p > 0:
            for node in self.temporal:
                law = self._law(node, p - 1, lambda f: self.values[f][p])
                self._define(self.values[node][p - 1] == law)

    def _node_value(self, node: Formula, p: int) -> z3.BoolRef:
        v = self.values
        if isinstance(node, TEMPORAL):
            return self._fresh("t", node, p)
        if isinstance(node, BoolConst):
            return z3.BoolVal(bool(node.value), self.ctx)
        if isinstance(node, Not):
            return z3.Not(v[node.arg][p])
        if isinstance(node, And):
            return z3.And(v[node.left][p], v[node.right][p])
        if isinstance(node, Or):
            return z3.Or(v[node.left][p], v[node.right][p])
        if isinstance(node, Implies):
            return z3.Implies(v[node.left][p], v[node.right][p])
        if isinstance(node, Iff):
            return v[node.left][p] == v[node.right][p]
        if node not in self.leaves:
            raise LassoEncodingError(f"no encoding for {type(node).__name__} node {node!r}")
        out = self.leaf(node, p)
        if isinstance(out, bool):
            return z3.BoolVal(out, self.ctx)
        if not isinstance(out, z3.BoolRef):
            raise TypeError(
                f"leaf callback returned {type(out).__name__} {out!r} for {node!r} at position {p}; "
                "expected a z3 BoolRef or a bool")
        if out.ctx != self.ctx:
            raise TypeError(f"leaf callback returned a term of another Z3 context for {node!r}")
        return out

    def _law(self, node: Formula, p: int, succ: Callable[[Formula], z3.BoolRef]) -> z3.BoolRef:
        v = self.values
        if isinstance(node, Next):
            return succ(node.arg)
        if isinstance(node, Eventually):
            return z3.Or(v[node.arg][p], succ(node))
        if isinstance(node, Always):
            return z3.And(v[node.arg][p], succ(node))
        if isinstance(node, (Until, Unless)):
            return z3.Or(v[node.right][p], z3.And(v[node.left][p], succ(node)))
        raise LassoEncodingError(f"no expansion law for {node!r}")

    def closing(self, n: int) -> list[z3.BoolRef]:
        """The constraints of bound n: the last position's laws (successor =
        the loop target) and the fixpoint choice on the loop."""
        if n < 1 or n != self.track.length:
            raise LassoEncodingError(
                f"{self.name}: bound {n} closed on a sequence of {self.track.length} positions")
        self.encode_upto(n)
        last = n - 1
        out: list[z3.BoolRef] = []
        for node in self.temporal:
            out.append(self.values[node][last] == self._law(node, last, lambda f: self.loop_value[f][last]))
            here = self.values[node][last]
            if isinstance(node, Eventually):
                out.append(z3.Implies(here, self.somewhere[node.arg][last]))
            elif isinstance(node, Until):
                out.append(z3.Implies(here, self.somewhere[node.right][last]))
            elif isinstance(node, Always):
                out.append(z3.Implies(self.everywhere[node.arg][last], here))
            elif isinstance(node, Unless):
                out.append(z3.Implies(self.everywhere[node.left][last], here))
        return out


# ---------------------------------------------------------------------------
# One-shot encoding over an explicit loop structure


def _check_int(name: str, v: object, least: int) -> int:
    if not isinstance(v, int) or isinstance(v, bool) or v < least:
        raise ValueError(f"{name} must be an int ≥ {least}, found {v!r}")
    return v


@dataclass(frozen=True, eq=False)
class LoopStructure:
    """Which positions of a sequence of ``length`` positions the last one may
    loop back to: ``targets`` are (position, literal) pairs, positions
    increasing, and exactly one literal is true in a lasso."""

    length: int
    targets: tuple[tuple[int, z3.BoolRef], ...]

    def __post_init__(self) -> None:
        _check_int("length", self.length, 1)
        object.__setattr__(self, "targets", tuple(tuple(t) for t in self.targets))
        if not self.targets:
            raise ValueError("a loop structure needs at least one loop target")
        last = -1
        for pos, lit in self.targets:
            _check_int("target position", pos, 0)
            if pos <= last or pos >= self.length:
                raise ValueError(
                    f"loop targets must be increasing positions below {self.length}, found {pos} after {last}")
            if not isinstance(lit, z3.BoolRef):
                raise TypeError(f"loop literal for position {pos} is not a z3 BoolRef: {lit!r}")
            if lit.ctx != self.targets[0][1].ctx:
                raise TypeError("loop literals from different Z3 contexts")
            last = pos

    @staticmethod
    def selectors(k: int, prefix: str = "loop", ctx: Optional[z3.Context] = None) -> "LoopStructure":
        """k fresh selectors l_0..l_{k−1}, every position a target."""
        _check_int("k", k, 1)
        return LoopStructure(k, tuple((j, z3.FreshBool(f"{prefix}@{j}", ctx)) for j in range(k)))

    @property
    def ctx(self) -> z3.Context:
        return self.targets[0][1].ctx

    @property
    def literals(self) -> tuple[z3.BoolRef, ...]:
        return tuple(lit for _, lit in self.targets)

    def stretched(self, factor: int) -> "LoopStructure":
        """The same selectors over ``factor`` positions per original one, each
        target moved to the first of its group (the environment sequence of a
        state loop structure is ``stretched(2)``)."""
        _check_int("stretch factor", factor, 1)
        return LoopStructure(self.length * factor, tuple((p * factor, lit) for p, lit in self.targets))

    def exactly_one(self) -> z3.BoolRef:
        lits = self.literals
        return z3.And(z3.Or(*lits), z3.AtMost(*lits, 1))

    def choose(self, position: int) -> z3.BoolRef:
        """The literal assignment that loops back to ``position``."""
        if position not in {p for p, _ in self.targets}:
            raise ValueError(f"position {position} is not a loop target of this structure")
        return z3.And(*[lit if p == position else z3.Not(lit) for p, lit in self.targets])

    def loop_start(self, model: z3.ModelRef) -> int:
        chosen = [p for p, lit in self.targets if z3.is_true(model.eval(lit, model_completion=True))]
        if len(chosen) != 1:
            raise LassoEncodingError(f"model chooses loop targets {chosen}, expected exactly one")
        return chosen[0]

    def lasso(self, model: z3.ModelRef) -> Lasso:
        return Lasso(self.length, self.loop_start(model))


@dataclass(frozen=True, eq=False)
class BoundedFormula:
    """A formula encoded over one loop structure: ``holds`` is ⟦φ⟧_0, valid
    under ``constraints`` (definitions, closing, exactly one loop target)."""

    formula: Formula
    loop: LoopStructure
    holds: z3.BoolRef
    constraints: tuple[z3.BoolRef, ...]
    size: EncodingSize
    _unroller: _Unroller

    def at(self, position: int, subformula: Optional[Formula] = None) -> z3.BoolRef:
        """⟦subformula⟧_position (the whole formula by default)."""
        if not 0 <= position < self.loop.length:
            raise LassoEncodingError(f"position {position} outside 0..{self.loop.length - 1}")
        return self._unroller.value(self.formula if subformula is None else subformula, position)

    def truth(self, model: z3.ModelRef, subformula: Optional[Formula] = None) -> tuple[bool, ...]:
        """⟦subformula⟧_p in ``model`` at every position p: the reference
        values of the decoded lasso, when ``model`` satisfies ``constraints``."""
        return tuple(z3.is_true(model.eval(self.at(p, subformula), model_completion=True))
                     for p in range(self.loop.length))

    def as_bool(self) -> z3.BoolRef:
        """``constraints ∧ holds``: satisfiable exactly on the lassos where the
        formula holds.  Use it positively only; to negate, encode ``Not(φ)``."""
        return z3.And(*self.constraints, self.holds)


def encode_lasso(formula: Formula, loop: LoopStructure, leaf: LeafEncoding, *,
                 name: str = "ltl") -> BoundedFormula:
    """Encode ``formula`` over the sequence of ``loop.length`` positions."""
    if not isinstance(loop, LoopStructure):
        raise TypeError(f"expected a LoopStructure, found {type(loop).__name__}")
    ctx = loop.ctx
    track = _Track(ctx)
    size = EncodingSize()
    constraints: list[z3.BoolRef] = [loop.exactly_one()]
    by_position = dict(loop.targets)
    prev = z3.BoolVal(False, ctx)
    for p in range(loop.length):
        lam = by_position.get(p)
        if lam is not None:
            iota = z3.FreshBool(f"{name}.inloop@{p}", ctx)
            size.aux_vars += 1
            constraints.append(iota == z3.Or(prev, lam))
            prev = iota
        track.append(lam, prev)
    unroller = _Unroller(formula, track, leaf, name)
    unroller.encode_upto(loop.length)
    constraints += unroller.drain()
    closing = unroller.closing(loop.length)
    constraints += closing
    size = size + unroller.size
    size.permanent += 1 + len(loop.targets)  # exactly-one and ι definitions
    size.guarded += len(closing)
    return BoundedFormula(formula, loop, unroller.values[formula][0], tuple(constraints), size, unroller)


def encode_holds(formula: Formula, k: int, loop: LoopStructure, leaf: LeafEncoding) -> z3.BoolRef:
    """A Boolean satisfiable exactly by the lassos of ``k`` positions (loop
    chosen by ``loop``) on which ``formula`` holds at position 0.

    It contains auxiliary variables defined by equations, so it is right in
    positive positions only (asserted, tracked, implied by a guard): never
    wrap it in ``Not``; encode ``Not(formula)`` instead.

    >>> from tr_proofs.lang.formula import Always, And, Eventually, Not, Prop
    >>> p = Prop("p")
    >>> ps = [z3.Bool(f"p@{i}") for i in range(3)]
    >>> loop = LoopStructure.selectors(3)
    >>> from tr_proofs.solver import new_solver
    >>> s = new_solver()
    >>> s.add(encode_holds(And(Always(Eventually(p)), Eventually(Always(Not(p)))), 3, loop, lambda a, i: ps[i]))
    >>> s.check()
    unsat
    >>> s = new_solver()
    >>> s.add(encode_holds(And(Eventually(p), Always(Eventually(Not(p)))), 3, loop, lambda a, i: ps[i]))
    >>> s.check()
    sat
    >>> model = s.model()
    >>> lasso = loop.lasso(model)
    >>> values = [z3.is_true(model.eval(x, model_completion=True)) for x in ps]
    >>> from tr_proofs.logic.ltl import holds
    >>> holds(And(Eventually(p), Always(Eventually(Not(p)))), lasso, lambda a, i: values[i])
    True
    """
    _check_int("k", k, 1)
    if not isinstance(loop, LoopStructure) or loop.length != k:
        raise LassoEncodingError(
            f"encode_holds: bound {k} with a loop structure of {getattr(loop, 'length', loop)!r} positions")
    return encode_lasso(formula, loop, leaf).as_bool()


# ---------------------------------------------------------------------------
# Finite prefixes: what an infinite word must already satisfy on its first n positions


def encode_prefix(formula: Formula, n: int, leaf: LeafEncoding,
                  beyond: Optional[Callable[[Formula], z3.BoolRef]] = None) -> z3.BoolRef:
    """A Boolean over the leaves at positions 0..n−1 that holds on the prefix
    of every infinite word satisfying ``formula`` at position 0: the part of
    ``formula`` that a finite prefix can already violate (its safety closure,
    approximated).  Unsatisfiable with other prefix constraints, it shows that
    no infinite word extends the prefix.

    Each node φ gets two values at each position p, *possible* ⟨φ⟩_p and
    *necessary* [φ]_p, such that on every infinite word w extending the prefix

        w, p ⊨ φ  ⇒  ⟨φ⟩_p            [φ]_p  ⇒  w, p ⊨ φ

    For p < n: a leaf is its own value (both); ¬ swaps them (⟨¬φ⟩ = ¬[φ]);
    ∧ ∨ ⇒ ⇔ combine them monotonically; X φ reads position p+1; F, G, U and W
    follow their expansion laws, valid on infinite words,

        F φ = φ ∨ X F φ    G φ = φ ∧ X G φ    φ U ψ, φ W ψ = ψ ∨ (φ ∧ X(self))

    so only the laws' last step leaves the prefix.  For p ≥ n, [φ]_p is true
    only where φ is true on every word, by constant folding (``G true``), and
    ⟨φ⟩_p is what φ needs of *some* position q ≥ n: a temporal-free φ holds
    at q, which ``beyond(φ)`` encodes (a Boolean that some position after the
    prefix can satisfy: the caller's fresh consistent state; without
    ``beyond``, true unless φ folds to false); X φ, F φ and G φ need ⟨φ⟩ at
    some q, φ U ψ needs ⟨ψ⟩, φ W ψ ⟨ψ⟩ or ⟨φ⟩.  A possible value is only ever
    used positively (¬ turns it into a necessary one), so each fresh position
    is existential, as it must be.  A rigid quantifier over a temporal body is
    not looked into: possible, not necessary.  Linear in n × |φ|.

    >>> from tr_proofs.lang.formula import Prop
    >>> p = Prop("p")
    >>> from tr_proofs.solver import new_solver
    >>> s = new_solver()
    >>> s.add(encode_prefix(Always(Implies(BoolConst(True), Eventually(BoolConst(False)))), 1, lambda a, i: z3.Bool(f"p@{i}")))
    >>> s.check()
    unsat
    >>> s = new_solver()
    >>> s.add(encode_prefix(Always(p), 2, lambda a, i: z3.Bool(f"p@{i}")), z3.Not(z3.Bool("p@1")))
    >>> s.check()
    unsat
    >>> s = new_solver()
    >>> s.add(encode_prefix(Eventually(p), 2, lambda a, i: z3.Bool(f"p@{i}")), z3.Not(z3.Bool("p@0")), z3.Not(z3.Bool("p@1")))
    >>> s.check()
    sat
    """
    _check_int("n", n, 1)
    return _Prefix(n, leaf, beyond).value(formula, 0, True)


def _constant(f: Formula) -> Optional[bool]:
    """The truth value of ``f`` on every infinite word, where constant folding
    finds one; None otherwise."""
    if isinstance(f, BoolConst):
        return f.value
    if isinstance(f, Not):
        c = _constant(f.arg)
        return None if c is None else not c
    if isinstance(f, (And, Or, Implies, Iff)):
        a, b = _constant(f.left), _constant(f.right)
        if isinstance(f, Implies):
            a = None if a is None else not a
        if isinstance(f, Iff):
            return None if a is None or b is None else a == b
        if isinstance(f, And):
            return False if False in (a, b) else True if (a, b) == (True, True) else None
        return True if True in (a, b) else False if (a, b) == (False, False) else None
    if isinstance(f, (Next, Always, Eventually)):
        return _constant(f.arg)
    if isinstance(f, (Until, Unless)):
        a, b = _constant(f.left), _constant(f.right)
        if b is True:
            return True
        if isinstance(f, Unless) and a is True:
            return True  # G true
        if b is False:
            return False if isinstance(f, Until) else a  # φ U false = false; φ W false = G φ
        if a is False or (a is True and isinstance(f, Until)):
            return b  # false U ψ = ψ, true U ψ = F ψ
        return None
    return None


class _Prefix:
    def __init__(self, n: int, leaf: LeafEncoding, beyond: Optional[Callable[[Formula], z3.BoolRef]]):
        self.n = n
        self.leaf = leaf
        self.beyond = beyond
        self.memo: dict[tuple[Formula, int, bool], z3.BoolRef] = {}
        self.later: dict[Formula, z3.BoolRef] = {}

    def possible_later(self, f: Formula) -> z3.BoolRef:
        """⟨f⟩_q for some position q ≥ n."""
        c = _constant(f)
        if c is not None:
            return z3.BoolVal(c)
        got = self.later.get(f)
        if got is None:
            got = self.later[f] = self._possible_later(f)
        return got

    def _possible_later(self, f: Formula) -> z3.BoolRef:
        later = self.possible_later
        necessary = lambda g: z3.BoolVal(_constant(g) is True)  # noqa: E731
        if not is_temporal(f):
            return self.beyond(f) if self.beyond is not None else z3.BoolVal(True)
        if isinstance(f, Not):
            return z3.Not(necessary(f.arg))
        if isinstance(f, And):
            return z3.And(later(f.left), later(f.right))
        if isinstance(f, Or):
            return z3.Or(later(f.left), later(f.right))
        if isinstance(f, Implies):
            return z3.Or(z3.Not(necessary(f.left)), later(f.right))
        if isinstance(f, Iff):
            return z3.Or(z3.And(later(f.left), later(f.right)), z3.And(z3.Not(necessary(f.left)), z3.Not(necessary(f.right))))
        if isinstance(f, (Next, Eventually, Always)):
            return later(f.arg)
        if isinstance(f, Until):
            return later(f.right)
        if isinstance(f, Unless):
            return z3.Or(later(f.right), later(f.left))
        return z3.BoolVal(True)  # a rigid quantifier over a temporal body

    def value(self, f: Formula, p: int, possible: bool) -> z3.BoolRef:
        """⟨f⟩_p if ``possible``, else [f]_p."""
        key = (f, p, possible)
        got = self.memo.get(key)
        if got is None:
            got = self.memo[key] = self._value(f, p, possible)
        return got

    def _value(self, f: Formula, p: int, possible: bool) -> z3.BoolRef:
        v = self.value
        if isinstance(f, BoolConst):
            return z3.BoolVal(f.value)
        if p >= self.n:
            return self.possible_later(f) if possible else z3.BoolVal(_constant(f) is True)
        if isinstance(f, Not):
            return z3.Not(v(f.arg, p, not possible))
        if isinstance(f, And):
            return z3.And(v(f.left, p, possible), v(f.right, p, possible))
        if isinstance(f, Or):
            return z3.Or(v(f.left, p, possible), v(f.right, p, possible))
        if isinstance(f, Implies):
            return z3.Or(z3.Not(v(f.left, p, not possible)), v(f.right, p, possible))
        if isinstance(f, Iff):
            other = not possible
            both = z3.And(v(f.left, p, possible), v(f.right, p, possible))
            neither = z3.And(z3.Not(v(f.left, p, other)), z3.Not(v(f.right, p, other)))
            return z3.Or(both, neither)
        if isinstance(f, Next):
            return v(f.arg, p + 1, possible)
        if isinstance(f, Eventually):
            return z3.Or(v(f.arg, p, possible), v(f, p + 1, possible))
        if isinstance(f, Always):
            return z3.And(v(f.arg, p, possible), v(f, p + 1, possible))
        if isinstance(f, (Until, Unless)):
            return z3.Or(v(f.right, p, possible), z3.And(v(f.left, p, possible), v(f, p + 1, possible)))
        if isinstance(f, (Forall, Exists)) and is_temporal(f.body):
            return z3.BoolVal(possible)
        if is_leaf(f):
            x = self.leaf(f, p)
            return z3.BoolVal(x) if isinstance(x, bool) else x
        raise InternalError(f"{type(f).__name__} in a formula over a prefix")


# ---------------------------------------------------------------------------
# Incremental unrolling (protocol in the module docstring)


class LassoUnrolling:
    """The loop selectors of one bounded run, shared by its sequences, and the
    bound literals.  At bound k (after k calls of :meth:`add_step`), l_j means
    "state k−1 is followed by state j"."""

    def __init__(self, solver: z3.Solver, name: str = "lasso"):
        if not isinstance(solver, z3.Solver):
            raise TypeError(f"expected a z3.Solver, found {type(solver).__name__}")
        self.solver = solver
        self.ctx = solver.ctx
        self.name = name
        self.selectors: list[z3.BoolRef] = []
        self._chosen: list[z3.BoolRef] = []  # σ_j = l_0 ∨ … ∨ l_j
        self._sequences: list[PositionSequence] = []
        self._formulas: list[UnrolledFormula] = []
        self._activation: Optional[tuple[int, z3.BoolRef, set[int]]] = None
        self.own_size = EncodingSize()

    @property
    def bound(self) -> int:
        return len(self.selectors)

    @property
    def size(self) -> EncodingSize:
        """Everything asserted so far: selectors and every formula."""
        total = self.own_size
        for f in self._formulas:
            total = total + f.size
        return total

    def sequence(self, name: str, positions_per_step: int = 1) -> "PositionSequence":
        """A sequence with ``positions_per_step`` positions per state, the
        first of each group a loop target under that state's selector."""
        seq = PositionSequence(self, name, _check_int("positions_per_step", positions_per_step, 1))
        self._sequences.append(seq)
        return seq

    def add_step(self) -> int:
        """Add state k (and its positions in every sequence); returns k."""
        j = self.bound
        lam = z3.FreshBool(f"{self.name}.loop@{j}", self.ctx)
        sigma = z3.FreshBool(f"{self.name}.chosen@{j}", self.ctx)
        self.own_size.aux_vars += 2
        if j == 0:
            self._permanent(sigma == lam)
        else:
            prev = self._chosen[-1]
            self._permanent(sigma == z3.Or(prev, lam))
            self._permanent(z3.Implies(lam, z3.Not(prev)))  # at most one selector
        self.selectors.append(lam)
        self._chosen.append(sigma)
        for seq in self._sequences:
            seq._extend(lam, sigma)
        return j

    def activate(self) -> z3.BoolRef:
        """The literal of the current bound k: assume it in ``solver.check``.
        Encodes every formula's new positions (permanently) and, under the
        literal, the choice of one selector and each formula's closing."""
        k = self.bound
        if k == 0:
            raise LassoEncodingError("activate() before the first add_step(): bound 0 has no lasso")
        if self._activation is None or self._activation[0] != k:
            act = z3.FreshBool(f"{self.name}.bound@{k}", self.ctx)
            self.own_size.aux_vars += 1
            self._activation = (k, act, set())
            self._guarded(act, self._chosen[k - 1])
        _, act, closed = self._activation
        for f in self._formulas:
            if id(f) in closed:
                continue
            f._sync()
            for c in f._unroller.closing(f.sequence.length):
                self.solver.add(z3.Implies(act, c))
                f._unroller.size.guarded += 1
            closed.add(id(f))
        return act

    def loop_start(self, model: z3.ModelRef) -> int:
        """The state j that state k−1 loops back to in ``model``."""
        chosen = [j for j, lam in enumerate(self.selectors)
                  if z3.is_true(model.eval(lam, model_completion=True))]
        if len(chosen) != 1:
            raise LassoEncodingError(
                f"model chooses loop selectors {chosen} at bound {self.bound}, expected exactly one")
        return chosen[0]

    def lasso(self, model: z3.ModelRef) -> Lasso:
        return Lasso(self.bound, self.loop_start(model))

    def _permanent(self, c: z3.BoolRef) -> None:
        self.solver.add(c)
        self.own_size.permanent += 1

    def _guarded(self, act: z3.BoolRef, c: z3.BoolRef) -> None:
        self.solver.add(z3.Implies(act, c))
        self.own_size.guarded += 1


class PositionSequence:
    """One position sequence of a :class:`LassoUnrolling` (the TeleoR states,
    or the environment positions with ``positions_per_step=2``)."""

    def __init__(self, unrolling: LassoUnrolling, name: str, positions_per_step: int):
        self.unrolling = unrolling
        self.name = name
        self.positions_per_step = positions_per_step
        self._track = _Track(unrolling.ctx)
        for lam, sigma in zip(unrolling.selectors, unrolling._chosen):
            self._extend(lam, sigma)

    @property
    def length(self) -> int:
        return self._track.length

    def _extend(self, lam: z3.BoolRef, sigma: z3.BoolRef) -> None:
        # ι of every position of state j's group is σ_j: the loop target is
        # the group's first position.
        self._track.append(lam, sigma)
        for _ in range(self.positions_per_step - 1):
            self._track.append(None, sigma)

    def formula(self, formula: Formula, leaf: LeafEncoding, name: Optional[str] = None) -> "UnrolledFormula":
        f = UnrolledFormula(self, formula, leaf, name or f"{self.name}.ltl{len(self.unrolling._formulas)}")
        self.unrolling._formulas.append(f)
        return f

    def loop_start(self, model: z3.ModelRef) -> int:
        return self.positions_per_step * self.unrolling.loop_start(model)

    def lasso(self, model: z3.ModelRef) -> Lasso:
        return Lasso(self.length, self.loop_start(model))


class UnrolledFormula:
    """A formula over a :class:`PositionSequence`, encoded as the sequence
    grows.  ``at(p)`` is ⟦φ⟧_p, exact at every activated bound."""

    def __init__(self, sequence: PositionSequence, formula: Formula, leaf: LeafEncoding, name: str):
        self.sequence = sequence
        self.formula = formula
        self._unroller = _Unroller(formula, sequence._track, leaf, name)

    @property
    def size(self) -> EncodingSize:
        return self._unroller.size

    @property
    def holds(self) -> z3.BoolRef:
        return self.at(0)

    def at(self, position: int, subformula: Optional[Formula] = None) -> z3.BoolRef:
        if not isinstance(position, int) or not 0 <= position < self.sequence.length:
            raise LassoEncodingError(
                f"position {position!r} of {self.sequence.name}, which has {self.sequence.length} so far")
        v = self._unroller.value(self.formula if subformula is None else subformula, position)
        self._flush()
        return v

    def truth(self, model: z3.ModelRef, subformula: Optional[Formula] = None) -> tuple[bool, ...]:
        """⟦subformula⟧_p in ``model`` at every position p of the sequence:
        the reference values of the decoded lasso when ``model`` comes from a
        check under the current bound literal."""
        return tuple(z3.is_true(model.eval(self.at(p, subformula), model_completion=True))
                     for p in range(self.sequence.length))

    def _sync(self) -> None:
        self._unroller.encode_upto(self.sequence.length)
        self._flush()

    def _flush(self) -> None:
        for c in self._unroller.drain():
            self.sequence.unrolling.solver.add(c)
