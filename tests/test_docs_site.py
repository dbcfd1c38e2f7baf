"""The documentation site: `mkdocs build --strict` from mkdocs.yml passes
(every page of docs/ in the navigation, no broken link or anchor), and the
same settings do catch a broken link.  Skipped, saying why, without mkdocs
(`pip install -e '.[docs]'`; the test extra has it too, so CI runs it)."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

WHY = "mkdocs and mkdocs-material are not installed (pip install -e '.[docs]')"
if importlib.util.find_spec("mkdocs") is None or importlib.util.find_spec("material") is None:
    pytest.skip(WHY, allow_module_level=True)
yaml = pytest.importorskip("yaml", reason=WHY)  # PyYAML comes with mkdocs


def _nav_pages(nav) -> list[str]:
    out = []
    for item in nav:
        for value in (item.values() if isinstance(item, dict) else [item]):
            out += _nav_pages(value) if isinstance(value, list) else [value]
    return out


def _build(config: Path, site: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-f", str(config), "-d", str(site)],
                          capture_output=True, text=True, timeout=300, env=env, cwd=config.parent)


def _config() -> dict:
    # mkdocs.yml has no !!python tags, so the safe loader reads it
    return yaml.safe_load((REPO / "mkdocs.yml").read_text(encoding="utf-8"))


def test_every_docs_page_is_in_the_navigation():
    pages = set(_nav_pages(_config()["nav"]))
    assert pages == {p.name for p in (REPO / "docs").glob("*.md")}


def test_the_site_builds_strictly(tmp_path):
    done = _build(REPO / "mkdocs.yml", tmp_path / "site")
    assert done.returncode == 0, done.stderr[-3000:]
    assert (tmp_path / "site" / "reports" / "index.html").is_file()
    assert (tmp_path / "site" / "index.html").is_file()


def test_a_broken_link_fails_the_strict_build(tmp_path):
    # the project's settings on a one-page site with a link to nowhere
    config = _config()
    (tmp_path / "docs").mkdir()
    (tmp_path / "docs" / "index.md").write_text("# Home\n\nSee [the missing page](missing.md).\n", encoding="utf-8")
    config.update(docs_dir="docs", nav=[{"Home": "index.md"}], theme={"name": "mkdocs"})
    (tmp_path / "mkdocs.yml").write_text(yaml.safe_dump(config), encoding="utf-8")
    done = _build(tmp_path / "mkdocs.yml", tmp_path / "site")
    assert done.returncode != 0 and "missing.md" in done.stderr
