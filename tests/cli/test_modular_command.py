"""`tr-prove modular`: the parametric regression of makeTower's calling rules
through the command line (text and --json), a rule it cannot prove (exit 1,
with the countermodel), and bad options (exit 2, never a traceback)."""

from __future__ import annotations

import json

import pytest

from conftest import REPO
from tr_proofs.cli import main

TOWERS = REPO / "theories" / "tower_builder.tr"
CORPUS = REPO.parent / "shared" / "corpus" / "qulog-examples" / "towers__towerBuilder.qlg"
pytestmark = pytest.mark.skipif(not CORPUS.exists(), reason="the corpus is not beside the repository")


def run(capsys, *args):
    code = main(["modular", str(TOWERS), *args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def test_the_parametric_theorem_of_makeTower(capsys):
    code, out, _ = run(capsys, "--procedure", "makeTower", "--max-length", "16")
    assert code == 0
    for j, callee in ((2, "unpile(Block)"), (3, "move_to_block(Block1, Block2)"), (4, "move_to_table(Block)"),
                      (5, "makeTower(Rest)")):
        assert f"rule {j}: proved (modular regression" in out
        assert f"(contract {callee}) G(do {callee} W bel" in out
    assert out.count("so every list of distinct block values") == 4
    assert "measure: makeTower(Rest) is on a shorter list than makeTower(Blocks)" in out


def test_json_and_a_rule_that_is_not_proved(capsys):
    code, out, _ = run(capsys, "--procedure", "unpile", "--json")
    assert code == 1
    doc = json.loads(out)
    (rule,) = doc["rules"]
    assert rule["rule"] == 2 and rule["status"] == "unproved" and "unpile(" in rule["reason"]
    code, out, _ = run(capsys, "--procedure", "makeTower", "--rule", "3", "--max-length", "2", "--json")
    assert code == 0
    (rule,) = json.loads(out)["rules"]
    assert rule["status"] == "proved" and rule["premises"][0]["name"] == "contract move_to_block(Block1, Block2)"
    assert rule["assumptions_used"] == ["(Action)"] and rule["every_distinct_list"] is False


@pytest.mark.parametrize("args, message", [
    (("--procedure", "makeTowers"), "no procedure of that name"),
    (("--procedure", "makeTower", "--rule", "1"), "regression is for rules 2 and after"),
    (("--procedure", "move_to_table", "--rule", "2"), "does not call a procedure"),
    (("--procedure", "makeTower", "--max-length", "-1"), "--max-length must be at least 0"),
])
def test_bad_options(capsys, args, message):
    code, out, err = run(capsys, *args)
    assert code == 2 and message in err


def test_a_guard_the_symbolic_encoding_cannot_take_is_not_encoded(capsys):
    # see(thing, dist, dir): thing is an open enumeration
    code = main(["modular", str(REPO / "theories" / "bottle_robot.tr"), "--procedure", "get_close_to"])
    out, err = capsys.readouterr()
    assert code == 2 and "Traceback" not in out + err
    assert "not supported yet: the percept see/3 over thing" in err
