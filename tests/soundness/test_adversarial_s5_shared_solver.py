"""Adversarial review, session 5: the kernel oracle's kept solvers (branch
h-obl, 581cdd3: tr_proofs/solver.py SharedBackgrounds, used by every
kernel query through kernel/oracle.py's discharge).

The kept solver answers each query on exactly its own constraints (a false
claim after a true one is still refuted: their test), but the labels it
names are not those a fresh solver names: an unsat core of one label is
reported unminimised, and which label Z3 puts in it depends on what the
solver learnt deciding the earlier goals.  So a theorem's assumptions_used
depend on which queries the same process decided before (with obligations:
on --jobs and on the order the pool hands out work), where main names the
same labels for the same query whatever ran before.  Seen on a theory: in
one process, verify_property of "F bel done2()" on tests/data/two_stage.tr
(fair-cycle freedom, a KernelTheory loaded with twelve properties) names
(a0) besides main's thirteen labels when two other properties were verified
before it, and main's thirteen (in another order) when it is the first.

Skipped where SharedBackgrounds does not exist (main at 494d893)."""

from __future__ import annotations

import pytest
import z3

solver = pytest.importorskip("tr_proofs.solver")
if not hasattr(solver, "SharedBackgrounds"):
    pytest.skip("no kept solvers on this branch (tr_proofs.solver.SharedBackgrounds)", allow_module_level=True)

from tr_proofs.solver import SharedBackgrounds, SolverQuery, SolverSettings, decide  # noqa: E402

SETTINGS = SolverSettings(timeout=30)
x0, x1, x2, x3 = z3.Reals("x0 x1 x2 x3")
LABELLED = [("(0)", x2 <= x3), ("(1)", x0 >= 2), ("(2)", x1 >= 0), ("(3)", x2 >= -1), ("(4)", x3 < x1 - 1)]


def _query(goal) -> SolverQuery:
    q = SolverQuery("a claim over x0..x3")
    for label, c in LABELLED:
        q.add(label, c)
    q.goal.append(goal)
    return q


@pytest.mark.xfail(strict=True, reason="h-obl 581cdd3: a kept solver's unsat core depends on the goals decided "
                                       "before in it; the labels differ from a fresh solver's")
def test_labels_of_a_query_do_not_depend_on_the_queries_decided_before_it():
    # x2 > x1 and x2 < -1 contradict (2) x1 >= 0 alone, and (3) x2 >= -1
    # alone: either is a minimal core, and a fresh solver names (2)
    claim = z3.And(x2 > x1, x2 < -1)
    fresh = decide(_query(claim), SETTINGS)
    assert (fresh.status, fresh.labels_used) == ("unsat", ("(2)",))
    assert decide(_query(claim), SETTINGS, SharedBackgrounds()).labels_used == fresh.labels_used
    shared = SharedBackgrounds()
    # two earlier claims about the same background, both proved
    for earlier in (z3.And(x2 > x1, x1 < 0), z3.And(x1 > x2, x3 < -1)):
        assert decide(_query(earlier), SETTINGS, shared).status == "unsat"
    after = decide(_query(claim), SETTINGS, shared)
    assert after.status == "unsat"
    assert after.labels_used == fresh.labels_used, (
        f"after two other queries the kept solver names {after.labels_used}, a fresh solver {fresh.labels_used}")
