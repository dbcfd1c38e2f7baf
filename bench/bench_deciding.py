"""How often `tr-prove verify` decides what SPIN decides, and how fast, on
generated propositional theories (tests/peer/propositional.py).

    python bench/bench_deciding.py [--count 200] [--seed 0] [--bound 20] [--quiet]

Theory i (seed + i) is asked one property, of shape SHAPES[i mod 6]
(G F B, G(A => F B), F B, regression, G P, LTL).  For each case it prints
tr-prove's verdict (verify_property in this process, after the theory is
loaded: the encoding, the lasso search and every proof attempt) and SPIN's
(tests/peer/promela.py: the translation, spin -a, gcc and pan -a), each with
its wall time, measured in the same run; then the disagreements (a proof
where SPIN finds a violation, or a refutation where SPIN finds none), the
table proved/holds, refuted/violated and unknown by property shape, how many
of SPIN's decided cases tr-prove decides, and the median times and their
ratio tr-prove / SPIN.  A case whose SPIN run fails is counted apart, with
the reason.
"""

from __future__ import annotations

import argparse
import random
import statistics
import sys
import time
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "peer"))

import promela  # noqa: E402
from propositional import SHAPES, generate, property_of, show  # noqa: E402

from tr_proofs.logic.resolve import resolve_property  # noqa: E402
from tr_proofs.logic.theory import theory_from_modules  # noqa: E402
from tr_proofs.solver import SolverSettings  # noqa: E402
from tr_proofs.syntax.parser import parse_formula, parse_theory_text  # noqa: E402
from tr_proofs.verify import verify_property  # noqa: E402


def case(seed: int, shape: str):
    rng = random.Random(seed)
    t = generate(rng)
    return t, property_of(rng, t, shape)


def tr_prove(t, prop, bound: int, settings: SolverSettings):
    theory = theory_from_modules("<generated>", [parse_theory_text(t.text(), "<generated>")])
    f = resolve_property(theory, parse_formula(show(prop), "<property>"))
    start = time.perf_counter()
    r = verify_property(theory, f, bound=bound, settings=settings, vacuity=False)
    return r, time.perf_counter() - start


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--bound", type=int, default=20)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--quiet", action="store_true", help="no line per case")
    args = ap.parse_args()
    why = promela.available()
    if why:
        print(f"bench_deciding: {why}")
        return 2
    settings = SolverSettings(timeout=args.timeout)
    table: dict[str, Counter] = defaultdict(Counter)
    disagreements = []
    failed = []
    ours, theirs = [], []
    for i in range(args.count):
        shape = SHAPES[i % len(SHAPES)]
        t, prop = case(args.seed + i, shape)
        r, mine = tr_prove(t, prop, args.bound, settings)
        s = promela.check(t, prop)
        ours.append(mine)
        theirs.append(s.seconds)
        if s.verdict == "failed":
            failed.append((args.seed + i, s.detail))
        else:
            table[shape][(r.status, s.verdict)] += 1
            if (r.status, s.verdict) in (("proved", "violated"), ("refuted", "holds")):
                disagreements.append((args.seed + i, shape, show(prop), r.status, s.verdict))
        if not args.quiet:
            print(f"{args.seed + i:5d} {shape:12s} tr-prove {r.status:8s} {mine:7.3f} s   spin {s.verdict:8s} "
                  f"{s.seconds:7.3f} s   {r.method if r.status != 'unknown' else ''}  {show(prop)}", flush=True)
    print()
    print(f"{args.count} theories, one property each; SPIN failed on {len(failed)}")
    for seed, detail in failed:
        print(f"  seed {seed}: {detail}")
    print(f"disagreements: {len(disagreements)}")
    for d in disagreements:
        print("  seed %d %s %s: tr-prove %s, SPIN %s" % d)
    print()
    print(f"{'shape':14s} {'proved/holds':>13s} {'refuted/viol.':>14s} {'unknown/holds':>14s} {'unknown/viol.':>14s} {'decided':>10s}")
    total_dec = total_spin = 0
    for shape in SHAPES:
        c = table[shape]
        holds = sum(n for (a, b), n in c.items() if b == "holds")
        viol = sum(n for (a, b), n in c.items() if b == "violated")
        decided = c[("proved", "holds")] + c[("refuted", "violated")]
        total_dec += decided
        total_spin += holds + viol
        print(f"{shape:14s} {c[('proved', 'holds')]:>6d}/{holds:<6d} {c[('refuted', 'violated')]:>7d}/{viol:<6d} "
              f"{c[('unknown', 'holds')]:>14d} {c[('unknown', 'violated')]:>14d} {decided:>4d}/{holds + viol:<5d}")
    share = 100.0 * total_dec / total_spin if total_spin else 0.0
    print(f"tr-prove decides {total_dec} of the {total_spin} cases SPIN decides ({share:.1f}%)")
    mo, mt = statistics.median(ours), statistics.median(theirs)
    print(f"median wall time: tr-prove {mo:.3f} s, SPIN {mt:.3f} s (translation, spin -a, gcc, pan -a); "
          f"ratio tr-prove/SPIN {mo / mt:.2f}")
    return 1 if disagreements else 0


if __name__ == "__main__":
    sys.exit(main())
