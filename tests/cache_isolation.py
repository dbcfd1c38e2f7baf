"""The suite's own cache directory, so that running the tests never fills the
user's (``~/.cache/tr-proofs``: the kept syntax trees, capped at 256 entries,
the vacuity witnesses, the parser tables, the proof cache).

tests/conftest.py imports this module, which points ``TR_PROOFS_CACHE_DIR``
(read by every cache at each use, tr_proofs/diskcache.py and
tr_proofs/cache) at a new temporary directory at once: before any test
module is imported, so that an environment a test module copies at import
(``dict(os.environ, ...)`` for the processes it starts) has it too.  Under
pytest-xdist the workers inherit the controller's directory; the process
that made it removes it when it exits.  A test that wants another directory
sets the variable with ``monkeypatch`` as before; :func:`private_cache_dir`
names this one.
"""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest

if "TR_PROOFS_TESTS_CACHE_DIR" not in os.environ:  # the first process of the run (xdist's controller, or the only one)
    _made = tempfile.mkdtemp(prefix="tr-proofs-tests-cache-")
    os.environ["TR_PROOFS_TESTS_CACHE_DIR"] = _made
    atexit.register(shutil.rmtree, _made, True)
os.environ["TR_PROOFS_CACHE_DIR"] = os.environ["TR_PROOFS_TESTS_CACHE_DIR"]


@pytest.fixture(scope="session")
def private_cache_dir() -> Path:
    """The suite's cache directory (``TR_PROOFS_CACHE_DIR`` when no test changes it)."""
    return Path(os.environ["TR_PROOFS_TESTS_CACHE_DIR"])
