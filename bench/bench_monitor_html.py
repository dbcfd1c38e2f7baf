"""What ``tr-prove monitor --html`` costs on a long log: speed and memory.

    .venv/bin/python bench/bench_monitor_html.py [--steps N]

Writes two JSON Lines logs of the paper's robot, of N steps (default 10^6)
and of N/10, each with 10 slips (violations of (1)) spread over it and a spin
at the end (so (4) is pending), then, each in a fresh process, checks them:

* the floor: the long log by the monitor without ``--html`` (the same pass,
  no timeline);
* the monitor keeping the timeline and writing the page, on the short log and
  on the long one (the same page but for the step numbers).

It prints steps per second (CPU time of that process), the peak resident
memory of each run and how much the run added, the page's size and rows, the
ratio to the floor, and (unless ``--no-heap``) the peak of the Python heap
allocated during the two ``--html`` runs, measured again under tracemalloc.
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

RUN = r"""
import itertools, json, resource, sys, time
from tr_proofs.logic.theory import load_theory
from tr_proofs.monitor.check import Monitor
from tr_proofs.monitor.decode import Decoder
from tr_proofs.monitor.formats import open_log
from tr_proofs.monitor.timeline import Timeline
from tr_proofs.report.monitor_html import monitor_page
theory_path, path, limit, html, traced = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4] == "1", sys.argv[5] == "1"
theory = load_theory(theory_path)
steps = open_log(path, list(theory.env))
if limit:
    steps = itertools.islice(steps, limit)
timeline = Timeline() if html else None
monitor = Monitor(theory, theory.task, Decoder(theory, path), timeline)
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
if traced:
    import tracemalloc
    tracemalloc.start()
c0 = time.process_time()
result = monitor.run(steps)
size = rows = 0
if html:
    kept = {k: monitor.describe(*item) for k, item in timeline.kept.items()}
    text = monitor_page(result.to_json(), kept, timeline)
    size, rows = len(text.encode("utf-8")), text.count("<tr class=")
c1 = time.process_time()
heap = tracemalloc.get_traced_memory()[1] if traced else None
print(json.dumps({"steps": result.steps, "cpu": c1 - c0, "base_kib": base, "size": size, "rows": rows, "heap_peak": heap,
                  "peak_kib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss,
                  "violations": sum(a.violations for a in result.assumptions)}))
"""


def measure(*args) -> dict:
    env = dict(os.environ, PYTHONPATH=str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    out = subprocess.run([sys.executable, "-c", RUN, *map(str, args)], capture_output=True, text=True, env=env, check=True)
    return json.loads(out.stdout)


def line(name: str, m: dict) -> str:
    page = f", page {m['size'] / 1024:.0f} KiB, {m['rows']} rows" if m["size"] else ""
    return (f"{name:<36} {m['steps']:>9,} steps  {m['steps'] / m['cpu']:>10,.0f} steps/s cpu  "
            f"peak {m['peak_kib'] / 1024:.1f} MiB resident (+{(m['peak_kib'] - m['base_kib']) / 1024:.1f} during the run){page}")


def write_log(path: Path, robot_run, steps: int) -> Path:
    """``steps`` steps of the robot with 10 slips spread over them (each where the robot turns right at 0.5:
    step 75 of the 60-step cycle, or 60 k after; the next step reads the slipped speed), then 125 of spinning."""
    slips = {75 + 60 * (j * (steps // 10) // 60) for j in range(10)}
    with open(path, "w", encoding="utf-8") as fh:
        for number, record in enumerate(robot_run(steps, spin_at_end=125), start=1):
            if number in slips:
                record["env_after"]["rot_spd"] = 0.4
            if number - 1 in slips:
                record["env"]["rot_spd"] = 0.4
            fh.write(json.dumps(record) + "\n")
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1_000_000, help="steps in the generated log (default 10^6)")
    parser.add_argument("--no-heap", action="store_true", help="skip the two runs under tracemalloc (slower) that measure the heap")
    args = parser.parse_args(argv)
    sys.path.insert(0, str(REPO))
    from tr_proofs.monitor.simulated import robot_run

    with tempfile.TemporaryDirectory() as tmp:
        # the same 10 slips and the same pending (4) in a log of N steps and in one of N/10: what --html keeps
        # may grow with what it shows (bounded: 100 violations at most), not with the steps
        log = write_log(Path(tmp) / "long.jsonl", robot_run, args.steps)
        short = write_log(Path(tmp) / "short.jsonl", robot_run, max(args.steps // 10, 1000))
        print(f"logs: {args.steps + 125:,} and {max(args.steps // 10, 1000) + 125:,} steps, each with 10 slips (a violation "
              f"of (1)) and ending in 125 steps of spinning ((4) pending); theory {THEORY.relative_to(REPO)}")
        floor = measure(THEORY, log, 0, 0, 0)
        tenth = measure(THEORY, short, 0, 1, 0)
        full = measure(THEORY, log, 0, 1, 0)
        print(line("floor: monitor without --html", floor))
        print(line("--html, the short log", tenth))
        print(line("--html, the long log", full))
        print(f"violations found: {tenth['violations']} and {full['violations']}; "
              f"ratio --html / floor on the long log (cpu): {floor['cpu'] / full['cpu']:.2f}")
        grown = (full["peak_kib"] - full["base_kib"]) - (tenth["peak_kib"] - tenth["base_kib"])
        print(f"peak resident memory, 10x the steps: {grown / 1024:+.1f} MiB")
        if not args.no_heap:
            heaps = [measure(THEORY, path, 0, 1, 1)["heap_peak"] for path in (short, log)]
            print(f"peak Python heap allocated during the run and the page (tracemalloc, separate runs, --html): "
                  f"{heaps[0] / 2**20:.2f} MiB for the short log, {heaps[1] / 2**20:.2f} MiB for the long one")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
