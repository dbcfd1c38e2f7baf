"""`tr-prove goals FILE.trp:LINE`: the goal the checker has at a line of
proofs/turn_regression.trp, against hand-written expectations."""

from __future__ import annotations

import json

import pytest

from tr_proofs.cli import main
from tr_proofs.proof.checker import check_script
from tr_proofs.proof.goals import goals_at

from conftest import PROOFS

PAPER = PROOFS / "turn_regression.trp"


@pytest.fixture(scope="module")
def checked():
    return check_script(str(PAPER))


def line_of(fragment: str) -> int:
    for n, line in enumerate(PAPER.read_text().splitlines(), start=1):
        if fragment in line:
            return n
    raise AssertionError(fragment)


def hyps(answer) -> dict:
    return {h["name"]: h["fact"] for h in answer.hypotheses}


def test_the_theorem_line_shows_the_statement(checked):
    a = goals_at(str(PAPER), line_of("theorem turn_sees_bottle"), result=checked)
    assert a.theorem == "turn_sees_bottle" and a.where == "the statement"
    assert a.goal == "G(active(get_close_to(bottle), 4) => F sees_bottle) at 0" and a.hypotheses == []


def test_after_fix_the_goal_is_at_the_new_index(checked):
    a = goals_at(str(PAPER), line_of("assume turning:"), result=checked)
    assert a.goal == "active(get_close_to(bottle), 4) => F sees_bottle at i"
    assert a.indices == ["i ≥ 0"] and a.hypotheses == []


def test_before_a_case_line_the_next_case_is_named(checked):
    a = goals_at(str(PAPER), line_of("case seen:"), result=checked)
    assert a.goal == "F sees_bottle at i"
    assert a.next_case == "case 1 of the cases on line 22: F bot_in_front at e(i)"
    assert list(hyps(a)) == ["turning", "acting", "spins"]


def test_inside_a_case_its_hypothesis_is_in_force(checked):
    a = goals_at(str(PAPER), line_of("have sees:"), result=checked)
    assert a.goal == "F sees_bottle at i"
    assert a.indices == ["i ≥ 0", "j ≥ i"]
    assert hyps(a)["seen"] == "F bot_in_front at e(i)"
    assert hyps(a)["front"] == "bot_in_front at e(j) | bot_in_front at e'(j)"


def test_inside_a_nested_proof_block(checked):
    a = goals_at(str(PAPER), line_of("show not sees_bottle at j by (6)"), result=checked)
    assert a.goal == "not sees_bottle at j"
    assert hyps(a)["no_front"] == "not bot_in_front at e(j)" and "unseen" in hyps(a)


def test_a_comment_line_shows_what_the_step_before_left(checked):
    a = goals_at(str(PAPER), line_of("which contradicts the case"), result=checked)
    assert a.where == "after the step" and a.step_line == line_of("have found:")
    assert a.goal == "F sees_bottle at i" and hyps(a)["found"] == "F bot_in_front at e'(i)"


def test_at_the_last_qed_no_goal_is_left(checked):
    a = goals_at(str(PAPER), line_of("contradiction from found, unseen") + 1, result=checked)
    assert a.goal is None


def test_the_command_prints_it_and_gives_json(capsys):
    line = line_of("have sees:")
    assert main(["goals", f"{PAPER}:{line}"]) == 0
    out = capsys.readouterr().out
    assert "  seen: F bot_in_front at e(i)" in out and "  ⊢ F sees_bottle at i" in out
    assert main(["goals", f"{PAPER}:{line}", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["goal"] == "F sees_bottle at i" and doc["theorem"] == "turn_sees_bottle" and doc["step_line"] == line


def test_a_line_past_the_end_is_bad_input(capsys):
    assert main(["goals", f"{PAPER}:999"]) == 2
    assert "lines, not 999" in capsys.readouterr().err
    assert main(["goals", str(PAPER)]) == 2


def test_inside_steps_that_were_not_checked_it_says_so(tmp_path):
    from catalogue import BROKEN_SCRIPTS
    import shutil

    shutil.copytree(PROOFS.parent / "theories", tmp_path / "theories")
    broken = next(b for b in BROKEN_SCRIPTS if b.name == "missing_case")
    path = broken.write(tmp_path)
    line = next(n for n, text in enumerate(path.read_text().splitlines(), 1) if "have driving:" in text)
    a = goals_at(str(path), line + 3)
    assert a.where == "not checked" and a.goal is None and "not checked" in a.render()
