"""Procedure call evaluation: the chain of active rules down to the primitive
actions, the closed world of do facts, and the ways a call can fail."""

from __future__ import annotations

import pytest
from rt_support import bottle_program, chain, do_facts, evaluate, program, shown

from tr_proofs.diagnostics import InputError, RuntimeEvalError, UnsupportedError
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.theory import load_theory

BOTTLE = bottle_program()


# ----------------------------------------------------- the paper's Example 1


def test_the_action_formula_example_of_section_3():
    # "if we are executing get_close_to(bottle) and the Belief Store contains only
    # see(bottle, far, left) then ... approach_until(near, bottle, 4.5, 0.5) will be
    # executing ... then move(4.5), turn(left, 0.5) will be executing"
    ev = evaluate(BOTTLE, "get_close_to(bottle)", "see(bottle, far, left)")
    assert chain(ev) == [("get_close_to(bottle)", 3), ("approach_until(near, bottle, 4.5, 0.5)", 3)]
    assert shown(ev.actions) == ["move(4.5)", "turn(left, 0.5)"]
    assert ev.complete and ev.stuck_call is None
    assert ev.chain == "get_close_to(bottle)#3 > approach_until(near, bottle, 4.5, 0.5)#3"
    assert {k: print_term(v) for k, v in ev.firings[1].bindings.items()} == {
        "Dist": "near", "Th": "bottle", "Fs": "4.5", "Ts": "0.5", "Dir": "left",
    }


def test_do_facts_are_exactly_the_task_the_chain_and_the_last_actions():
    ev = evaluate(BOTTLE, "get_close_to(bottle)", "see(bottle, near, centre)")
    assert do_facts(ev) == {"get_close_to(bottle)", "approach_until(close, bottle, 3.0, 1.0)", "move(3.0)"}


def test_the_last_rule_leaves_no_move_in_the_closed_world():
    # the paper's Section 4.3 concludes "not exists x. do move(x)" from rule 4
    ev = evaluate(BOTTLE, "get_close_to(bottle)")
    assert chain(ev) == [("get_close_to(bottle)", 4)]
    assert do_facts(ev) == {"get_close_to(bottle)", "turn(right, 0.5)"}
    assert not any(print_term(t).startswith("move(") for t in ev.do_facts)


def test_the_first_inferable_guard_wins_and_the_first_fact_in_arrival_order_binds():
    ev = evaluate(BOTTLE, "get_close_to(bottle)", "see(bottle, far, right)", "see(bottle, near, left)")
    assert chain(ev)[0] == ("get_close_to(bottle)", 2)  # rule 2 (near) before rule 3 (far)
    ev = evaluate(BOTTLE, "get_close_to(bottle)", "see(bottle, far, right)", "see(bottle, far, left)")
    assert shown(ev.actions) == ["move(4.5)", "turn(right, 0.5)"]
    ev = evaluate(BOTTLE, "get_close_to(bottle)", "see(bottle, far, left)", "see(bottle, far, right)")
    assert shown(ev.actions) == ["move(4.5)", "turn(left, 0.5)"]


def test_a_goal_achieved_fires_the_empty_tuple():
    ev = evaluate(BOTTLE, "get_close_to(bottle)", "see(drop, far, left)", "see(bottle, close, centre)")
    assert chain(ev) == [("get_close_to(bottle)", 1)] and ev.actions == ()
    assert ev.active_rule(ev.firings[0].call) == 1


# ----------------------------------------------------- corpus programs


