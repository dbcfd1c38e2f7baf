"""Running tr-prove as a user would, for the reliability tests: in a child
process (so that a hang is a bounded failure, not a stuck test run) or in this
one (fast, through ``tr_proofs.cli.main``)."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import tr_proofs
from conftest import REPO

# the tr_proofs under test (the one this process imported), for child processes too
CODE = Path(tr_proofs.__file__).resolve().parent.parent

BOTTLE = REPO / "theories" / "bottle_robot.tr"
TURN_PROOF = REPO / "proofs" / "turn_regression.trp"


@dataclass
class Ran:
    code: int
    out: str
    err: str

    @property
    def text(self) -> str:
        return self.out + self.err


def child_env(**extra: str) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(CODE) + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    env.pop("TR_PROOFS_DEBUG", None)
    env.update(extra)
    return env


def tr_prove(*args, timeout: float = 120, env: dict | None = None, cwd: Path | None = None, **popen) -> Ran:
    """``tr-prove ARGS`` in a child process; a run that outlives ``timeout``
    fails the test (it is killed first)."""
    proc = subprocess.run([sys.executable, "-m", "tr_proofs.cli", *map(str, args)], capture_output=True,
                          timeout=timeout, env=env or child_env(), cwd=cwd, **popen)
    out = proc.stdout.decode("utf-8", errors="replace") if isinstance(proc.stdout, bytes) else proc.stdout
    err = proc.stderr.decode("utf-8", errors="replace") if isinstance(proc.stderr, bytes) else proc.stderr
    assert "Traceback" not in (out or "") + (err or ""), err
    return Ran(proc.returncode, out or "", err or "")


def in_process(capsys, *args) -> Ran:
    from tr_proofs.cli import main

    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return Ran(code, out, err)


def assert_input_error(ran: Ran, *words: str) -> None:
    """Exit 2 with an error that names what is wrong, never "internal error"."""
    assert ran.code == 2, ran
    assert "internal error" not in ran.text, ran.text
    for w in words:
        assert w in ran.err, (w, ran.err)


#: a theory whose verify query (a product of two env ints equal to a
#: semiprime) keeps Z3 busy for a long time: for timeouts and signals
FACTORING = """\
percept seen()
durative go()
tel t()
t() {
  seen() ~> go()
  true ~> ()
}
env a : int, b : int
task t()
"""
