"""`tr-prove obligations` on the two theories of issue 12, this checkout against another, in one run.

    python bench/bench_obligations_real.py --checkout DIR [--repeat N] [--tower-repeat M] [--jobs J] [--quick]

Times whole processes (``--no-cache --json``): the bottle robot
(``theories/bottle_robot.tr``, 32 obligations; target under 1 s wall) and the
corpus tower builder (``towers__towerBuilder.qlg --task 'makeTower([2, 5, 9,
6])' --bound 2``, 419 obligations; target at least twice as fast as the
issue's 22 s, so at most 11 s wall), each for this checkout and for the
checkout ``--checkout DIR`` (the before figure), the two taken in turn
within each round so that a machine whose load changes slows them alike.
The floor, ``python -c "import z3, lark"``, is timed in the same rounds.
Prints each median wall and CPU time (user + system of the process and its
workers), the ratio of the other checkout's median to this one's, and the
target verdict.  ``--quick``: the bottle robot only.

It also compares the JSON documents of the last round (times masked):
verdicts, methods and assumption labels must be the same; a counterexample
may differ (another genuine lasso of the same length: the obligation's
counterexamples are confirmed by the reference semantics before they are
reported), and the counts of those that differ are printed.

Bytecode is written to a private ``PYTHONPYCACHEPREFIX`` (an installed
package has its ``.pyc`` files), as in ``bench_startup.py``.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
CORPUS = Path("/work/shared/corpus/qulog-examples")

BOTTLE = ("bottle robot", ["theories/bottle_robot.tr"], 1.0)
TOWER = ("tower builder", [str(CORPUS / "towers__towerBuilder.qlg"), "--task", "makeTower([2, 5, 9, 6])", "--bound", "2"],
         11.0)


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _env(repo: Path) -> dict:
    env = dict(os.environ, PYTHONPATH=str(repo), TR_PROOFS_NO_CACHE="1",
               PYTHONPYCACHEPREFIX=os.path.join(tempfile.gettempdir(), f"tr-proofs-bench-pycache-{os.getuid()}"))
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def run_once(args: list[str], repo: Path) -> tuple[float, float, str]:
    """(wall seconds, CPU seconds, stdout) of one process run in ``repo``."""
    cpu = _children_cpu()
    start = time.perf_counter()
    done = subprocess.run([sys.executable, *args], cwd=repo, env=_env(repo), stdout=subprocess.PIPE,
                          stderr=subprocess.PIPE)
    elapsed = time.perf_counter() - start
    if done.returncode not in (0, 1):  # 1: something refuted, as both theories have
        raise SystemExit(f"{repo}: {' '.join(args)}: exit {done.returncode}\n{done.stderr.decode(errors='replace')}")
    return elapsed, _children_cpu() - cpu, done.stdout.decode()


def _masked(doc):
    if isinstance(doc, dict):
        return {k: (None if k == "seconds" else _masked(v)) for k, v in doc.items()}
    if isinstance(doc, list):
        return [_masked(v) for v in doc]
    return doc


def compare(before: str, after: str) -> str:
    """What differs between two obligations documents, times masked."""
    a, b = _masked(json.loads(before)), _masked(json.loads(after))
    oa, ob = a.pop("obligations"), b.pop("obligations")
    if a != b or [o["id"] for o in oa] != [o["id"] for o in ob]:
        return "DIFFERENT runs (summary or obligation list)"
    core = ("status", "method", "assumptions_used", "vacuous", "warning", "reaches")
    changed = [x["id"] for x, y in zip(oa, ob) if any(x[k] != y[k] for k in core)]
    if changed:
        return f"DIFFERENT verdicts, methods or labels: {', '.join(changed[:5])}" + (" ..." if len(changed) > 5 else "")
    cex = sum(1 for x, y in zip(oa, ob) if x["counterexample"] != y["counterexample"])
    notes = sum(1 for x, y in zip(oa, ob) if x["notes"] != y["notes"])
    return (f"same verdicts, methods and labels for all {len(oa)}; "
            f"{cex} counterexamples and {notes} notes differ")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checkout", type=Path, required=True, help="the other checkout (the before figure)")
    parser.add_argument("--repeat", type=int, default=5, help="timed rounds of the bottle robot and the floor (default 5)")
    parser.add_argument("--tower-repeat", type=int, default=1, help="timed rounds of the tower builder (default 1)")
    parser.add_argument("--jobs", type=int, default=None, help="--jobs of both runs (default: theirs, the number of cores)")
    parser.add_argument("--quick", action="store_true", help="the bottle robot only")
    args = parser.parse_args(argv)
    repos = {"this": REPO, "other": args.checkout.resolve()}
    jobs = ["--jobs", str(args.jobs)] if args.jobs else []
    cases = [(BOTTLE, args.repeat)] + ([] if args.quick else [(TOWER, args.tower_repeat)])
    run_once(["-c", "import z3, lark"], REPO)
    for repo in repos.values():  # warm-up: bytecode, parser tables, disk caches
        run_once(["-m", "tr_proofs.cli", "obligations", "--no-cache", "--json", *BOTTLE[1], *jobs], repo)
    floor = []
    times: dict = {(label, side): [] for (label, _, _), _ in cases for side in repos}
    last: dict = {}
    for n in range(max(r for _, r in cases)):
        floor.append(run_once(["-c", "import z3, lark"], REPO)[:2])
        for (label, argv_, _), rounds in cases:
            if n >= rounds:
                continue
            for side, repo in repos.items():
                wall, cpu, out = run_once(["-m", "tr_proofs.cli", "obligations", "--no-cache", "--json", *argv_, *jobs], repo)
                times[(label, side)].append((wall, cpu))
                last[(label, side)] = out
    med = lambda xs, i: statistics.median(x[i] for x in xs)  # noqa: E731
    fw, fc = med(floor, 0), med(floor, 1)
    print(f"this checkout {repos['this']} against {repos['other']}, {sys.executable}, load {os.getloadavg()[0]:.1f}")
    print(f"medians of whole processes (--no-cache --json{' ' + ' '.join(jobs) if jobs else ''}); "
          "CPU is user + system of the process and its workers")
    print(f"{'':<30} {'wall s':>8} {'cpu s':>8}")
    print(f"{'floor: import z3, lark':<30} {fw:8.3f} {fc:8.3f}")
    for (label, _, target), rounds in cases:
        this, other = times[(label, "this")], times[(label, "other")]
        tw, tc, ow, oc = med(this, 0), med(this, 1), med(other, 0), med(other, 1)
        print(f"{label + ' (other)':<30} {ow:8.3f} {oc:8.3f}   {rounds} run{'s' if rounds > 1 else ''}")
        print(f"{label + ' (this)':<30} {tw:8.3f} {tc:8.3f}   other/this: wall {ow / tw:.2f}x, cpu {oc / tc:.2f}x; "
              f"{tw / fw:.1f}x the floor; target < {target:g} s wall: {'meets' if tw < target else 'MISSES'}")
        print(f"{'':<30} outputs: {compare(last[(label, 'other')], last[(label, 'this')])}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
