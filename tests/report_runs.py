"""The paper's theory run once per test session through `tr-prove obligations
--json --html DIR --graph DIR/picture.svg`, and its Section 4.3 proof through
`tr-prove explain` (as a page and as text), shared by the report and browser
tests (each run takes seconds; the tests only read what it wrote)."""

from __future__ import annotations

import atexit
import contextlib
import functools
import io
import json
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from catalogue import PAPER
from conftest import PROOFS
from tr_proofs.cli import main
from tr_proofs.report import graph


@dataclass(frozen=True)
class ReportRun:
    code: int
    doc: dict  # what --json printed
    stderr: str
    directory: Path  # --html DIR
    picture: Path  # --graph FILE.svg (written when dot is installed)

    @property
    def page(self) -> str:
        return (self.directory / "index.html").read_text(encoding="utf-8")


@functools.lru_cache(maxsize=None)
def paper_report() -> ReportRun:
    directory = Path(tempfile.mkdtemp(prefix="tr-proofs-report-"))
    atexit.register(shutil.rmtree, directory, ignore_errors=True)
    picture = directory / "picture.svg"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["obligations", str(PAPER), "--json", "--jobs", "1", "--html", str(directory), "--graph", str(picture)])
    return ReportRun(code, json.loads(out.getvalue()), err.getvalue(), directory, picture)


@dataclass(frozen=True)
class Derivation:
    page: Path  # explain --format html -o PAGE
    text: str  # explain's text format, for comparing the steps


@functools.lru_cache(maxsize=None)
def paper_derivation() -> Derivation:
    """`tr-prove explain proofs/turn_regression.trp` as a page and as text."""
    directory = Path(tempfile.mkdtemp(prefix="tr-proofs-explain-"))
    atexit.register(shutil.rmtree, directory, ignore_errors=True)
    page = directory / "derivation.html"
    script = str(PROOFS / "turn_regression.trp")
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(io.StringIO()):
        codes = (main(["explain", script, "--format", "html", "-o", str(page)]), main(["explain", script]))
    if codes != (0, 0):
        raise AssertionError(f"explain exited {codes}")
    return Derivation(page, out.getvalue().split(f"wrote {page}\n", 1)[-1])


def have_dot() -> bool:
    return graph.dot_program() is not None
