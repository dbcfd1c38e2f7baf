"""Benchmark: replaying proof scripts through the kernel.

Prints, for each script in proofs/, the wall time of a full check (parsing,
loading the theory, building the encoding, every step), the number of steps
and of Z3 queries, and steps per second; then the same for a script whose
proof is repeated N times, to show how checking time grows with script length.

    python bench/bench_check.py
"""

from __future__ import annotations

import re
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

from tr_proofs.proof.checker import check_script  # noqa: E402


def best_of(n, fn):
    best = None
    result = None
    for _ in range(n):
        start = time.perf_counter()
        result = fn()
        took = time.perf_counter() - start
        best = took if best is None else min(best, took)
    return best, result


def queries(result) -> int:
    return sum(1 for t in result.theorems for s in t.steps if s.rule.startswith(("local", "auto")))


def main() -> None:
    print(f"{'script':38s} {'seconds':>8s} {'steps':>6s} {'Z3 steps':>9s} {'steps/s':>8s}")
    for path in sorted((REPO / "proofs").glob("*.trp")):
        took, result = best_of(3, lambda: check_script(str(path)))
        steps = sum(len(t.steps) for t in result.theorems)
        print(f"{path.name:38s} {took:8.3f} {steps:6d} {queries(result):9d} {steps / took:8.1f}")
    print()
    print("the paper's proof repeated n times in one script (one theory load, one encoding):")
    print(f"{'n':>4s} {'seconds':>8s} {'steps':>6s} {'ms/step':>8s}")
    text = (REPO / "proofs" / "turn_regression.trp").read_text()
    text = text.replace('theory "../theories/bottle_robot.tr"', f'theory "{REPO / "theories" / "bottle_robot.tr"}"')
    header, body = text.split("theorem turn_sees_bottle", 1)
    first = "theorem turn_sees_bottle" + body.split("% The regression obligation itself")[0]
    with tempfile.TemporaryDirectory() as tmp:
        for n in (1, 2, 4, 8, 16):
            copies = "\n".join(re.sub(r"turn_sees_bottle", f"turn_sees_bottle_{k}", first) for k in range(n))
            path = Path(tmp) / f"repeat{n}.trp"
            path.write_text(header + copies)
            took, result = best_of(2, lambda: check_script(str(path)))
            if not result.ok():
                raise SystemExit(f"the repeated script does not check: {[d.message for d in result.errors]}")
            steps = sum(len(t.steps) for t in result.theorems)
            print(f"{n:4d} {took:8.3f} {steps:6d} {1000 * took / steps:8.2f}")


if __name__ == "__main__":
    main()
