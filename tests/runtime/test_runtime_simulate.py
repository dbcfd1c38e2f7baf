"""Runs over percept batches: the paper's walk-through, commit_while and
or_while across re-evaluations, failures part way."""

from __future__ import annotations

import pytest
from rt_support import BOTTLE_THEORY, chain, facts, program, shown

from tr_proofs.diagnostics import InputError, UnsupportedError
from tr_proofs.logic.theory import load_theory
from tr_proofs.runtime.simulate import SimulationError, simulate
from tr_proofs.syntax.parser import parse_term


def run(theory_or_program, task, *batches, **kw):
    return simulate(theory_or_program, None if task is None else parse_term(task), [facts(*b) for b in batches], **kw)


def sent(step) -> set[str]:
    return {str(c) for c in step.sent}


def test_the_papers_walk_through_of_example_1_step_by_step():
    theory = load_theory(str(BOTTLE_THEORY))
    steps = run(theory, None, ["see(bottle, near, centre)"], ["see(bottle, far, right)"], ["see(bottle, close, centre)"])
    one, two, three = steps
    # the second rule of get_close_to(bottle), then approach_until's second rule
    assert chain(one.evaluation) == [("get_close_to(bottle)", 2), ("approach_until(close, bottle, 3.0, 1.0)", 2)]
    assert shown(one.actions) == ["move(3.0)"] and sent(one) == {"start(move(3.0))"}
    # the bottle is moved far to the right: rule 4... of the paper is our rule 3 (far)
    assert chain(two.evaluation) == [("get_close_to(bottle)", 3), ("approach_until(near, bottle, 4.5, 0.5)", 3)]
    assert shown(two.actions) == ["move(4.5)", "turn(right, 0.5)"]
    assert sent(two) == {"start(turn(right, 0.5))", "mod(move(3.0), move(4.5))"}
    # close: the goal is achieved, everything stops
    assert chain(three.evaluation) == [("get_close_to(bottle)", 1)] and three.actions == ()
    assert sent(three) == {"stop(move(4.5))", "stop(turn(right, 0.5))"}
    assert [s.index for s in steps] == [1, 2, 3]


def test_the_walk_through_branch_where_the_bottle_gets_close_from_near():
    theory = load_theory(str(BOTTLE_THEORY))
    one, two = run(theory, "get_close_to(bottle)", ["see(bottle, near, centre)"], ["see(bottle, close, centre)"])
    assert sent(two) == {"stop(move(3.0))"}


def test_each_batch_replaces_the_percepts_and_an_unchanged_tuple_continues():
    theory = load_theory(str(BOTTLE_THEORY))
    steps = run(theory, None, ["see(bottle, far, left)"], ["see(bottle, far, left)"], [], ["see(bottle, far, left)"])
    assert sent(steps[1]) == set() and shown(steps[1].continued) == ["move(4.5)", "turn(left, 0.5)"]
    # no bottle seen: the last rule; the move stops and the turn is modified
    assert sent(steps[2]) == {"stop(move(4.5))", "mod(turn(left, 0.5), turn(right, 0.5))"}
    assert shown(steps[3].store.percepts) == ["see(bottle, far, left)"]
    assert steps[3].store.does(parse_term("approach_until(near, bottle, 4.5, 0.5)"))


def test_commit_while_keeps_the_rule_even_when_an_earlier_guard_holds(corpus_dir):
    prog = load_theory(str(corpus_dir / "bottle_collector__bottleCollector.qlg")).program
    steps = run(
        prog,
        "collect_bottle()",
        ["gripper_open()", "see_at(bottle, 20, left)"],
        # seen at centre: approach's rule 1 would fire, but rule 2 is committed
        # while not_dead_centre_yet(bottle, left) holds
        ["gripper_open()", "see_at(bottle, 18, centre)"],
        # dead centre, still near: the commit condition fails, rule 1 fires
        ["gripper_open()", "see_at(bottle, 18, dead_centre)"],
    )
    approach = [step.firings[-1] for step in steps]
    assert [str(f) for f in approach] == ["approach(bottle, 1.5, 0.5)#2"] * 2 + ["approach(bottle, 1.5, 0.5)#1"]
    assert [f.held for f in approach] == [None, "commit_while", None]
    assert shown(steps[1].actions) == ["move(1.5)", "turn(left, 0.5)"] and sent(steps[1]) == set()
    assert shown(steps[2].actions) == ["move(1.5)"]
    assert sent(steps[2]) == {"stop(turn(left, 0.5))"}


