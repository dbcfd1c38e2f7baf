"""Commands that need no solver do not load one: `tr-prove --help` imports
neither z3, sympy, lark nor the syntax trees (the command modules it imports
for their arguments import those inside their run functions), and `lint`
imports lark and the syntax trees but not z3 or sympy (each is a second or so
of start-up on a loaded machine)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

PROBE = """
import json, sys
from tr_proofs import cli
try:
    cli.main(sys.argv[1:])
except SystemExit:
    pass
sys.__stdout__.write("\\n" + json.dumps(sorted(m for m in ("z3", "sympy", "lark", "tr_proofs.lang.ast") if m in sys.modules)))
"""


def loaded(*args: str) -> list[str]:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    done = subprocess.run([sys.executable, "-c", PROBE, *args], cwd=REPO, env=env, capture_output=True, text=True, timeout=300)
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_help_loads_no_solver_no_parser_and_no_syntax_trees():
    assert loaded("--help") == []


def test_lint_loads_the_parser_but_no_solver():
    assert loaded("lint", "theories/bottle_robot.tr") == ["lark", "tr_proofs.lang.ast"]
