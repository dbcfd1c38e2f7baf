"""Commands that need no solver do not load one: `tr-prove --help` imports
neither z3, sympy, lark nor the syntax trees (the command modules it imports
for their arguments import those inside their run functions), and `lint`
imports the syntax trees but not z3 or sympy (each is a second or so
of start-up on a loaded machine), and lark only when the theory has not been
parsed before (syntax/astcache.py keeps the trees of unchanged files)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]

PROBE = """
import json, sys
from tr_proofs import cli
try:
    cli.main(sys.argv[1:])
except SystemExit:
    pass
sys.__stdout__.write("\\n" + json.dumps(sorted(m for m in ("z3", "sympy", "lark", "tr_proofs.lang.ast", "tr_proofs.obligations.discharge") if m in sys.modules)))
"""


def loaded(*args: str, cache_dir=None) -> list[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    if cache_dir is not None:
        env["TR_PROOFS_CACHE_DIR"] = str(cache_dir)
    done = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_help_loads_no_solver_no_parser_and_no_syntax_trees():
    assert loaded("--help") == []


@pytest.fixture(scope="module")
def cache_dir(tmp_path_factory):
    """One cache directory for this file's processes (its parser tables are built once)."""
    return tmp_path_factory.mktemp("cache")


def test_lint_loads_the_parser_but_no_solver(cache_dir):
    # a theory never parsed before: lark parses it (and its tree is kept)
    assert loaded("lint", "theories/bottle_robot.tr", cache_dir=cache_dir) == ["lark", "tr_proofs.lang.ast"]
    # the same theory again: its tree is read back, and lark is not even imported
    assert loaded("lint", "theories/bottle_robot.tr", cache_dir=cache_dir) == ["tr_proofs.lang.ast"]


def test_a_proof_script_checked_again_does_not_import_lark(cache_dir):
    # conftest.py sets TR_PROOFS_NO_CACHE=1: the kernel checks every step, only the parse is read back
    assert os.environ.get("TR_PROOFS_NO_CACHE") == "1"
    assert "lark" in loaded("proofs/turn_regression.trp", cache_dir=cache_dir)  # the script is new here
    again = loaded("proofs/turn_regression.trp", cache_dir=cache_dir)
    assert "lark" not in again and "z3" in again
    # the text report needs none of the obligations' modules (only --json's vacuity record does)
    assert "tr_proofs.obligations.discharge" not in again
