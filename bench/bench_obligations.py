"""Benchmark of `tr-prove obligations` on a generated family of theories.

The family: N procedures p1 … pN with M rules each, each procedure calling the
next from its last rule, and a percept per procedure:

    def lvl ::= v1 | … | vM
    percept s1(lvl), …, sN(lvl)
    pk() {
        sk(v1) ~> ()                       % the goal of pk
        sk(vi) ~> move(i)                  % i = 2 … M−1
        true ~> p(k+1)()                   % for k < N;  pN: true ~> turn(right, 0.5)
    }

with the paper's assumptions about turning (1), not moving (2), spinning until
something is seen (4), the sensor (5) `seen |- bel sN(v1)` and the
speeds carried over (7).  So the regression of pN's last rule is proved by the
paper's argument (physics progress through (4)), the regressions of the move
rules and of the calling rules are refuted (nothing says moving or calling
helps), completeness, ground actions and live rules are proved, the goal is
refuted.  Obligations per theory: 3·N·M + 2.

Prints obligations per second and the time against M (rules), against N
(procedures) and against the bound (with --progress the progress of pN's last
rule is true but has no automatic proof, so it is searched up to the bound).

    .venv/bin/python bench/bench_obligations.py [--quick] [--jobs J] [--repeat R]
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import tempfile
import time
from collections import Counter

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from tr_proofs.kernel.oracle import SolverSettings, z3_version  # noqa: E402
from tr_proofs.logic.theory import load_theory  # noqa: E402
from tr_proofs.obligations.run import run_obligations  # noqa: E402


def family(n: int, m: int) -> str:
    """The theory of N procedures × M rules (M ≥ 2)."""
    if n < 1 or m < 2:
        raise ValueError("need N ≥ 1 procedures and M ≥ 2 rules")
    lines = [
        "def dir ::= left | centre | right",
        "def lvl ::= " + " | ".join(f"v{i}" for i in range(1, m + 1)),
        "percept " + ", ".join(f"s{k}(lvl)" for k in range(1, n + 1)),
        "durative move(num), turn(dir, num)",
        "",
    ]
    for k in range(1, n + 1):
        lines.append(f"tel p{k}()")
        lines.append(f"p{k}() {{")
        lines.append(f"    s{k}(v1) ~> ()")
        for i in range(2, m):
            lines.append(f"    s{k}(v{i}) ~> move({i}.0)")
        lines.append(f"    true ~> p{k + 1}()" if k < n else "    true ~> turn(right, 0.5)")
        lines.append("}")
        lines.append("")
    lines += [
        "env rot_spd : num, fwd_spd : num, seen : bool",
        "actuated rot_spd, fwd_spd",
        "assume (1) action:  forall S. do turn(right, S) |- rot_spd = S",
        "assume (2) action:  not (exists S. do move(S)) |- fwd_spd = 0",
        "assume (4) physics: G(((rot_spd = 0.5 & fwd_spd = 0) W seen) => F seen)",
        f"assume (5) sensor:  seen |- bel s{n}(v1)",
        "assume (7) system:  forall K, L. G(rot_spd' = K & fwd_spd' = L => X(rot_spd = K & fwd_spd = L))",
        "task p1()",
    ]
    return "\n".join(lines) + "\n"


def _measure(directory: str, n: int, m: int, *, bound: int = 20, progress: bool = False, jobs: int = 1, repeat: int = 1):
    """The run of the N × M theory, the fastest of ``repeat`` (the machine may be shared)."""
    path = os.path.join(directory, f"family_{n}x{m}.tr")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(family(n, m))
    best = None
    for _ in range(max(1, repeat)):
        theory = load_theory(path)
        start = time.perf_counter()
        run = run_obligations(theory, theory.task, bound=bound, settings=SolverSettings(), jobs=jobs, progress=progress)
        seconds = time.perf_counter() - start
        if best is None or seconds < best[0]:
            best = (seconds, run)
    seconds, run = best
    counts = Counter(r.status for r in run.results)
    slowest = max(run.results, key=lambda r: r.seconds)
    return len(run.results), seconds, counts, slowest


def row(label: str, result) -> str:
    total, seconds, counts, slowest = result
    return (f"{label:<22} {total:>5} {seconds:>8.2f} {total / seconds:>8.1f}   "
            f"{counts['proved']:>3}/{counts['refuted']:>3}/{counts['unknown']:>3}   {slowest.id} {slowest.seconds:.2f}s")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smaller sizes (a smoke run)")
    ap.add_argument("--jobs", type=int, default=2, help="workers for the parallel comparison (default 2)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per measurement, the fastest reported (default 3)")
    args = ap.parse_args(argv)
    repeat = max(1, args.repeat)
    rules = [2, 3, 4] if args.quick else [2, 4, 6, 8, 12]
    procedures = [1, 2, 3] if args.quick else [1, 2, 4, 6, 8]
    bounds = [2, 5] if args.quick else [2, 5, 10, 20, 40]
    print(f"tr-prove obligations on the N × M family (z3 {z3_version()}, {os.cpu_count()} cores, --jobs 1 unless said,"
          f" fastest of {repeat} runs)")
    header = f"{'':<22} {'obls':>5} {'seconds':>8} {'obl/s':>8}   proved/refuted/unknown   slowest"
    with tempfile.TemporaryDirectory() as d:
        _measure(d, 1, 2)  # warm up: imports, z3
        measure = functools.partial(_measure, repeat=repeat)
        print("\ntime against the number of rules M (N = 2, bound 20)")
        print(header)
        for m in rules:
            print(row(f"N = 2, M = {m}", measure(d, 2, m)))
        print("\ntime against the number of procedures N (M = 3, bound 20)")
        print(header)
        for n in procedures:
            print(row(f"N = {n}, M = 3", measure(d, n, 3)))
        print("\ntime against the bound (N = 2, M = 3)")
        print(header)
        for b in bounds:
            print(row(f"bound {b}", measure(d, 2, 3, bound=b)))
        for b in bounds:
            print(row(f"bound {b}, --progress", measure(d, 2, 3, bound=b, progress=True)))
        n, m = (3, 3) if args.quick else (6, 6)
        print(f"\nparallel (N = {n}, M = {m}, bound 20)")
        print(header)
        print(row("--jobs 1", measure(d, n, m)))
        print(row(f"--jobs {args.jobs}", measure(d, n, m, jobs=args.jobs)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
