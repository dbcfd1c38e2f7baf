"""`obligations` and `verify` without --task take the theory's own task from
its tree: a theory whose tree is kept (syntax/astcache.py) is checked without
importing the parser or lark, which only a --task to parse needs."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

PROBE = """
import argparse, json, sys
from tr_proofs.commands.verify import task_from
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.theory import load_theory

theory = load_theory("theories/bottle_robot.tr")
task = task_from(argparse.Namespace(task=sys.argv[1] or None), theory)
print(json.dumps([print_term(task), sorted(m for m in ("lark", "tr_proofs.syntax.parser") if m in sys.modules)]))
"""


def probe(task: str, cache: Path) -> list:
    env = dict(os.environ, PYTHONPATH=str(REPO), TR_PROOFS_CACHE_DIR=str(cache))
    done = subprocess.run([sys.executable, "-c", PROBE, task], cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_theory_task_needs_no_parser_once_the_tree_is_kept(tmp_path):
    first = probe("", tmp_path)  # the theory is parsed here, and its tree kept
    assert first == ["get_close_to(bottle)", ["lark", "tr_proofs.syntax.parser"]]
    assert probe("", tmp_path) == ["get_close_to(bottle)", []]


def test_a_task_option_is_still_parsed(tmp_path):
    probe("", tmp_path)
    assert probe("approach_until(near, bottle, 4.5, 0.5)", tmp_path) == [
        "approach_until(near, bottle, 4.5, 0.5)", ["lark", "tr_proofs.syntax.parser"]]
