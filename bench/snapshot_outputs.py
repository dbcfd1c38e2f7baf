"""What `tr-prove` prints on the project's own theories and proofs, saved so
that a refactoring can be shown to change none of it.

    python bench/snapshot_outputs.py save DIR      run every command, write DIR/NN.txt
    python bench/snapshot_outputs.py compare DIR   run them again, diff against DIR

Each file holds the command, its exit status, its standard output and its
standard error.  Times (``0.12 s``, ``(0.03s)``, ``"seconds": 0.5``) are
masked, since they differ from run to run; everything else must be
byte-identical.  ``compare`` exits 1 and prints a unified diff when anything
differs.
"""

from __future__ import annotations

import difflib
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT.parent / "shared" / "corpus" / "qulog-examples"

COMMANDS = [
    ["lint", "theories/bottle_robot.tr"],
    ["lint", "theories/bottle_approach.tr"],
    ["lint", "--json", "theories/bottle_robot.tr"],
    ["check", "proofs/turn_regression.trp"],
    ["check", "proofs/approach_regression.trp"],
    ["check", "--json", "proofs/turn_regression.trp"],
    ["explain", "proofs/turn_regression.trp"],
    ["explain", "--format", "md", "proofs/approach_regression.trp"],
    ["explain", "--format", "latex", "proofs/turn_regression.trp"],
    ["verify", "theories/bottle_robot.tr", "--ltl",
     "G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))"],
    ["verify", "theories/bottle_robot.tr", "--ltl", "G(not (exists S. do move(S)))", "--json"],
    ["verify", "theories/bottle_robot.tr", "--ltl",
     "G(bel see(bottle, close, centre) => not (exists S. do move(S)))"],
    ["verify", "theories/bottle_approach.tr", "--ltl", "G(fwd_spd >= 0)"],
    ["obligations", "theories/bottle_robot.tr"],
    ["obligations", "theories/bottle_robot.tr", "--json", "--jobs", "1"],
    ["obligations", "theories/bottle_approach.tr", "--proofs", "proofs/"],
]

_TIMES = [
    (re.compile(r"\d+(\.\d+)?(e-?\d+)? ?s\b"), "T s"),
    (re.compile(r'"seconds": [0-9.e-]+'), '"seconds": T'),
    (re.compile(r'"time": [0-9.e-]+'), '"time": T'),
]


def mask(text: str) -> str:
    for pattern, repl in _TIMES:
        text = pattern.sub(repl, text)
    return text


def run(args: list[str]) -> str:
    proc = subprocess.run([sys.executable, "-m", "tr_proofs.cli", *args], cwd=ROOT, capture_output=True,
                          text=True, env={**os.environ, "COLUMNS": "100"})
    return mask(f"$ tr-prove {' '.join(args)}\nexit {proc.returncode}\n--- stdout\n{proc.stdout}--- stderr\n{proc.stderr}")


def main(argv: list[str]) -> int:
    if len(argv) != 2 or argv[0] not in ("save", "compare"):
        print(__doc__)
        return 2
    what, folder = argv[0], Path(argv[1])
    folder.mkdir(parents=True, exist_ok=True)
    differ = 0
    for n, args in enumerate(COMMANDS):
        out = run(args)
        path = folder / f"{n:02d}.txt"
        if what == "save":
            path.write_text(out, encoding="utf-8")
            print(f"saved {path}: tr-prove {' '.join(args)}")
            continue
        old = path.read_text(encoding="utf-8") if path.exists() else ""
        if old != out:
            differ += 1
            sys.stdout.writelines(difflib.unified_diff(old.splitlines(True), out.splitlines(True), str(path), "now"))
    if what == "compare":
        print(f"{len(COMMANDS) - differ} of {len(COMMANDS)} outputs identical")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
