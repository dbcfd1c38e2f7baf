"""The bounded lasso encoding of LTL (tr_proofs.encode.ltl) against the
reference semantics (tr_proofs.logic.ltl).

A wrong encoding makes the whole tool unsound, so the tests are differential:
on fixed lassos Z3's values must be the reference values (and the only
solution); on symbolic lassos every model must decode to a lasso the
reference accepts, and every "unsat" at bound k must survive brute force over
all lassos of exactly k positions.
"""

from __future__ import annotations

from itertools import product

import pytest
import z3
from hypothesis import event, given, settings
from hypothesis import strategies as st

from tr_proofs.diagnostics import InternalError
from tr_proofs.encode.ltl import (
    LassoEncodingError,
    LassoUnrolling,
    LoopStructure,
    encode_holds,
    encode_lasso,
    term_count,
)
from tr_proofs.lang.formula import (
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
    Prop,
    Unless,
    Until,
)
from tr_proofs.logic.ltl import Lasso, LTLFormulaError, evaluate, holds, ltl_nodes

p, q, e = Prop("p"), Prop("q"), Prop("e")


# --- strategies and helpers ------------------------------------------------


def examples(n: int):
    """A fixed, derandomised sample of n examples (a bug hunt raises n and
    drops derandomize): each count is the smallest tried that still fails on
    the deliberate breaks listed in the README's test section."""
    return settings(max_examples=n, deadline=None, derandomize=True, database=None)



UNARY = (Not, Next, Always, Eventually)
BINARY = (And, Or, Implies, Iff, Until, Unless)


def formulas(props=("p", "q"), max_depth=4):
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
    n = draw(st.integers(1, max_length))
    lasso = Lasso(n, draw(st.integers(0, n - 1)))
    val = {name: tuple(draw(st.lists(st.booleans(), min_size=n, max_size=n))) for name in props}
    return lasso, val


def solve(solver: z3.Solver, *assumptions) -> bool:
    """sat → True, unsat → False; unknown is a test failure, never a verdict."""
    result = solver.check(*assumptions)
    if result == z3.unknown:
        raise RuntimeError(f"z3 returned unknown: {solver.reason_unknown()}")
    return result == z3.sat


class Props:
    """Z3 Booleans for props at positions, created on demand (a leaf callback)."""

    def __init__(self, tag: str):
        self.tag = tag
        self.vars: dict[tuple[str, int], z3.BoolRef] = {}

    def __call__(self, f: Formula, i: int) -> z3.BoolRef:
        if not isinstance(f, Prop):
            raise AssertionError(f"unexpected leaf {f!r}")
        return self.var(f.name, i)

    def var(self, name: str, i: int) -> z3.BoolRef:
        key = (name, i)
        if key not in self.vars:
            self.vars[key] = z3.Bool(f"{self.tag}.{name}@{i}")
        return self.vars[key]

    def fix(self, val: dict) -> list[z3.BoolRef]:
        return [self.var(name, i) == v for name, vs in val.items() for i, v in enumerate(vs)]

    def decode(self, model: z3.ModelRef, names, n: int) -> dict:
        return {name: tuple(z3.is_true(model.eval(self.var(name, i), model_completion=True)) for i in range(n))
                for name in names}


def prop_leaf(val):
    return lambda f, i: val[f.name][i]


def valuations(names, n):
    for bits in product((False, True), repeat=len(names) * n):
        yield {name: bits[j * n:(j + 1) * n] for j, name in enumerate(names)}


def satisfying_lassos(formula, k, names):
    """Brute force: every (loop start, valuation) of exactly k positions where formula holds."""
    return {(l, tuple(sorted(val.items())))
            for l in range(k) for val in valuations(names, k)
            if holds(formula, Lasso(k, l), prop_leaf(val))}


# --- (a) fixed lassos: the values are the reference values, and unique ----


@examples(100)  # was 150, random
@given(formulas(props=("p", "q", "r"), max_depth=4), words())
def test_on_a_fixed_lasso_every_value_is_the_reference_value_and_unique(formula, w):
    lasso, val = w
    loop = LoopStructure.selectors(lasso.length)
    props = Props("a")
    enc = encode_lasso(formula, loop, props)
    s = z3.Solver()
    s.add(*enc.constraints, loop.choose(lasso.loop_start), *props.fix(val))
    assert solve(s), "the definitions must have a solution for every lasso"
    model = s.model()
    reference = evaluate(formula, lasso, prop_leaf(val))
    for sub in ltl_nodes(formula):
        assert enc.truth(model, sub) == reference[sub], (sub, lasso, val)
    pairs = [(sub, i) for sub in ltl_nodes(formula) for i in range(lasso.length)]
    # nothing else satisfies the constraints: the encoding defines the values
    s.add(z3.Or(*[enc.at(i, sub) != z3.BoolVal(reference[sub][i]) for sub, i in pairs]))
    assert not solve(s)


