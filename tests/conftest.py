"""Shared test fixtures: where the repository, its theories and the corpus are."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
THEORIES = REPO / "theories"
PROOFS = REPO / "proofs"

# the proof cache (tr_proofs/cache.py) stays off in tests, theirs and their
# subprocesses' (a test that patches the checker must see its own verdicts);
# tests/test_cache.py turns it on, in a directory of its own
os.environ["TR_PROOFS_NO_CACHE"] = "1"
# the tr-prove processes the tests start read tr_proofs' bytecode from its
# __pycache__ (written by the first of them, as any user's run writes it)
# instead of compiling every module from source again: a machine that sets
# PYTHONDONTWRITEBYTECODE (this one does) would make each of them pay that
os.environ.pop("PYTHONDONTWRITEBYTECODE", None)
from cache_isolation import private_cache_dir  # noqa: E402,F401  the suite's own cache directory, not ~/.cache/tr-proofs


@pytest.fixture
def cli(capsys, monkeypatch):
    """``tr-prove ARGS`` in this process, through ``tr_proofs.cli.main``:
    ``cli(*args, env={NAME: value or None}, cwd=DIR)`` gives a
    ``subprocess.CompletedProcess`` (``returncode``, ``stdout``, ``stderr``),
    with no Python start-up to pay.  ``env`` sets (None: removes) variables for
    the run only.  Tests where the process itself matters (signals, a closed
    standard output, the imports at start-up, limits on a child's memory) run
    ``python -m tr_proofs.cli`` instead."""
    from tr_proofs.cli import main

    def run(*args, env: dict | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
        argv = [str(a) for a in args]
        with monkeypatch.context() as patch:
            for name, value in (env or {}).items():
                if value is None:
                    patch.delenv(name, raising=False)
                else:
                    patch.setenv(name, str(value))
            if cwd is not None:
                patch.chdir(cwd)
            capsys.readouterr()
            try:
                code = main(argv)
            except SystemExit as exc:  # argparse's usage errors
                code = exc.code if isinstance(exc.code, int) else 2
            out, err = capsys.readouterr()
        return subprocess.CompletedProcess(["tr-prove", *argv], code, out, err)

    return run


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


# ------------------------------------------------------- running on every core
# The suite runs on pytest-xdist's workers (pyproject.toml: -n auto --dist
# loadgroup).  Tests that share something costly built once per process run on
# one worker, so it is built once: the module-scoped browser and language
# server, the package's import graph (tests/test_architecture.py), and the obligations report of the paper's theory (tests/report_runs.py)
# that the report, graph and browser tests read.
ONE_WORKER = {
    "tests/browser/test_report_in_browser.py": "paper-report",
    "tests/report/test_html.py": "paper-report",
    "tests/report/test_graph.py": "paper-report",
    "tests/editor/test_server.py": "language-server",
    "tests/test_architecture.py": "architecture",  # the package's source, read once
}


def pytest_collection_modifyitems(config, items):
    for item in items:
        path = Path(item.path)
        group = ONE_WORKER.get(path.relative_to(REPO).as_posix()) if path.is_relative_to(REPO) else None
        if group is not None:
            item.add_marker(pytest.mark.xdist_group(group))
    # the longest tests first, so that no worker is left with one at the end
    # while the other is idle (a stable sort: the order is otherwise kept)
    items.sort(key=lambda item: item.get_closest_marker("slow") is None)
