"""A rule's live_rule and regression obligations both ask whether the rule
is dead (G ¬active to bound 3): the workspace asks once and keeps the answer
(tr_proofs/obligations/discharge.py, Workspace.never_active), with the
outcomes each obligation gets alone; the pool gives both to one worker
(tr_proofs/obligations/run.py, work_units)."""

from __future__ import annotations

import pytest

from catalogue import PAPER
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations import discharge as D
from tr_proofs.obligations.generate import obligations
from tr_proofs.obligations.run import work_units
from tr_proofs.verify import VerifyResult


@pytest.fixture(scope="module")
def paper():
    theory = load_theory(str(PAPER))
    return theory, obligations(theory, theory.task)


def _verdict(out):
    return out.status, out.method, tuple(out.labels), out.vacuous, out.warning, tuple(out.notes)


def test_a_rule_is_asked_once_whether_it_is_dead(paper, monkeypatch):
    theory, obs = paper
    asked = []
    verify = D.verify_property

    def counting(theory_, prop, **kwargs):
        if isinstance(prop, L.Always) and isinstance(prop.arg, L.Not) and isinstance(prop.arg.arg, L.Active):
            asked.append((prop, kwargs["bound"]))
        return verify(theory_, prop, **kwargs)

    monkeypatch.setattr(D, "verify_property", counting)
    ws = D.Workspace(theory, theory.task)
    at_once = ws._active_at_once

    def one_state(prop):
        found = at_once(prop)
        asked.append((prop, "one state" if found is not None else "one state, then verify"))
        return found

    monkeypatch.setattr(ws, "_active_at_once", one_state)
    both = [ob for ob in obs if ob.kind in ("live_rule", "regression")]
    shared = {ob.id: D.discharge_obligation(ob, ws) for ob in both}
    rules = {(ob.call, ob.rule) for ob in both}
    # once per rule: a lasso of one state, else verify to bound 3; none of the
    # paper's rules needs the whole bound
    assert len({prop for prop, _ in asked}) == len(rules)
    assert sum(how == "one state, then verify" for _, how in asked) == sum(how == 3 for _, how in asked)
    assert {how for _, how in asked} <= {"one state", "one state, then verify", 3}
    assert any(how == "one state" for _, how in asked)
    monkeypatch.setattr(D, "verify_property", verify)
    for ob in both:
        alone = D.discharge_obligation(ob, D.Workspace(theory, theory.task))
        assert _verdict(shared[ob.id]) == _verdict(alone), ob.id


def test_an_undecided_rule_is_searched_to_the_whole_bound(paper, monkeypatch):
    theory, obs = paper
    ob = next(o for o in obs if o.kind == "live_rule")
    ws = D.Workspace(theory, theory.task, bound=20)
    bounds = []
    unknown = VerifyResult("unknown", "bounded model checking", 0.0, 3, notes=["no lasso up to bound 3"])

    def undecided(theory_, prop, **kwargs):
        bounds.append(kwargs["bound"])
        return unknown if kwargs["bound"] == 3 else verify(theory_, prop, **kwargs)

    verify = D.verify_property
    monkeypatch.setattr(D, "verify_property", undecided)
    monkeypatch.setattr(ws, "_active_at_once", lambda prop: None)  # as for a rule with no lasso of one state
    out = D.discharge_obligation(ob, ws)
    assert bounds == [3, 20]
    assert out.status == "proved"  # the whole search found the witness


def test_a_regression_goes_to_the_worker_of_its_live_rule(paper):
    _, obs = paper
    units = work_units(obs)
    assert sorted(n for unit in units for n in unit) == list(range(len(obs)))
    assert [unit[0] for unit in units] == sorted(unit[0] for unit in units)
    for unit in units:
        if len(unit) > 1:
            live, *rest = (obs[n] for n in unit)
            assert live.kind == "live_rule" and [r.kind for r in rest] == ["regression"]
            assert (rest[0].call, rest[0].rule) == (live.call, live.rule)
    regressions = [ob for ob in obs if ob.kind == "regression"]
    assert regressions and sum(len(unit) > 1 for unit in units) == len(regressions)
