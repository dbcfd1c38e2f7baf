"""Discharging obligations (tr_proofs.obligations.discharge): the verdicts of
the paper's theory, that "proved" is a kernel theorem of the obligation itself,
that refutations are real lassos, and each strategy on a theory built for it."""

from __future__ import annotations

import pytest

from catalogue import (ALL_PROVED, INCONSISTENT_LABELS, INCONSISTENT_LINES, NEAR, NO_DEFAULT, PAPER,
                                   PAPER_RULE4_LABELS, PAPER_VERDICTS, TASK, THREE_NUM_FACTS, TWO_STATE_CONFLICT,
                                   paper_text, unknown_rule4_text, with_assumptions, without_assumption, write)
from tr_proofs.diagnostics import SoundnessError
from tr_proofs.kernel.theorem import Theorem
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.semantics import TraceSemantics
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations import discharge as D
from tr_proofs.obligations.generate import obligations
from tr_proofs.report.trace import replay


def discharge_all(path, *, bound: int = 20, only=None):
    theory = load_theory(str(path))
    ws = D.Workspace(theory, theory.task, bound=bound)
    out = {}
    for ob in obligations(theory, theory.task):
        if only is None or ob.id in only or ob.kind in only:
            out[ob.id] = (ob, D.discharge_obligation(ob, ws))
    return theory, out


@pytest.fixture(scope="module")
def paper():
    return discharge_all(PAPER)


def test_the_paper_theory_verdicts(paper):
    _, got = paper
    assert {k: o.status for k, (_, o) in got.items()} == PAPER_VERDICTS


def test_proved_is_a_kernel_theorem_of_the_obligation_itself(paper):
    _, got = paper
    for ob, o in got.values():
        if o.status != "proved" or ob.kind == "ground_action":
            continue
        assert isinstance(o.theorem, Theorem), ob.id
        if ob.formula is not None:
            assert o.theorem.formula == ob.formula, ob.id
        if ob.kind in ("regression", "completeness"):
            assert not o.theorem.exists and not o.theorem.hypotheses, ob.id  # about every trace, not a witness
        if ob.kind in ("live_rule", "vacuity"):
            assert o.theorem.exists, ob.id  # a witness lasso the reference semantics re-checked


def test_regression_of_rule_4_is_the_papers_argument(paper):
    _, got = paper
    _, o = got[f"regression:{TASK}#4"]
    assert o.status == "proved" and not o.vacuous
    assert o.method == "physics progress by (4)"
    assert set(o.labels) >= PAPER_RULE4_LABELS
    # DESIGN.md: the paper's proof uses the frame without saying so
    assert "(frame)" in o.labels
    assert set(o.labels) == set(o.theorem.labels)


def test_refutations_are_lassos_the_reference_semantics_confirms(paper):
    theory, got = paper
    refuted = [(ob, o) for ob, o in got.values() if o.status == "refuted" and ob.kind != "live_rule"]
    assert {ob.id for ob, _ in refuted} == {k for k, v in PAPER_VERDICTS.items() if v == "refuted" and not k.startswith("live_rule")}
    for ob, o in refuted:
        sem = TraceSemantics(theory, theory.task, o.counterexample.trace)
        assert sem.violations() == [], ob.id  # every assumption holds on it
        assert not sem.holds(ob.formula), ob.id  # and the obligation fails


def test_the_rules_2_and_3_counterexamples_keep_the_rule_active_forever(paper):
    theory, got = paper
    for j in (2, 3):
        _, o = got[f"regression:{TASK}#{j}"]
        trace = o.counterexample.trace
        steps = replay(theory, theory.task, trace)
        for step in steps[trace.loop_start:]:
            assert (print_term(step.firings[0].call), step.firings[0].rule) == (TASK, j)


def test_counterexamples_are_small(paper):
    # the solver's first model of the regression of rule 2 had two percept facts
    # where one is enough; the canonical one has one per step
    _, got = paper
    for ob, o in got.values():
        if o.status == "refuted" and o.counterexample is not None:
            assert [len(s.percepts) for s in o.counterexample.trace.states] == [1] * len(o.counterexample.trace.states), ob.id


def test_a_counterexample_does_not_depend_on_what_the_solver_was_asked_before(paper):
    theory, got = paper
    ob, shared = got[f"regression:{NEAR}#3"]  # discharged after 20 others in one workspace
    fresh = D.discharge_obligation(ob, D.Workspace(theory, theory.task))
    assert fresh.counterexample.trace == shared.counterexample.trace


def test_a_dead_rule_regresses_vacuously(tmp_path):
    _, got = discharge_all(write(tmp_path, "face.tr", ALL_PROVED))
    ob, o = got["regression:face()#2"]
    assert o.status == "proved" and o.vacuous
    assert o.theorem.formula == ob.formula and o.theorem.rule.startswith("vacuous")
    live = got["live_rule:face()#2"][1]
    assert live.status == "refuted" and "can never fire" in live.warning
    # a live rule is not vacuous: rules 3 and 4 regress by physics progress
    for j in (3, 4):
        o = got[f"regression:face()#{j}"][1]
        assert o.status == "proved" and not o.vacuous and o.method == "physics progress by (2)"
        assert {"(1)", "(2)", "(3)", "(4)", "(frame)"} <= set(o.labels)


