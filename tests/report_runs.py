"""The paper's theory run once per test session through `tr-prove obligations
--json --html DIR --graph DIR/picture.svg`, shared by the report tests (the run
takes seconds; the tests only read what it wrote)."""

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


def have_dot() -> bool:
    return graph.dot_program() is not None
