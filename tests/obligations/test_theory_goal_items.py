"""`goal FORMULA` and `invariant (label) FORMULA` in a theory (issue 13): the
goal obligation states the theory's goal instead of F active(T, 1), and each
invariant is a safety obligation of its own, discharged like any other."""

from __future__ import annotations

import json

from tr_proofs.cli import main
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations.generate import obligations

from conftest import THEORIES

BATTERY = THEORIES / "battery_robot.tr"
BOTTLE = THEORIES / "bottle_robot.tr"


def test_the_goal_obligation_states_the_theorys_goal():
    theory = load_theory(str(BATTERY))
    obs = {o.id: o for o in obligations(theory, theory.task)}
    goal = obs["goal:maintain()"]
    assert isinstance(goal.formula, L.Always) and isinstance(goal.formula.arg, L.Eventually)
    assert not any(isinstance(g, L.Active) for g in L.subformulas(goal.formula))
    inv = obs["invariant:(in_range)"]
    assert inv.kind == "invariant" and inv.formula == theory.invariants[0].formula


def test_without_a_goal_the_goal_obligation_is_the_first_rule():
    theory = load_theory(str(BOTTLE))
    goal = next(o for o in obligations(theory, theory.task) if o.kind == "goal")
    assert goal.formula == L.Eventually(L.Active(theory.task, 1))
    assert not any(o.kind == "invariant" for o in obligations(theory, theory.task))


def test_an_invariant_is_proved_with_the_assumptions_it_uses(capsys):
    code = main(["obligations", str(BATTERY), "--json", "--bound", "3", "--jobs", "1"])
    doc = json.loads(capsys.readouterr().out)
    inv = next(o for o in doc["obligations"] if o["id"] == "invariant:(in_range)")
    assert inv["kind"] == "invariant" and inv["status"] == "proved"
    assert "(init)" in inv["assumptions_used"] and "(carry)" in inv["assumptions_used"]
    assert code == 1  # the goal and two regressions are refuted: the robot may be told `low` forever


def test_a_false_invariant_is_refuted(tmp_path):
    from tr_proofs.obligations.discharge import Workspace, discharge_obligation

    path = tmp_path / "b.tr"
    path.write_text(BATTERY.read_text().replace("invariant (in_range) G(battery =< 100)", "invariant (in_range) G(battery >= 50)"))
    theory = load_theory(str(path))
    inv = next(o for o in obligations(theory, theory.task) if o.kind == "invariant")
    out = discharge_obligation(inv, Workspace(theory, theory.task, bound=5))
    assert out.status == "refuted" and out.counterexample is not None


def test_two_goals_and_a_label_used_twice_are_bad_input(tmp_path, capsys):
    text = BATTERY.read_text()
    two = tmp_path / "two.tr"
    two.write_text(text + "goal F docked\n")
    assert main(["lint", str(two)]) == 2
    assert "a theory states one goal" in capsys.readouterr().err
    clash = tmp_path / "clash.tr"
    clash.write_text(text + "invariant (carry) G(battery >= 0)\n")
    assert main(["lint", str(clash)]) == 2
    assert "duplicate label (carry)" in capsys.readouterr().err


def test_a_goal_naming_an_undeclared_variable_is_a_located_error(tmp_path, capsys):
    path = tmp_path / "b.tr"
    path.write_text(BATTERY.read_text().replace("goal G F do work()", "goal G F batery = 100"))
    assert main(["lint", str(path)]) == 2
    err = capsys.readouterr().err
    assert "b.tr:" in err and "batery" in err
