"""``CanonicalBases.some_lasso`` (tr_proofs/search/canonical.py): one check in
the kept solver of k states, in a scope of its own, so a false claim is still
refuted after a true one, and the canonical lassos searched after it are the
ones a fresh solver finds."""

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
        fresh = canonical_lasso(enc, prop, 1, settings=SETTINGS, numbers=numbers, budget=60.0)
        assert kept is not None and fresh is not None
        assert (kept.trace, kept.rigid) == (fresh.trace, fresh.rigid)
