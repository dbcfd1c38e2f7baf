"""Queries in Prolog order: SLD left to right, rules and facts in source order,
percept facts in arrival order; negation as failure, forall, once, exact
arithmetic, lists, functions, recursion and its limits."""

from __future__ import annotations


import pytest
from rt_support import condition, first, program, solutions, store

from tr_proofs.diagnostics import RuntimeEvalError, UnsupportedError
from tr_proofs.lang import ast as A
from tr_proofs.logic.theory import load_theory
from tr_proofs.runtime.solve import Solver
from tr_proofs.runtime.store import BeliefStore
from tr_proofs.syntax.parser import parse_term

FAMILY = program(
    """
def person ::= ann | bob | cy | dee
percept child_of(person, person), male(person), age_is(person, int)
rel parent(?person)
parent(P) <= child_of(_, P)
rel colour(?atom)
colour(red)
colour(green)
colour(blue)
rel greater(!num, !num, ?num)
greater(A, B, C) :: A > B <= C = A
greater(A, B, C) :: B >= A <= C = B
rel sum_list(!list(num), ?num)
sum_list([], 0)
sum_list([H,..T], N) <= sum_list(T, M) & N = H+M
rel len(!list(term), ?int)
len([], 0)
len([_,..T], N) <= len(T, M) & N = M + 1
fun op_dir(atom) -> atom
op_dir(left) -> right
op_dir(right) -> left
op_dir(_) -> centre
fun factorial(nat) -> nat
factorial(0) -> 1
factorial(N) :: N1 = N-1 & type(N1, nat) -> N*factorial(N1)
fun half(int) -> int
half(N) :: N mod 2 = 0 -> N // 2
"""
)


# ------------------------------------------------------------ solution order


def test_rules_and_facts_are_tried_in_source_order():
    assert [s["C"] for s in solutions(FAMILY, "colour(C)")] == ["red", "green", "blue"]


def test_percept_facts_are_tried_in_arrival_order():
    one = first(FAMILY, "male(X)", "male(cy)", "male(bob)")
    other = first(FAMILY, "male(X)", "male(bob)", "male(cy)")
    assert one == {"X": "cy"} and other == {"X": "bob"}


def test_conjunction_left_to_right_with_backtracking():
    facts = ("child_of(cy, ann)", "child_of(dee, bob)", "male(dee)")
    # the first parent (ann) has no male child: backtrack to bob
    assert first(FAMILY, "child_of(C, P) & male(C)", *facts) == {"C": "dee", "P": "bob"}
    assert solutions(FAMILY, "colour(C) & C \\= green") == [{"C": "red"}, {"C": "blue"}]


def test_relation_rules_run_through_percepts():
    sols = solutions(FAMILY, "parent(P)", "child_of(cy, bob)", "child_of(dee, ann)", "child_of(ann, bob)")
    assert [s["P"] for s in sols] == ["bob", "ann", "bob"]


def test_a_committed_rule_stops_later_rules():
    # greater(A, B, C) :: A > B <= C = A   commits when A > B
    assert solutions(FAMILY, "greater(5, 3, C)") == [{"C": "5"}]
    assert solutions(FAMILY, "greater(3, 5, C)") == [{"C": "5"}]
    # the commit holds even when the body then fails: the second rule is not tried
    assert solutions(FAMILY, "greater(5, 3, 3)") == []


def test_bindings_given_by_the_caller_are_used_and_returned():
    sols = solutions(FAMILY, "male(X) & age_is(X, A)", "male(bob)", "age_is(bob, 40)", bindings={"X": parse_term("bob")})
    assert sols == [{"X": "bob", "A": "40"}]


# ------------------------------------------------------ negation and friends


def test_negation_as_failure_on_a_ground_goal():
    facts = ("male(bob)",)
    assert first(FAMILY, "not male(ann)", *facts) == {}
    assert first(FAMILY, "not male(bob)", *facts) is None
    # an anonymous variable inside the negation is existential
    assert first(FAMILY, "not child_of(_, ann)", "child_of(cy, bob)") == {}
    assert first(FAMILY, "not child_of(_, bob)", "child_of(cy, bob)") is None


def test_negation_of_a_non_ground_goal_is_a_clear_error():
    with pytest.raises(RuntimeEvalError) as err:
        solutions(FAMILY, "not male(X)", "male(bob)")
    message = str(err.value)
    assert "negation as failure" in message and "X is unbound" in message


def test_not_exists_makes_a_variable_local():
    assert first(FAMILY, "not exists X male(X)") == {}
    assert first(FAMILY, "not exists X male(X)", "male(cy)") is None


def test_exists_does_not_bind_the_callers_variable_of_the_same_name():
    sols = solutions(FAMILY, "(exists X male(X)) & age_is(X, 3)", "male(bob)", "age_is(cy, 3)")
    assert sols == [{"X": "cy"}]


