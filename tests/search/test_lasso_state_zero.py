"""The incremental lasso search starts in a kept solver of state 0
(tr_proofs/search/lasso.py, StateZero): lent to one search at a time, and
everything the search adds is popped when it is dropped, so each search
answers as a fresh solver of its own does."""

from __future__ import annotations

import gc

import pytest

from catalogue import PAPER
from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import load_theory
from tr_proofs.search import lasso as S
from tr_proofs.solver import SolverSettings, Verdict
from tr_proofs.syntax.parser import parse_term

SETTINGS = SolverSettings(timeout=30)
CALL = parse_term("get_close_to(bottle)", "test")


@pytest.fixture(scope="module")
def te():
    theory = load_theory(str(PAPER))
    return TraceEncoder(KernelTheory.load(theory, theory.task).encoding())


def _answers(search, bound=3):
    out = []
    for _ in range(bound):
        search.extend()
        out.append(search.check().status)
    return out


def _props():
    active = L.Active(CALL, 2)
    return [L.Always(L.Not(active)),  # violated where rule 2 is active in state 0
            L.Always(active),  # violated where it is not
            L.Always(L.Implies(L.Active(CALL, 4), L.Eventually(L.Not(L.Active(CALL, 4))))),
            # violated where rule 1 is never active: the negation, G ¬active(C, 1),
            # constrains every state of the lasso; left in the solver, it would
            # hide the lassos of the next property, whose violations need rule 1
            L.Eventually(L.Active(CALL, 1)),
            L.Always(L.Not(L.Active(CALL, 1)))]


def test_searches_in_the_kept_solver_answer_as_fresh_ones(te):
    kept = []
    for prop in _props():
        search = S.incremental(te, prop, SETTINGS)
        assert search._base is not None
        kept.append(_answers(search))
        del search
        gc.collect()
    fresh = [_answers(S.IncrementalLasso(te, prop, SETTINGS)) for prop in _props()]
    assert kept == fresh
    assert ["sat"] * 3 in kept and any("unsat" in a for a in kept)


def test_the_kept_solver_is_lent_to_one_search_at_a_time(te):
    gc.collect()
    a = S.incremental(te, _props()[0], SETTINGS)
    b = S.incremental(te, _props()[1], SETTINGS)
    assert a._base is not None and b._base is None and b.solver is not a.solver
    assert _answers(a, 1) == _answers(b, 1) == ["sat"]
    base = a._base
    del a
    gc.collect()
    assert not base.busy and base.tracked.solver.num_scopes() == 0
    assert S.StateZero.free(te, SETTINGS) is base


def test_a_kept_solver_that_answered_unknown_is_not_lent_again(te, monkeypatch):
    gc.collect()
    search = S.incremental(te, _props()[0], SETTINGS)
    base = search._base
    search.extend()
    monkeypatch.setattr(search.tracked, "check", lambda *a, **k: Verdict("unknown", 0.0, reason="timeout"))
    assert search.check().status == "unknown"
    del search
    gc.collect()
    again = S.StateZero.free(te, SETTINGS)
    assert again is not None and again is not base
