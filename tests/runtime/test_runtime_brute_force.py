"""Property: on random belief stores over Example 1's types, the rule chosen is
the first whose guard a brute-force evaluation finds true, with the first
inferable instance, all the way down the chain.

The brute force is independent of the solver: it enumerates every substitution
of a guard's variables over the finite universe of values, keeps those under
which every literal is a fact of the store, and takes as the first inferable
instance the one whose facts come first in arrival order, literal by literal
(the order in which SLD resolution meets them)."""

from __future__ import annotations

import itertools
from fractions import Fraction

from hypothesis import given, settings
from hypothesis import strategies as st
from rt_support import bottle_program

from tr_proofs.lang import ast as A
from tr_proofs.runtime.evaluate import evaluate_call
from tr_proofs.runtime.solve import Solver
from tr_proofs.runtime.store import BeliefStore

PROGRAM = bottle_program()
SOLVER = Solver(PROGRAM)
THINGS = ["bottle", "drop", "cup"]  # cup: an atom the open type thing does not name
DISTS = ["close", "near", "far"]
DIRS = ["left", "centre", "right"]


# ---- a tiny term model of its own: atoms are str, numbers Fraction, compounds tuples


def py(t: A.Term):
    if isinstance(t, A.Atom):
        return t.name
    if isinstance(t, A.Num):
        return t.value
    if isinstance(t, A.Var):
        return ("?", t.name)
    if isinstance(t, A.Compound):
        return (t.functor,) + tuple(py(a) for a in t.args)
    raise TypeError(t)


def is_var(x) -> bool:
    return isinstance(x, tuple) and len(x) == 2 and x[0] == "?"


def subst(x, theta: dict):
    if is_var(x):
        return theta.get(x[1], x)
    if isinstance(x, tuple):
        return (x[0],) + tuple(subst(a, theta) for a in x[1:])
    return x


def variables(x, out: list) -> list:
    if is_var(x):
        out.append(x[1])
    elif isinstance(x, tuple):
        for a in x[1:]:
            variables(a, out)
    return out


def literals(guard: A.Condition) -> list:
    if isinstance(guard, A.Truth):
        return [] if guard.value else None
    if isinstance(guard, A.Query):
        return [py(guard.term)]
    if isinstance(guard, A.Conj):
        out = []
        for item in guard.items:
            out += literals(item)
        return out
    raise TypeError(f"the brute force handles conjunctions of percept queries only: {guard!r}")


def rename_anonymous(lits: list) -> list:
    counter = itertools.count()

    def walk(x):
        if is_var(x) and x[1] == "_":
            return ("?", f"_{next(counter)}")
        if isinstance(x, tuple) and not is_var(x):
            return (x[0],) + tuple(walk(a) for a in x[1:])
        return x

    return [walk(lit) for lit in lits]


def brute_first_instance(guard: A.Condition, params: dict, facts: list):
    """The first inferable instance of the guard under ``params``, or None."""
    lits = literals(guard)
    if lits is None:
        return None
    lits = [subst(lit, params) for lit in rename_anonymous(lits)]
    names = sorted({v for lit in lits for v in variables(lit, [])})
    universe = THINGS + DISTS + DIRS + [Fraction(v) for v in ("3.0", "1.0", "4.5", "0.5")]
    best = None
    for values in itertools.product(universe, repeat=len(names)):
        theta = dict(zip(names, values))
        ground = [subst(lit, theta) for lit in lits]
        if all(g in facts for g in ground):
            key = tuple(facts.index(g) for g in ground)
            if best is None or key < best[0]:
                best = (key, theta)
    return None if best is None else {**params, **best[1]}


def brute_chain(call, facts: list):
    """(chain of (call, rule), actions, the call with no fireable rule or None)
    by brute force."""
    out = []
    while True:
        proc = PROGRAM.procedures[call[0]].definition
        params = {p.name: a for p, a in zip(proc.params, call[1:])}
        for index, rule in enumerate(proc.rules, start=1):
            theta = brute_first_instance(rule.guard, params, facts)
            if theta is not None:
                break
        else:
            return out, (), call
        out.append((call, index))
        items = tuple(subst(py(t), theta) for t in rule.action.items)
        if len(items) == 1 and items[0][0] in PROGRAM.procedures:
            call = items[0]
            continue
        return out, items, None


fact_st = st.tuples(st.sampled_from(THINGS), st.sampled_from(DISTS), st.sampled_from(DIRS))
task_st = st.one_of(
    st.tuples(st.just("get_close_to"), st.sampled_from(THINGS)),
    st.tuples(st.just("approach_until"), st.sampled_from(DISTS), st.sampled_from(THINGS), st.just(Fraction("3.0")), st.just(Fraction("1.0"))),
)


def to_term(x) -> A.Term:
    if isinstance(x, str):
        return A.Atom(x)
    if isinstance(x, Fraction):
        return A.Num(x, False, "")
    return A.Compound(x[0], tuple(to_term(a) for a in x[1:]))


@settings(max_examples=300, deadline=None)
@given(seen=st.lists(fact_st, max_size=6), task=task_st)
def test_the_chosen_rule_is_the_first_whose_guard_brute_force_finds_true(seen, task):
    facts_in_order = []
    for thing, dist, direction in seen:
        fact = ("see", thing, dist, direction)
        if fact not in facts_in_order:  # the store is a set; a repeat keeps its first place
            facts_in_order.append(fact)
    store = BeliefStore(PROGRAM, [to_term(("see",) + tuple(f)) for f in seen])
    ev = evaluate_call(PROGRAM, to_term(task), store, SOLVER, allow_incomplete=True)

    expected_chain, expected_actions, stuck = brute_chain(task, facts_in_order)
    assert [(py(f.call), f.rule) for f in ev.firings] == expected_chain
    assert tuple(py(a) for a in ev.actions) == expected_actions
    assert ev.complete == (stuck is None)
    assert (None if ev.stuck_call is None else py(ev.stuck_call)) == stuck
    # the closed world of do: the task, the chain (down to a stuck call), the
    # primitive actions of the last fired rule, and nothing else
    calls = {c for c, _ in expected_chain} | ({stuck} if stuck is not None else set())
    assert {py(t) for t in ev.do_facts} == calls | set(expected_actions)
