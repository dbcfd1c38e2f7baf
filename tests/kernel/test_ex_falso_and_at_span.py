"""The kernel rules *ex falso* and *at span*, which the proof checker reaches
(``ex falso`` closes any goal from a step that proved ``false``; every step's
theorem is recorded at its script span), each applied where it applies and
where it does not.

    Γ ⊢ false@p   ⟹   Γ ⊢ f                                      ex falso
    Γ ⊢ f   ⟹   Γ ⊢ f, recorded at a span                        at span
"""

from __future__ import annotations

import pytest

from tr_proofs.diagnostics import RuleError, Source, Span
from tr_proofs.kernel import proof_rules as K
from tr_proofs.kernel.sequent import STATE, Fact, Index, Pos, Sequent
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import load_theory

from conftest import THEORIES

FALSE = L.BoolConst(False)


@pytest.fixture(scope="module")
def kt():
    return KernelTheory.load(load_theory(str(THEORIES / "bottle_robot.tr")))


def at(index):
    return Pos(STATE, index, 0)


def _with_false_hypothesis():
    """i; h: false@i — and a theorem of false@i from that hypothesis (not a sorry)."""
    return Sequent((Index("i"),), (), Fact(FALSE, at("i"))).with_hyp("h", Fact(FALSE, at("i")))


def test_ex_falso_concludes_any_goal_from_false(kt):
    seq = _with_false_hypothesis()
    false = K.hypothesis(kt, seq, "h")
    goal = seq.with_goal(Fact(L.Always(L.Prop("bot_in_front")), at("i")))
    th = K.ex_falso(goal, false)
    assert th.sequent == goal and th.rule == "ex falso" and th.premises == (false,)
    assert th.origin is kt and not th.admitted and not th.closed  # it still rests on h


def test_ex_falso_needs_a_premise_of_false(kt):
    seq = _with_false_hypothesis()
    true = K.sorry(kt, seq.with_goal(Fact(L.BoolConst(True), at("i"))))
    with pytest.raises(RuleError) as exc:
        K.ex_falso(seq.with_goal(Fact(L.Prop("bot_in_front"), at("i"))), true)
    assert exc.value.rule == "ex falso" and "not false" in str(exc.value)


def test_ex_falso_needs_the_premises_context_in_the_conclusion(kt):
    false = K.hypothesis(kt, _with_false_hypothesis(), "h")
    without_h = Sequent((Index("i"),), (), Fact(L.Prop("bot_in_front"), at("i")))
    with pytest.raises(RuleError, match="hypotheses or indices the conclusion lacks"):
        K.ex_falso(without_h, false)
    with pytest.raises(RuleError, match="not a theorem"):
        K.ex_falso(without_h, Fact(FALSE, at("i")))


def test_at_span_records_the_span_and_changes_nothing_else(kt):
    seq = _with_false_hypothesis()
    th = K.ex_falso(seq.with_goal(Fact(L.Prop("bot_in_front"), at("i"))), K.hypothesis(kt, seq, "h"))
    span = Span(Source("proof.trp", "theorem t: G bot_in_front\n"), 1, 1, 1, 8)
    moved = K.at_span(th, span)
    assert moved is not th and moved.span == span and th.span is None
    for slot in ("origin", "sequent", "rule", "premises", "labels", "checks", "exists", "admitted", "note"):
        assert getattr(moved, slot) == getattr(th, slot), slot


def test_at_span_needs_a_theorem(kt):
    with pytest.raises(RuleError) as exc:
        K.at_span(Fact(FALSE, at(None)), None)
    assert exc.value.rule == "at span"
