"""`tr-prove simulate` end to end: the paper's walk-through as a timeline and as
JSON, the task from --task or the theory, and each way it can fail with the
right exit status and a message, never a traceback."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from conftest import REPO
from tr_proofs.cli import main

BOTTLE = REPO / "theories" / "bottle_robot.tr"
WALK = REPO / "tests" / "runtime" / "data" / "example1_walkthrough.percepts"


def simulate(capsys, *args: str):
    code = main(["simulate", *map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def percepts(tmp_path: Path, *lines: str) -> Path:
    path = tmp_path / "run.percepts"
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_the_walk_through_timeline(capsys, tmp_path):
    run = percepts(tmp_path, "[see(bottle, near, centre)]", "[see(bottle, far, right)]")
    code, out, err = simulate(capsys, BOTTLE, "--percepts", run)
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0].startswith("task get_close_to(bottle)")
    header = next(line for line in lines if line.startswith("step"))
    assert header.split() == ["step", "percepts", "firings", "actions", "control"]
    step1 = next(line for line in lines if line.strip().startswith("1 "))
    assert "see(bottle, near, centre)" in step1
    assert "get_close_to(bottle)#2 > approach_until(close, bottle, 3.0, 1.0)#2" in step1
    assert "move(3.0)" in step1 and "start(move(3.0))" in step1
    i = lines.index(next(line for line in lines if line.strip().startswith("2 ")))
    step2 = "\n".join(lines[i : i + 2])
    assert "get_close_to(bottle)#3 > approach_until(near, bottle, 4.5, 0.5)#3" in step2
    assert "move(4.5), turn(right, 0.5)" in step2
    assert "mod(move(3.0), move(4.5))" in step2 and "start(turn(right, 0.5))" in step2


def test_the_walk_through_as_json(capsys):
    code, out, err = simulate(capsys, BOTTLE, "--percepts", WALK, "--json")
    assert code == 0
    doc = json.loads(out)
    steps = doc["steps"]
    assert [s["percepts"] for s in steps] == [["see(bottle, near, centre)"], ["see(bottle, far, right)"], ["see(bottle, close, centre)"]]
    assert [[(f["call"], f["rule"]) for f in s["firings"]] for s in steps] == [
        [("get_close_to(bottle)", 2), ("approach_until(close, bottle, 3.0, 1.0)", 2)],
        [("get_close_to(bottle)", 3), ("approach_until(near, bottle, 4.5, 0.5)", 3)],
        [("get_close_to(bottle)", 1)],
    ]
    assert [s["actions"] for s in steps] == [["move(3.0)"], ["move(4.5)", "turn(right, 0.5)"], []]
    assert [sorted(s["control"]) for s in steps] == [
        ["start(move(3.0))"],
        ["mod(move(3.0), move(4.5))", "start(turn(right, 0.5))"],
        ["stop(move(4.5))", "stop(turn(right, 0.5))"],
    ]
    assert doc["task"] == "get_close_to(bottle)" and doc["status"] == "ok"


def test_the_task_from_the_command_line(capsys, tmp_path):
    run = percepts(tmp_path, "[see(drop, far, left), see(bottle, near, centre)]")
    code, out, _ = simulate(capsys, BOTTLE, "--percepts", run, "--task", "get_close_to(drop)", "--json")
    assert code == 0
    (step,) = json.loads(out)["steps"]
    assert step["firings"][-1] == {**step["firings"][-1], "call": "approach_until(near, drop, 4.5, 0.5)", "rule": 3}
    assert step["actions"] == ["move(4.5)", "turn(left, 0.5)"]


def test_a_call_with_no_fireable_rule_exits_1_naming_it(capsys, tmp_path, corpus_dir):
    run = percepts(tmp_path, "[on_table(2)]", "[on_table(9)]")
    tower = corpus_dir / "towers__towerBuilder.qlg"
    code, out, err = simulate(capsys, tower, "--percepts", run, "--task", "makeTower([])")
    assert code == 1
    assert "error: step 1: no rule of makeTower([]) can fire" in err
    assert "on_table(2)" in err  # the belief store is shown
    code, out, err = simulate(capsys, tower, "--percepts", run, "--task", "makeTower([])", "--json")
    assert code == 1
    doc = json.loads(out)
    assert doc["status"] == "failed" and doc["error"]["step"] == 1 and doc["steps"] == []


def test_the_steps_before_a_failure_are_shown(capsys, tmp_path):
    theory = tmp_path / "seek.tr"
    theory.write_text("percept seen(int)\ndurative go(int)\ntel seek()\nseek() {\n    seen(N) ~> go(N)\n}\ntask seek()\n")
    run = percepts(tmp_path, "[seen(1)]", "[]")
    code, out, err = simulate(capsys, theory, "--percepts", run)
    assert code == 1
    assert "seek()#1" in out and "start(go(1))" in out
    assert f"{theory}:4:1: error: step 2: no rule of seek() can fire" in err
    assert "(no percept facts)" in err
    code, out, _ = simulate(capsys, theory, "--percepts", run, "--json")
    doc = json.loads(out)
    assert code == 1 and [s["actions"] for s in doc["steps"]] == [["go(1)"]] and doc["error"]["step"] == 2


def test_unsupported_constructs_exit_2_after_the_steps_before(capsys, tmp_path, corpus_dir):
    run = percepts(tmp_path, "[gripper_open(), see_at(bottle, 20, left)]", "[gripper_open()]")
    code, out, err = simulate(capsys, corpus_dir / "bottle_collector__bottleCollector.qlg", "--percepts", run, "--task", "collect_bottle()")
    assert code == 2
    assert "approach(bottle, 1.5, 0.5)#2" in out  # step 1 is on screen
    assert "not supported yet: timed action sequence at line 91" in err


def test_bad_input_exits_2_with_file_line_and_column(capsys, tmp_path):
    run = percepts(tmp_path, "[see(bottle, near, centre)]", "[see(bottle, nowhere, centre)]")
    code, out, err = simulate(capsys, BOTTLE, "--percepts", run)
    assert code == 2 and f"{run}:2:14: error: see(bottle, nowhere, centre): nowhere is not a value of type dist" in err
    code, _, err = simulate(capsys, BOTTLE, "--percepts", tmp_path / "missing.percepts")
    assert code == 2 and "no such file" in err
    code, _, err = simulate(capsys, BOTTLE, "--percepts", WALK, "--task", "get_close_to(X)")
    assert code == 2 and "--task:1:1: error: the task get_close_to(X) must be ground" in err
    code, _, err = simulate(capsys, BOTTLE, "--percepts", WALK, "--task", "no_such(bottle)")
    assert code == 2 and "no_such is not a defined TeleoR procedure" in err
    code, _, err = simulate(capsys, BOTTLE, "--percepts", WALK, "--task", "get_close_to(bottle")
    assert code == 2 and err.startswith("--task:1:")


def test_a_theory_without_a_task_is_a_usage_error(capsys, corpus_dir, tmp_path):
    run = percepts(tmp_path, "[]")
    code, out, err = simulate(capsys, corpus_dir / "towers__towerBuilder.qlg", "--percepts", run)
    assert code == 2 and "has no task" in err and "--task" in err


def test_the_percepts_option_is_required(capsys):
    code, _, err = simulate(capsys, BOTTLE)
    assert code == 2 and "--percepts" in err


def test_the_console_script_prints_no_traceback_on_failure(tmp_path, corpus_dir):
    run = percepts(tmp_path, "[on_table(9)]")
    done = subprocess.run(
        [sys.executable, "-m", "tr_proofs.cli", "simulate", str(corpus_dir / "towers__towerBuilder.qlg"),
         "--percepts", str(run), "--task", "makeTower([])"],
        capture_output=True, text=True, timeout=60,
    )
    assert done.returncode == 1
    assert "Traceback" not in done.stderr and "no rule of makeTower([]) can fire" in done.stderr
