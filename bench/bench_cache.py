"""Benchmark: the proof cache on a whole ``tr-prove`` process.

Runs ``tr-prove proofs/turn_regression.trp`` three ways, each a fresh process
with an empty or a filled cache directory of its own: cold (empty cache),
warm (the same inputs again: the run's recorded output, checked against the
hash of every file it read) and warm after one theorem's proof is edited
(that theorem and the ones that name it re-proved).  The floor is the
interpreter starting and importing ``tr_proofs.cli``.  Prints each time, the floor, and
the cold/warm ratio (the issue's target: at least 10).

    python bench/bench_cache.py [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCRIPT = REPO / "proofs" / "turn_regression.trp"


def run(args: list[str], cache: str) -> float:
    env = dict(os.environ, PYTHONPATH=str(REPO), TR_PROOFS_CACHE_DIR=cache)
    env.pop("TR_PROOFS_NO_CACHE", None)
    command = [sys.executable, "-c", "import tr_proofs.cli"] if args == ["--floor"] else [sys.executable, "-m", "tr_proofs.cli", *args]
    start = time.perf_counter()
    done = subprocess.run(command, env=env, capture_output=True, text=True)
    took = time.perf_counter() - start
    if done.returncode != 0:
        raise SystemExit(f"tr-prove {' '.join(args)} exited {done.returncode}:\n{done.stderr}")
    return took


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="warm runs and floor runs (best of)")
    opts = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        cache = os.path.join(tmp, "cache")
        floor = min(run(["--floor"], cache) for _ in range(opts.repeat))
        cold = run([str(SCRIPT)], cache)
        warm = min(run([str(SCRIPT)], cache) for _ in range(opts.repeat))
        # one step's comment edited in the last theorem: the first is taken from the cache
        work = Path(tmp) / "proofs"
        work.mkdir()
        shutil.copytree(REPO / "theories", Path(tmp) / "theories")
        text = SCRIPT.read_text(encoding="utf-8")
        at = text.rindex("qed")
        edited = work / SCRIPT.name
        edited.write_text(text[:at] + "  % edited\n" + text[at:], encoding="utf-8")
        run([str(edited)], cache)  # its cold run, in the copy's place
        edited.write_text(text[:at] + "  % edited again\n" + text[at:], encoding="utf-8")
        partial = run([str(edited)], cache)
    print(f"tr-prove {SCRIPT.relative_to(REPO)}, whole process:")
    print(f"  floor (python -c 'import tr_proofs.cli') {floor:5.2f} s")
    print(f"  cold (empty cache)                {cold:7.2f} s")
    print(f"  warm (unchanged, best of {opts.repeat})        {warm:7.2f} s")
    print(f"  last theorem edited (it and what it names re-proved) {partial:5.2f} s")
    print(f"  cold / warm = {cold / warm:.1f}x (target >= 10x); warm - floor = {warm - floor:.2f} s")


if __name__ == "__main__":
    main()
