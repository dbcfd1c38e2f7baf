"""Size and solve time of the bounded LTL lasso encoding against the bound.

    .venv/bin/python bench/bench_ltl.py [--bounds 5,10,20,40,80]

Leaves are free Booleans per position, so the figures are those of the LTL
layer alone (tr_proofs.encode.ltl), without TeleoR states.  Two tables:

* one-shot: ``encode_lasso`` at bound k, a fresh solver per k: assertions,
  auxiliary variables, distinct Z3 terms, check time;
* incremental: one ``LassoUnrolling`` grown from bound 1 to the largest bound,
  checking every bound; at the listed bounds, everything asserted so far and
  the time of that bound's check and of all checks up to it.

``size/k`` staying constant is the linear growth.  An unknown answer is
printed as such, never counted as sat or unsat.
"""

from __future__ import annotations

import argparse
import time

import z3

from tr_proofs.encode.ltl import LassoUnrolling, LoopStructure, encode_lasso, term_count
from tr_proofs.lang.formula import Always, And, Eventually, Implies, Next, Not, Prop, Unless, Until

a, b, c = Prop("a"), Prop("b"), Prop("c")

# Definition 2's regression shape, G(active => ((active W up) => F up)).
REGRESSION = Always(Implies(a, Implies(Unless(a, b), Eventually(b))))
# A physics-like assumption in the shape of the paper's (4).
PHYSICS = Always(Implies(Unless(a, b), Eventually(b)))

# name, state formula, env formula (over 2k positions, sharing the loop) or None
QUERIES = [
    ("refute regression (sat)", Not(REGRESSION), None),
    ("regression under physics-like assumption (unsat)", And(PHYSICS, Not(REGRESSION)), None),
    ("nested fairness (sat)",
     And(And(Always(Eventually(a)), Eventually(Always(Not(b)))), Until(a, Until(Next(c), a))), None),
    ("state ¬regression + env physics, coupled (unsat)", Not(REGRESSION), PHYSICS),
]


class Leaves:
    def __init__(self, tag: str):
        self.tag = tag
        self.vars: dict[tuple[str, int], z3.BoolRef] = {}

    def __call__(self, f, i: int) -> z3.BoolRef:
        return self.var(f.name, i)

    def var(self, name: str, i: int) -> z3.BoolRef:
        if (name, i) not in self.vars:
            self.vars[(name, i)] = z3.Bool(f"{self.tag}.{name}@{i}")
        return self.vars[(name, i)]


def coupling(state: Leaves, env: Leaves, i: int) -> list[z3.BoolRef]:
    # ε_i and ε′_i both read the state's a and b (a stand-in for the frame)
    return [env.var(n, 2 * i + d) == state.var(n, i) for n in ("a", "b") for d in (0, 1)]


def verdict(result: z3.CheckSatResult) -> str:
    if result == z3.sat:
        return "sat"
    if result == z3.unsat:
        return "unsat"
    return "UNKNOWN"


def one_shot(state_f, env_f, k: int):
    loop = LoopStructure.selectors(k)
    state, env = Leaves("s"), Leaves("e")
    encs = [encode_lasso(state_f, loop, state, name="state")]
    extra = []
    if env_f is not None:
        encs.append(encode_lasso(env_f, loop.stretched(2), env, name="env"))
        extra = [x for i in range(k) for x in coupling(state, env, i)]
    exprs = [x for e in encs for x in e.constraints] + [e.holds for e in encs] + extra
    s = z3.Solver()
    s.add(*exprs)
    t0 = time.perf_counter()
    result = s.check()
    seconds = time.perf_counter() - t0
    assertions = sum(e.size.assertions for e in encs)
    aux = sum(e.size.aux_vars for e in encs)
    return assertions, aux, term_count(exprs), seconds, verdict(result)


def incremental(state_f, env_f, bounds: list[int]):
    s = z3.Solver()
    unrolling = LassoUnrolling(s)
    state, env = Leaves("s"), Leaves("e")
    fs = [unrolling.sequence("state").formula(state_f, state, name="state")]
    if env_f is not None:
        fs.append(unrolling.sequence("env", 2).formula(env_f, env, name="env"))
    rows = {}
    total = 0.0
    for k in range(1, max(bounds) + 1):
        unrolling.add_step()
        if env_f is not None:
            s.add(*coupling(state, env, k - 1))
        act = unrolling.activate()
        if k == 1:
            s.add(*[f.holds for f in fs])
        t0 = time.perf_counter()
        result = s.check(act)
        seconds = time.perf_counter() - t0
        total += seconds
        if k in bounds:
            size = unrolling.size
            rows[k] = (size.assertions, size.aux_vars, term_count(s.assertions()), seconds, total,
                       verdict(result))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bounds", default="5,10,20,40,80")
    args = ap.parse_args()
    bounds = sorted({int(x) for x in args.bounds.split(",")})
    print(f"z3 {z3.get_version_string()}; leaves are free Booleans; times in seconds\n")
    for name, state_f, env_f in QUERIES:
        print(f"== {name}")
        print(f"   one-shot     {'k':>4} {'assert':>7} {'/k':>6} {'aux':>6} {'/k':>6} {'terms':>7} {'/k':>6}"
              f" {'check':>8}  verdict")
        for k in bounds:
            n, aux, terms, secs, v = one_shot(state_f, env_f, k)
            print(f"                {k:>4} {n:>7} {n / k:>6.1f} {aux:>6} {aux / k:>6.1f} {terms:>7}"
                  f" {terms / k:>6.1f} {secs:>8.4f}  {v}")
        print(f"   incremental  {'k':>4} {'assert':>7} {'/k':>6} {'aux':>6} {'/k':>6} {'terms':>7} {'/k':>6}"
              f" {'check':>8} {'total':>8}  verdict")
        for k, (n, aux, terms, secs, total, v) in incremental(state_f, env_f, bounds).items():
            print(f"                {k:>4} {n:>7} {n / k:>6.1f} {aux:>6} {aux / k:>6.1f} {terms:>7}"
                  f" {terms / k:>6.1f} {secs:>8.4f} {total:>8.3f}  {v}")
        print()


if __name__ == "__main__":
    main()
