"""`fix` over the environment sequence: a `have` proved in the first half,
before anything else changes its context, serves the second half too."""

from __future__ import annotations

from tr_proofs.proof.checker import check_script

from conftest import PROOFS, THEORIES

PAPER = PROOFS / "turn_regression.trp"
REHAVE = "      have blind_before: not sees_bottle at j from blind\n"


def script(tmp_path, old: str, new: str):
    text = PAPER.read_text().replace('"../theories/bottle_robot.tr"', f'"{THEORIES / "bottle_robot.tr"}"')
    assert old in text
    path = tmp_path / "s.trp"
    path.write_text(text.replace(old, new, 1))
    return check_script(str(path))


def test_a_have_before_the_first_show_serves_the_second_half(tmp_path):
    result = script(tmp_path, REHAVE, "")
    assert result.ok(), [d.render() for d in result.errors]
    step = next(s for s in result.theorems[0].steps if s.fact_text.startswith("spinning at e'(j)") and s.kind == "have")
    assert step.hyps_used == ["still_blind"]  # the first half's fact, in the second half


def test_restating_the_shared_fact_under_its_name_is_accepted(tmp_path):
    result = script(tmp_path, REHAVE, "      have still_blind: not sees_bottle at j from blind\n")
    assert result.ok(), [d.render() for d in result.errors]


