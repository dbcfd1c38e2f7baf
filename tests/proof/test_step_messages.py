"""What a failed local step says: the countermodel's states named by the
proof's own indices, and which labels would make it follow, or that even all
assumptions do not."""

from __future__ import annotations

import re

from tr_proofs.proof.checker import check_script

from conftest import PROOFS, THEORIES

PAPER = PROOFS / "turn_regression.trp"


def broken(tmp_path, old: str, new: str):
    text = PAPER.read_text().replace('"../theories/bottle_robot.tr"', f'"{THEORIES / "bottle_robot.tr"}"')
    assert old in text
    path = tmp_path / "s.trp"
    path.write_text(text.replace(old, new, 1))
    result = check_script(str(path))
    assert len(result.errors) == 1, [d.render() for d in result.errors]
    return result.errors[0]


def test_countermodel_states_are_named_by_the_proofs_indices(tmp_path):
    error = broken(tmp_path, "show spinning at e(j+1) by (7)", "show spinning at e(j+1) by (1)")
    states = re.findall(r"^\s+state (\S+):", error.message, flags=re.M)
    assert states == ["j", "j+1"], error.message
    assert "state b" not in error.message


def test_a_step_missing_a_label_says_which_to_cite(tmp_path):
    error = broken(tmp_path, "have spins: spinning at e'(i) by (1), (2)", "have spins: spinning at e'(i) by (1)")
    assert error.hint == "it follows if you also cite (2)", error.render()


def test_a_step_that_no_label_saves_says_so_and_points_at_the_g_fact(tmp_path):
    error = broken(tmp_path, "      have no_front: not bot_in_front at e(j) from unseen\n", "")
    assert error.hint.startswith("it does not follow even with all assumptions"), error.render()
    assert "unseen is a G fact" in error.hint and "at j" in error.hint


def test_an_unused_definition_in_error_fails_the_check_and_the_summary_says_so(tmp_path, capsys):
    from tr_proofs.cli import main

    path = tmp_path / "s.trp"
    path.write_text(f'theory "{THEORIES / "battery_robot.tr"}"\ndefine bad = batery = 100\n'
                    "theorem full: battery = 100\nproof\n  show battery = 100 at 0 by (init)\nqed\n")
    # a formula that does not resolve is bad input (exit 2), found before any
    # step runs: no "1/1 theorems proved" that hides it
    assert main(["check", str(path)]) == 2
    out = capsys.readouterr()
    assert "theorems proved" not in out.out
    assert "did you mean battery?" in out.err and ":2:14: error:" in out.err
