"""Shared test fixtures: where the repository, its theories and the corpus are."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
THEORIES = REPO / "theories"
PROOFS = REPO / "proofs"

# the proof cache (tr_proofs/cache.py) stays off in tests, theirs and their
# subprocesses' (a test that patches the checker must see its own verdicts);
# tests/test_cache.py turns it on, in a directory of its own
os.environ["TR_PROOFS_NO_CACHE"] = "1"


def _corpus_dir() -> Path | None:
    candidates = []
    if os.environ.get("TR_PROOFS_CORPUS"):
        candidates.append(Path(os.environ["TR_PROOFS_CORPUS"]))
    candidates += [REPO.parent / "shared" / "corpus" / "qulog-examples", Path("/work/shared/corpus/qulog-examples")]
    for c in candidates:
        if c.is_dir():
            return c
    return None


def _seed_paper() -> Path | None:
    for c in (REPO.parent / "shared" / "seed" / "teleor-ltl-semantics-paper.txt",
              Path("/work/shared/seed/teleor-ltl-semantics-paper.txt")):
        if c.is_file():
            return c
    return None


CORPUS = _corpus_dir()
PAPER = _seed_paper()


def corpus_files() -> list[Path]:
    if CORPUS is None:
        return []
    return sorted(CORPUS.glob("*.qlg"))


@pytest.fixture
def corpus_dir() -> Path:
    if CORPUS is None:
        pytest.skip("the QuLog example corpus (../shared/corpus/qulog-examples) is not on this machine; set TR_PROOFS_CORPUS")
    return CORPUS


@pytest.fixture
def bottle_theory_path() -> Path:
    return THEORIES / "bottle_robot.tr"
