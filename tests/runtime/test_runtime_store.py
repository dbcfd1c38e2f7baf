"""The belief store: typed ground percept facts in arrival order, do facts."""

from __future__ import annotations

import pytest
from rt_support import bottle_program, facts, program, shown

from tr_proofs.diagnostics import InputError
from tr_proofs.runtime.store import BeliefStore
from tr_proofs.syntax.parser import parse_term

PROG = program(
    """
def thing ::= bottle | drop | ...
def dist ::= close | near | far
def block ::= (1 .. 16)
percept see(thing, dist, num), holding(), count(int), tower(list(block))
durative move(num)
rel near_to(thing)
near_to(T) <= see(T, near, _)
"""
)


def test_facts_keep_their_arrival_order_and_a_repeat_is_kept_once():
    st = BeliefStore(PROG, facts("see(drop, far, 1)", "see(bottle, near, 0.5)", "see(drop, far, 1.0)"))
    assert shown(st.percepts) == ["see(drop, far, 1)", "see(bottle, near, 0.5)"]
    assert shown(st.facts("see", 3)) == ["see(drop, far, 1)", "see(bottle, near, 0.5)"]
    assert st.facts("holding", 0) == ()


def test_an_open_enumeration_accepts_atoms_it_does_not_name():
    st = BeliefStore(PROG, facts("see(cup, close, 2)"))
    assert len(st) == 1


def test_a_zero_argument_percept_may_be_written_as_an_atom():
    st = BeliefStore(PROG, facts("holding"))
    assert shown(st.percepts) == ["holding()"]


@pytest.mark.parametrize(
    "fact, message",
    [
        ("see(bottle, nowhere, 1)", "nowhere is not a value of type dist (close | near | far)"),
        ("see(bottle, near)", "percept see takes 3 arguments, not 2"),
        ("see(bottle, X, 1)", "is not ground"),
        ("see(bottle, near, far)", "far is not a number"),
        ("count(2.5)", "2.5 is not an int"),
        ("tower([1, 17])", "17 is not in block (1 .. 16)"),
        ("near_to(bottle)", "near_to is not a declared percept"),
        ("move(3)", "move is not a declared percept"),
        ("3", "is not a percept fact"),
    ],
)
def test_a_bad_percept_fact_is_an_input_error_naming_it(fact, message):
    with pytest.raises(InputError) as err:
        BeliefStore(PROG, [parse_term(fact)])
    assert message in str(err.value)


def test_every_bad_fact_is_reported_at_once():
    with pytest.raises(InputError) as err:
        BeliefStore(PROG, facts("count(a)", "see(bottle, near, 1)", "holding(1)"))
    assert len(err.value.diagnostics) == 2


def test_do_facts_are_compared_by_value():
    st = BeliefStore(PROG, [], facts("move(3)"))
    assert st.does(parse_term("move(3.0)"))
    assert not st.does(parse_term("move(4)"))
    again = st.with_do(facts("move(4)"))
    assert again.does(parse_term("move(4)")) and not again.does(parse_term("move(3)"))


def test_show_lists_the_facts_for_error_messages():
    st = BeliefStore(bottle_program(), facts("see(bottle, far, left)"))
    assert st.show() == "see(bottle, far, left)"
    assert BeliefStore(bottle_program(), []).show() == "(no percept facts)"
