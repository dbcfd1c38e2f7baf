"""Kernel rule fair-cycle freedom on the tower builder's calling rules, with
Spacer alone (the floor) and with the explicit oracle (search/explicit.py),
in the same run: time and verdict of each, and the ratio.

    python bench/bench_fair_oracle.py [--timeout S] [--budget S] [--limit N] [--rule CALL#J ...] [--oracle-only] [--spacer-only]

By default it runs rule 3 of `makeTower([5, 9, 6])` (79 s with Spacer alone
on an idle machine in session 4).  Each attempt calls the kernel rule on the
regression's formula directly, as the regression strategy does after its
lasso search; the oracle's world graph is printed (states, edges, SCCs, time).
"""

from __future__ import annotations

import argparse
import functools
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

from tr_proofs.kernel.liveness import fair_cycle_freedom, reduction  # noqa: E402
from tr_proofs.kernel.theorem import Theorem  # noqa: E402
from tr_proofs.logic.theory import load_theory  # noqa: E402
from tr_proofs.obligations.discharge import Workspace  # noqa: E402
from tr_proofs.obligations.generate import obligations, survey  # noqa: E402
from tr_proofs.search.explicit import STATE_LIMIT, explicit_oracle, world_graph  # noqa: E402
from tr_proofs.solver import SolverSettings, z3_version  # noqa: E402

THEORY = os.path.join(os.path.dirname(__file__), "..", "theories", "tower_builder.tr")


def attempt(kt, formula, settings, oracle) -> tuple[str, float, str]:
    start = time.perf_counter()
    r = fair_cycle_freedom(kt, formula, settings, oracle=oracle)
    seconds = time.perf_counter() - start
    if isinstance(r, Theorem):
        return "proved", seconds, r.note
    return "unknown", seconds, r.reason


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per solver query (Spacer's included)")
    ap.add_argument("--rule", action="append", default=[], metavar="CALL#J",
                    help="a regression to run (repeatable); default makeTower([5, 9, 6])#3")
    ap.add_argument("--budget", type=float, default=None,
                    help="seconds for the world graph (default: the oracle's, a quarter of the timeout, at most 30)")
    ap.add_argument("--limit", type=int, default=STATE_LIMIT, help="world states at most (default %(default)s)")
    ap.add_argument("--oracle-only", action="store_true", help="skip the Spacer-alone floor")
    ap.add_argument("--spacer-only", action="store_true", help="skip the oracle")
    args = ap.parse_args(argv)
    rules = args.rule or ["makeTower([5, 9, 6])#3"]
    theory = load_theory(THEORY)
    task = theory.task
    found = survey(theory, task)
    wanted = {f"{ob.call}#{ob.rule}": ob for ob in obligations(theory, task, found=found) if ob.kind == "regression"}
    settings = SolverSettings(timeout=args.timeout)
    ws = Workspace(theory, task, bound=2, settings=settings)
    ws.encoding()
    print(f"bench_fair_oracle: z3 {z3_version()}, timeout {args.timeout:g} s", flush=True)
    for rule in rules:
        ob = wanted.get(rule)
        if ob is None:
            print(f"{rule}: no such regression obligation", flush=True)
            continue
        red = reduction(ws.kernel, ob.formula)
        g, why = world_graph(red, settings, limit=args.limit, budget=args.budget)
        print(f"{rule}: world graph " + (f"{len(g.states)} states, {sum(len(e) for e in g.edges.values())} edges, "
                                         f"{len(set(g.topo))} SCCs in {g.seconds:.1f} s" if g else f"none ({why})"), flush=True)
        floor = helped = None
        if not args.spacer_only:
            oracle = functools.partial(explicit_oracle, limit=args.limit, budget=args.budget)
            status, helped, note = attempt(ws.kernel, ob.formula, settings, oracle)
            print(f"  oracle:       {status} in {helped:.1f} s ({note})", flush=True)
        if not args.oracle_only:
            status, floor, note = attempt(ws.kernel, ob.formula, settings, None)
            print(f"  Spacer alone: {status} in {floor:.1f} s ({note})", flush=True)
        if floor is not None and helped is not None:
            print(f"  ratio (Spacer alone / oracle): {floor / helped:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
