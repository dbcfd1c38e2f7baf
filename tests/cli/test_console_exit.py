"""The `tr-prove` process ends with os._exit after main (tr_proofs.cli.console):
the interpreter's teardown is skipped, but nothing a run prints or registers
to do at exit is lost, and main's status is the process's."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]

#: a process that calls console(ARGS) with an object whose finaliser would
#: speak at teardown and an exit handler that must still run
PROBE = """
import atexit, sys
from tr_proofs import cli

class Teardown:
    def __del__(self):
        sys.stderr.write("torn down\\n")

keep = Teardown()
atexit.register(lambda: sys.stderr.write("exit handler ran\\n"))
{before}
cli.console(sys.argv[1:])
"""


def _env() -> dict:
    """This checkout first on the path, and the standard streams buffered as a
    user's are (PYTHONUNBUFFERED would hide a missing flush)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    env.pop("PYTHONUNBUFFERED", None)
    return env


def run(*args: str, before: str = "") -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", PROBE.format(before=before), *args], cwd=REPO, env=_env(),
                          capture_output=True, text=True, timeout=120)


def test_the_process_skips_the_teardown_but_runs_the_exit_handlers():
    done = run("--help")
    assert done.returncode == 0  # main's status for --help
    assert "usage: tr-prove" in done.stdout
    assert "exit handler ran" in done.stderr
    assert "torn down" not in done.stderr  # the teardown an ordinary exit does


def test_buffered_output_to_a_pipe_is_all_written(tmp_path):
    # standard output to a pipe is block-buffered: os._exit without a flush would lose it
    done = run("lint", "theories/bottle_robot.tr")
    assert done.returncode == 0
    assert done.stdout.strip() and done.stdout.endswith("\n")
    ordinary = subprocess.run([sys.executable, "-c", "import sys\nfrom tr_proofs import cli\nsys.exit(cli.main(sys.argv[1:]))",
                               "lint", "theories/bottle_robot.tr"], cwd=REPO, capture_output=True, text=True, timeout=120,
                              env=_env())
    assert done.stdout == ordinary.stdout


def test_a_running_thread_that_is_not_a_daemon_gets_the_ordinary_exit():
    # the interpreter waits for such a thread; os._exit would cut it off
    before = ("import threading, time\n"
              "threading.Thread(target=lambda: (time.sleep(0.3), sys.stderr.write('thread finished\\n'))).start()")
    done = run("--help", before=before)
    assert done.returncode == 0
    assert "thread finished" in done.stderr
    assert "torn down" in done.stderr


def test_python_m_and_the_console_script_use_it():
    text = (REPO / "tr_proofs" / "cli.py").read_text(encoding="utf-8")
    assert text.rstrip().endswith('if __name__ == "__main__":\n    console()')
    assert 'tr-prove = "tr_proofs.cli:console"' in (REPO / "pyproject.toml").read_text(encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "tr_proofs.cli", "lint", "theories/no-such.tr"], cwd=REPO,
                          capture_output=True, text=True, timeout=120, env=_env())
    assert done.returncode == 2 and "error" in done.stderr and "Traceback" not in done.stderr


def test_under_a_profiler_the_ordinary_exit_lets_it_report():
    # python -m cProfile -m tr_proofs.cli prints its table after the run returns
    done = subprocess.run([sys.executable, "-m", "cProfile", "-m", "tr_proofs.cli", "--help"], cwd=REPO,
                          capture_output=True, text=True, timeout=120, env=_env())
    assert done.returncode == 0
    assert "usage: tr-prove" in done.stdout and "function calls" in done.stdout