def test_tower_builder_runs_make_tower_through_its_recursive_relations(corpus_dir):
    prog = load_theory(str(corpus_dir / "towers__towerBuilder.qlg")).program
    # all four blocks on the table: recurse down to the two-block tower [9, 6]
    ev = evaluate(prog, "makeTower([2, 5, 9, 6])", "on_table(2)", "on_table(5)", "on_table(9)", "on_table(6)")
    assert chain(ev) == [
        ("makeTower([2, 5, 9, 6])", 5), ("makeTower([5, 9, 6])", 5), ("makeTower([9, 6])", 3), ("move_to_block(9, 6)", 4),
    ]
    assert shown(ev.actions) == ["pickup(9)"]
    # [5, 9, 6] built and 2 held: put it on 5
    ev = evaluate(prog, "makeTower([2, 5, 9, 6])", "on_table(6)", "on(9, 6)", "on(5, 9)", "holding(2)")
    assert chain(ev)[-1] == ("move_to_block(2, 5)", 2) and shown(ev.actions) == ["put_on_block(5)"]
    # the stack is right but covered by 3: unpile through the mutual recursion
    ev = evaluate(prog, "makeTower([2, 5, 9, 6])", "on_table(6)", "on(9, 6)", "on(5, 9)", "on(2, 5)", "on(3, 2)")
    assert chain(ev) == [("makeTower([2, 5, 9, 6])", 2), ("unpile(2)", 2), ("move_to_table(3)", 3)]
    assert shown(ev.actions) == ["pickup(3)"]
    # the tower is built
    ev = evaluate(prog, "makeTower([2, 5, 9, 6])", "on_table(6)", "on(9, 6)", "on(5, 9)", "on(2, 5)")
    assert chain(ev) == [("makeTower([2, 5, 9, 6])", 1)] and ev.actions == ()
    # a block on the bottom block: the one-block tower [6] is unpiled first
    ev = evaluate(prog, "makeTower([9, 6])", "on_table(6)", "on(3, 6)", "on_table(9)")
    assert chain(ev) == [("makeTower([9, 6])", 5), ("makeTower([6])", 2), ("unpile(6)", 2), ("move_to_table(3)", 3)]
    assert shown(ev.actions) == ["pickup(3)"]


def test_bottle_collector_with_its_derived_relations(corpus_dir):
    prog = load_theory(str(corpus_dir / "bottle_collector__bottleCollector.qlg")).program
    ev = evaluate(prog, "collect_bottle()", "see_at(bottle, 20, left)", "gripper_open()")
    assert chain(ev) == [("collect_bottle()", 5), ("get_next_to(bottle)", 4), ("approach(bottle, 1.5, 0.5)", 2)]
    assert shown(ev.actions) == ["move(1.5)", "turn(left, 0.5)"]
    ev = evaluate(prog, "collect_bottle()", "see_at(bottle, 0, dead_centre)", "gripper_open()")
    assert chain(ev) == [("collect_bottle()", 4)] and shown(ev.actions) == ["close_gripper()"]
    ev = evaluate(prog, "collect_bottle()", "holding()", "see_at(drop, 10, centre)")
    assert chain(ev) == [("collect_bottle()", 3), ("get_next_to(drop)", 3), ("approach(drop, 0.5, 0.7)", 1)]
    assert shown(ev.actions) == ["move(0.5)"]
    ev = evaluate(prog, "collect_bottle()", "holding()", "see_at(drop, 0, centre)")
    assert chain(ev) == [("collect_bottle()", 2)] and shown(ev.actions) == ["open_gripper()"]
    ev = evaluate(prog, "collect_bottle()", "see_at(drop, 0, centre)", "see_at(bottle, 0, left)", "gripper_open()")
    assert chain(ev) == [("collect_bottle()", 1)]  # delivered()
    ev = evaluate(prog, "collect_bottle()")
    assert chain(ev) == [("collect_bottle()", 6)] and shown(ev.actions) == ["open_gripper()"]


def test_bottle_collector_wandering_uses_a_timed_sequence_which_is_rejected(corpus_dir):
    prog = load_theory(str(corpus_dir / "bottle_collector__bottleCollector.qlg")).program
    with pytest.raises(UnsupportedError) as err:
        evaluate(prog, "collect_bottle()", "gripper_open()")
    assert "not supported yet: timed action sequence at line 91" in str(err.value)


# ----------------------------------------------------- failures


def test_a_call_with_no_fireable_rule_names_the_call_and_shows_the_store(corpus_dir):
    prog = load_theory(str(corpus_dir / "towers__towerBuilder.qlg")).program
    with pytest.raises(RuntimeEvalError) as err:
        evaluate(prog, "makeTower([])", "on_table(9)", "holding(3)")
    assert "no rule of makeTower([]) can fire" in str(err.value)
    assert "on_table(9)" in err.value.detail and "holding(3)" in err.value.detail


