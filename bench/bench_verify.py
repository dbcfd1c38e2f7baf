"""Encoding size and bounded model checking time of `tr-prove verify` against
the bound, on the paper's rule-4 regression property.

    .venv/bin/python bench/bench_verify.py [--bounds 5,10,20,40,80] [--one-shot-max 40]
    .venv/bin/python bench/bench_verify.py --bounds 20,80 --ratios-only   # verify, alone and floor only
    .venv/bin/python bench/bench_verify.py --bounds 20,40,80 --one-shot-max 0 --checkout /work/wt-base4

Property: G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))
on theories/bottle_robot.tr.  It holds (Section 4.3), so every bound is unsat
and the search runs to the end: the worst case for BMC.

Two ways of searching k = 1 … K:

* incremental (what verify does): one solver, each state asserted once
  (IncrementalLasso); the size is everything asserted after bound K;
* one-shot (what verify did before): a fresh query per k (TraceEncoder.lasso_query
  through the kernel's discharge); the size is that of the bound-K query alone.

Columns: assertions and distinct Z3 terms (tr_proofs.encode.ltl.term_count,
shared subterms counted once), their growth per state since the previous
bound (constant = linear in the bound), the time of the check at K alone and
of the whole search 1 … K, and the time of verify_property at bound K.  An
answer other than unsat is printed as such, never counted as one.

Then verify_property at each bound K, in a child process per checkout (this
one and each ``--checkout DIR``, e.g. the base commit for the before
figures: PYTHONPATH=DIR): one warm-up run, then the median of ``--repeat``
runs; and the whole process ``python -m tr_proofs.cli verify ... --no-physics
--bound K`` (TR_PROOFS_NO_CACHE=1), median of ``--repeat``, start-up included.

Last, side by side at each bound K, in the same run: the bound-K question
alone (a fresh search, states 0 … K-1 encoded, one check at K: encoding and
solving) against the floor, bench/lasso_floor.py, a hand-written linear lasso
encoding of the same question (build and solve); then the ratios
verify(K_max)/verify(K_min), alone(K_max)/alone(K_min), floor(K_max)/floor(K_min)
and alone/floor at K_max (targets: verify 80/20 <= 5, alone/floor at 80 <= 3).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import z3

from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.encode.ltl import term_count
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.kernel.oracle import SolverSettings, discharge
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.search.lasso import IncrementalLasso
from tr_proofs.syntax.parser import parse_formula
from tr_proofs.verify import verify_property

import lasso_floor

REPO = Path(__file__).resolve().parent.parent
THEORY = REPO / "theories" / "bottle_robot.tr"
PROPERTY = "G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))"


def load():
    theory = load_theory(str(THEORY))
    return theory, resolve_property(theory, parse_formula(PROPERTY, "<bench>"))


def incremental(theory, prop, bounds, settings):
    enc = TheoryEncoding(theory, formulas=[prop])
    search = IncrementalLasso(TraceEncoder(enc), prop, settings)
    rows, total, verdicts = [], 0.0, set()
    for k in range(1, max(bounds) + 1):
        search.extend()
        t = time.perf_counter()
        v = search.check()
        dt = time.perf_counter() - t
        total += dt
        verdicts.add(v.status)
        if k in bounds:
            assertions, terms = search.size()
            rows.append((k, assertions, terms, dt, total, v.status))
    return rows, verdicts


def one_shot(theory, prop, bounds, settings, limit):
    enc = TheoryEncoding(theory, formulas=[prop])
    te = TraceEncoder(enc)
    rows, total = [], 0.0
    for k in range(1, min(max(bounds), limit) + 1):
        lq = te.lasso_query(prop, k)
        t = time.perf_counter()
        v = discharge(lq.query, settings)
        dt = time.perf_counter() - t
        total += dt
        if k in bounds:
            q = lq.query
            exprs = list(q.background) + [c for _, c in q.labelled] + list(q.goal)
            rows.append((k, len(exprs), term_count(exprs), dt, total, v.status))
    return rows


def alone(theory, prop, k, settings):
    """(answer, seconds): the bound-k question by itself, encoding included."""
    start = time.perf_counter()
    search = IncrementalLasso(TraceEncoder(TheoryEncoding(theory, formulas=[prop])), prop, settings)
    for _ in range(k):
        search.extend()
    v = search.check()
    return v.status, time.perf_counter() - start


def verify_times(theory, prop, bounds, settings, repeat):
    """{K: median seconds of verify_property at bound K} after one warm-up run."""
    verify_property(theory, prop, bound=min(bounds), settings=settings, progress=False)
    out = {}
    for k in bounds:
        runs = []
        for _ in range(repeat):
            t = time.perf_counter()
            verify_property(theory, prop, bound=k, settings=settings, progress=False)
            runs.append(time.perf_counter() - t)
        out[k] = statistics.median(runs)
    return out


def child_verify_times(checkout: Path, bounds, timeout, repeat):
    """verify_times in a child process that imports tr_proofs from ``checkout``."""
    env = dict(os.environ, PYTHONPATH=str(checkout), TR_PROOFS_NO_CACHE="1")
    cmd = [sys.executable, __file__, "--measure-verify", "--bounds", ",".join(map(str, bounds)),
           "--timeout", str(timeout), "--repeat", str(repeat)]
    done = subprocess.run(cmd, env=env, capture_output=True, text=True, check=True)
    return {int(k): v for k, v in json.loads(done.stdout.strip().splitlines()[-1]).items()}


def process_times(checkout: Path, bounds, repeat):
    """{K: median seconds of the whole process `tr-prove verify --no-physics --bound K`} of ``checkout``."""
    env = dict(os.environ, PYTHONPATH=str(checkout), TR_PROOFS_NO_CACHE="1")
    out = {}
    for k in bounds:
        runs = []
        for _ in range(repeat):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "tr_proofs.cli", "verify", str(checkout / "theories" / "bottle_robot.tr"),
                            "--ltl", PROPERTY, "--no-physics", "--bound", str(k)],
                           env=env, cwd=checkout, capture_output=True, text=True)
            runs.append(time.perf_counter() - t)
        out[k] = statistics.median(runs)
    return out


def table(title, rows):
    print(title)
    print(f"{'bound':>6} {'assertions':>11} {'per state':>10} {'terms':>9} {'per state':>10} {'check at K':>11} {'search 1..K':>12}  answer")
    prev = None
    for k, a, t, dt, total, status in rows:
        if prev is None:
            growth_a = growth_t = "-"
        else:
            pk, pa, pt = prev
            growth_a = f"{(a - pa) / (k - pk):.1f}"
            growth_t = f"{(t - pt) / (k - pk):.1f}"
        print(f"{k:>6} {a:>11} {growth_a:>10} {t:>9} {growth_t:>10} {dt:>10.3f}s {total:>11.3f}s  {status}")
        prev = (k, a, t)
    print()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bounds", default="5,10,20,40,80")
    ap.add_argument("--one-shot-max", type=int, default=40, help="largest bound for the one-shot search (it is slow)")
    ap.add_argument("--timeout", type=float, default=600.0)
    ap.add_argument("--ratios-only", action="store_true", help="skip the incremental and one-shot tables")
    ap.add_argument("--checkout", action="append", default=[], metavar="DIR",
                    help="also time verify in this checkout (e.g. the base commit, for the before figures)")
    ap.add_argument("--repeat", type=int, default=3, help="runs per figure of verify (their median)")
    ap.add_argument("--no-processes", action="store_true", help="skip the whole-process timings of tr-prove verify")
    ap.add_argument("--measure-verify", action="store_true", help=argparse.SUPPRESS)  # the child of child_verify_times
    args = ap.parse_args()
    bounds = sorted({int(b) for b in args.bounds.split(",")})
    settings = SolverSettings(timeout=args.timeout)
    theory, prop = load()
    if args.measure_verify:
        print(json.dumps(verify_times(theory, prop, bounds, settings, args.repeat)))
        return
    print(f"theory   {THEORY.relative_to(REPO)}")
    print(f"property {PROPERTY}")
    print(f"z3       {z3.get_version_string()}")
    print()
    if not args.ratios_only:
        rows, verdicts = incremental(theory, prop, bounds, settings)
        table("incremental (one solver, each state asserted once, every bound checked): everything asserted after bound K", rows)
        print("every bound of the incremental search answered: " + ", ".join(sorted(verdicts)))
        print()
        table(f"one-shot (a fresh query per k, as before), up to bound {args.one_shot_max}: the bound-K query alone",
              one_shot(theory, prop, bounds, settings, args.one_shot_max))
    for k in bounds:
        r = verify_property(theory, prop, bound=k, settings=settings, progress=False)
        print(f"verify_property at bound {k}: {r.status}: {r.notes[0] if r.notes else r.method}")
    print()
    checkouts = [("this checkout", REPO)] + [(d, Path(d).resolve()) for d in args.checkout]
    lo, hi = min(bounds), max(bounds)
    print(f"verify_property at bound K (what `tr-prove verify --no-physics --bound K` runs), in a child process,")
    print(f"median of {args.repeat} after a warm-up; and the whole process `tr-prove verify --no-physics --bound K`, median of {args.repeat}:")
    figures = {}
    for name, path in checkouts:
        v = child_verify_times(path, bounds, args.timeout, args.repeat)
        p = {} if args.no_processes else process_times(path, bounds, args.repeat)
        figures[name] = (v, p)
        print(f"  {name}")
        for k in bounds:
            whole = f"   whole process {p[k]:8.3f}s" if p else ""
            print(f"  {k:>6}  verify_property {v[k]:8.3f}s{whole}")
    print()
    print("the bound-K question alone (encode and solve), tr-proofs against the hand-written floor (bench/lasso_floor.py),")
    print("in a general solver as tr-proofs uses, and in Z3's QF_LRA solver (preprocessing, one-shot only):")
    print(f"{'bound':>6} {'tr-proofs':>10} {'answer':>7} {'floor':>9} {'answer':>7} {'ratio':>6} {'QF_LRA':>9} {'ratio':>6}")
    alone_s, floor_s, lra_s = {}, {}, {}
    for k in bounds:
        a, alone_s[k] = alone(theory, prop, k, settings)
        f, floor_s[k] = lasso_floor.check_at(k)
        g, lra_s[k] = lasso_floor.check_at(k, "QF_LRA")
        print(f"{k:>6} {alone_s[k]:9.3f}s {a:>7} {floor_s[k]:8.3f}s {f:>7} {alone_s[k] / floor_s[k]:6.2f}"
              f" {lra_s[k]:8.3f}s {alone_s[k] / lra_s[k]:6.2f}  {g}")
    print()
    if lo != hi:
        print(f"ratios, bound {hi} against bound {lo} (target for verify: <= {hi / lo * 1.25:.1f}, i.e. linear; 5 for 80/20):")
        for name, (v, p) in figures.items():
            whole = f"   whole process {p[hi] / p[lo]:6.2f}" if p else ""
            print(f"  verify_property, {name:<24} {v[hi] / v[lo]:6.2f}{whole}")
        print(f"  question alone                          {alone_s[hi] / alone_s[lo]:6.2f}")
        print(f"  floor                                   {floor_s[hi] / floor_s[lo]:6.2f}")
        print(f"  floor (QF_LRA)                          {lra_s[hi] / lra_s[lo]:6.2f}")
    v_hi = figures["this checkout"][0][hi]
    print(f"at bound {hi}: alone / floor {alone_s[hi] / floor_s[hi]:.2f} (target <= 3), against the QF_LRA floor "
          f"{alone_s[hi] / lra_s[hi]:.2f}; verify_property (this checkout) / floor {v_hi / floor_s[hi]:.2f}, "
          f"against the QF_LRA floor {v_hi / lra_s[hi]:.2f}")


if __name__ == "__main__":
    main()
