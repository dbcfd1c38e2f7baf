"""The suite keeps its syntax trees in its own cache directory
(tests/cache_isolation.py), never in the user's: TR_PROOFS_CACHE_DIR points
every cache there, the tree cache (syntax/astcache.py) included."""

from __future__ import annotations

import os
from pathlib import Path

from tr_proofs.syntax import astcache

#: what a test module that copies the environment at import (for the
#: processes it starts, as tests/editor/test_server.py does) sees
AT_IMPORT = os.environ.get("TR_PROOFS_CACHE_DIR")

THEORY = "percept p()\ndurative go()\ntel t()\nt() {\n    p() ~> ()\n    true ~> go()\n}\ntask t()\n"


def test_the_suite_runs_with_a_cache_directory_of_its_own(private_cache_dir):
    assert os.environ["TR_PROOFS_CACHE_DIR"] == str(private_cache_dir) == AT_IMPORT
    home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "tr-proofs"
    assert not Path(private_cache_dir).resolve().is_relative_to(home.resolve())


def test_a_tree_parsed_in_a_test_is_kept_there_not_in_the_users_directory(tmp_path, private_cache_dir):
    path = tmp_path / "t.tr"
    path.write_text(THEORY, encoding="utf-8")
    where = astcache.entry_path(THEORY, str(path), "theory")
    astcache.parse_module_file(str(path))
    assert Path(where).parent == Path(private_cache_dir)
    assert Path(where).is_file()
