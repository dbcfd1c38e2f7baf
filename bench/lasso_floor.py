"""A floor for bench_verify.py: the rule-4 question as a hand-written linear
lasso encoding, with none of tr-proofs' machinery.

Is there a lasso of exactly k states of the bottle robot (theories/bottle_robot.tr,
its rule-4 behaviour only) that satisfies the assumptions (1), (2), (4)-(7), the frame and
violates G(active(get_close_to(bottle), 4) => F not active(..., 4))?  It
should be unsat at every k.  State i reads the percepts see(bottle, D, R) and
the environment at e(i) (position 2i) and after its actions at e'(i)
(position 2i+1); state k-1 goes back to the state selected by l_j.  F, G and U
on a lasso are each a backward pass over the positions plus one disjunction or
conjunction over the loop selectors, so the query is linear in k.

This is a yardstick, not a checker: it encodes only what the question needs
(rule 4 is active exactly when no bottle is seen) and is trusted for nothing.
"""

from __future__ import annotations

import time

import z3

DISTS, DIRS = ("close", "near", "far"), ("left", "centre", "right")


class Lasso:
    """Definitions ``name_i == ...`` of one fresh Boolean per position and
    temporal subformula, asserted into ``solver`` (the linear encoding)."""

    def __init__(self, solver: z3.Solver):
        self.solver = solver
        self.count = 0

    def define(self, value):
        self.count += 1
        b = z3.Bool(f"aux{self.count}")
        self.solver.add(b == value)
        return b

    def suffix(self, p, combine):
        """out[i] = combine(p[i], out[i+1]), out[n-1] = p[n-1]."""
        out = [None] * len(p)
        out[-1] = self.define(p[-1])
        for i in range(len(p) - 2, -1, -1):
            out[i] = self.define(combine(p[i], out[i + 1]))
        return out

    def eventually(self, p, sel):
        some = self.suffix(p, z3.Or)
        in_loop = self.define(z3.Or([z3.And(s, some[j]) for j, s in enumerate(sel) if s is not None]))
        return [self.define(z3.Or(x, in_loop)) for x in some]

    def always(self, p, sel):
        every = self.suffix(p, z3.And)
        in_loop = self.define(z3.And([z3.Implies(s, every[j]) for j, s in enumerate(sel) if s is not None]))
        return [self.define(z3.And(x, in_loop)) for x in every]

    def until(self, p, q, sel):
        first = [None] * len(p)  # p U q reached before the end, on the first pass
        first[-1] = self.define(q[-1])
        for i in range(len(p) - 2, -1, -1):
            first[i] = self.define(z3.Or(q[i], z3.And(p[i], first[i + 1])))
        every_p = self.suffix(p, z3.And)
        from_loop = self.define(z3.Or([z3.And(s, first[j]) for j, s in enumerate(sel) if s is not None]))
        return [self.define(z3.Or(f, z3.And(a, from_loop))) for f, a in zip(first, every_p)]

    def unless(self, p, q, sel):
        return [self.define(z3.Or(u, g)) for u, g in zip(self.until(p, q, sel), self.always(p, sel))]


def query(k: int, logic: str = "") -> z3.Solver:
    """The bound-k question in a general solver (``z3.Solver()``, the kind
    tr-proofs uses), or in Z3's solver for ``logic`` (e.g. "QF_LRA"), whose
    preprocessing a one-shot query can use."""
    s = z3.SolverFor(logic) if logic else z3.Solver()
    ltl = Lasso(s)
    loop = [z3.Bool(f"l{j}") for j in range(k)]
    s.add(z3.PbEq([(x, 1) for x in loop], 1))
    rot = [z3.Real(f"rot{p}") for p in range(2 * k)]
    fwd = [z3.Real(f"fwd{p}") for p in range(2 * k)]
    front = [z3.Bool(f"front{p}") for p in range(2 * k)]
    rule4 = []
    for i in range(k):
        see = [z3.Bool(f"see_{d}_{r}_{i}") for d in DISTS for r in DIRS]
        seen = z3.Or(see)
        rule4.append(z3.Not(seen))
        s.add(front[2 * i] == seen)                                        # (5), (6)
        s.add(front[2 * i + 1] == front[2 * i])                            # frame: not actuated
        s.add(z3.Implies(z3.Not(seen), z3.And(rot[2 * i + 1] == 0.5,      # (1): turn(right, 0.5)
                                               fwd[2 * i + 1] == 0)))      # (2): no move
        s.add(z3.Implies(z3.Or(see[:3]), fwd[2 * i + 1] == 0))            # rule 1 acts not at all
        if i + 1 < k:                                                      # (7)
            s.add(rot[2 * i + 2] == rot[2 * i + 1], fwd[2 * i + 2] == fwd[2 * i + 1])
    for j in range(k):                                                     # (7) across the loop
        s.add(z3.Implies(loop[j], z3.And(rot[2 * j] == rot[-1], fwd[2 * j] == fwd[-1])))
    env_loop = [loop[p // 2] if p % 2 == 0 else None for p in range(2 * k)]
    spin = [z3.And(r == 0.5, f == 0) for r, f in zip(rot, fwd)]
    physics = ltl.always([z3.Implies(w, f) for w, f in zip(ltl.unless(spin, front, env_loop), ltl.eventually(front, env_loop))],
                         env_loop)
    s.add(physics[0])                                                      # (4)
    s.add(ltl.eventually([z3.And(a, g) for a, g in zip(rule4, ltl.always(rule4, loop))], loop)[0])  # not the property
    return s


def check_at(k: int, logic: str = "") -> tuple[str, float]:
    """(answer, seconds to build and solve the bound-k query)."""
    start = time.perf_counter()
    answer = str(query(k, logic).check())
    return answer, time.perf_counter() - start


if __name__ == "__main__":
    print(f"{'bound':>5} {'z3.Solver()':>12}        {'SolverFor(QF_LRA)':>18}")
    for k in (5, 10, 20, 40, 80):
        (a, s), (b, t) = check_at(k), check_at(k, "QF_LRA")
        print(f"{k:>5} {s:11.3f}s {a:<6} {t:17.3f}s {b}")
