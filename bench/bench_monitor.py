"""How fast ``tr-prove monitor`` checks a long log, and in how much memory.

    .venv/bin/python bench/bench_monitor.py [--steps N] [--keep DIR]

Writes a JSON Lines log of N steps (default 10^6) of the paper's robot
(theories/bottle_robot.tr; made up by tr_proofs.monitor.simulated, obeying
every assumption), then, each in a fresh process:

* the floor: reading the file and parsing every line with the json module,
  nothing else;
* the monitor: the theory loaded (not timed), then the whole check (actions
  against the program, every assumption), as ``tr-prove monitor`` runs it;
* the monitor on the first tenth of the log, to show that memory does not
  grow with the log;
* the monitor on a fiftieth as many steps whose measured rotation is noisy
  (within the paper's tolerance, which the theory then states in (1)): no
  reading repeats, so no cache helps;
* the first two again under tracemalloc (slower, not timed): the peak of the Python
  heap the run allocated.

It prints steps per second (wall clock and CPU time of that process; the
machine may be shared, so CPU is the steadier figure), the peak resident
memory of each process and how much of it the run added, and the ratio of
the monitor's speed to the floor's.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
THEORY = REPO / "theories" / "bottle_robot.tr"

FLOOR = r"""
import json, resource, sys, time
path = sys.argv[1]
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0, c0 = time.perf_counter(), time.process_time()
n = 0
with open(path, encoding="utf-8") as fh:
    for line in fh:
        json.loads(line)
        n += 1
t1, c1 = time.perf_counter(), time.process_time()
print(json.dumps({"steps": n, "wall": t1 - t0, "cpu": c1 - c0, "base_kib": base,
                  "peak_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss}))
"""

MONITOR = r"""
import itertools, json, resource, sys, time
from tr_proofs.logic.theory import load_theory
from tr_proofs.monitor.check import Monitor
from tr_proofs.monitor.decode import Decoder
from tr_proofs.monitor.formats import open_log
theory_path, path, limit, traced = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4] == "1"
theory = load_theory(theory_path)
steps = open_log(path, list(theory.env))
if limit:
    steps = itertools.islice(steps, limit)
monitor = Monitor(theory, theory.task, Decoder(theory, path))
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
if traced:
    import tracemalloc
    tracemalloc.start()
t0, c0 = time.perf_counter(), time.process_time()
result = monitor.run(steps)
t1, c1 = time.perf_counter(), time.process_time()
heap = tracemalloc.get_traced_memory()[1] if traced else None
print(json.dumps({"steps": result.steps, "wall": t1 - t0, "cpu": c1 - c0, "base_kib": base,
                  "peak_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, "heap_peak": heap,
                  "status": "violated" if result.violated else "holds"}))
"""


def measure(code: str, *args) -> dict:
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", code, *map(str, args)], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout)


def line(name: str, m: dict) -> str:
    return (f"{name:<34} {m['steps']:>9,} steps  {m['steps'] / m['wall']:>11,.0f} steps/s wall  "
            f"{m['steps'] / m['cpu']:>11,.0f} steps/s cpu  peak {m['peak_kib'] / 1024:>7.1f} MiB "
            f"(+{(m['peak_kib'] - m['base_kib']) / 1024:.1f} MiB during the run)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000, help="steps in the generated log (default 10^6)")
    parser.add_argument("--no-heap", action="store_true", help="skip the two runs under tracemalloc (slower) that measure the heap")
    parser.add_argument("--keep", metavar="DIR", help="write the log there and keep it (default: a temporary directory)")
    args = parser.parse_args(argv)

    sys.path.insert(0, str(REPO))
    from tr_proofs.monitor.simulated import CYCLE_LENGTH, robot_run

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(args.keep or tmp)
        folder.mkdir(parents=True, exist_ok=True)
        log = folder / "bottle_robot.jsonl"
        with open(log, "w", encoding="utf-8") as fh:
            for record in robot_run(args.steps):
                fh.write(json.dumps(record) + "\n")
        size = log.stat().st_size
        print(f"log: {log.name}, {args.steps:,} steps ({args.steps // CYCLE_LENGTH:,} cycles of the robot's world), "
              f"{size / 2**20:.1f} MiB; theory {THEORY.relative_to(REPO)}")
        floor = measure(FLOOR, log)
        tenth = measure(MONITOR, THEORY, log, max(args.steps // 10, 1), 0)
        full = measure(MONITOR, THEORY, log, 0, 0)
        print(line("floor: json.loads per line", floor))
        print(line("monitor, first tenth of the log", tenth))
        print(line("monitor, the whole log", full))
        print(f"monitor verdict: {full['status']}")
        # readings that never repeat: every state is new to the caches
        noisy = folder / "noisy.jsonl"
        n_noisy = max(args.steps // 50, 1)
        with open(noisy, "w", encoding="utf-8") as fh:
            for record in robot_run(n_noisy, noise=0.08, seed=1):
                fh.write(json.dumps(record) + "\n")
        tolerant = folder / "bottle_robot_tolerant.tr"
        tolerant.write_text(THEORY.read_text(encoding="utf-8").replace("|- rot_spd = S\n", "|- rot_spd = S ± S * 0.1\n"), encoding="utf-8")
        slow = measure(MONITOR, tolerant, noisy, 0, 0)
        print(line("monitor, noisy readings (±8%)", slow))
        print(f"  (the paper's tolerance rot_spd = S ± S * 0.1 in (1); verdict: {slow['status']}; every reading new, "
              "so every step is evaluated by the reference semantics)")
        print(f"ratio monitor (the whole log) / floor: {floor['wall'] / full['wall']:.2f} (wall), {floor['cpu'] / full['cpu']:.2f} (cpu)")
        grown = (full["peak_kib"] - full["base_kib"]) - (tenth["peak_kib"] - tenth["base_kib"])
        print(f"peak resident memory, 10x the steps: {grown / 1024:+.1f} MiB")
        if not args.no_heap:
            heaps = [measure(MONITOR, THEORY, log, limit, 1)["heap_peak"] for limit in (max(args.steps // 10, 1), 0)]
            print(f"peak Python heap allocated during the run (tracemalloc, separate runs): "
                  f"{heaps[0] / 2**20:.2f} MiB for the first tenth, {heaps[1] / 2**20:.2f} MiB for the whole log")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
