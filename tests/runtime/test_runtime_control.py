"""Control actions between consecutive action tuples."""

from __future__ import annotations

import pytest
from rt_support import bottle_program, facts, program

from tr_proofs.runtime.control import ControlAction, control_actions

BOTTLE = bottle_program()
MIXED = program("durative move(num), turn(atom, num)\ndiscrete beep(int), say(atom)")


def controls(old, new, prog=BOTTLE) -> set[str]:
    return {str(c) for c in control_actions(facts(*old), facts(*new), prog)}


def test_the_papers_walk_through():
    assert controls([], ["move(3.0)"]) == {"start(move(3.0))"}
    assert controls(["move(3.0)"], ["move(4.5)", "turn(right, 0.5)"]) == {
        "start(turn(right, 0.5))", "mod(move(3.0), move(4.5))",
    }
    assert controls(["move(3.0)"], []) == {"stop(move(3.0))"}


def test_numbers_are_compared_by_value():
    assert controls(["move(3)"], ["move(3.0)"]) == {"continue(move(3.0))"}
    assert controls(["turn(left, 0.50)"], ["turn(left, 0.5)"]) == {"continue(turn(left, 0.5))"}


def test_matching_is_by_functor_and_arity_whatever_the_order():
    got = controls(["turn(right, 0.5)", "move(3.0)"], ["move(3.0)", "turn(left, 0.5)"])
    assert got == {"continue(move(3.0))", "mod(turn(right, 0.5), turn(left, 0.5))"}


def test_continue_is_not_sent():
    (c,) = control_actions(facts("move(1)"), facts("move(1)"), BOTTLE)
    assert c.kind == "continue" and not c.sent
    assert all(c.sent for c in control_actions(facts("move(1)"), facts("turn(left, 1)"), BOTTLE))


def test_discrete_actions_are_sent_once_and_never_stopped_or_modified():
    assert controls([], ["beep(1)"], MIXED) == {"start(beep(1))"}
    assert controls(["beep(1)"], ["beep(1)"], MIXED) == {"continue(beep(1))"}  # not sent again
    assert controls(["beep(1)"], [], MIXED) == set()  # nothing running to stop
    assert controls(["beep(1)"], ["beep(2)"], MIXED) == {"start(beep(2))"}  # a new discrete action
    assert controls(["beep(1)", "move(2)"], ["say(hi)"], MIXED) == {"start(say(hi))", "stop(move(2))"}


def test_control_actions_print_as_teleor_source():
    (a,) = facts("turn(right, 0.5)")
    (b,) = facts("move(3.0)")
    assert str(ControlAction("start", None, a)) == "start(turn(right, 0.5))"
    assert str(ControlAction("stop", b, None)) == "stop(move(3.0))"
    with pytest.raises(ValueError):
        ControlAction("pause", b, None)
