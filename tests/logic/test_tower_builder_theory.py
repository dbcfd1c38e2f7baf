"""theories/tower_builder.tr: the corpus's tower builder with an arm and four
blocks as environment.  It is written by theories/make_tower_builder.py (one
assumption per block or pair of blocks); the two must not drift apart, and
the theory must load with every kind of assumption the issue asks for."""

from __future__ import annotations

import subprocess
import sys

import pytest

from conftest import CORPUS, REPO, THEORIES
from tr_proofs.logic.theory import load_theory

pytestmark = pytest.mark.skipif(CORPUS is None or CORPUS != REPO.parent / "shared" / "corpus" / "qulog-examples",
                                reason="the theory imports the corpus program by its path beside the repository")


def test_the_theory_is_what_its_script_writes():
    written = subprocess.run([sys.executable, str(THEORIES / "make_tower_builder.py")], capture_output=True, text=True,
                             check=True).stdout
    assert written == (THEORIES / "tower_builder.tr").read_text(encoding="utf-8")


def test_the_theory_loads_with_the_arm_and_the_blocks_as_environment():
    theory = load_theory(str(THEORIES / "tower_builder.tr"))
    kinds = {a.kind for a in theory.assumptions}
    assert kinds == {"action", "sensor", "system", "physics"}
    assert {"pickup", "put_on_block", "put_on_table"} <= set(theory.program.actions)
    labels = {a.label for a in theory.assumptions}
    # an action done long enough completes, for each block and for lowering
    assert {f"p_lift_{b}" for b in (2, 5, 9, 6)} | {f"p_stack_{b}" for b in (2, 5, 9, 6)} | {"p_lower"} <= labels
    # blocks do not move by themselves
    assert {f"w_still_{b}" for b in (2, 5, 9, 6)} <= labels
