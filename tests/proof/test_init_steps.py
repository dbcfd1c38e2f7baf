"""`by (init)`: the theory's initial conditions as a citable fact at state 0
(and at e(0)), never elsewhere, never for a claim they do not give; and
`verify` proving a state formula (a claim about state 0) from `init`."""

from __future__ import annotations

import json
from pathlib import Path

from tr_proofs.cli import main
from tr_proofs.proof.checker import check_script

from conftest import PROOFS, THEORIES

BATTERY = THEORIES / "battery_robot.tr"


def write(tmp_path: Path, body: str, theory: Path = BATTERY) -> Path:
    path = tmp_path / "s.trp"
    path.write_text(f'theory "{theory}"\n\n' + body, encoding="utf-8")
    return path


def errors(path: Path) -> list[str]:
    return [f"{d.span.line}: {d.message}" for d in check_script(str(path)).errors]


def test_init_proves_a_state_zero_fact(tmp_path):
    path = write(tmp_path, "theorem full: battery = 100\nproof\n  show battery = 100 at 0 by (init)\nqed\n")
    result = check_script(str(path))
    assert result.ok(), errors(path)
    assert result.theorems[0].theorem.labels == ("(init)",)


def test_init_holds_at_e0_too(tmp_path):
    path = write(tmp_path, "theorem off_dock: not docked\nproof\n  have at_start: not docked at e(0) by (init)\n"
                           "  show not docked at 0 from at_start\nqed\n")
    result = check_script(str(path))
    # `not docked at 0` reads docked in ε_0: the step from e(0) to 0 is a local one
    assert [s.status for s in result.theorems[0].steps][0] == "ok", errors(path)


def test_a_false_state_zero_claim_is_not_proved_by_init(tmp_path):
    path = write(tmp_path, "theorem wrong: battery = 90\nproof\n  show battery = 90 at 0 by (init)\nqed\n")
    result = check_script(str(path))
    assert not result.ok() and result.theorems[0].status == "failed"
    assert "does not follow from (init)" in result.errors[0].message


def test_init_is_not_citable_past_state_zero(tmp_path):
    body = ("theorem always_full: G(battery = 100)\nproof\n  fix j\n  show battery = 100 at j by (init)\nqed\n")
    path = write(tmp_path, body)
    result = check_script(str(path))
    assert not result.ok()
    assert "(init) holds at state 0" in result.errors[0].message, result.errors[0].message


def test_a_theory_without_init_has_nothing_to_cite(tmp_path):
    path = write(tmp_path, "theorem t: bot_in_front\nproof\n  show bot_in_front at 0 by (init)\nqed\n", THEORIES / "bottle_robot.tr")
    result = check_script(str(path))
    assert not result.ok()
    assert "has no init" in result.errors[0].message


def test_the_battery_invariant_is_proved_by_hand_from_init_by_induction():
    script = PROOFS / "battery_invariant.trp"
    assert "auto" not in script.read_text()
    result = check_script(str(script))
    assert result.ok(), [d.render() for d in result.errors]
    th = result.theorems[0]
    assert th.name == "battery_within_range" and th.status == "proved"
    assert "(init)" in th.theorem.labels and "(carry)" in th.theorem.labels
    rules = [s.rule for s in th.steps]
    assert "induction" in rules and "auto" not in " ".join(rules)


def test_verify_proves_a_state_formula_from_init(capsys):
    code = main(["verify", str(BATTERY), "--ltl", "battery = 100", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 0 and doc["status"] == "proved", doc
    assert "(init)" in doc["assumptions_used"]


def test_verify_refutes_a_false_state_formula(capsys):
    code = main(["verify", str(BATTERY), "--ltl", "battery = 90", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 1 and doc["status"] == "refuted"


def test_auto_on_a_state_zero_goal_uses_init(tmp_path):
    body = ("theorem within: G(battery =< 100)\nproof\n  induction\n  show battery =< 100 at 0 by auto\n"
            "  show G(battery =< 100 => X battery =< 100) at 0\n  proof\n    fix j\n    assume now: battery =< 100 at j\n"
            "    show X battery =< 100 at j by auto\n  qed\nqed\n")
    path = write(tmp_path, body)
    result = check_script(str(path))
    assert result.ok(), errors(path)
    base = result.theorems[0].steps[1]
    assert base.labels_used == ["(init)"]


def test_a_system_assumption_of_any_shape_is_citable_at_state_zero(tmp_path):
    theory = tmp_path / "t.tr"
    theory.write_text(BATTERY.read_text() + "assume (busy) system: G F do work()\n")
    body = ("theorem busy_always: G F do work()\nproof\n  show G F do work() at 0 by (busy)\nqed\n")
    path = write(tmp_path, body, theory)
    result = check_script(str(path))
    assert result.ok(), errors(path)
    assert result.theorems[0].theorem.labels == ("(busy)",)
