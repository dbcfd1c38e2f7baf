"""Generating the obligations (tr_proofs.obligations.generate): which ones, per
call instance and rule, and their formulas as DESIGN.md defines them."""

from __future__ import annotations

import pytest

from catalogue import FAR, NEAR, PAPER, PAPER_VERDICTS, TASK
from tr_proofs.lang.printer import print_formula
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations.generate import KINDS, obligations, survey
from tr_proofs.syntax.parser import parse_term


@pytest.fixture(scope="module")
def paper():
    theory = load_theory(str(PAPER))
    return theory, obligations(theory, theory.task)


def test_the_paper_theory_has_one_obligation_per_kind_call_and_rule(paper):
    _, obs = paper
    assert [ob.id for ob in obs] == list(PAPER_VERDICTS)  # the catalogue's order is the generation order
    assert len(obs) == 32
    calls = list(dict.fromkeys(ob.call for ob in obs if ob.call))
    assert calls == [TASK, NEAR, FAR]  # the task first, then the instances it reaches
    assert {ob.kind for ob in obs} <= set(KINDS)
    for ob in obs:
        if ob.kind == "regression":
            assert ob.rule > 1  # rule 1 is the goal of its call: nothing to regress to
        if ob.kind in ("vacuity",):
            assert ob.call is None and ob.rule is None
        if ob.kind in ("completeness", "goal"):
            assert ob.rule is None and ob.call is not None


def test_regression_is_definition_2(paper):
    _, obs = paper
    ob = next(o for o in obs if o.id == f"regression:{TASK}#4")
    act = L.Active(parse_term(TASK), 4)
    assert ob.formula == L.Always(L.Implies(act, L.Eventually(L.Not(act))))
    assert print_formula(ob.formula) == "G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))"


def test_the_goal_is_for_the_task_only(paper):
    _, obs = paper
    goals = [ob for ob in obs if ob.kind == "goal"]
    assert [g.call for g in goals] == [TASK]
    assert goals[0].formula == L.Eventually(L.Active(parse_term(TASK), 1))


def test_completeness_is_the_disjunction_of_the_guards_under_do(paper):
    _, obs = paper
    printed = {ob.id: print_formula(ob.formula) for ob in obs if ob.kind == "completeness"}
    # the guards of each instance with its parameters substituted, existentially closed
    assert printed[f"completeness:{TASK}"] == (
        "G(do get_close_to(bottle) => bel see(bottle, close, _) or bel see(bottle, near, _)"
        " or bel see(bottle, far, _) or bel (true))")
    assert printed[f"completeness:{FAR}"] == (
        "G(do approach_until(near, bottle, 4.5, 0.5) => bel see(bottle, near, _)"
        " or bel see(bottle, _, centre) or bel see(bottle, _, Dir))")


def test_progress_obligations_only_on_request(paper):
    theory, obs = paper
    assert not [ob for ob in obs if ob.kind == "progress"]
    more = obligations(theory, theory.task, progress=True)
    progress = [ob for ob in more if ob.kind == "progress"]
    assert [(ob.call, ob.rule) for ob in progress] == [(o.call, o.rule) for o in obs if o.kind == "regression"]
    ob = next(o for o in progress if o.call == TASK and o.rule == 3)
    call = parse_term(TASK)
    up = L.disj([L.Active(call, 1), L.Active(call, 2), L.Not(L.Do(call))])
    assert ob.formula == L.Always(L.Implies(L.Active(call, 3), L.Eventually(up)))


def test_another_task_gives_other_instances(paper):
    theory, _ = paper
    obs = obligations(theory, parse_term("get_close_to(drop)"))
    calls = list(dict.fromkeys(ob.call for ob in obs if ob.call))
    assert calls == ["get_close_to(drop)", "approach_until(close, drop, 3.0, 1.0)", "approach_until(near, drop, 4.5, 0.5)"]


def test_the_bottle_collector_survey_finds_every_call(corpus_dir):
    # its timed sequence and commit_while are encoded (over-approximated), so
    # nothing is left out of the survey
    theory = load_theory(str(corpus_dir / "bottle_collector__bottleCollector.qlg"))
    task = parse_term("collect_bottle()")
    found = survey(theory, task)
    assert [p.message for p in found.problems] == []
    obs = obligations(theory, task, found=found)
    assert {ob.call for ob in obs if ob.call} >= {"collect_bottle()", "get_next_to(drop)", "get_next_to(bottle)", "approach(bottle, 0.5, 0.7)"}