def test_forall_from_the_manual():
    # each parent who only has male children aged over 17
    facts = (
        "child_of(cy, ann)", "child_of(dee, ann)", "child_of(bob, dee)",
        "male(cy)", "male(dee)", "male(bob)",
        "age_is(cy, 20)", "age_is(dee, 18)", "age_is(bob, 12)",
    )
    query = "child_of(_, P) & forall C (child_of(C, P) => exists A (male(C) & age_is(C, A) & A > 17))"
    assert [s["P"] for s in solutions(FAMILY, query, *facts)] == ["ann", "ann"]


def test_once_commits_to_the_first_solution():
    assert solutions(FAMILY, "once colour(C)") == [{"C": "red"}]
    assert solutions(FAMILY, "once (colour(C) & C \\= red)") == [{"C": "green"}]


# ---------------------------------------------------------------- arithmetic


@pytest.mark.parametrize(
    "query, holds",
    [
        ("0.1 + 0.2 = 0.3", True),  # exact rationals, not floats
        ("3 = 3.0", True),  # numbers compared by value
        ("3 == 3.0", True),
        ("7 // 2 = 3", True),
        ("-7 // 2 = -3", True),  # truncating integer division
        ("-7 mod 2 = 1", True),  # mod takes the sign of the divisor
        ("-7 rem 2 = -1", True),  # rem takes the sign of the dividend
        ("2 ** 10 = 1024", True),
        ("7 / 2 = 3.5", True),
        ("1 / 3 * 3 = 1", True),
        ("abs(-2.5) = 2.5", True),
        ("round(2.5) = 3", True),
        ("floor(-0.5) = -1", True),
        ("2 =< 2", True),
        ("2 >= 3", False),
        ("1 < 1.5", True),
        ("2 > 1.5", True),
        ("3 \\= 3.0", False),
        ("a \\= b", True),
        ("1 @< a", True),  # the standard order: numbers, atoms, strings, compounds, lists
        ("a @< \"s\"", True),
        ("\"s\" @< f(x)", True),
        ("f(x) @< g(a, b)", True),  # arity first
        ("g(z) @< f(a, a)", True),
        ("f(a, b) @< [a]", True),
        ("#[a, b, c] = 3", True),
        ("#\"abc\" = 3", True),
        ("b in [a, b]", True),
        ("c in [a, b]", False),
        ("[a, b] <> [c] = [a, b, c]", True),
        ("\"ab\" ++ \"c\" = \"abc\"", True),
        ("f(X, b) = f(a, Y) & X == a & Y == b", True),
        ("f(X) =@ f(Y)", True),
        ("f(X, X) =@ f(Y, Z)", False),
    ],
)
def test_comparisons_and_arithmetic(query, holds):
    assert (first(FAMILY, query) is not None) == holds


def test_arithmetic_results_keep_int_and_num_apart():
    assert first(FAMILY, "X = 2 + 3") == {"X": "5"}
    assert first(FAMILY, "X = 2 + 0.5") == {"X": "2.5"}
    assert first(FAMILY, "X = 6 / 3") == {"X": "2.0"}
    assert first(FAMILY, "X = 1 / 3") == {"X": "1/3"}


def test_division_by_zero_and_arithmetic_on_unbound_variables_are_errors():
    with pytest.raises(RuntimeEvalError, match="division by zero"):
        first(FAMILY, "X = 1 / 0")
    with pytest.raises(RuntimeEvalError, match="Y is unbound"):
        first(FAMILY, "X = Y + 1")
    with pytest.raises(RuntimeEvalError, match="not a number"):
        first(FAMILY, "a < 1")


# --------------------------------------------------------------- lists


def test_list_patterns_unify_with_comma_dots():
    assert first(FAMILY, "[1, 2, 3] = [H,..T]") == {"H": "1", "T": "[2, 3]"}
    assert first(FAMILY, "[1] = [H,..T]") == {"H": "1", "T": "[]"}
    assert first(FAMILY, "[] = [_,..T]") is None
    assert first(FAMILY, "[1, 2, 3] = [A, B,..]") == {"A": "1", "B": "2"}
    assert first(FAMILY, "[X, 2,..T] = [1,..R] & R = [2, 3]") == {"X": "1", "T": "[3]", "R": "[2, 3]"}
    assert first(FAMILY, "[1, 2] = [X | Y]") == {"X": "1", "Y": "[2]"}


def test_in_enumerates_in_list_order():
    assert [s["X"] for s in solutions(FAMILY, "X in [c, a, b]")] == ["c", "a", "b"]
    with pytest.raises(RuntimeEvalError, match="`in` needs a list"):
        first(FAMILY, "X in L")


def test_append_reverse_and_member_built_ins():
    splits = solutions(FAMILY, "append(X, Y, [1, 2])")
    assert splits == [{"X": "[]", "Y": "[1, 2]"}, {"X": "[1]", "Y": "[2]"}, {"X": "[1, 2]", "Y": "[]"}]
    assert first(FAMILY, "append([1], [2, 3], Z)") == {"Z": "[1, 2, 3]"}
    assert first(FAMILY, "reverse([1, 2, 3], R)") == {"R": "[3, 2, 1]"}
    assert [s["X"] for s in solutions(FAMILY, "member(X, [b, a])")] == ["b", "a"]
    assert first(FAMILY, "length([a, b], N)") == {"N": "2"}