def test_a_commit_is_local_to_its_call(corpus_dir):
    prog = load_theory(str(corpus_dir / "bottle_collector__bottleCollector.qlg")).program
    # closer: get_next_to calls approach(bottle, 0.5, 0.7), a new call, whose
    # rules are chosen afresh although not_dead_centre_yet(bottle, left) holds
    steps = run(prog, "collect_bottle()", ["gripper_open()", "see_at(bottle, 20, left)"], ["gripper_open()", "see_at(bottle, 16, centre)"])
    assert str(steps[1].firings[-1]) == "approach(bottle, 0.5, 0.7)#1" and steps[1].firings[-1].held is None
    assert sent(steps[1]) == {"mod(move(1.5), move(0.5))", "stop(turn(left, 0.5))"}


def test_commit_while_ends_when_the_commit_condition_fails(corpus_dir):
    prog = load_theory(str(corpus_dir / "bottle_collector__bottleCollector.qlg")).program
    # the bottle moves from left to right: not_dead_centre_yet(bottle, left) fails
    # (right is op_dir(left)), so rule 2 refires with Dir = right
    steps = run(prog, "collect_bottle()", ["gripper_open()", "see_at(bottle, 20, left)"], ["gripper_open()", "see_at(bottle, 20, right)"])
    assert steps[1].firings[-1].held is None
    assert shown(steps[1].actions) == ["move(1.5)", "turn(right, 0.5)"]


OR_WHILE = program(
    """
def place ::= home | hall | door
percept at(place), seen(place), tired()
durative walk(place), rest()
patrol() {
    tired() ~> rest()
    seen(P) or_while at(P) ~> walk(P)
    true ~> walk(home)
}
"""
)


def test_or_while_continues_while_the_guard_or_the_or_condition_holds():
    steps = run(
        OR_WHILE,
        "patrol()",
        ["seen(hall)"],
        ["at(hall)"],  # hall no longer seen, but we are at it: rule 2 continues with P = hall
        ["seen(door)", "at(hall)"],  # the guard has another first instance, but hall still holds
        ["seen(door)"],  # neither seen(hall) nor at(hall): rule 2 refires with P = door
        ["seen(door)", "tired()"],  # an earlier rule fires: the or_while gives way
        [],
    )
    assert [(s.firings[0].rule, s.firings[0].held, shown(s.actions)) for s in steps] == [
        (2, None, ["walk(hall)"]),
        (2, "or_while", ["walk(hall)"]),
        (2, "or_while", ["walk(hall)"]),
        (2, None, ["walk(door)"]),
        (1, None, ["rest()"]),
        (3, None, ["walk(home)"]),
    ]


def test_without_or_while_the_rule_would_not_continue():
    plain = program(
        "def place ::= home | hall\npercept at(place), seen(place)\ndurative walk(place)\n"
        "patrol() {\n seen(P) ~> walk(P)\n true ~> walk(home)\n}"
    )
    steps = run(plain, "patrol()", ["seen(hall)"], ["at(hall)"])
    assert chain(steps[1].evaluation) == [("patrol()", 2)]


def test_a_failure_part_way_names_the_step_and_keeps_the_steps_before(corpus_dir):
    prog = load_theory(str(corpus_dir / "bottle_collector__bottleCollector.qlg")).program
    with pytest.raises(UnsupportedError, match="timed action sequence at line 91"):
        run(prog, "collect_bottle()", ["gripper_open()", "see_at(bottle, 20, left)"], ["gripper_open()"])
    stuck = program("percept seen(int)\ndurative go(int)\np() { seen(N) ~> go(N) }")
    with pytest.raises(SimulationError) as err:
        run(stuck, "p()", ["seen(1)"], ["seen(2)"], [])
    assert err.value.step == 3 and str(err.value).startswith("step 3: no rule of p() can fire")
    assert [shown(s.actions) for s in err.value.steps] == [["go(1)"], ["go(2)"]]


def test_allow_incomplete_records_the_stuck_step_and_goes_on():
    stuck = program("percept seen(int)\ndurative go(int)\np() { seen(N) ~> go(N) }")
    steps = run(stuck, "p()", ["seen(1)"], [], ["seen(2)"], allow_incomplete=True)
    assert [s.complete for s in steps] == [True, False, True]
    assert sent(steps[1]) == {"stop(go(1))"} and sent(steps[2]) == {"start(go(2))"}
    assert steps[1].to_json()["stuck_call"] == "p()"


def test_a_theory_without_a_task_needs_one():
    with pytest.raises(InputError, match="no task"):
        run(OR_WHILE, None, [])


def test_the_json_of_a_step():
    theory = load_theory(str(BOTTLE_THEORY))
    (step,) = run(theory, None, ["see(bottle, far, right)"])
    doc = step.to_json()
    assert doc["percepts"] == ["see(bottle, far, right)"]
    assert [(f["call"], f["rule"]) for f in doc["firings"]] == [
        ("get_close_to(bottle)", 3), ("approach_until(near, bottle, 4.5, 0.5)", 3),
    ]
    assert doc["actions"] == ["move(4.5)", "turn(right, 0.5)"]
    assert sorted(doc["control"]) == ["start(move(4.5))", "start(turn(right, 0.5))"]
