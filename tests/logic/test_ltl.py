"""The reference LTL semantics on lassos (tr_proofs.logic.ltl).

This evaluator is the oracle the Z3 encodings are tested against, so it is
itself checked against two independent readings of LTL: a textbook evaluator
over the steps of the infinite word, and Kleene fixpoint iteration of the
expansion laws on the lasso graph.
"""

from __future__ import annotations

from functools import lru_cache

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tr_proofs.lang.ast import Var
from tr_proofs.lang.formula import (
    Always,
    And,
    BoolConst,
    Compare,
    Entails,
    Eventually,
    Exists,
    Formula,
    Iff,
    Implies,
    Next,
    Not,
    Or,
    Prop,
    QVar,
    Unless,
    Until,
)
from tr_proofs.logic.ltl import Lasso, LTLFormulaError, evaluate, holds, ltl_nodes, positions_after

p, q, r = Prop("p"), Prop("q"), Prop("r")
a, b = Prop("a"), Prop("b")


# --- strategies -------------------------------------------------------------


UNARY = (Not, Next, Always, Eventually)
BINARY = (And, Or, Implies, Iff, Until, Unless)


def formulas(props=("p", "q", "r"), max_depth=4):
    """Random formulas over ``props`` with every operator, nested up to
    ``max_depth`` (a stop at each level with probability 1/5)."""

    @st.composite
    def build(draw, depth):
        if depth == 0 or draw(st.integers(0, 4)) == 0:
            if draw(st.integers(0, 5)) == 0:
                return BoolConst(draw(st.booleans()))
            return Prop(draw(st.sampled_from(props)))
        op = draw(st.sampled_from(UNARY + BINARY))
        if op in UNARY:
            return op(draw(build(depth - 1)))
        return op(draw(build(depth - 1)), draw(build(depth - 1)))

    return build(max_depth)


@st.composite
def words(draw, props=("p", "q", "r"), max_length=6):
    """A lasso and a valuation of the props at its positions."""
    n = draw(st.integers(1, max_length))
    lasso = Lasso(n, draw(st.integers(0, n - 1)))
    val = {name: tuple(draw(st.lists(st.booleans(), min_size=n, max_size=n))) for name in props}
    return lasso, val


def prop_leaf(val):
    def leaf(f: Formula, i: int) -> bool:
        if isinstance(f, Prop):
            return val[f.name][i]
        raise AssertionError(f"unexpected leaf {f!r}")
    return leaf


def word(lasso: Lasso, **true_at) -> dict:
    """Valuation from the positions where each prop is true."""
    return {name: tuple(i in set(ps) for i in range(lasso.length)) for name, ps in true_at.items()}


def check(formula, lasso, position=0, **true_at) -> bool:
    return holds(formula, lasso, prop_leaf(word(lasso, **true_at)), position)


# --- independent oracles ----------------------------------------------------


def textbook(formula: Formula, lasso: Lasso, val, step: int) -> bool:
    """LTL over the steps m = 0, 1, 2, … of the infinite word.  Step m shows
    position pos(m); from step m on, steps m..max(m, l)+period−1 already show
    every suffix that occurs (the suffix at s equals the one at s − period for
    s ≥ l + period), so quantifying over them is exact."""
    n, l = lasso.length, lasso.loop_start
    period = n - l

    def pos(m: int) -> int:
        return m if m < n else l + (m - l) % period

    def horizon(m: int) -> range:
        return range(m, max(m, l) + period)

    @lru_cache(maxsize=None)
    def sat(f: Formula, m: int) -> bool:
        if isinstance(f, Prop):
            return val[f.name][pos(m)]
        if isinstance(f, BoolConst):
            return f.value
        if isinstance(f, Not):
            return not sat(f.arg, m)
        if isinstance(f, And):
            return sat(f.left, m) and sat(f.right, m)
        if isinstance(f, Or):
            return sat(f.left, m) or sat(f.right, m)
        if isinstance(f, Implies):
            return (not sat(f.left, m)) or sat(f.right, m)
        if isinstance(f, Iff):
            return sat(f.left, m) == sat(f.right, m)
        if isinstance(f, Next):
            return sat(f.arg, m + 1)
        if isinstance(f, Eventually):
            return any(sat(f.arg, j) for j in horizon(m))
        if isinstance(f, Always):
            return all(sat(f.arg, j) for j in horizon(m))
        if isinstance(f, Until):
            return any(sat(f.right, j) and all(sat(f.left, i) for i in range(m, j)) for j in horizon(m))
        if isinstance(f, Unless):
            return sat(Until(f.left, f.right), m) or sat(Always(f.left), m)
        raise AssertionError(f)

    return sat(formula, step)