@settings(max_examples=100, deadline=None)
@given(formulas(props=("p", "q", "r")), words())
def test_encode_holds_verdict_on_a_fixed_lasso(formula, w):
    lasso, val = w
    expected = holds(formula, lasso, prop_leaf(val))
    for phi, truth in ((formula, expected), (Not(formula), not expected)):
        loop = LoopStructure.selectors(lasso.length)
        props = Props("h")
        s = z3.Solver()
        s.add(encode_holds(phi, lasso.length, loop, props), loop.choose(lasso.loop_start), *props.fix(val))
        assert solve(s) == truth, (phi, lasso, val)


# --- (b) symbolic lassos: models are real, unsat is real -------------------


@examples(120)  # was 200, random
@given(formulas(), st.integers(1, 4))
def test_models_decode_to_satisfying_lassos_and_unsat_survives_brute_force(formula, k):
    for phi in (formula, Not(formula)):
        loop = LoopStructure.selectors(k)
        props = Props("b")
        s = z3.Solver()
        s.add(encode_holds(phi, k, loop, props))
        sat = solve(s)
        event("sat" if sat else "unsat")
        if sat:
            model = s.model()
            lasso = loop.lasso(model)
            val = props.decode(model, ("p", "q"), k)
            assert holds(phi, lasso, prop_leaf(val)), (phi, lasso, val)
        else:
            assert not satisfying_lassos(phi, k, ("p", "q")), (phi, k)


@examples(30)  # was 40, random
@given(formulas(max_depth=3), st.integers(1, 3))
def test_models_are_exactly_the_satisfying_lassos(formula, k):
    loop = LoopStructure.selectors(k)
    props = Props("c")
    s = z3.Solver()
    s.add(encode_holds(formula, k, loop, props))
    names = ("p", "q")
    found = set()
    while solve(s):
        model = s.model()
        l = loop.loop_start(model)
        val = props.decode(model, names, k)
        found.add((l, tuple(sorted(val.items()))))
        s.add(z3.Or(z3.Not(loop.choose(l)), z3.Not(z3.And(*props.fix(val)))))
    assert found == satisfying_lassos(formula, k, names)


# --- two sequences driven by one set of selectors ---------------------------


def coupled_brute_force(phi, psi, k):
    """Exists a loop start j, state values of p (k positions) and env values
    of e (2k positions) with e at 2i equal to p at i, phi on Lasso(k, j),
    psi on Lasso(2k, 2j)?"""
    for j in range(k):
        states = [val for val in valuations(("p",), k) if holds(phi, Lasso(k, j), prop_leaf(val))]
        for val in states:
            for odd in product((False, True), repeat=k):
                env = tuple(x for i in range(k) for x in (val["p"][i], odd[i]))
                if holds(psi, Lasso(2 * k, 2 * j), prop_leaf({"e": env})):
                    return True
    return False


@settings(max_examples=150, deadline=None)
@given(formulas(props=("p",), max_depth=3), formulas(props=("e",), max_depth=3), st.integers(1, 3))
def test_state_and_environment_sequences_share_the_loop(phi, psi, k):
    loop = LoopStructure.selectors(k)
    env_loop = loop.stretched(2)
    state, env = Props("s"), Props("e")
    s = z3.Solver()
    s.add(encode_holds(phi, k, loop, state), encode_holds(psi, 2 * k, env_loop, env))
    s.add(*[env.var("e", 2 * i) == state.var("p", i) for i in range(k)])  # ε_i agrees with state i
    sat = solve(s)
    event("sat" if sat else "unsat")
    if sat:
        model = s.model()
        j = loop.loop_start(model)
        assert env_loop.loop_start(model) == 2 * j
        assert holds(phi, Lasso(k, j), prop_leaf(state.decode(model, ("p",), k)))
        assert holds(psi, Lasso(2 * k, 2 * j), prop_leaf(env.decode(model, ("e",), 2 * k)))
    else:
        assert not coupled_brute_force(phi, psi, k), (phi, psi, k)