def test_isa_enumerates_a_finite_type_and_type_tests():
    assert [s["P"] for s in solutions(FAMILY, "isa(P, person)")] == ["ann", "bob", "cy", "dee"]
    assert first(FAMILY, "isa(bob, person)") == {}
    assert first(FAMILY, "isa(zed, person)") is None
    assert first(FAMILY, "type(3, nat) & type(-3, int) & type(2.5, num) & type([1], list(int))") == {}
    assert first(FAMILY, "type(-3, nat)") is None


def test_list_comprehension_collects_in_solution_order():
    assert first(FAMILY, "L = [C :: colour(C)]") == {"L": "[red, green, blue]"}


# --------------------------------------------------------------- functions


def test_function_takes_its_first_matching_rule():
    assert first(FAMILY, "X = op_dir(left)") == {"X": "right"}
    assert first(FAMILY, "X = op_dir(centre)") == {"X": "centre"}
    # function calls in arguments are evaluated before the call
    assert first(FAMILY, "D = left & D \\= op_dir(right)") is None


def test_function_with_a_commit_condition_and_recursion():
    assert first(FAMILY, "X = factorial(5)") == {"X": "120"}
    with pytest.raises(RuntimeEvalError, match="no rule of the function half applies to half\\(3\\)"):
        first(FAMILY, "X = half(3)")


# --------------------------------------------------------------- recursion


def test_recursive_relations_from_the_manual():
    assert first(FAMILY, "sum_list([1, 2, 3.5], N)") == {"N": "6.5"}


def test_long_recursion_uses_no_python_stack():
    # deeper than Python's default recursion limit of 1000 frames
    items = ", ".join(str(i) for i in range(1500))
    assert first(FAMILY, f"len([{items}], N)") == {"N": "1500"}


def test_corpus_stack_and_tower_relations(corpus_dir):
    prog = load_theory(str(corpus_dir / "towers__towerBuilder.qlg")).program
    percepts = ("on_table(2)", "on(5, 2)", "on(9, 5)", "on_table(6)", "on(3, 9)")
    stacks = [s["S"] for s in solutions(prog, "stack(S)", *percepts)]
    assert stacks == ["[2]", "[6]", "[5, 2]", "[9, 5, 2]", "[3, 9, 5, 2]"]
    assert first(prog, "tower([3, 9, 5, 2])", *percepts) == {}
    assert first(prog, "tower([9, 5, 2])", *percepts) is None  # 3 is on 9
    assert first(prog, "clear(3) & clear(6) & not clear(2)", *percepts) == {}


def test_runaway_recursion_ends_at_the_step_limit():
    prog = program("rel loop(?int)\nloop(X) <= loop(X)\nrel count(!int)\ncount(N) <= count(N + 1)")
    solver = Solver(prog, step_limit=2_000)
    for query in ("loop(1)", "count(0)"):
        # the limit ends the search (how fast is bench/'s concern, not a timed assert)
        with pytest.raises(RuntimeEvalError, match="did not finish within 2000 steps"):
            first(prog, query, solver=solver)


def test_runaway_recursion_through_negation_and_functions_is_a_clear_error():
    prog = program("rel p(!int)\np(X) <= not p(X)\nfun f(int) -> int\nf(N) -> f(N + 1)")
    with pytest.raises(RuntimeEvalError, match="nest more than"):
        first(prog, "p(1)")
    with pytest.raises(RuntimeEvalError, match="nest more than"):
        first(prog, "X = f(0)")


# --------------------------------------------------------------- unsupported


def test_unsupported_constructs_are_named_with_their_line():
    prog = program('percept word(string)\nrel split(!string)\nsplit(S) <= S =? A ++ B')
    with pytest.raises(UnsupportedError) as err:
        first(prog, 'split("ab")')
    assert "=? pattern match" in str(err.value) and "line 3" in str(err.value)


def test_an_unknown_relation_is_unsupported_not_a_crash():
    with pytest.raises(UnsupportedError, match="the relation no_such/1"):
        first(FAMILY, "no_such(1)")


def test_solve_is_lazy_and_repeatable():
    solver = Solver(FAMILY)
    st = BeliefStore(FAMILY, [])
    cond = condition("colour(C)")
    it = solver.solve(cond, st, {})
    assert next(it) == {"C": A.Atom("red")}
    # an independent query while the first is suspended
    assert solver.first(cond, st, {}) == {"C": A.Atom("red")}
    assert [s["C"].name for s in it] == ["green", "blue"]
    assert solver.first(condition("colour(C) & C = green"), store(FAMILY), {}) == {"C": A.Atom("green")}