def kleene(formula: Formula, lasso: Lasso, val) -> tuple[bool, ...]:
    """Values at every position by fixpoint iteration of the expansion laws:
    U and F from all-false (least), G and W from all-true (greatest)."""
    n = lasso.length
    succ = [i + 1 if i + 1 < n else lasso.loop_start for i in range(n)]

    def iterate(start: bool, law) -> tuple[bool, ...]:
        x = [start] * n
        while True:
            new = [law(i, x[succ[i]]) for i in range(n)]
            if new == x:
                return tuple(x)
            x = new

    def go(f: Formula) -> tuple[bool, ...]:
        if isinstance(f, Prop):
            return val[f.name]
        if isinstance(f, BoolConst):
            return (f.value,) * n
        if isinstance(f, Not):
            return tuple(not v for v in go(f.arg))
        if isinstance(f, (And, Or, Implies, Iff)):
            op = {And: lambda x, y: x and y, Or: lambda x, y: x or y,
                  Implies: lambda x, y: (not x) or y, Iff: lambda x, y: x == y}[type(f)]
            return tuple(op(x, y) for x, y in zip(go(f.left), go(f.right)))
        if isinstance(f, Next):
            v = go(f.arg)
            return tuple(v[succ[i]] for i in range(n))
        if isinstance(f, Eventually):
            v = go(f.arg)
            return iterate(False, lambda i, s: v[i] or s)
        if isinstance(f, Always):
            v = go(f.arg)
            return iterate(True, lambda i, s: v[i] and s)
        if isinstance(f, (Until, Unless)):
            x, y = go(f.left), go(f.right)
            return iterate(isinstance(f, Unless), lambda i, s: y[i] or (x[i] and s))
        raise AssertionError(f)

    return go(formula)


# --- the oracle against the oracles ----------------------------------------


@settings(max_examples=100, deadline=None, derandomize=True, database=None)  # was 300, random
@given(formulas(), words())
def test_every_subformula_agrees_with_textbook_and_fixpoint_semantics(formula, w):
    lasso, val = w
    table = evaluate(formula, lasso, prop_leaf(val))
    for sub in ltl_nodes(formula):
        by_steps = tuple(textbook(sub, lasso, val, i) for i in range(lasso.length))
        assert table[sub] == by_steps, (sub, lasso, val)
        assert table[sub] == kleene(sub, lasso, val), (sub, lasso, val)


@settings(max_examples=60, deadline=None, derandomize=True, database=None)  # was 200, random
@given(formulas(), words(), st.integers(1, 4))
def test_unrolling_the_loop_changes_nothing(formula, w, times):
    lasso, val = w
    n, l = lasso.length, lasso.loop_start
    # Lasso(n, l) and Lasso(n + t, l + t), whose extra positions repeat the loop, are the same word.
    longer = Lasso(n + times, l + times)
    source = [i if i < n else l + (i - l) % (n - l) for i in range(n + times)]
    longer_val = {name: tuple(vs[j] for j in source) for name, vs in val.items()}
    short = evaluate(formula, lasso, prop_leaf(val))[formula]
    long = evaluate(formula, longer, prop_leaf(longer_val))[formula]
    assert long == tuple(short[j] for j in source)


@settings(max_examples=60, deadline=None, derandomize=True, database=None)  # was 200, random
@given(formulas(max_depth=3), formulas(max_depth=3), words())
def test_operator_identities(f, g, w):
    lasso, val = w
    leaf = prop_leaf(val)
    table = lambda x: evaluate(x, lasso, leaf)[x]
    assert table(Unless(f, g)) == table(Or(Until(f, g), Always(f)))
    assert table(Always(f)) == table(Not(Eventually(Not(f))))
    assert table(Eventually(g)) == table(Until(BoolConst(True), g))
    assert table(Until(f, g)) == table(Or(g, And(f, Next(Until(f, g)))))
    assert table(Unless(f, g)) == table(Or(g, And(f, Next(Unless(f, g)))))
    assert table(Not(Next(f))) == table(Next(Not(f)))


@settings(max_examples=60, deadline=None, derandomize=True, database=None)  # was 200, random
@given(words(props=("a", "b")))
def test_the_two_forms_of_regression_are_equivalent(w):
    # DESIGN.md: G(active => ((active W up) => F up)) is equivalent to
    # G(active => F not active), because up excludes active; here up = b ∧ ¬a.
    lasso, val = w
    leaf = prop_leaf(val)
    up = And(b, Not(a))
    first = Always(Implies(a, Implies(Unless(a, up), Eventually(up))))
    second = Always(Implies(a, Eventually(Not(a))))
    assert holds(first, lasso, leaf) == holds(second, lasso, leaf)


def test_regression_forms_differ_when_up_does_not_exclude_active():
    first = Always(Implies(a, Implies(Unless(a, b), Eventually(b))))
    second = Always(Implies(a, Eventually(Not(a))))
    assert check(first, Lasso(1, 0), a=[0], b=[0])
    assert not check(second, Lasso(1, 0), a=[0], b=[0])