@st.composite
def two_sequence_words(draw, max_states=4):
    """A state lasso of k positions, its environment lasso of 2k, and values
    for p, q at the states and e, f at the environment positions."""
    k = draw(st.integers(1, max_states))
    states = Lasso(k, draw(st.integers(0, k - 1)))
    # sometimes sparse, so that where on the loop a witness sits matters
    bit = st.booleans() if draw(st.booleans()) else st.sampled_from([False, False, False, True])
    bits = lambda n: tuple(draw(st.lists(bit, min_size=n, max_size=n)))
    return states, {"p": bits(k), "q": bits(k)}, {"e": bits(2 * k), "f": bits(2 * k)}


@examples(50)  # was 150, random
@given(formulas(props=("p", "q"), max_depth=3), formulas(props=("e", "f"), max_depth=3),
       two_sequence_words(), st.booleans())
def test_on_fixed_lassos_both_sequences_have_the_reference_values(phi, psi, w, incremental):
    # G F x and F G x (and G x, F x) of each random formula x: every loop position matters
    phi, psi = (Or(Always(Eventually(x)), Eventually(Always(x))) for x in (phi, psi))
    states, state_val, env_val = w
    k, env_lasso = states.length, states.stretched(2)
    state, env = Props("fs"), Props("fe")
    s = z3.Solver()
    if incremental:
        unrolling = LassoUnrolling(s)
        encs = [unrolling.sequence("state").formula(phi, state), unrolling.sequence("env", 2).formula(psi, env)]
        for _ in range(k):
            unrolling.add_step()
        assumptions = [unrolling.activate()]
        s.add(*[lam == (j == states.loop_start) for j, lam in enumerate(unrolling.selectors)])
    else:
        loop = LoopStructure.selectors(k)
        encs = [encode_lasso(phi, loop, state), encode_lasso(psi, loop.stretched(2), env)]
        for enc in encs:
            s.add(*enc.constraints)
        assumptions = []
        s.add(loop.choose(states.loop_start))
    s.add(*state.fix(state_val), *env.fix(env_val))
    assert solve(s, *assumptions)
    model = s.model()
    differences = []
    for formula, enc, lasso, val in ((phi, encs[0], states, state_val), (psi, encs[1], env_lasso, env_val)):
        reference = evaluate(formula, lasso, prop_leaf(val))
        for sub in ltl_nodes(formula):
            assert enc.truth(model, sub) == reference[sub], (sub, lasso, val)
            differences += [enc.at(i, sub) != z3.BoolVal(reference[sub][i]) for i in range(lasso.length)]
    s.add(z3.Or(*differences))
    assert not solve(s, *assumptions)


# --- incremental solving ---------------------------------------------------


@settings(max_examples=80, deadline=None)
@given(formulas(props=("p",), max_depth=3), formulas(props=("e",), max_depth=3))
def test_incremental_bounds_agree_with_brute_force(phi, psi):
    s = z3.Solver()
    unrolling = LassoUnrolling(s)
    states = unrolling.sequence("state")
    env_seq = unrolling.sequence("env", positions_per_step=2)
    state, env = Props("is"), Props("ie")
    f = states.formula(phi, state, name="phi")
    g = env_seq.formula(psi, env, name="psi")
    for k in range(1, 4):
        assert unrolling.add_step() == k - 1
        s.add(env.var("e", 2 * (k - 1)) == state.var("p", k - 1))  # the per-state constraint, once
        act = unrolling.activate()
        if k == 1:
            s.add(f.holds, g.holds)
        sat = solve(s, act)
        event(f"bound {k} " + ("sat" if sat else "unsat"))
        if sat:
            model = s.model()
            lasso = unrolling.lasso(model)
            assert lasso == states.lasso(model) and lasso.length == k
            assert env_seq.lasso(model) == lasso.stretched(2)
            state_val = prop_leaf(state.decode(model, ("p",), k))
            env_val = prop_leaf(env.decode(model, ("e",), 2 * k))
            assert holds(phi, lasso, state_val)
            assert holds(psi, lasso.stretched(2), env_val)
            # every subformula's value at every position is the reference value
            for formula, enc, word, values in ((phi, f, lasso, state_val), (psi, g, lasso.stretched(2), env_val)):
                reference = evaluate(formula, word, values)
                for sub in ltl_nodes(formula):
                    assert enc.truth(model, sub) == reference[sub], (sub, word)
        else:
            assert not coupled_brute_force(phi, psi, k), (phi, psi, k)


@settings(max_examples=40, deadline=None)
@given(formulas(max_depth=3))
def test_incremental_verdicts_equal_one_shot_verdicts(formula):
    s = z3.Solver()
    unrolling = LassoUnrolling(s)
    inc = unrolling.sequence("state").formula(formula, Props("inc"))
    for k in range(1, 6):
        unrolling.add_step()
        act = unrolling.activate()
        if k == 1:
            s.add(inc.holds)
        one_shot = z3.Solver()
        one_shot.add(encode_holds(formula, k, LoopStructure.selectors(k), Props("one")))
        assert solve(s, act) == solve(one_shot), (formula, k)


