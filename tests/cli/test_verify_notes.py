"""What `tr-prove verify` says to a user: the notes of a failed physics
progress attempt in the theory's terms (no kernel sub-check letters, no ε′),
and the step of the counterexample lasso that violates the property, marked
in the table and given as ``violation_step`` in --json."""

from __future__ import annotations

import json

from conftest import REPO
from tr_proofs.cli import main
from tr_proofs.lang import ast as A
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.semantics import LassoTrace, TraceState
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula

BOTTLE = REPO / "theories" / "bottle_robot.tr"
BATTERY = REPO / "theories" / "battery_robot.tr"
REGRESSION_2 = "G(active(get_close_to(bottle), 2) => F not active(get_close_to(bottle), 2))"
JARGON = ("(a)", "(b)", "(c)", "(d)", "gives", "ε′", "ε", "falsifiable")


def verify(capsys, *args: str):
    code = main(["verify", *map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out


def test_rule_2_regression_notes_are_plain_and_name_the_assumption(capsys):
    code, out = verify(capsys, BOTTLE, "--ltl", REGRESSION_2, "--bound", "3")
    assert code == 1 and "status:   refuted" in out
    notes = [line for line in out.splitlines() if line.startswith("  note: ")]
    assert notes, out
    physics = [n for n in notes if "physics" in n]
    assert len(physics) == 1, notes
    note = physics[0]
    for word in JARGON:
        assert word not in note, (word, note)
    assert "tried physics assumption (4) G((rot_spd = 0.5 & fwd_spd = 0) W bot_in_front => F bot_in_front)" in note
    assert "for R = active(get_close_to(bottle), 2)" in note
    # the formula that did not follow, and where
    assert "after the step, rot_spd = 0.5 & fwd_spd = 0 is false" in note


def test_carry_over_failure_is_said_in_plain_words(capsys):
    # rule 2 of maintain() drives, but nothing keeps drive true between steps
    code, out = verify(capsys, BATTERY, "--ltl", "G(active(maintain(), 2) => F not active(maintain(), 2))", "--bound", "2")
    assert code == 1
    note = next(line for line in out.splitlines() if "physics assumption (docking)" in line)
    for word in JARGON:
        assert word not in note, (word, note)
    assert "drive should carry over from after one step to before the next" in note


def test_g_p_violation_marks_the_first_failing_step(capsys):
    # init sets battery = 100 at step 1, so the first step where
    # battery = 100 can fail is step 2: the shortest lasso has two states
    code, out = verify(capsys, BATTERY, "--ltl", "G(battery = 100)", "--bound", "3")
    assert code == 1 and "lasso of 2 states" in out
    rows = [line for line in out.splitlines() if line[:1].isdigit()]
    marked = [line for line in rows if line.endswith("<- violated here")]
    assert len(marked) == 1 and marked[0].startswith("2"), rows
    assert "violated here: step 2 is the first step where battery = 100 is false" in out

    code = main(["verify", str(BATTERY), "--ltl", "G(battery = 100)", "--bound", "3", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert doc["counterexample"]["violation_step"] == 2
    assert "battery = 100" in doc["counterexample"]["violation"]


def _point(prop: str, batteries, loop_start: int):
    from tr_proofs.report.violation import violation_point

    theory = load_theory(str(BATTERY))
    f = resolve_property(theory, parse_formula(prop, "--ltl"))
    env = lambda b: {"battery": A.Num.of(b), "docked": A.Atom("false"), "drive": A.Atom("false"),  # noqa: E731
                     "charging": A.Atom("false")}
    states = tuple(TraceState(env(b), (), env(b)) for b in batteries)
    return violation_point(theory, theory.task, LassoTrace(states, loop_start), None, f)


def test_violation_point_by_hand():
    # battery 100, 80, 40, 30 then back to 40: battery > 50 first fails at step 3
    assert _point("G(battery > 50)", [100, 80, 40, 30], 2).step == 3
    # G(A => F B): A (battery < 50) first at step 3, and B (battery > 90) never after it
    p = _point("G(battery < 50 => F battery > 90)", [100, 80, 40, 30], 2)
    assert p.step == 3 and "never holds" in p.text
    # on the loop B does come back: nothing to mark (the property holds)
    assert _point("G(battery < 50 => F battery > 90)", [100, 40, 95], 1).step is None
    # F B: no step, and the sentence says B never holds, the loop included
    p = _point("F battery > 200", [100, 40], 0)
    assert p.step is None and "holds at no step" in p.text
