"""Session 3's adversary: attempts to get "proved" for a false claim through
the features merged in it ((init), import, goal/invariant declarations, the
halves of an environment G introduction).  Each test is a false claim (shown
false by the countermodel or by the reference semantics) that must stay
unproved, or a vacuous proof that must be reported as such."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from tr_proofs.cli import main
from tr_proofs.diagnostics import InputError
from tr_proofs.logic.theory import load_theory
from tr_proofs.proof.checker import check_script

from conftest import PROOFS, THEORIES

BATTERY = THEORIES / "battery_robot.tr"


def script(path: Path, body: str, theory: Path = BATTERY) -> Path:
    path.write_text(f'theory "{theory}"\n\n' + body, encoding="utf-8")
    return path


def inconsistent_theory(tmp_path: Path) -> Path:
    text = BATTERY.read_text(encoding="utf-8")
    assert "init battery = 100 & not docked" in text
    out = tmp_path / "incons.tr"
    out.write_text(text.replace("init battery = 100 & not docked", "init battery = 100 & battery = 50"), encoding="utf-8")
    return out


def test_init_does_not_fix_an_actuated_variable_in_e_prime_0(tmp_path):
    # battery is actuated: ε′_0 may differ from ε_0, where init holds
    path = script(tmp_path / "s.trp", "theorem t: battery = 100\nproof\n"
                  "  have h: battery = 100 at e'(0) by (init)\n  show battery = 100 at 0 by (init)\nqed\n")
    result = check_script(str(path))
    assert not result.ok()
    assert "does not follow from (init)" in result.errors[0].message


def test_init_carries_an_unactuated_variable_to_e_prime_0_only_with_the_frame(tmp_path):
    path = script(tmp_path / "s.trp", "theorem t: not docked\nproof\n"
                  "  have h: not docked at e'(0) by (init)\n  show not docked at 0 by (init)\nqed\n")
    assert not check_script(str(path)).ok()
    path.write_text(path.read_text().replace("at e'(0) by (init)", "at e'(0) by (init), (frame)"))
    assert check_script(str(path)).ok()


def test_verify_does_not_prove_a_primed_state_formula_from_init(capsys):
    code = main(["verify", str(BATTERY), "--ltl", "battery' = 100", "--json"])
    doc = json.loads(capsys.readouterr().out)
    assert code == 1 and doc["status"] == "refuted", doc


def test_an_inconsistent_init_is_reported_vacuous_in_verify_and_check(tmp_path, capsys):
    theory = inconsistent_theory(tmp_path)
    code = main(["verify", str(theory), "--ltl", "battery = 7"])
    out = capsys.readouterr().out
    assert code == 1 and "vacuous" in out, out
    path = script(tmp_path / "s.trp", "theorem bad: battery = 7\nproof\n  show battery = 7 at 0 by (init)\nqed\n", theory)
    result = check_script(str(path))
    assert not result.ok()


def test_a_three_file_import_cycle_is_refused(tmp_path):
    for a, b in (("a", "b"), ("b", "c"), ("c", "a")):
        script(tmp_path / f"{a}.trp", f'import "{b}.trp"\n')
    with pytest.raises(InputError) as exc:
        check_script(str(tmp_path / "a.trp"))
    assert "cycle" in exc.value.diagnostics[0].message


def test_a_same_named_script_about_another_theory_is_refused(tmp_path):
    # lib.trp in another folder is about its own battery_robot.tr (a copy,
    # free to be edited): same file name, another file, so it is refused
    other = tmp_path / "other"
    other.mkdir()
    edited = other / "battery_robot.tr"
    edited.write_text(BATTERY.read_text(encoding="utf-8"), encoding="utf-8")
    lib = (PROOFS / "battery_invariant.trp").read_text(encoding="utf-8").replace('"../theories/battery_robot.tr"', '"battery_robot.tr"')
    (other / "lib.trp").write_text(lib, encoding="utf-8")
    path = script(tmp_path / "main.trp", 'import "other/lib.trp"\n')
    with pytest.raises(InputError) as exc:
        check_script(str(path))
    assert "imports theorems about its own theory" in (exc.value.diagnostics[0].hint or "")


def test_an_imported_theorem_keeps_its_own_definitions(tmp_path):
    # the importer's `within` is stronger (and false: battery starts at 100)
    lib = (PROOFS / "battery_invariant.trp").read_text(encoding="utf-8").replace('"../theories/battery_robot.tr"', f'"{BATTERY}"')
    (tmp_path / "lib.trp").write_text(lib, encoding="utf-8")
    path = script(tmp_path / "main.trp", 'import "lib.trp"\ndefine within = battery =< 50\n\n'
                  "theorem bad: G within\nproof\n  show G within at 0 from battery_within_range\nqed\n")
    result = check_script(str(path))
    assert not result.ok()
    assert "does not follow structurally" in result.errors[0].message


def test_an_assumption_may_not_be_labelled_init(tmp_path):
    # before: `assume (init) system: G(not docked)` loaded, and `verify --ltl
    # 'not docked'` on a theory with no init said "proved (initial state
    # (init ...)), assumptions used: (init)": the label named two things
    text = BATTERY.read_text(encoding="utf-8").replace("init battery = 100 & not docked", "assume (init) system: G(not docked)")
    theory = tmp_path / "labelled.tr"
    theory.write_text(text, encoding="utf-8")
    with pytest.raises(InputError) as exc:
        load_theory(str(theory))
    d = exc.value.diagnostics[0]
    assert d.message == "(init) is reserved" and d.span.line == text.splitlines().index("assume (init) system: G(not docked)") + 1


def test_the_first_halfs_facts_at_e_prime_j_do_not_reach_e_j_plus_1_without_the_carry(tmp_path):
    # spinning at e'(j) (shared from the first half and restated) holds; at
    # e(j+1) only the system assumption (7) carries it there
    text = (PROOFS / "turn_regression.trp").read_text(encoding="utf-8").replace(
        '"../theories/bottle_robot.tr"', f'"{THEORIES / "bottle_robot.tr"}"')
    old = ("      have blind_before: not sees_bottle at j from blind\n"
           "      have spins_before: spinning at e'(j) by (Action), (1), (2)\n"
           "      show spinning at e(j+1) by (7)\n")
    assert old in text
    path = tmp_path / "s.trp"
    path.write_text(text.replace(old, "      have spins_before: spinning at e'(j) by (Action), (1), (2)\n"
                                      "      show spinning at e(j+1) by (Action), (1), (2), (frame)\n"), encoding="utf-8")
    result = check_script(str(path))
    assert not result.ok()
    assert "spinning at e(j+1) does not follow" in result.errors[0].message


def test_an_invariant_is_not_citable_in_its_own_proof(tmp_path):
    path = script(tmp_path / "s.trp", "theorem t: G(battery =< 100)\nproof\n  fix j\n"
                  "  show battery =< 100 at j by (in_range)\nqed\n")
    result = check_script(str(path))
    assert not result.ok() and "the theory has no assumption (in_range)" in result.errors[0].message


def test_a_false_goal_and_invariant_are_refuted_not_proved_from_themselves(tmp_path):
    from tr_proofs.obligations import discharge as D
    from tr_proofs.obligations.generate import obligations

    text = BATTERY.read_text(encoding="utf-8")
    text = text.replace("goal G F do work()", "goal G(battery = 100)")
    text = text.replace("invariant (in_range) G(battery =< 100)", "invariant (in_range) G(battery = 100)")
    theory_path = tmp_path / "false_goal.tr"
    theory_path.write_text(text, encoding="utf-8")
    theory = load_theory(str(theory_path))
    ws = D.Workspace(theory, theory.task, bound=3)
    verdicts = {ob.kind: D.discharge_obligation(ob, ws).status for ob in obligations(theory, theory.task)
                if ob.kind in ("goal", "invariant")}
    assert verdicts == {"goal": "refuted", "invariant": "refuted"}
