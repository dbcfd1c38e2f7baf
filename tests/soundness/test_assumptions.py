"""False claims that the one-point shortcuts and the state encoding used to
"prove": each must not be proved, and the reference semantics on an explicit
lasso (a consistent trace that violates it) shows why.

* A quantified variable's declared type bounds the one-point instantiation:
  ``forall S: int. do turn(S) |- rot = S`` says nothing of ``turn(0.5)``, and
  ``forall K: int. G(x' = K => X(x = K))`` nothing of x' = 0.5.
* ``nat`` quantifiers range over the naturals only.
* A do pattern with a variable inside a list is matched with its value put in.
* A declared type that shares no value with the parameter it is used at is a
  located error; a quantifier inside a window formula in a proof script is
  handled, not an internal error.
"""

from __future__ import annotations

import json
from fractions import Fraction

import pytest

from tr_proofs.cli import main
from tr_proofs.lang import ast as A
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


def verify_json(capsys, path, prop: str):
    code = main(["verify", str(path), "--ltl", prop, "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    return code, json.loads(out)


def run(capsys, *args: str):
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    return code, out + err


def assert_false_on(path, prop: str, states, loop_start: int = 0) -> None:
    """The lasso is a consistent trace of the theory and the property fails on it."""
    theory = load_theory(str(path))
    sem = TraceSemantics(theory, theory.task, LassoTrace(tuple(states), loop_start))
    assert sem.violations() == []
    assert not sem.holds(resolve_property(theory, parse_formula(prop)))


def num(x) -> A.Num:
    return A.Num.of(x) if isinstance(x, int) else A.Num(Fraction(str(x)), False)


TURN = """
percept p()
durative turn(num)

tel t()
t() {{
    true ~> turn({arg})
}}

env rot : num
actuated rot

assume (1) action: forall S: {qtype}. do turn(S) |- rot = S

task t()
"""


def test_an_int_action_assumption_says_nothing_of_turning_at_a_half(capsys, tmp_path):
    path = write(tmp_path, "turn.tr", TURN.format(arg="0.5", qtype="int"))
    code, doc = verify_json(capsys, path, "G(rot' = 0.5)")
    assert code == 1 and doc["status"] == "refuted", doc
    # turning at 0.5, the robot rotates at 2: no integer S is 0.5, so (1) allows it
    assert_false_on(path, "G(rot' = 0.5)", [TraceState({"rot": num(0)}, (), {"rot": num(2)})])


def test_an_int_action_assumption_still_applies_to_an_integer_spelt_as_a_num(capsys, tmp_path):
    # turn(2.0) is the int 2 by value: (1) instantiated with S = 2 gives rot' = 2
    path = write(tmp_path, "turn.tr", TURN.format(arg="2.0", qtype="int"))
    code, doc = verify_json(capsys, path, "G(rot' = 2)")
    assert code == 0 and doc["status"] == "proved", doc


def test_a_range_action_assumption_says_nothing_outside_its_range(capsys, tmp_path):
    text = "def small ::= 1 .. 3\n" + TURN.format(arg="5", qtype="small")
    path = write(tmp_path, "turn.tr", text)
    code, doc = verify_json(capsys, path, "G(rot' = 5)")
    assert code == 1 and doc["status"] == "refuted", doc
    assert_false_on(path, "G(rot' = 5)", [TraceState({"rot": num(0)}, (), {"rot": num(0)})])


def test_a_range_action_assumption_applies_inside_its_range(capsys, tmp_path):
    path = write(tmp_path, "turn.tr", "def small ::= 1 .. 3\n" + TURN.format(arg="2", qtype="small"))
    code, doc = verify_json(capsys, path, "G(rot' = 2)")
    assert code == 0 and doc["status"] == "proved", doc


WINDOW = """
percept p()
durative go(num)

tel t()
t() {
    true ~> go(1)
}

env x : num
actuated x

assume (w) system: forall K: int. G(x' = K => X(x = K))

task t()
"""


def test_an_int_window_assumption_does_not_carry_a_half_to_the_next_state(capsys, tmp_path):
    path = write(tmp_path, "window.tr", WINDOW)
    prop = "G(x' = 0.5 => X(x = 0.5))"
    code, doc = verify_json(capsys, path, prop)
    assert code == 1 and doc["status"] == "refuted", doc
    # x' = 0.5 is no integer, so (w) lets the next state start at x = 2
    assert_false_on(path, prop, [TraceState({"x": num(2)}, (), {"x": num(0.5)})])


def test_an_int_window_assumption_carries_an_integer(capsys, tmp_path):
    code, doc = verify_json(capsys, write(tmp_path, "window.tr", WINDOW), "G(x' = 2 => X(x = 2))")
    assert code == 0 and doc["status"] == "proved", doc


NAT = """
percept p()
durative go(num)

tel t()
t() {
    true ~> go(1)
}

env x : num
actuated x

assume (n) action: forall N: nat. do go(1) |- not (x = N)

task t()
"""


def test_a_nat_quantifier_ranges_over_the_naturals_only(capsys, tmp_path):
    # (n) keeps x' off 0, 1, 2, ..., not off -1
    path = write(tmp_path, "nat.tr", NAT)
    code, doc = verify_json(capsys, path, "G(not (x' = -1))")
    assert code == 1 and doc["status"] == "refuted", doc
    assert_false_on(path, "G(not (x' = -1))", [TraceState({"x": num(0)}, (), {"x": num(-1)})])


def test_a_nat_sensor_assumption_says_nothing_of_negative_readings(capsys, tmp_path):
    # (n) ranges over 0, 1, 2, ...: a belief q(-1) is consistent with it
    path = write(tmp_path, "nat.tr", """percept q(int)
durative go(num)

tel t()
t() {
    true ~> go(1)
}

env flag : bool

assume (n) sensor: forall N: nat. flag |- not bel q(N)
init flag

task t()
""")
    code, doc = verify_json(capsys, path, "not bel q(-1)")
    assert code == 1 and doc["status"] == "refuted", doc
    on = {"flag": A.Atom("true")}
    assert_false_on(path, "not bel q(-1)", [TraceState(on, (A.Compound("q", (num(-1),)),), on)])


def test_a_declared_type_that_cannot_match_the_action_is_a_located_error(capsys, tmp_path):
    text = """def dir ::= left | right
percept p()
durative move(num)

tel t()
t() {
    true ~> move(1)
}

env x : num
actuated x

assume (1) action: forall S: dir. do move(S) |- x = 1

task t()
"""
    path = write(tmp_path, "mismatch.tr", text)
    code, out = run(capsys, "lint", path)
    assert code == 2
    assert f"{path}:13:43: error: S is declared dir, but move takes num there" in out


def test_a_forall_in_a_window_fact_of_a_proof_script_is_checked(capsys, tmp_path):
    write(tmp_path, "carry.tr", WINDOW.replace("forall K: int", "forall K: num"))
    script = write(tmp_path, "carry.trp", """theory "carry.tr"

theorem carried: G(forall K: num. x' = K => X(x = K))
proof
  fix i
  show (forall K: num. x' = K => X(x = K)) at i by (w)
qed
""")
    code, out = run(capsys, "check", script)
    assert code == 0, out
    assert "theorem carried (line 3): proved" in out


def test_an_int_window_assumption_does_not_prove_the_num_window_fact(capsys, tmp_path):
    write(tmp_path, "carry.tr", WINDOW)
    script = write(tmp_path, "carry.trp", """theory "carry.tr"

theorem carried: G(forall K: num. x' = K => X(x = K))
proof
  fix i
  show (forall K: num. x' = K => X(x = K)) at i by (w)
qed
""")
    code, out = run(capsys, "check", script)
    assert code == 1, out
    assert "theorem carried (line 3): proved" not in out


SAYS = """
def c ::= a | b
percept p()
durative say(list(c))

tel t()
t() {
    true ~> say([a])
}

task t()
"""


def test_a_do_pattern_with_a_variable_inside_a_list_matches_by_value(capsys, tmp_path):
    # the robot says [a]: some V of c has do say([V]) (the pattern was compared
    # with its variable left in, so never matched)
    path = write(tmp_path, "says.tr", SAYS)
    prop = "G(not (exists V: c. do say([V])))"
    code, doc = verify_json(capsys, path, prop)
    assert code == 1 and doc["status"] == "refuted", doc
    assert_false_on(path, prop, [TraceState({}, (), {})])
