"""The suite's own cache directory, so that running the tests never fills the
user's (``~/.cache/tr-proofs``: the kept syntax trees, capped at 256 entries,
the vacuity witnesses, the parser tables, the proof cache).

tests/conftest.py imports :func:`private_cache_dir`; being autouse and
session-scoped, it points ``TR_PROOFS_CACHE_DIR`` (read by every cache at
each use, tr_proofs/diskcache.py and tr_proofs/cache) at a directory under
pytest's base temporary directory before the first test, for this process
and the ``tr-prove`` processes its tests start.  Under pytest-xdist each
worker has its own; pytest removes old base directories itself.  A test that
wants another directory sets the variable with ``monkeypatch`` as before.
"""

from __future__ import annotations

import os

import pytest


@pytest.fixture(autouse=True, scope="session")
def private_cache_dir(tmp_path_factory):
    directory = tmp_path_factory.mktemp("tr-proofs-cache")
    before = os.environ.get("TR_PROOFS_CACHE_DIR")
    os.environ["TR_PROOFS_CACHE_DIR"] = str(directory)
    yield directory
    if before is None:
        os.environ.pop("TR_PROOFS_CACHE_DIR", None)
    else:
        os.environ["TR_PROOFS_CACHE_DIR"] = before
