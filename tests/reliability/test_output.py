"""Issue 17, output and the JSON contract: a standard output that cannot show
the notation, a full disk and a closed standard output are the environment's
problems (a message, never "internal error" or a crashed verdict); with
--json a usage error is one JSON document too; an irrational Z3 model is
unknown, not bad input; after a timeout the report gives the bound reached."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from reliability.support import BOTTLE, FACTORING, child_env, in_process, tr_prove

PROVED = "G(bel see(bottle, close, centre) => not (exists S. do move(S)))"


@pytest.mark.parametrize("encoding", ["latin-1", "ascii"])
def test_a_verdict_survives_a_standard_output_that_is_not_utf8(encoding):
    ran = tr_prove("verify", BOTTLE, "--ltl", PROVED, env=child_env(PYTHONIOENCODING=encoding, LC_ALL="POSIX"))
    assert ran.code == 0, ran
    assert "status:   proved" in ran.out
    assert "UnicodeEncodeError" not in ran.text and "internal error" not in ran.text
    if encoding == "ascii":
        assert "=> not exists S" in ran.out  # the notation falls back to ASCII


def test_json_on_an_ascii_standard_output_is_the_same_document():
    ran = tr_prove("verify", BOTTLE, "--ltl", "G(F (exists D, R. bel see(bottle, D, R)))", "--json", "--bound", "2",
                   env=child_env(PYTHONIOENCODING="ascii"))
    utf8 = tr_prove("verify", BOTTLE, "--ltl", "G(F (exists D, R. bel see(bottle, D, R)))", "--json", "--bound", "2")
    a, b = json.loads(ran.out), json.loads(utf8.out)
    for doc in (a, b):
        doc.pop("seconds")
    assert a == b


def test_a_full_disk_is_an_environment_error():
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "tr_proofs.cli", "verify", str(BOTTLE), "--ltl", PROVED],
                              stdout=full, stderr=subprocess.PIPE, env=child_env(), timeout=120)
    err = proc.stderr.decode()
    assert proc.returncode == 2, err
    assert "cannot write the result to standard output: No space left on device" in err
    assert "internal error" not in err and "Traceback" not in err and "Exception ignored" not in err


def test_a_closed_standard_output_is_an_environment_error():
    proc = subprocess.run([sys.executable, "-m", "tr_proofs.cli", "verify", str(BOTTLE), "--ltl", PROVED],
                          stderr=subprocess.PIPE, env=child_env(), timeout=120, preexec_fn=lambda: os.close(1))
    err = proc.stderr.decode()
    assert proc.returncode == 2, err
    assert "standard output is closed" in err
    assert "internal error" not in err and "Traceback" not in err


@pytest.mark.parametrize("args", [["verify", "--json"], ["verify", str(BOTTLE), "--ltl", "G true", "--bound", "x", "--json"],
                                  ["obligations", "--json", str(BOTTLE), "--no-such-option"]])
def test_a_usage_error_under_json_is_one_json_document(capsys, args):
    ran = in_process(capsys, *args)
    assert ran.code == 2
    doc = json.loads(ran.out)
    assert doc["error"] == "usage" and doc["diagnostics"][0]["severity"] == "error"


def test_an_irrational_model_is_unknown_not_bad_input(capsys):
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", "G(not (rot_spd * rot_spd = 2))", "--bound", "3", "--json")
    assert ran.code == 1, ran
    doc = json.loads(ran.out)
    assert doc["status"] == "unknown"
    assert any("irrational" in n for n in doc["notes"])


def test_after_a_timeout_the_bound_reached_is_reported(capsys, tmp_path):
    theory = tmp_path / "factor.tr"
    theory.write_text(FACTORING, encoding="utf-8")
    ran = in_process(capsys, "verify", theory, "--ltl", "G(not (a > 1 & b > 1 & a * b = 999999999989 * 1000000000039))",
                     "--timeout", "0.1", "--bound", "3", "--no-physics", "--json")
    assert ran.code == 1
    doc = json.loads(ran.out)
    assert doc["status"] == "unknown"
    assert doc["bound"] == 0  # Z3 ran out at lassos of 1 state: no bound was searched through
    assert not any("up to bound 3" in n for n in doc["notes"]), doc["notes"]