def test_the_goal_by_the_papers_argument_for_not_active_1(tmp_path):
    _, got = discharge_all(write(tmp_path, "face.tr", ALL_PROVED), only={"goal"})
    ob, o = got["goal:face()"]
    assert o.status == "proved"
    assert o.theorem.formula == ob.formula and o.theorem.closed and not o.theorem.exists
    assert o.theorem.rule == "eventually (from progress)"
    assert {"(1)", "(2)", "(3)", "(4)", "(frame)"} <= set(o.labels)


def test_without_4_the_regression_of_rule_4_is_refuted(tmp_path):
    path = write(tmp_path, "no4.tr", without_assumption(paper_text(), "4"))
    theory, got = discharge_all(path, only={f"regression:{TASK}#4"})
    ob, o = got[f"regression:{TASK}#4"]
    assert o.status == "refuted"
    trace = o.counterexample.trace
    assert TraceSemantics(theory, theory.task, trace).violations() == []
    # spinning forever and never seeing a bottle: rule 4 active at every step of the loop
    for step in replay(theory, theory.task, trace)[trace.loop_start:]:
        assert step.firings[0].rule == 4 and step.percepts == ()


def test_an_unknown_regression_says_what_was_tried(tmp_path):
    path = write(tmp_path, "unknown4.tr", unknown_rule4_text())
    _, got = discharge_all(path, bound=4, only={f"regression:{TASK}#4"})
    _, o = got[f"regression:{TASK}#4"]
    assert o.status == "unknown" and o.theorem is None
    text = "\n".join(o.notes)
    assert o.notes[0].startswith("no counterexample up to bound 4 and no proof")
    assert "not vacuous: the rule is active on a consistent lasso" in text
    # the attempt said in the theory's terms, as verify says it (report/progress_notes.py)
    assert "tried physics assumption (4)" in text and "R = active(get_close_to(bottle), 4)" in text
    assert "gives A in ε′" not in text
    assert "bounded model checking: no counterexample up to bound 4" in text


def test_a_procedure_without_a_default_rule_is_incomplete(tmp_path):
    theory, got = discharge_all(write(tmp_path, "look.tr", NO_DEFAULT), only={"completeness"})
    ob, o = got["completeness:look()"]
    assert o.status == "refuted"
    assert o.notes[0] == "at step 1 no guard of look() is inferable from the belief store []"
    (step,) = replay(theory, theory.task, o.counterexample.trace)
    assert not step.complete and print_term(step.evaluation.stuck_call) == "look()"


def test_inconsistent_assumptions_name_a_minimal_conflicting_set(tmp_path):
    path = write(tmp_path, "inconsistent.tr", with_assumptions(paper_text(), *INCONSISTENT_LINES))
    _, got = discharge_all(path, only={"vacuity"})
    _, o = got["vacuity"]
    assert o.status == "refuted"
    assert list(o.labels) == INCONSISTENT_LABELS  # not (8), which conflicts with neither alone
    assert isinstance(o.theorem, Theorem) and o.theorem.formula.arg.value is False  # the kernel's G false


def test_a_prefix_of_two_states_can_be_the_conflict(tmp_path):
    _, got = discharge_all(write(tmp_path, "two.tr", TWO_STATE_CONFLICT), only={"vacuity"})
    _, o = got["vacuity"]
    assert o.status == "refuted" and o.method == "inconsistent assumptions (no consistent prefix of 2 states)"
    assert list(o.labels) == ["(a)", "(b)"]


def test_no_state_in_a_bounded_encoding_is_not_inconsistency(tmp_path):
    # three dist/1 facts are needed and the encoding has two slots: unknown, never refuted
    _, got = discharge_all(write(tmp_path, "slots.tr", THREE_NUM_FACTS), bound=2, only={"vacuity"})
    _, o = got["vacuity"]
    assert o.status == "unknown"
    assert "bounded encoding" in o.notes[0] and "2 fact slots" in o.notes[0]


def test_the_soundness_check_refuses_a_proof_the_kernel_did_not_make(paper, monkeypatch):
    theory, got = paper
    ob, _ = got[f"live_rule:{TASK}#4"]
    ws = D.Workspace(theory, theory.task)
    monkeypatch.setattr(D, "_live_rule", lambda ob, ws: D.Outcome("proved", "forged"))
    with pytest.raises(SoundnessError, match="without a kernel theorem"):
        D.discharge_obligation(ob, ws)
    other = got[f"regression:{TASK}#4"][1].theorem  # a theorem, but of another formula
    monkeypatch.setattr(D, "_live_rule", lambda ob, ws: D.Outcome("proved", "borrowed", theorem=other))
    with pytest.raises(SoundnessError, match="not the obligation's formula"):
        D.discharge_obligation(ob, ws)


def test_progress_of_the_turning_rule_is_proved_and_setbacks_refute_the_others():
    from tr_proofs.logic.theory import load_theory
    from tr_proofs.obligations.discharge import Workspace, discharge_obligation
    from tr_proofs.obligations.generate import obligations

    from conftest import THEORIES

    theory = load_theory(str(THEORIES / "bottle_robot.tr"))
    ws = Workspace(theory, theory.task, bound=6)
    obs = {ob.id: ob for ob in obligations(theory, theory.task, progress=True)}
    turning = discharge_obligation(obs["progress:get_close_to(bottle)#4"], ws)
    assert turning.status == "proved" and "stronger antecedent" in turning.method
    assert {"(1)", "(2)", "(4)", "(5)", "(7)"} <= set(turning.labels)
    near = discharge_obligation(obs["progress:get_close_to(bottle)#2"], ws)
    assert near.status == "refuted"
