"""The corpus, settled: `tr-prove obligations` on every zero-argument task of
every corpus program.

For each program of the QuLog example corpus (../shared/corpus/qulog-examples,
or TR_PROOFS_CORPUS) and each of its TeleoR procedures that takes no
argument, runs

    tr-prove obligations PROGRAM --task 'p()' --bound K --timeout S --jobs 1 --json

in a child process (with a wall-clock limit per task) and prints, per program
and overall, how many obligations were proved, refuted and left unknown, the
share settled (proved or refuted), and the time.  Every unknown is named by
the construct behind it, read from the obligation's notes ("not encoded:
timed action sequence", "no counterexample up to bound 3", ...), and a task
that cannot be run at all (a program that does not load, a task whose
encoding is refused before any obligation) is listed with its message.

The programs carry no assumptions about their robots, so most regressions
are refuted: a verdict either way counts as settled.

    python bench/bench_corpus.py [--bound K] [--timeout S] [--wall W] [--only SUBSTRING] [--repo DIR]

It is slow (minutes): run it in the background at a low priority,
`nice -n 10 timeout 3600 python bench/bench_corpus.py > corpus.txt`.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
# --repo DIR runs another checkout's tr_proofs (a pristine one, for figures
# before and after a change): read it before anything is imported
if "--repo" in sys.argv[:-1]:
    REPO = Path(sys.argv[sys.argv.index("--repo") + 1]).resolve()
sys.path.insert(0, str(REPO))

from tr_proofs.diagnostics import InputError  # noqa: E402
from tr_proofs.kernel.oracle import z3_version  # noqa: E402
from tr_proofs.logic.theory import load_theory  # noqa: E402


def corpus_dir() -> Path:
    for c in (os.environ.get("TR_PROOFS_CORPUS"), REPO.parent / "shared" / "corpus" / "qulog-examples",
              "/work/shared/corpus/qulog-examples"):
        if c and Path(c).is_dir():
            return Path(c)
    raise SystemExit("the corpus is not on this machine: set TR_PROOFS_CORPUS")


def zero_argument_tasks(path: Path) -> tuple[list[str], str | None]:
    """The calls ``p()`` of the program's procedures without parameters, or
    the message that the program does not load."""
    try:
        theory = load_theory(str(path))
    except InputError as exc:
        return [], _first_line(str(exc))
    return [f"{name}()" for name, info in theory.program.procedures.items()
            if info.definition is not None and info.definition.arity == 0], None


def _first_line(text: str) -> str:
    return text.strip().splitlines()[0] if text.strip() else "(no message)"


# The construct behind an unknown, from its notes: the first note that names
# one, shortened to the construct.
_NOT_ENCODED = re.compile(r"not (?:encoded|supported)[^:]*:\s*(.*)", re.I)


# Constructs that the runtime itself refuses (UnsupportedError: it gives them
# no meaning, so no encoding of them can be exact and they stay "not
# encoded"); tests/runtime/test_unmodelled_constructs.py checks each.
RUNTIME_REFUSES = (
    ("min_time", "the runtime refuses it on a trace without times (runtime/evaluate.py)"),
    ("timed action sequence", "the runtime refuses it on a trace without times (runtime/evaluate.py)"),
    ("task/2", "the runtime runs one task, with no relation of running tasks (runtime/solve.py)"),
    ("random_int", "the runtime refuses random values, which would make runs unrepeatable (lang/arithmetic.py)"),
)


def runtime_refuses(reason: str):
    """Why the runtime refuses the construct behind ``reason``, or None."""
    return next((why for construct, why in RUNTIME_REFUSES if reason.startswith("not encoded") and construct in reason), None)


def unknown_reason(ob: dict) -> str:
    notes = [n for n in ob.get("notes") or [] if n]
    for n in notes:
        m = _NOT_ENCODED.search(n)
        if m:
            return "not encoded: " + _short(m.group(1))
    for n in notes:
        if "inconsistent" in n:
            return "assumptions inconsistent"
    for n in notes:
        if "timeout" in n.lower() or "timed out" in n.lower():
            return "solver timeout"
    for n in notes:
        if "bound" in n:
            return _short(re.sub(r"\d+", "K", n))
    return _short(notes[0]) if notes else ob.get("method") or "unknown"


def _short(text: str) -> str:
    # the construct comes before " at LINE..." (the place, which differs per rule)
    text = re.sub(r"\s+", " ", text).strip().split(" at ")[0].rstrip(" :")
    text = re.sub(r"\(line \d+\)|line \d+|at [\w./-]+:\d+:\d+", "", text).strip()
    return text[:90]


def run_task(path: Path, task: str, bound: int, timeout: float, wall: float) -> dict:
    cmd = [sys.executable, "-m", "tr_proofs.cli", "obligations", str(path), "--task", task, "--bound", str(bound),
           "--timeout", str(timeout), "--jobs", "1", "--json"]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    start = time.perf_counter()
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=wall, env=env, cwd=str(REPO))
    except subprocess.TimeoutExpired:
        return {"error": f"wall-clock limit of {wall:g} s", "seconds": time.perf_counter() - start}
    seconds = time.perf_counter() - start
    try:
        data = json.loads(done.stdout)
    except json.JSONDecodeError:
        return {"error": _first_line(done.stderr) or f"exit {done.returncode}", "seconds": seconds}
    if "obligations" not in data:
        message = data.get("error") or json.dumps(data.get("diagnostics"))[:200]
        return {"error": _first_line(str(message)), "seconds": seconds}
    return {"obligations": data["obligations"], "seconds": seconds}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bound", type=int, default=3, help="lasso bound per obligation (default 3)")
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per solver query (default 10)")
    ap.add_argument("--wall", type=float, default=600.0, help="seconds per task, wall clock (default 600)")
    ap.add_argument("--only", default="", help="only programs whose file name contains this")
    ap.add_argument("--repo", metavar="DIR", help="run the tr_proofs of this checkout (default: this one)")
    args = ap.parse_args(argv)

    print(f"bench_corpus: tr_proofs of {REPO}, z3 {z3_version()}, bound {args.bound}, timeout {args.timeout:g} s per query, "
          f"wall {args.wall:g} s per task")
    total: Counter = Counter()
    reasons: Counter = Counter()
    failures: list[tuple[str, str, str]] = []
    start = time.perf_counter()
    header = f"{'program':48} {'tasks':>5} {'obl':>5} {'proved':>6} {'refuted':>7} {'unknown':>7} {'settled':>7} {'s':>7}"
    print(header)
    for path in sorted(corpus_dir().glob("*.qlg")):
        if args.only not in path.name:
            continue
        tasks, problem = zero_argument_tasks(path)
        row: Counter = Counter()
        seconds = 0.0
        if problem is not None:
            failures.append((path.name, "(load)", problem))
        for task in tasks:
            result = run_task(path, task, args.bound, args.timeout, args.wall)
            seconds += result["seconds"]
            if "error" in result:
                failures.append((path.name, task, result["error"]))
                row["failed"] += 1
                continue
            for ob in result["obligations"]:
                row[ob["status"]] += 1
                if ob["status"] == "unknown":
                    reasons[unknown_reason(ob)] += 1
        total.update(row)
        total["tasks"] += len(tasks)
        total["seconds"] += seconds
        print(_row(path.stem, len(tasks), row, seconds), flush=True)
    print("-" * len(header))
    print(_row("overall", total["tasks"], total, time.perf_counter() - start))
    if reasons:
        print("\nthe unknowns, by the construct behind them:")
        for reason, n in reasons.most_common():
            why = runtime_refuses(reason)
            print(f"  {n:5}  {reason}" + (f"  [the runtime refuses it too: {why}]" if why else ""))
        refused = sum(n for reason, n in reasons.items() if runtime_refuses(reason))
        if refused:
            print(f"  ({refused} of the {sum(reasons.values())} unknowns rest on constructs the runtime gives no meaning; "
                  "they stay refused)")
    if failures:
        print("\ntasks that could not be run (not counted above):")
        for name, task, message in failures:
            print(f"  {name} {task}: {message}")
    return 0


def _row(name: str, tasks: int, c: Counter, seconds: float) -> str:
    n = c["proved"] + c["refuted"] + c["unknown"]
    settled = f"{100 * (c['proved'] + c['refuted']) / n:.0f}%" if n else "-"
    return (f"{name[:48]:48} {tasks:5} {n:5} {c['proved']:6} {c['refuted']:7} {c['unknown']:7} {settled:>7} "
            f"{seconds:7.1f}")


if __name__ == "__main__":
    sys.exit(main())
