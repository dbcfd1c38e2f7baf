"""Canonical counterexamples searched in a kept solver per number of states
(tr_proofs/search/canonical.py, CanonicalBases): each search sees exactly
its own lasso query, so it finds the canonical lasso a fresh solver finds,
whatever was searched before in the same solver; ``some_lasso``'s one check
is made in a scope of its own too."""

from __future__ import annotations

import pytest

from catalogue import NEAR, PAPER, TASK
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import load_theory
from tr_proofs.search.canonical import CanonicalBases, canonical_lasso, theory_numbers
from tr_proofs.search.decode import confirm
from tr_proofs.solver import SolverSettings
from tr_proofs.syntax.parser import parse_term

SETTINGS = SolverSettings(timeout=30)


@pytest.fixture(scope="module")
def paper():
    theory = load_theory(str(PAPER))
    enc = KernelTheory.load(theory, theory.task).encoding()
    return theory, enc, theory_numbers(theory)


def _regression(call_text: str, j: int) -> L.Formula:
    act = L.Active(parse_term(call_text, "test"), j)
    return L.Always(L.Implies(act, L.Eventually(L.Not(act))))


def _fresh(enc, numbers, prop, k):
    return canonical_lasso(enc, prop, k, settings=SETTINGS, numbers=numbers, budget=60.0)


def test_kept_solvers_find_the_lassos_a_fresh_solver_finds(paper):
    theory, enc, numbers = paper
    bases = CanonicalBases(enc, SETTINGS)
    props = [_regression("get_close_to(bottle)", 2), _regression(NEAR, 3), _regression("get_close_to(bottle)", 3),
             _regression(NEAR, 2)]
    for prop in props:
        for k in (1, 2):
            kept, fresh = bases.lasso(prop, k, numbers=numbers, budget=60.0), _fresh(enc, numbers, prop, k)
            assert kept is not None and fresh is not None
            assert (kept.trace, kept.rigid) == (fresh.trace, fresh.rigid)
    assert sorted(bases._bases) == [1, 2]


def test_a_search_with_no_lasso_leaves_nothing_for_the_next(paper):
    theory, enc, numbers = paper
    bases = CanonicalBases(enc, SETTINGS)
    # rule 4's regression holds (the paper's argument): no lasso violates it
    assert bases.lasso(_regression("get_close_to(bottle)", 4), 1, numbers=numbers, budget=60.0) is None
    prop = _regression("get_close_to(bottle)", 2)
    after = bases.lasso(prop, 1, numbers=numbers, budget=60.0)
    assert after is not None and after.trace == _fresh(enc, numbers, prop, 1).trace
    base_solver = bases._bases[1][2]
    assert base_solver.num_scopes() == 0


TRUE_CLAIM = _regression(TASK, 4)  # the paper's argument proves it: no lasso violates it
FALSE_CLAIM = _regression(TASK, 2)


def test_a_false_claim_is_still_refuted_after_a_true_one(paper):
    _, enc, _ = paper
    bases = CanonicalBases(enc, SETTINGS)
    assert bases.some_lasso(TRUE_CLAIM, 1) is None
    found = bases.some_lasso(FALSE_CLAIM, 1)
    assert found is not None and len(found.trace.states) == 1
    assert confirm(enc, found, FALSE_CLAIM).ok
    assert bases.some_lasso(TRUE_CLAIM, 1) is None
    assert bases._bases[1][2].num_scopes() == 0


def test_canonical_lassos_after_it_are_a_fresh_solvers(paper):
    _, enc, numbers = paper
    bases = CanonicalBases(enc, SETTINGS)
    for claim in (TRUE_CLAIM, FALSE_CLAIM, _regression(NEAR, 2)):
        bases.some_lasso(claim, 1)
    for prop in (FALSE_CLAIM, _regression(NEAR, 2)):
        kept = bases.lasso(prop, 1, numbers=numbers, budget=60.0)
        fresh = _fresh(enc, numbers, prop, 1)
        assert kept is not None and fresh is not None
        assert (kept.trace, kept.rigid) == (fresh.trace, fresh.rigid)
