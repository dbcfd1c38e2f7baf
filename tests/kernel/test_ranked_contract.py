"""The ranked-contract rule (kernel/ranking.py): a callee's contract from
progress theorems about its modes, a cover query and a rank query.

The toy procedure q(1) does wa() while the percept flag() holds and wb()
otherwise; wa() clears the flag, wb() either sets it (CYCLE: the world
lets q alternate for ever) or achieves the goal done(1) (ONCE: the flag,
once cleared, stays clear)."""

import pytest

from tr_proofs.diagnostics import RuleError, SoundnessError
from tr_proofs.kernel.ranking import ranked_contract, ranked_progress
from tr_proofs.kernel.rules import physics_progress, state_validity
from tr_proofs.kernel.theorem import Theorem
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.lang.printer import print_formula
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula, parse_term
from tr_proofs.verify import verify_property

TOY = """
def block ::= (1 .. 1)
tel_percept done(block), flag()
tel_action wa(), wb()

tel p(block)
p(B) {
    done(B) ~> ()
    true ~> q(B)
}
tel q(block)
q(B) {
    done(B) ~> ()
    flag() ~> wa()
    true ~> wb()
}

env f : bool, d1 : bool, a : bool, b : bool
actuated a, b

assume (sf) sensor: f = true |- bel flag()
assume (snf) sensor: f = false |- not bel flag()
assume (sd) sensor: d1 = true |- bel done(1)
assume (snd) sensor: d1 = false |- not bel done(1)
assume (aa) action: do wa() |- a = true
assume (ana) action: not do wa() |- a = false
assume (ab) action: do wb() |- b = true
assume (anb) action: not do wb() |- b = false
assume (keep_a) system: G(a' = true => X a = true)
assume (keep_b) system: G(b' = true => X b = true)
assume (pa) physics: G((a = true W f = false) => F f = false)
"""

CYCLE = TOY + """
assume (pb) physics: G((b = true W f = true) => F f = true)
task p(1)
"""

ONCE = TOY + """
assume (once) system: G(f' = false => X f = false)
assume (pb) physics: G((b = true W d1 = true) => F d1 = true)
task p(1)
"""

CONTRACT = "G((do q(1) W bel done(1)) => F bel done(1))"


def _kernel(tmp_path, text, name):
    path = tmp_path / f"{name}.tr"
    path.write_text(text)
    theory = load_theory(str(path))
    return theory, KernelTheory.load(theory)


def _modes(kt):
    wa = physics_progress(kt, "pa", L.Do(parse_term("wa()")))
    wb = physics_progress(kt, "pb", L.Do(parse_term("wb()")))
    assert isinstance(wa, Theorem) and isinstance(wb, Theorem), (wa, wb)
    return wa, wb


def test_a_contract_whose_modes_only_go_down_is_proved(tmp_path):
    theory, kt = _kernel(tmp_path, ONCE, "once")
    wa, wb = _modes(kt)
    th = ranked_contract(kt, parse_term("q(1)"), [wb, wa])
    assert isinstance(th, Theorem), th
    assert th.formula == resolve_property(theory, parse_formula(CONTRACT, "test"))
    assert th.premises == (wb, wa)
    assert {"(once)", "(pa)", "(pb)"} <= set(th.labels)


def test_the_order_of_the_modes_is_checked(tmp_path):
    # wa -> wb happens (wa clears the flag): with wa ranked below wb the rank goes up
    theory, kt = _kernel(tmp_path, ONCE, "once")
    wa, wb = _modes(kt)
    r = ranked_contract(kt, parse_term("q(1)"), [wa, wb])
    assert not isinstance(r, Theorem) and "(rank)" in r.reason and r.countermodel


def test_modes_that_cycle_for_ever_give_no_contract_and_the_rank_premise_is_what_stops_it(tmp_path):
    theory, kt = _kernel(tmp_path, CYCLE, "cycle")
    wa, wb = _modes(kt)   # each mode ends: the progress premises hold
    for order in ([wa, wb], [wb, wa]):
        r = ranked_contract(kt, parse_term("q(1)"), order)
        # the cover query passed; the rank query is the one that fails
        assert not isinstance(r, Theorem) and "(rank)" in r.reason and r.countermodel, r
    # and the contract is false: without (rank) the rule would prove a false claim
    prop = resolve_property(theory, parse_formula(CONTRACT, "test"))
    result = verify_property(theory, prop, bound=4, progress=False, vacuity=False)
    assert result.status == "refuted" and result.counterexample is not None


def test_a_mode_that_is_not_covered_is_refused(tmp_path):
    theory, kt = _kernel(tmp_path, ONCE, "once")
    wa, wb = _modes(kt)
    r = ranked_contract(kt, parse_term("q(1)"), [wb])
    assert not isinstance(r, Theorem) and "(cover)" in r.reason and r.countermodel


def test_premises_of_the_wrong_shape_or_theory_are_refused(tmp_path):
    theory, kt = _kernel(tmp_path, ONCE, "once")
    wa, wb = _modes(kt)
    _other_theory, other = _kernel(tmp_path, ONCE, "other")
    wa2, _ = _modes(other)
    with pytest.raises(SoundnessError):
        ranked_contract(kt, parse_term("q(1)"), [wb, wa2])
    with pytest.raises(RuleError):
        ranked_contract(kt, parse_term("q(1)"), [])
    with pytest.raises(RuleError):
        ranked_contract(kt, parse_term("wa()"), [wb, wa])
    with pytest.raises(RuleError):
        ranked_contract(kt, parse_term("q(1)"), [wb, wa], [parse_formula("F bel flag()", "test")])


def test_a_theorem_that_is_not_a_progress_theorem_is_no_mode(tmp_path):
    theory, kt = _kernel(tmp_path, ONCE, "once")
    wa, wb = _modes(kt)
    never_both = state_validity(kt, resolve_property(theory, parse_formula("not (do wa() & do wb())", "test")))
    assert isinstance(never_both, Theorem)
    with pytest.raises(RuleError, match="is not G"):
        ranked_contract(kt, parse_term("q(1)"), [wb, never_both])


def test_ranked_progress_over_a_region(tmp_path):
    # R = not bel done(1): the task p(1) keeps q(1) running, whose modes only go down (ONCE)
    theory, kt = _kernel(tmp_path, ONCE, "once")
    wa, wb = _modes(kt)
    region = resolve_property(theory, parse_formula("not bel done(1)", "test"))
    th = ranked_progress(kt, region, [wb, wa])
    assert isinstance(th, Theorem), th
    assert print_formula(th.formula) == "G(not bel done(1) => F bel done(1))"
    assert not isinstance(ranked_progress(kt, region, [wa, wb]), Theorem)
    # and where they alternate for ever, the same region does not end (CYCLE)
    theory2, kt2 = _kernel(tmp_path, CYCLE, "cycle")
    wa2, wb2 = _modes(kt2)
    region2 = resolve_property(theory2, parse_formula("not bel done(1)", "test"))
    r = ranked_progress(kt2, region2, [wb2, wa2])
    assert not isinstance(r, Theorem) and "(rank)" in r.reason
    with pytest.raises(RuleError):
        ranked_progress(kt, parse_formula("F bel flag()", "test"), [wb, wa])