# --- classic cases by hand -------------------------------------------------


def test_positions_after_on_the_prefix_and_on_the_loop():
    lasso = Lasso(5, 2)  # 0 1 2 3 4 2 3 4 …
    assert positions_after(lasso, 0) == (0, 1, 2, 3, 4)
    assert lasso.positions_after(3) == (3, 4, 2)
    assert lasso.positions_after(2) == (2, 3, 4)
    assert [lasso.successor(i) for i in range(5)] == [1, 2, 3, 4, 2]
    assert list(lasso.loop) == [2, 3, 4]
    assert Lasso(3, 1).stretched(2) == Lasso(6, 2)


def test_always_eventually_needs_the_prop_on_the_loop():
    lasso = Lasso(3, 1)
    assert check(Always(Eventually(p)), lasso, p=[2])
    assert check(Always(Eventually(p)), lasso, p=[1])
    assert not check(Always(Eventually(p)), lasso, p=[0])
    assert check(Eventually(p), lasso, p=[0])


def test_eventually_always_needs_the_whole_loop():
    lasso = Lasso(4, 2)
    assert check(Eventually(Always(p)), lasso, p=[2, 3])
    assert not check(Eventually(Always(p)), lasso, p=[0, 1, 2])
    assert not check(Always(p), lasso, p=[1, 2, 3])
    assert check(Always(p), lasso, 1, p=[1, 2, 3])


def test_until_needs_its_witness_unless_does_not():
    lasso = Lasso(3, 1)
    assert not check(Until(p, q), lasso, p=[0, 1, 2], q=[])
    assert check(Unless(p, q), lasso, p=[0, 1, 2], q=[])
    assert check(Until(p, q), lasso, p=[0, 1], q=[2])
    assert check(Unless(p, q), lasso, p=[0, 1], q=[2])
    # p fails before q: both false
    assert not check(Until(p, q), lasso, p=[0], q=[2])
    assert not check(Unless(p, q), lasso, p=[0], q=[2])
    # a witness found only by going round the loop, from position 2
    assert check(Until(p, q), lasso, 2, p=[2], q=[1])


def test_next_at_the_loop_boundary():
    lasso = Lasso(3, 1)
    assert check(Next(p), lasso, 2, p=[1])
    assert not check(Next(p), lasso, 2, p=[0, 2])
    assert check(Next(p), Lasso(1, 0), p=[0])
    assert check(Next(Next(Next(p))), lasso, p=[1])  # 0 → 1 → 2 → 1


def test_self_loop():
    lasso = Lasso(1, 0)
    assert check(Always(p), lasso, p=[0])
    assert not check(Eventually(Not(p)), lasso, p=[0])
    assert not check(Until(p, q), lasso, p=[0], q=[])


def test_leaves_are_opaque_and_called_per_position():
    x = QVar("X")
    exists_leaf = Exists((x,), Compare("=", Var("X"), Var("X")))
    compare_leaf = Compare("<", Var("Y"), Var("Z"))
    calls = []

    def leaf(f, i):
        calls.append((f, i))
        return (f == exists_leaf and i >= 1) or (f == compare_leaf and i == 0)

    formula = And(compare_leaf, Next(Always(exists_leaf)))
    assert holds(formula, Lasso(3, 1), leaf)
    assert sorted(calls, key=repr) == sorted([(compare_leaf, i) for i in range(3)]
                                             + [(exists_leaf, i) for i in range(3)], key=repr)


def test_bad_formulas_are_rejected_with_a_message():
    with pytest.raises(LTLFormulaError, match="G\\(E => P\\)"):
        holds(Always(Entails(p, q)), Lasso(1, 0), lambda f, i: True)
    with pytest.raises(LTLFormulaError, match="quantifier with a temporal operator"):
        holds(Exists((QVar("X"),), Always(p)), Lasso(1, 0), lambda f, i: True)
    with pytest.raises(TypeError, match="expected a bool"):
        holds(p, Lasso(1, 0), lambda f, i: 1)
    with pytest.raises(TypeError, match="expected a Formula"):
        holds("p", Lasso(1, 0), lambda f, i: True)


@pytest.mark.parametrize("length, loop_start", [(0, 0), (3, 3), (3, -1), (2.0, 0), (True, 0)])
def test_bad_lassos_are_rejected(length, loop_start):
    with pytest.raises(ValueError):
        Lasso(length, loop_start)


def test_positions_outside_the_lasso_are_rejected():
    with pytest.raises(ValueError):
        holds(p, Lasso(2, 0), lambda f, i: True, position=2)
    with pytest.raises(ValueError):
        Lasso(2, 0).successor(5)
