"""The instance rule (kernel/modular.py): a modular theorem and a proved
contract of the callee give a closed regression theorem of one call, naming
the contract's assumptions and (Action); the contract must be the one for
the call the rule makes, of the same kernel theory and program."""

import pytest

from tr_proofs.diagnostics import RuleError
from tr_proofs.kernel.liveness import fair_cycle_freedom
from tr_proofs.kernel.modular import callee_goal_regression, instance_regression
from tr_proofs.kernel.theorem import Theorem
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang.printer import print_formula
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula, parse_term

# p(B) calls q(B), which works on block 1 until the world says it is done
TOY = """
def block ::= (1 .. 2)
tel_percept done(block)
tel_action work(block)

tel p(block)
p(B) {
    done(B) ~> ()
    true ~> q(B)
}
tel q(block)
q(B) {
    done(B) ~> ()
    true ~> work(B)
}

env d1 : bool, busy : bool
actuated busy

assume (sd) sensor: d1 = true |- bel done(1)
assume (snd) sensor: d1 = false |- not bel done(1)
assume (sd2) sensor: true |- not bel done(2)
assume (aw) action: do work(1) |- busy = true
assume (anw) action: not do work(1) |- busy = false
assume (keep) system: G(busy' = true => X busy = true)
assume (stay) system: G(d1' = true => X d1 = true)
assume (work) physics: G((busy = true W d1 = true) => F d1 = true)

task p(1)
"""


@pytest.fixture(scope="module")
def toy(tmp_path_factory):
    path = tmp_path_factory.mktemp("toy") / "toy.tr"
    path.write_text(TOY)
    theory = load_theory(str(path))
    contracts = [resolve_property(theory, parse_formula(f"G((do q({b}) W bel done({b})) => F bel done({b}))", "test"))
                 for b in (1, 2)]
    kt = KernelTheory.load(theory, formulas=contracts)
    proved = [fair_cycle_freedom(kt, f) for f in contracts]
    assert all(isinstance(c, Theorem) for c in proved), proved
    return theory, kt, proved, callee_goal_regression(theory, "p", 2, 0)


def test_the_contract_of_the_callee_gives_the_regression_of_the_call(toy):
    theory, kt, (h1, _h2), mt = toy
    th = instance_regression(mt, kt, parse_term("p(1)"), h1)
    assert print_formula(th.formula) == "G(active(p(1), 2) => F not active(p(1), 2))"
    assert th.premises == (h1,)
    assert "(Action)" in th.labels and set(h1.labels) <= set(th.labels) and "(work)" in th.labels


def test_the_contract_of_another_call_is_refused(toy):
    # H(q(2)) is proved too (q(2) is never called), but rule 2 of p(1) calls q(1)
    theory, kt, (_h1, h2), mt = toy
    with pytest.raises(RuleError, match="the contract states"):
        instance_regression(mt, kt, parse_term("p(1)"), h2)


def test_a_call_outside_the_theorem_or_another_theory_is_refused(toy, tmp_path):
    theory, kt, (h1, _h2), mt = toy
    with pytest.raises(RuleError, match="outside the type"):
        instance_regression(mt, kt, parse_term("p(3)"), h1)
    other = KernelTheory.load(theory)
    with pytest.raises(RuleError, match="closed theorem about every trace of this kernel theory"):
        instance_regression(mt, other, parse_term("p(1)"), h1)
    (tmp_path / "t.tr").write_text(TOY.replace("true ~> q(B)", "true ~> q(B)\n    true ~> q(B)"))
    changed = callee_goal_regression(load_theory(str(tmp_path / "t.tr")), "p", 2, 0)
    with pytest.raises(RuleError, match="another program"):
        instance_regression(changed, kt, parse_term("p(1)"), h1)