def test_an_incomplete_call_can_be_returned_instead():
    prog = program(
        "percept seen(int)\ndurative go(int)\n"
        "top() { seen(1) ~> () \n true ~> sub(2) }\n"
        "sub(N) { seen(N) ~> go(N) }"
    )
    ev = evaluate(prog, "top()", "seen(3)", allow_incomplete=True)
    assert not ev.complete and print_term(ev.stuck_call) == "sub(2)"
    assert chain(ev) == [("top()", 2)] and ev.actions == ()
    assert do_facts(ev) == {"top()", "sub(2)"}
    assert ev.chain == "top()#2 > sub(2)#none"
    with pytest.raises(RuntimeEvalError, match="no rule of sub\\(2\\) can fire") as err:
        evaluate(prog, "top()", "seen(3)")
    assert "called from: top()#2" in err.value.detail


def test_a_non_ground_action_names_the_rule():
    prog = program("durative move(num)\np() { true ~> move(X) }")
    with pytest.raises(RuntimeEvalError, match="rule 1 of p\\(\\) \\(line 2\\): its action move\\(X\\) is not ground"):
        evaluate(prog, "p()")


def test_a_tuple_with_the_same_functor_twice_names_the_rule():
    prog = program("durative move(num)\np() {\n true ~> move(1), move(2)\n}")
    with pytest.raises(RuntimeEvalError, match="rule 1 of p\\(\\) \\(line 3\\): its action tuple holds move twice"):
        evaluate(prog, "p()")


def test_a_call_cycle_is_an_error_not_a_hang():
    prog = program("p(N) { true ~> q(N) }\nq(N) { true ~> p(N) }")
    with pytest.raises(RuntimeEvalError, match="call cycle: p\\(1\\)"):
        evaluate(prog, "p(1)")


def test_an_ever_deeper_call_chain_ends_at_the_chain_limit():
    prog = program("p(N) { true ~> p(N + 1) }")
    with pytest.raises(RuntimeEvalError, match="deeper than 50 calls"):
        evaluate(prog, "p(0)", chain_limit=50)


def test_a_task_must_be_a_ground_call_of_a_defined_procedure():
    for call, message in [
        ("no_such(bottle)", "not a defined TeleoR procedure"),
        ("get_close_to(X)", "must be ground"),
        ("get_close_to(bottle, drop)", "takes 1 argument, not 2"),
        ("get_close_to(3)", "3 is not a value of type thing"),
    ]:
        with pytest.raises(InputError, match=message):
            evaluate(BOTTLE, call)


@pytest.mark.parametrize(
    "rule, construct",
    [
        ("true commit_while min_time 3 ~> go(1)", "min_time"),
        ("true or_while seen(1) min_time 3 ~> go(1)", "min_time"),
        ("true ~> [go(1):2, go(2)]", "timed action sequence"),
        ("true ~> go(1) ++ remember([seen(1)])", "QuLog actions after ++ or ~+>"),
    ],
)
def test_constructs_that_need_a_clock_or_effects_are_unsupported_when_they_fire(rule, construct):
    prog = program(f"percept seen(int)\ndurative go(int)\np() {{\n seen(0) ~> ()\n {rule}\n}}")
    assert evaluate(prog, "p()", "seen(0)").actions == ()  # not reached: fine
    with pytest.raises(UnsupportedError) as err:
        evaluate(prog, "p()")
    assert f"not supported yet: {construct} at line 5" in str(err.value)


def test_actions_declared_as_robotic_action_constructors():
    # the older TeleoR convention: def robotic_action ::= ... lists the primitive actions
    prog = program(
        "def turn_dir ::= left | right\ndef robotic_action ::= turn_at(turn_dir) | forwards()\n"
        "percept wall()\np() {\n wall() ~> turn_at(left)\n true ~> forwards()\n}"
    )
    assert shown(evaluate(prog, "p()", "wall()").actions) == ["turn_at(left)"]
    assert shown(evaluate(prog, "p()").actions) == ["forwards()"]
    bad = program("percept wall()\np() { true ~> forwards() }")
    with pytest.raises(RuntimeEvalError, match="forwards is neither a procedure nor a declared primitive action"):
        evaluate(bad, "p()")
