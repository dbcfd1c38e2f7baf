"""The regressions of the tower builder's 4-block task, one line each as they
are discharged (theories/tower_builder.tr, docs/tutorial-towers.md).

`tr-prove obligations theories/tower_builder.tr` discharges every obligation
of every reachable call instance, most of them over blocks that the theory's
sensors never report (block is 1 .. 16, the world has four).  This script
discharges, with the same strategies (obligations/discharge.py), only the
regression obligations, and by default only those of the calls whose block
arguments are all among the four blocks of the task; it prints each verdict
as it comes, with its method and time, and the totals.

    python bench/bench_tower_regressions.py [--bound K] [--timeout S] [--all-calls] [--only TEXT] [--rule CALL#J ...]

`--rule 'unpile(2)#2'` (repeatable) discharges only those regressions, to
re-run a few without the whole list.  `--proofs DIR` counts, as
`tr-prove obligations --proofs DIR` does, an obligation that a checked proof
script of DIR proves (a theorem about this theory and task whose statement is
exactly the obligation's formula, the match `obligations` makes) as proved by
that script; unlike `obligations`, it then skips the automatic strategies for
that obligation (they are the slow part), so it does not also look for a
counterexample to it.
"""

from __future__ import annotations

import argparse
import os
import re
import sys
import time
from collections import Counter

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from tr_proofs.logic.theory import load_theory  # noqa: E402
from tr_proofs.obligations.discharge import Workspace, discharge_obligation  # noqa: E402
from tr_proofs.obligations.generate import obligations, survey  # noqa: E402
from tr_proofs.solver import SolverSettings, z3_version  # noqa: E402

THEORY = os.path.join(os.path.dirname(__file__), "..", "theories", "tower_builder.tr")
FOUR = {2, 5, 9, 6}


def over_the_four(call: str) -> bool:
    return all(int(n) in FOUR for n in re.findall(r"\d+", call))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bound", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=20.0, help="seconds per solver query")
    ap.add_argument("--all-calls", action="store_true", help="every reachable call, not only those over the four blocks")
    ap.add_argument("--only", default="", help="only the calls whose text contains this")
    ap.add_argument("--rule", action="append", default=[], metavar="CALL#J",
                    help="only this regression (repeatable), e.g. 'unpile(2)#2'")
    ap.add_argument("--proofs", metavar="DIR", help="count an obligation that a checked proof script in DIR proves as proved (its automatic discharge is skipped)")
    args = ap.parse_args(argv)
    # the kernel context names the theory's path: read it as the proof scripts name it (relative to here)
    theory = load_theory(os.path.relpath(os.path.normpath(THEORY)) if args.proofs else THEORY)
    task = theory.task
    found = survey(theory, task)
    obs = [ob for ob in obligations(theory, task, found=found) if ob.kind == "regression"
           and (args.all_calls or over_the_four(ob.call)) and args.only in ob.call
           and (not args.rule or f"{ob.call}#{ob.rule}" in args.rule)]
    print(f"bench_tower_regressions: z3 {z3_version()}, bound {args.bound}, timeout {args.timeout:g} s, "
          f"{len(obs)} regression obligations", flush=True)
    ws = Workspace(theory, task, bound=args.bound, settings=SolverSettings(timeout=args.timeout),
                   problems=list(dict.fromkeys(p.message for p in found.problems)))
    scripted: dict = {}
    if args.proofs:
        from tr_proofs.proof.library import proved_statements

        t = time.perf_counter()
        found_proofs, notes = proved_statements(theory, task, args.proofs, SolverSettings(timeout=args.timeout))
        for formula, path, _th in found_proofs:
            scripted.setdefault(formula, path)
        print(f"--proofs {args.proofs}: {len(found_proofs)} theorems checked in {time.perf_counter() - t:.0f} s"
              + "".join(f"\n    {n}" for n in notes), flush=True)
    counts: Counter = Counter()
    start = time.perf_counter()
    for ob in obs:
        t = time.perf_counter()
        if ob.formula in scripted:
            counts["proved"] += 1
            print(f"{ob.call} rule {ob.rule}: proved by proof script {scripted[ob.formula]}", flush=True)
            continue
        out = discharge_obligation(ob, ws)
        counts[out.status + (" (vacuous)" if out.vacuous else "")] += 1
        print(f"{ob.call} rule {ob.rule}: {out.status}{' (vacuous)' if out.vacuous else ''} by {out.method} "
              f"[{time.perf_counter() - t:.1f} s]", flush=True)
        if out.status != "proved":
            for note in out.notes:
                if note.startswith("fair-cycle freedom") or "fair-cycle freedom" in note:
                    print(f"    {note}", flush=True)
    print(f"total: {len(obs)} in {time.perf_counter() - start:.0f} s: "
          + ", ".join(f"{n} {k}" for k, n in sorted(counts.items())))
    return 0


if __name__ == "__main__":
    sys.exit(main())
