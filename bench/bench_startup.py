"""Start-up: whole `tr-prove` processes against the import floor, in one run.

    python bench/bench_startup.py [--repeat N] [--checkout DIR] [--before DIR]

Runs, as separate processes of this Python with this checkout first on the
path, the floor ``python -c "import z3, lark"`` and five commands:
``tr-prove proofs/turn_regression.trp`` (the paper's proof) twice, warm (the
proof cache on, as a user re-running an unchanged script sees it: the cache
replays the whole run) and cold (``TR_PROOFS_NO_CACHE=1``: the kernel checks
every step again; the vacuity check's witness lasso, kept by
search/witnesses.py, is handed to the kernel instead of searched for), the
same cold with the kept witnesses removed before each run (the search too),
``tr-prove lint theories/bottle_robot.tr`` and ``tr-prove --help``.  The
processes keep their caches in a directory of this run's
(``TR_PROOFS_CACHE_DIR``), removed at the end, not in the user's.  Each
is run once to warm up (that also fills the parser-table cache and the
proof cache), then N times (default 5), the commands taken in
turn within each round, so that a machine whose load changes slows them
alike.  Prints each median wall time, its ratio to the floor's median and the
target ratio.  ``--checkout DIR`` times another checkout of tr-proofs instead
of this one; ``--before DIR`` times another checkout (an older commit) as
well, its commands in the same rounds, and prints its table beside: the
before/after figures of one run.  Absolute times on a shared machine are
noise; the ratios are the figures.

The processes may write bytecode (``PYTHONDONTWRITEBYTECODE`` is removed), into
a private ``PYTHONPYCACHEPREFIX`` under the temporary directory: an installed
package has its ``.pyc`` files, as z3 and lark (the floor) have theirs, and
without them every run would be timing Python compiling tr_proofs.
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent

#: (label, arguments after the interpreter, environment added, target ratio to the floor or None)
CASES = [
    ("floor: import z3, lark", ["-c", "import z3, lark"], {}, None),
    ("tr-prove proofs/turn_regression.trp (warm)", ["-m", "tr_proofs.cli", "proofs/turn_regression.trp"], {}, 3.0),
    ("  the same, cold: TR_PROOFS_NO_CACHE=1", ["-m", "tr_proofs.cli", "proofs/turn_regression.trp"],
     {"TR_PROOFS_NO_CACHE": "1"}, 3.0),
    ("  the same, cold, no vacuity witness kept", ["-m", "tr_proofs.cli", "proofs/turn_regression.trp"],
     {"TR_PROOFS_NO_CACHE": "1"}, 3.0),
    ("tr-prove lint theories/bottle_robot.tr", ["-m", "tr_proofs.cli", "lint", "theories/bottle_robot.tr"], {}, 1.5),
    ("tr-prove --help", ["-m", "tr_proofs.cli", "--help"], {}, 1.2),
]


#: the cases run with the kept vacuity witnesses (search/witnesses.py) removed
#: first: the kernel checks the same steps, and the vacuity search runs again
FORGET_WITNESSES = {"  the same, cold, no vacuity witness kept"}

#: the caches of the timed processes (parser tables, trees, witnesses, the
#: proof cache): a directory of this run's, not the user's, with one folder
#: per checkout (removing one checkout's witnesses leaves the other's)
CACHE_DIR = tempfile.mkdtemp(prefix="tr-proofs-bench-cache-")


def forget_witnesses(env: dict) -> None:
    directory = env["TR_PROOFS_CACHE_DIR"]
    for name in os.listdir(directory) if os.path.isdir(directory) else ():
        if name.startswith("witness-"):
            os.unlink(os.path.join(directory, name))


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_once(args: list[str], env: dict, repo: Path) -> tuple[float, float]:
    """(wall seconds, CPU seconds) of one process."""
    cpu = _children_cpu()
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *args], cwd=repo, env=env,
                          stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    elapsed = time.perf_counter() - start
    if done.returncode not in (0,):
        raise SystemExit(f"{' '.join(args)}: exit {done.returncode}\n{done.stderr.decode(errors='replace')}")
    return elapsed, _children_cpu() - cpu


def environment(repo: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(repo), os.environ.get("PYTHONPATH", "")]).rstrip(os.pathsep),
               PYTHONPYCACHEPREFIX=os.path.join(tempfile.gettempdir(), f"tr-proofs-bench-pycache-{os.getuid()}"))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    env.pop("TR_PROOFS_NO_CACHE", None)
    env["TR_PROOFS_CACHE_DIR"] = os.path.join(CACHE_DIR, str(abs(hash(str(repo)))))
    return env


def print_table(repo: Path, repeat: int, times: dict[str, list[tuple[float, float]]]) -> None:
    def medians(label: str) -> tuple[float, float]:
        return (statistics.median(w for w, _ in times[label]), statistics.median(c for _, c in times[label]))

    floor, floor_cpu = medians(CASES[0][0])
    print(f"{repo}: medians of {repeat} whole processes after a warm-up, {sys.executable}")
    print("(wall time is the figure; CPU time, user + system, is printed beside it: it wanders less on a loaded machine)")
    print(f"{'process':<44} {'wall s':>8} {'x floor':>8} {'cpu s':>7} {'x floor':>8} {'target':>7}  verdict (wall)")
    for label, _, _, target in CASES:
        wall, cpu = medians(label)
        ratio = wall / floor
        head = f"{label:<44} {wall:8.3f} {ratio:8.2f} {cpu:7.3f} {cpu / floor_cpu:8.2f}"
        if target is None:
            print(head)
        else:
            print(f"{head} {target:6.1f}x  {'meets' if ratio <= target else 'MISSES'}")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timed runs of each process (default 5)")
    parser.add_argument("--checkout", type=Path, default=REPO, help="the tr-proofs checkout to time (default: this one)")
    parser.add_argument("--before", type=Path, help="another checkout to time in the same rounds (the before figures)")
    args = parser.parse_args(argv)
    repos = [args.checkout.resolve()] + ([args.before.resolve()] if args.before else [])
    envs = {repo: environment(repo) for repo in repos}

    for repo in repos:  # warm-up: disk caches, the parser-table cache, the proof cache
        for label, cmd, extra, _ in CASES:
            if label in FORGET_WITNESSES:
                forget_witnesses(envs[repo])
            run_once(cmd, dict(envs[repo], **extra), repo)
    times = {repo: {label: [] for label, _, _, _ in CASES} for repo in repos}
    for _ in range(args.repeat):
        for label, cmd, extra, _ in CASES:
            for repo in repos:
                if label in FORGET_WITNESSES:
                    forget_witnesses(envs[repo])
                times[repo][label].append(run_once(cmd, dict(envs[repo], **extra), repo))
    shutil.rmtree(CACHE_DIR, ignore_errors=True)

    for i, repo in enumerate(repos):
        if len(repos) > 1:
            print("after:" if i == 0 else "\nbefore:")
        print_table(repo, args.repeat, times[repo])
    return 0


if __name__ == "__main__":
    sys.exit(main())