@settings(max_examples=40, deadline=None)
@given(formulas(max_depth=3), st.integers(1, 5), st.data())
def test_unactivated_constraints_never_restrict_anything(formula, k, data):
    # What is asserted outside the bound literals is definitional: it has a
    # solution for any leaf values and any (at most one) chosen selector.
    s = z3.Solver()
    unrolling = LassoUnrolling(s)
    props = Props("d")
    f = unrolling.sequence("state").formula(formula, props)
    for _ in range(k):
        unrolling.add_step()
    f.at(k - 1)
    val = {name: tuple(data.draw(st.lists(st.booleans(), min_size=k, max_size=k))) for name in ("p", "q")}
    chosen = data.draw(st.one_of(st.none(), st.integers(0, k - 1)))
    selectors = [lam == (j == chosen) for j, lam in enumerate(unrolling.selectors)]
    assert solve(s, *props.fix(val), *selectors)


def test_formulas_and_sequences_added_late_catch_up():
    s = z3.Solver()
    unrolling = LassoUnrolling(s)
    unrolling.add_step()
    unrolling.add_step()
    props = Props("late")
    # G F p ∧ F G ¬p is unsat at every bound; registered after two steps
    f = unrolling.sequence("state").formula(And(Always(Eventually(p)), Eventually(Always(Not(p)))), props)
    s.add(f.holds)
    assert not solve(s, unrolling.activate())
    g = unrolling.sequence("env", 2).formula(Until(e, Not(e)), Props("late_env"))
    assert g.at(3) is not None and not solve(s, unrolling.activate())


# --- classic cases by hand -------------------------------------------------


def fixed_verdict(formula, lasso, **true_at) -> bool:
    val = {name: tuple(i in ps for i in range(lasso.length)) for name, ps in true_at.items()}
    loop = LoopStructure.selectors(lasso.length)
    props = Props("x")
    s = z3.Solver()
    s.add(encode_holds(formula, lasso.length, loop, props), loop.choose(lasso.loop_start), *props.fix(val))
    return solve(s)


def satisfiable_at(formula, k) -> bool:
    s = z3.Solver()
    s.add(encode_holds(formula, k, LoopStructure.selectors(k), Props("y")))
    return solve(s)


def test_always_eventually_on_the_loop():
    assert fixed_verdict(Always(Eventually(p)), Lasso(3, 1), p=[2])
    assert not fixed_verdict(Always(Eventually(p)), Lasso(3, 1), p=[0])


def test_eventually_always_needs_the_whole_loop():
    assert fixed_verdict(Eventually(Always(p)), Lasso(4, 2), p=[2, 3])
    assert not fixed_verdict(Eventually(Always(p)), Lasso(4, 2), p=[0, 1, 2])


def test_until_is_not_satisfied_by_waiting_forever_but_unless_is():
    for k in range(1, 7):
        assert not satisfiable_at(And(Until(p, q), Always(Not(q))), k)
        assert satisfiable_at(And(Unless(p, q), Always(Not(q))), k)
        assert not satisfiable_at(And(Always(p), Eventually(Not(p))), k)
    assert not fixed_verdict(Until(p, q), Lasso(2, 0), p=[0, 1], q=[])
    assert fixed_verdict(Unless(p, q), Lasso(2, 0), p=[0, 1], q=[])


def test_next_at_the_loop_boundary():
    # X X X p from 0 on Lasso(3, 1) reads position 1 (0 → 1 → 2 → 1)
    assert fixed_verdict(Next(Next(Next(p))), Lasso(3, 1), p=[1])
    assert not fixed_verdict(Next(Next(Next(p))), Lasso(3, 1), p=[0, 2])
    assert fixed_verdict(Next(p), Lasso(1, 0), p=[0])


def test_a_regression_counterexample_needs_a_loop():
    # ¬G(a => ((a W b) => F b)): a forever and b never, found at every bound
    a, b = Prop("p"), Prop("q")
    refuted = Not(Always(Implies(a, Implies(Unless(a, b), Eventually(b)))))
    for k in range(1, 5):
        loop = LoopStructure.selectors(k)
        props = Props("r")
        s = z3.Solver()
        s.add(encode_holds(refuted, k, loop, props))
        assert solve(s)
        model = s.model()
        val = props.decode(model, ("p", "q"), k)
        assert holds(refuted, loop.lasso(model), prop_leaf(val))


