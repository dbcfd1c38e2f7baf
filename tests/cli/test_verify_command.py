"""`tr-prove verify` end to end: the catalogue's verdicts through the command
line (text and --json, exit 0 only for proved), bad formulas with a named
message and exit 2 (never a traceback), bad options, a timeout that is
unknown (exit 1), --seed, and --smt2 files that another run of Z3 answers
the same way."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from catalogue import CASES, REGRESSION_4, assert_expected, assert_refuted_with, assert_unknown, case, theory_file
from conftest import REPO
from tr_proofs.cli import main

BOTTLE = REPO / "theories" / "bottle_robot.tr"


def verify(capsys, *args: str):
    code = main(["verify", *map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def verify_json(capsys, *args: str):
    code, out, err = verify(capsys, *args, "--json")
    doc = json.loads(out)  # one JSON document, nothing else on stdout
    return code, doc


EXIT = {"proved": 0, "refuted": 1, "unknown": 1}


@pytest.mark.parametrize("c", [c for c in CASES if c.bound <= 20 and "ranger" not in c.name][:10], ids=str)
def test_the_catalogue_through_the_command_line(capsys, tmp_path, c):
    path = theory_file(c, tmp_path)
    code, doc = verify_json(capsys, path, "--ltl", c.prop, "--bound", c.bound, *([] if c.physics else ["--no-physics"]))
    assert code == EXIT[c.expected], doc
    assert_expected(c, doc)
    assert doc["bound"] == c.bound and doc["z3_version"] and doc["task"]
    assert isinstance(doc["seconds"], float)


def test_proved_in_text(capsys):
    c = case("close and centred")
    code, out, err = verify(capsys, BOTTLE, "--ltl", c.prop)
    assert code == 0 and err == ""
    assert "status:   proved (state validity (one symbolic state))" in out
    assert "assumptions used: (Action)" in out
    assert re.search(r"z3 \d+\.\d+", out)


def test_refuted_with_a_timeline(capsys):
    code, out, err = verify(capsys, BOTTLE, "--ltl", "G(not (exists S. do move(S)))")
    assert code == 1
    assert "status:   refuted (bounded model checking (lasso of 1 state))" in out
    assert "counterexample:" in out and "1 ↺" in out
    assert "after step 1 the trace goes back to step 1" in out


def test_refuted_as_json(capsys, tmp_path):
    c = case("bottle without (4): spinning")
    code, doc = verify_json(capsys, theory_file(c, tmp_path), "--ltl", c.prop)
    assert code == 1
    assert_refuted_with(doc)
    step = doc["counterexample"]["steps"][0]
    assert {"percepts", "firings", "actions", "control", "env", "env_after"} <= set(step)
    assert [(f["call"], f["rule"]) for f in step["firings"]] == [("get_close_to(bottle)", 4)]
    assert step["actions"] == ["turn(right, 0.5)"]


def test_unknown_says_what_was_tried(capsys):
    c = case("spinning brings a bottle into view (by bounded search alone")
    code, out, err = verify(capsys, BOTTLE, "--ltl", c.prop, "--bound", "20", "--no-physics")
    assert code == 1
    assert "status:   unknown" in out
    assert "no counterexample up to bound 20" in out


def test_a_tiny_timeout_is_unknown_and_exit_1(capsys):
    # bounded search only: the paper's argument takes a handful of small
    # queries, which may well be answered within a millisecond
    code, doc = verify_json(capsys, BOTTLE, "--ltl", REGRESSION_4, "--bound", "80", "--timeout", "0.001", "--no-physics")
    assert code == 1
    assert_unknown(doc, note="Z3 answered unknown")
    assert any("timeout" in n or "canceled" in n for n in doc["notes"])


def test_the_seed_is_accepted_and_the_verdict_repeats(capsys):
    _, a = verify_json(capsys, BOTTLE, "--ltl", "G(not (exists S. do move(S)))", "--seed", "7")
    _, b = verify_json(capsys, BOTTLE, "--ltl", "G(not (exists S. do move(S)))", "--seed", "7")
    assert a["status"] == b["status"] == "refuted"
    assert a["counterexample"] == b["counterexample"]


BAD_FORMULAS = [
    # wrong kind
    ("bot_in_front |- bel see(bottle, near, left)", "|- belongs to sensor and action assumptions only"),
    # free variables
    ("G(do move(S))", "free variable S"),
    ("G(rot_spd = K)", "K"),
    # type errors
    ("G(rot_spd = left)", "comparison of num with dir"),
    ("G(bot_in_front = 3)", "comparison of bool with int"),
    ("G(bel see(bottle, close))", "see takes 3 arguments, not 2"),
    ("G(active(get_close_to(bottle), 9))", "there is no rule 9"),
    # names and syntax
    ("G(speed = 1)", "undeclared environment variable or value speed"),
    ("G(exists G. rot_spd = G)", "may not be named G"),
    ("G(", "unclosed '('"),
]


@pytest.mark.parametrize("formula,message", BAD_FORMULAS, ids=[m for _, m in BAD_FORMULAS])
def test_bad_formulas_exit_2_with_a_named_message(capsys, formula, message):
    code, out, err = verify(capsys, BOTTLE, "--ltl", formula)
    assert code == 2, out + err
    assert out == ""
    assert message in err
    assert re.search(r"^--ltl:\d+:\d+: error: ", err, re.M), err


@pytest.mark.parametrize("args,message", [
    (["--bound", "0"], "--bound must be at least 1"),
    (["--timeout", "0"], "--timeout must be positive"),
    (["--task", "get_close_to(nothing_known, 3)"], "get_close_to"),
    (["--task", "no_such_procedure(bottle)"], "no_such_procedure"),
])
def test_bad_options_exit_2(capsys, args, message):
    code, out, err = verify(capsys, BOTTLE, "--ltl", "G(true)", *args)
    assert code == 2
    assert message in err


def test_a_missing_theory_exits_2(capsys, tmp_path):
    code, out, err = verify(capsys, tmp_path / "nothing.tr", "--ltl", "G(true)")
    assert code == 2 and "nothing.tr" in err


def test_a_bad_formula_as_json_still_exits_2_without_stdout_noise(capsys):
    code = main(["verify", str(BOTTLE), "--ltl", "G(do move(S))", "--json"])
    out, err = capsys.readouterr()
    assert code == 2 and "free variable S" in err
    assert "Traceback" not in out + err


@pytest.mark.skipif(shutil.which("z3", path=str(Path(sys.executable).parent)) is None and shutil.which("z3") is None,
                    reason="no z3 executable to re-check the SMT-LIB2 files with")
def test_smt2_files_are_answered_the_same_by_z3(capsys, tmp_path):
    z3_bin = shutil.which("z3", path=str(Path(sys.executable).parent)) or shutil.which("z3")
    out_dir = tmp_path / "smt2"
    code, doc = verify_json(capsys, BOTTLE, "--ltl", "F G (exists D, R. bel see(bottle, D, R))", "--smt2", out_dir)
    assert doc["status"] == "refuted"
    n = len(doc["counterexample"]["steps"])
    files = sorted(out_dir.glob("lasso*.smt2"))
    assert len(files) == n, [f.name for f in files]
    for f in files:
        k = int(re.search(r"k_?=?(\d+)", f.name).group(1))
        answer = subprocess.run([z3_bin, str(f)], capture_output=True, text=True, timeout=120).stdout.split()
        assert answer and answer[0] == ("sat" if k == n else "unsat"), (f.name, answer)
