"""Kept solvers for queries that share their background and labelled
constraints (tr_proofs/solver.py, SharedBackgrounds; the kernel's oracle
uses one): every query is decided on exactly its own constraints, with the
labels a fresh solver names, and nothing of one query's goal is left for
the next."""

from __future__ import annotations

import z3

from catalogue import PAPER
from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations.generate import guard_formula, survey
from tr_proofs.solver import SharedBackgrounds, SolverQuery, SolverSettings, decide

SETTINGS = SolverSettings(timeout=30)
x, y = z3.Real("x"), z3.Real("y")


def _query(goal, *, low=0):
    q = SolverQuery("claim about x")
    q.background.append(y == x + 1)
    q.add("(low)", x >= low)
    q.add("(high)", x <= 10)
    q.add("(far)", y >= 3)
    q.goal.append(goal)
    return q


def _answer(v):
    return v.status, v.labels_used


def test_a_false_claim_after_a_true_one_is_still_refuted():
    shared = SharedBackgrounds()
    proved = decide(_query(x > 20), SETTINGS, shared)
    assert _answer(proved) == ("unsat", ("(high)",))
    # x ≤ 5/2 contradicts the first goal (x > 20) and nothing else: left in
    # the solver, it would make this claim (x > 5/2) look proved
    refuted = decide(_query(x <= 2.5), SETTINGS, shared)
    assert refuted.status == "sat" and len(shared) == 1
    assert 2 <= refuted.model.eval(x, model_completion=True).as_fraction() <= 2.5


def test_the_core_of_a_later_query_names_only_its_own_labels():
    shared = SharedBackgrounds()
    decide(_query(x < 2), SETTINGS, shared)  # unsat by (far) alone
    later = decide(_query(x > 10), SETTINGS, shared)
    assert _answer(later) == _answer(decide(_query(x > 10), SETTINGS)) == ("unsat", ("(high)",))


def test_other_labelled_constraints_get_a_solver_of_their_own():
    shared = SharedBackgrounds()
    assert decide(_query(x < 1), SETTINGS, shared).status == "unsat"  # (far): x ≥ 2
    other = _query(x < 1, low=-5)
    assert decide(other, SETTINGS, shared).status == "unsat" and len(shared) == 2
    q = SolverQuery("claim about x")
    q.background.append(y == x + 1)
    q.add("(low)", x >= 0)
    q.goal.append(x < 1)  # without (high) and (far) the claim is false
    assert decide(q, SETTINGS, shared).status == "sat" and len(shared) == 3


def test_the_oldest_kept_solver_goes_first():
    shared = SharedBackgrounds(size=2)
    for low in (0, 1, 2):
        decide(_query(x < 1, low=low), SETTINGS, shared)
    assert len(shared) == 2
    assert shared.solver(_query(x < 1, low=2), SETTINGS) is shared.solver(_query(x < 1, low=2), SETTINGS)


def _state_queries():
    """The kernel's state-validity queries on the paper's theory: one
    symbolic state, the goal the negation of a guard, of "some guard holds"
    (completeness) or of "the rule is not active"."""
    theory = load_theory(str(PAPER))
    kt = KernelTheory.load(theory, theory.task)
    enc = kt.encoding()
    claims = []
    for inst in survey(theory, theory.task).instances:
        claims.append(L.Implies(L.Do(inst.call), L.disj([guard_formula(inst, r) for r in inst.rules])))
        for j, rule in enumerate(inst.rules, start=1):
            claims.append(L.Not(L.Active(inst.call, j)))
            claims.append(guard_formula(inst, rule))
    queries = []
    for claim in claims:
        q = SolverQuery("state validity")
        TraceEncoder(enc).add_state(q, 0)
        q.goal.append(z3.Not(enc.state_formula(claim, 0, {})))
        queries.append(q)
    return queries


def test_the_labels_of_kernel_queries_are_those_of_a_fresh_solver():
    shared = SharedBackgrounds()
    queries = _state_queries()
    got = [_answer(decide(q, SETTINGS, shared)) for q in queries]
    fresh = [_answer(decide(q, SETTINGS)) for q in queries]
    assert got == fresh
    assert len(shared) == 1  # all on the one kept solver
    statuses = [status for status, _ in got]
    assert statuses.count("unsat") >= 3 and statuses.count("sat") >= 3
    assert any(labels for _, labels in got)


def test_with_smt2_dumps_every_query_is_written_whole(tmp_path):
    shared = SharedBackgrounds()
    settings = SolverSettings(timeout=30, smt2_dir=str(tmp_path))
    for goal in (x > 20, x <= 2.5):
        decide(_query(goal), settings, shared)
    files = sorted(tmp_path.glob("*.smt2"))
    assert len(files) == 2 and not len(shared)
    assert all("(far)" in f.read_text() for f in files)