@pytest.mark.parametrize("incremental", [False, True])
def test_primed_environment_positions_inside_the_loop_count(incremental):
    # Env lasso 0 1 2 3 4 5 → 0 (states 0..2, loop to state 0): e holds only at
    # ε′_1 = position 3, so G F e holds and G F ¬e too; G e does not.
    values = (False, False, False, True, False, False)
    for formula, expected in ((Always(Eventually(e)), True), (Always(Eventually(Not(e))), True),
                              (Eventually(Always(e)), False), (Until(Not(e), And(e, Next(Not(e)))), True)):
        s = z3.Solver()
        leaf = lambda f, i: z3.BoolVal(values[i])
        if incremental:
            unrolling = LassoUnrolling(s)
            enc = unrolling.sequence("env", positions_per_step=2).formula(formula, leaf)
            for _ in range(3):
                unrolling.add_step()
            s.add(unrolling.selectors[0], enc.holds if expected else z3.Not(enc.holds))
            assert solve(s, unrolling.activate())
        else:
            loop = LoopStructure.selectors(3).stretched(2)
            s.add(loop.choose(0), encode_holds(formula if expected else Not(formula), 6, loop, leaf))
            assert solve(s)


# --- size ------------------------------------------------------------------


REGRESSION = Always(Implies(p, Implies(Unless(p, q), Eventually(q))))


@pytest.mark.parametrize("formula", [REGRESSION, Until(Until(p, q), Next(Always(Not(p))))])
def test_one_shot_size_grows_linearly_in_the_bound(formula):
    sizes = []
    for k in range(2, 12):
        enc = encode_lasso(formula, LoopStructure.selectors(k), Props("z"))
        sizes.append((enc.size.assertions, enc.size.aux_vars, term_count(enc.constraints)))
    steps = {tuple(b - a for a, b in zip(s0, s1)) for s0, s1 in zip(sizes, sizes[1:])}
    assert len(steps) == 1, steps


def test_incremental_size_grows_linearly_in_the_bound():
    s = z3.Solver()
    unrolling = LassoUnrolling(s)
    unrolling.sequence("state").formula(Not(REGRESSION), Props("w"))
    unrolling.sequence("env", 2).formula(Always(Implies(Unless(p, q), Eventually(q))), Props("v"))
    sizes = []
    for _ in range(10):
        unrolling.add_step()
        unrolling.activate()
        sizes.append((unrolling.size.permanent, unrolling.size.guarded, unrolling.size.aux_vars,
                      len(s.assertions())))
    steps = {tuple(b - a for a, b in zip(s0, s1)) for s0, s1 in zip(sizes[1:], sizes[2:])}
    assert len(steps) == 1, steps


# --- misuse is an error ----------------------------------------------------


def test_protocol_errors_are_raised():
    s = z3.Solver()
    unrolling = LassoUnrolling(s)
    f = unrolling.sequence("state").formula(p, Props("err"))
    with pytest.raises(LassoEncodingError, match="bound 0"):
        unrolling.activate()
    with pytest.raises(LassoEncodingError):
        f.at(0)
    unrolling.add_step()
    with pytest.raises(LassoEncodingError):
        f.at(1)
    assert issubclass(LassoEncodingError, InternalError)
    with pytest.raises(LassoEncodingError):
        encode_holds(p, 3, LoopStructure.selectors(2), Props("err"))


def test_a_model_without_one_selector_does_not_decode():
    loop = LoopStructure.selectors(3)
    s = z3.Solver()
    s.add(*[z3.Not(lit) for lit in loop.literals])
    assert solve(s)
    with pytest.raises(LassoEncodingError, match="exactly one"):
        loop.loop_start(s.model())


def test_bad_formulas_and_leaves_are_rejected():
    loop = LoopStructure.selectors(2)
    with pytest.raises(LTLFormulaError):
        encode_holds(Always(Entails(p, q)), 2, loop, Props("bad"))
    with pytest.raises(TypeError, match="expected a z3 BoolRef"):
        encode_holds(p, 2, loop, lambda f, i: 1)
    with pytest.raises(TypeError):
        encode_holds(p, 2, loop, lambda f, i: z3.Int("n"))


@pytest.mark.parametrize("targets", [(), ((2, None),), ((1, z3.Bool("t1")), (0, z3.Bool("t0"))),
                                     ((3, z3.Bool("t3")),)])
def test_bad_loop_structures_are_rejected(targets):
    with pytest.raises((ValueError, TypeError)):
        LoopStructure(3, targets)
