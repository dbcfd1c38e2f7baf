"""The example logs of docs/monitor/ give what docs/monitor.md says."""

from __future__ import annotations

import json

from conftest import REPO
from tr_proofs.cli import main

BOTTLE = REPO / "theories" / "bottle_robot.tr"
EXAMPLES = REPO / "docs" / "monitor"


def run(capsys, name):
    code = main(["monitor", str(BOTTLE), "--log", str(EXAMPLES / name), "--json"])
    out, err = capsys.readouterr()
    return code, json.loads(out)


def test_the_example_run_holds_as_json_lines_and_as_csv(capsys):
    for name in ("bottle_robot_run.jsonl", "bottle_robot_run.csv"):
        code, doc = run(capsys, name)
        assert code == 0 and doc["status"] == "holds" and doc["steps"] == 10, name
        assert doc["conformance"]["steps_checked"] == 10


def test_the_example_slip_names_1_at_step_2(capsys):
    code, doc = run(capsys, "bottle_robot_slip.jsonl")
    assert code == 1
    [bad] = [a for a in doc["assumptions"] if a["violations"]]
    assert bad["label"] == "(1)" and bad["first_violation"]["step"] == 2
