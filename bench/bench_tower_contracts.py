"""The tower builder's calling rules, unconditional, for every task list of
distinct blocks (theories/tower_builder.tr, docs/tutorial-towers.md §10).

For each task makeTower(L), L a list of distinct blocks among the world's
2, 5, 9, 6 (by default the 24 orders of all four: every shorter list of
distinct blocks is a suffix of one of them, so it is on that task's chain
too), this runs what `tr-prove modular THEORY --procedure makeTower
--contracts --measure ...` runs (obligations/contracts.py) and prints one
line per task: whether every rule 2 … 5 of every makeTower call on the
chain is unconditional, how many contracts were proved, and the time.

    python bench/bench_tower_contracts.py [--length N] [--start I] [--limit K] [--timeout S] [--unminimised]

`--length N` takes the task lists of N blocks; `--start I` skips the first I
of them and `--limit K` takes K.  `--unminimised` keeps Z3's unsat cores as
they come (each theorem then names more assumptions than it needs; the
deletion that minimises a core is most of the time).  No figure here is
compared with a floor: it is a census, not a performance claim.
"""

from __future__ import annotations

import argparse
import itertools
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from tr_proofs.kernel.oracle import SolverSettings  # noqa: E402
from tr_proofs.kernel.theorem import Theorem  # noqa: E402
from tr_proofs.kernel.theory import KernelTheory  # noqa: E402
from tr_proofs.lang.printer import print_term  # noqa: E402
from tr_proofs.logic.theory import load_theory  # noqa: E402
from tr_proofs.obligations.contracts import parse_measure, unconditional  # noqa: E402
from tr_proofs.syntax.parser import parse_term  # noqa: E402

THEORY = os.path.join(os.path.dirname(__file__), "..", "theories", "tower_builder.tr")
BLOCKS = (2, 5, 9, 6)
OFF_TABLE = "for Y: block. bel holding(Y); for Y: block. bel on(Y, _)"
MEASURES = ("move_to_table(B): " + OFF_TABLE, "unpile(B): " + OFF_TABLE,
            "move_to_block(B1, B2): for Y: block. bel (holding(Y) & not Y = B1); "
            "for Y: block. bel (on(Y, _) & not Y = B1); bel (holding(B1) & on(_, B2))")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--length", type=int, default=len(BLOCKS), help="blocks in each task list (default 4)")
    ap.add_argument("--start", type=int, default=0, help="skip the first I task lists")
    ap.add_argument("--limit", type=int, default=0, help="only K task lists (default: all)")
    ap.add_argument("--unminimised", action="store_true", help="do not minimise the unsat cores")
    ap.add_argument("--timeout", type=float, default=60.0, help="Z3 timeout per query, seconds (default 60)")
    args = ap.parse_args()
    os.environ.setdefault("TR_PROOFS_NO_CACHE", "1")
    theory = load_theory(THEORY)
    measures = {s.procedure: s for s in (parse_measure(theory.program, m) for m in MEASURES)}
    settings = SolverSettings(timeout=args.timeout, minimise=not args.unminimised)
    tasks = list(itertools.permutations(BLOCKS, args.length))[args.start:]
    if args.limit:
        tasks = tasks[:args.limit]
    total, every = time.time(), 0
    for order in tasks:
        task = parse_term(f"makeTower([{', '.join(map(str, order))}])")
        start = time.time()
        kt = KernelTheory.load(theory, task)
        outcome = unconditional(kt, "makeTower", args.length, measures, settings)
        rules = list(outcome.regressions.values())
        good = [r for r in rules if isinstance(r, Theorem) and not r.admitted]
        contracts = [c for c in outcome.contracts.values() if isinstance(c, Theorem)]
        ok = len(good) == len(rules) and bool(rules)
        every += ok
        print(f"{print_term(task):28} {'unconditional' if ok else 'CONDITIONAL':13} rules {len(good)}/{len(rules)}  "
              f"contracts {len(contracts)}/{len(outcome.contracts)}  {time.time() - start:6.1f} s", flush=True)
    print(f"{every} of {len(tasks)} tasks unconditional, {time.time() - total:.0f} s in all")
    return 0 if every == len(tasks) else 1


if __name__ == "__main__":
    sys.exit(main())
