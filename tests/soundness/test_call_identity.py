"""Call instances are identified by value, as the runtime and the reference
semantics compare calls (3 = 3.0): a formula naming a call in another
spelling than the program's, and one call reached by two rules in two
spellings, mean the one instance; the history of commit_while is not split
between spellings.  Where the two spellings could make the rules behave
differently (an int and a num are not interchangeable in arithmetic or type
tests), the call is not encoded."""

from __future__ import annotations

import json
from fractions import Fraction

import pytest

from conftest import REPO
from tr_proofs.cli import main
from tr_proofs.encode.program import value_key
from tr_proofs.lang import ast as A
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula, parse_term

BOTTLE = REPO / "theories" / "bottle_robot.tr"


def verify_json(capsys, path, prop: str):
    code = main(["verify", str(path), "--ltl", prop, "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    return code, json.loads(out)


def assert_false_on(path, prop: str, states, loop_start: int = 0) -> None:
    """The lasso is a consistent trace of the theory and the property fails on it."""
    theory = load_theory(str(path))
    sem = TraceSemantics(theory, theory.task, LassoTrace(tuple(states), loop_start))
    assert sem.violations() == []
    assert not sem.holds(resolve_property(theory, parse_formula(prop)))


def n(text: str) -> A.Num:
    return A.Num.of(text)


@pytest.mark.parametrize("spelling", ["3, 1", "3.0, 1.0", "3, 1.0"])
def test_an_active_call_in_any_spelling_of_its_numbers_is_the_programs(capsys, spelling):
    prop = f"G(not active(approach_until(close, bottle, {spelling}), 2))"
    code, doc = verify_json(capsys, BOTTLE, prop)
    assert code == 1 and doc["status"] == "refuted", doc
    # a bottle near and centred: get_close_to(bottle) calls approach_until(close,
    # bottle, 3.0, 1.0), whose rule 2 moves towards it
    env = {"rot_spd": n("0"), "fwd_spd": n("3.0"), "bot_in_front": A.Atom("true")}
    seen = (A.Compound("see", (A.Atom("bottle"), A.Atom("near"), A.Atom("centre"))),)
    assert_false_on(BOTTLE, prop, [TraceState(env, seen, env)])


def test_the_key_of_a_call_is_its_value():
    assert value_key(parse_term("approach_until(close, bottle, 3.0, 1.0)")) == value_key(parse_term("approach_until(close, bottle, 3, 1)"))
    assert value_key(parse_term("t()")) == value_key(parse_term("t"))
    assert value_key(parse_term("f(3)")) != value_key(parse_term("f(3.5)"))
    assert value_key(parse_term("f(a)")) != value_key(parse_term("f('A')"))


TWO_SPELLINGS = """
percept a(), b()
durative go(num)

tel t()
t() {{
    a() ~> sub(3)
    true ~> sub(3.0)
}}

tel sub(num)
sub(N) {{
    {guard} commit_while true ~> go(N)
    true ~> go(0)
}}

task t()
"""


@pytest.mark.parametrize("named", ["sub(3.0)", "sub(3)"])
def test_commit_while_history_is_one_for_a_call_reached_in_two_spellings(capsys, tmp_path, named):
    """sub(3) fires its rule 1 while a() and b() hold; then a() goes, so t()
    calls sub(3.0), the same call by value: the runtime keeps rule 1 (it is
    committed while true) although b() is gone."""
    path = tmp_path / "spell.tr"
    path.write_text(TWO_SPELLINGS.format(guard="b()"))
    prop = f"G(bel a() => X(not bel a() & not bel b() => not active({named}, 1)))"
    code, doc = verify_json(capsys, path, prop)
    assert code == 1 and doc["status"] == "refuted", doc
    both = (A.Compound("a", ()), A.Compound("b", ()))
    assert_false_on(path, prop, [TraceState({}, both, {}), TraceState({}, (), {})], loop_start=1)


def test_a_call_whose_rules_may_tell_the_two_spellings_apart_is_not_encoded(capsys, tmp_path):
    # 3 rem 2 is 1, but 3.0 rem 2 stops the run (3.0 is not an integer): one
    # instance for both would be wrong for one of them, so it is refused
    path = tmp_path / "spell.tr"
    path.write_text(TWO_SPELLINGS.format(guard="b() & N rem 2 > 0"))
    code = main(["verify", str(path), "--ltl", "G(do go(3))", "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    assert code == 2
    assert "one value spelt as an int and as a num" in out + err


def test_obligations_name_calls_as_written(capsys):
    code = main(["obligations", str(BOTTLE), "--json", "--jobs", "1"])
    out, _ = capsys.readouterr()
    ids = [ob["id"] for ob in json.loads(out)["obligations"]]
    assert "regression:approach_until(close, bottle, 3.0, 1.0)#2" in ids
    assert "goal:get_close_to(bottle)" in ids


def test_an_active_call_with_a_quantified_argument_is_the_call_of_its_value(capsys):
    # D = close names approach_until(close, bottle, 3.0, 1.0) (the call with D
    # left in was no instance, so active(...) was false for every D)
    prop = "G(not (exists D: dist. active(approach_until(D, bottle, 3.0, 1.0), 2)))"
    code, doc = verify_json(capsys, BOTTLE, prop)
    assert code == 1 and doc["status"] == "refuted", doc
    env = {"rot_spd": n("0"), "fwd_spd": n("3.0"), "bot_in_front": A.Atom("true")}
    seen = (A.Compound("see", (A.Atom("bottle"), A.Atom("near"), A.Atom("centre"))),)
    assert_false_on(BOTTLE, prop, [TraceState(env, seen, env)])


def test_an_active_call_with_a_variable_over_an_infinite_type_is_not_encoded(capsys):
    code = main(["verify", str(BOTTLE), "--ltl", "G(not (exists S: num. active(approach_until(close, bottle, S, 1.0), 2)))", "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    assert code == 2
    assert "with a variable over an infinite type" in out + err
