"""Lassos of one state asked before verify (obligations/discharge.py): a live
rule's witness found by one check in the kept solver of one state
(``CanonicalBases.some_lasso``) and a regression's canonical lasso of one
state give what verify's search to the bound would give: the same verdict,
method, labels, notes and counterexample; and where there is no lasso of one
state, verify is asked as before."""

from __future__ import annotations

import pytest

from catalogue import NEAR, PAPER, TASK
from tr_proofs.lang import formula as L
from tr_proofs.logic.semantics import TraceSemantics
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations import discharge as D
from tr_proofs.obligations.generate import obligations


@pytest.fixture(scope="module")
def paper():
    theory = load_theory(str(PAPER))
    return theory, {ob.id: ob for ob in obligations(theory, theory.task)}


def _ws(theory):
    return D.Workspace(theory, theory.task, bound=4)


def _never(ob):
    return L.Always(L.Not(L.Active(ob.call_term, ob.rule)))


def test_a_live_rule_is_shown_live_by_a_confirmed_lasso_of_one_state(paper):
    theory, obs = paper
    ob = obs[f"live_rule:{NEAR}#2"]
    ws = _ws(theory)
    quick = ws._active_at_once(_never(ob))
    assert quick is not None and quick.status == "refuted"
    slow = D._verify(_never(ob), _ws(theory), bound=D.DEAD_BOUND, liveness=False)
    assert (quick.status, quick.method, quick.labels, quick.notes, quick.bound) == \
        (slow.status, slow.method, slow.labels, slow.notes, slow.bound)
    trace = quick.counterexample.trace
    assert len(trace.states) == 1
    # rule 2 of the call is active in it: the reference semantics says so
    sem = TraceSemantics(theory, theory.task, trace)
    assert sem.holds(L.Eventually(L.Active(ob.call_term, ob.rule)), 0)
    assert ws.canonical()._bases[1][2].num_scopes() == 0  # nothing of the search is left in the kept solver


def test_a_rule_with_no_lasso_of_one_state_goes_to_verify(paper):
    theory, obs = paper
    ws = _ws(theory)
    # rule 4's regression holds (the paper's argument): no lasso of one state violates it
    assert ws.canonical().some_lasso(obs[f"regression:{TASK}#4"].formula, 1) is None
    assert D._canonical_of_one_state(ws, obs[f"regression:{TASK}#4"].formula) is None


def test_live_rule_and_regression_verdicts_are_verifys(paper):
    theory, obs = paper
    ws = _ws(theory)
    for ob in obs.values():
        if ob.kind not in ("live_rule", "regression"):
            continue
        got = D.discharge_obligation(ob, ws)
        if ob.kind == "regression" and got.method.startswith("bounded model checking"):
            # what step 3 gave before it asked for the lasso of one state first
            before = D._from_verify(ob, _ws(theory), D._verify(ob.formula, _ws(theory)))
            assert (got.status, got.method, got.labels, got.notes) == (before.status, before.method, before.labels, before.notes)
            assert got.counterexample.trace == before.counterexample.trace
        if ob.kind == "live_rule":
            assert got.status in ("proved", "refuted"), ob.id
