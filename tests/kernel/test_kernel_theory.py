"""The kernel owns its inputs: a KernelTheory pairs a theory and task with the
context and the encoding the kernel builds from them, and no rule can be given
the context of one theory and the encoding (or the assumptions) of another.

The attack of issue 10: the paper's theory, and a copy that adds
``assume (bad) system: G(bot_in_front)``.  Whatever is taken from the copy must
not give a theorem of ``G bot_in_front`` about the paper's theory, which
``verify`` refutes.
"""

from __future__ import annotations

import pytest

from tr_proofs.diagnostics import RuleError, SoundnessError
from tr_proofs.kernel import proof_rules as K
from tr_proofs.kernel import rules as R
from tr_proofs.kernel.sequent import Fact, Pos, Sequent
from tr_proofs.kernel.theorem import _KERNEL, Theorem
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula
from tr_proofs.verify import verify_property

from conftest import THEORIES

BAD = "assume (bad) system: G(bot_in_front)\n"


@pytest.fixture(scope="module")
def paper_and_copy(tmp_path_factory):
    source = (THEORIES / "bottle_robot.tr").read_text(encoding="utf-8")
    copy = tmp_path_factory.mktemp("copy") / "bottle_robot_bad.tr"
    copy.write_text(source.replace("task get_close_to(bottle)", BAD + "task get_close_to(bottle)"), encoding="utf-8")
    paper = KernelTheory.load(load_theory(str(THEORIES / "bottle_robot.tr")))
    bad = KernelTheory.load(load_theory(str(copy)))
    return paper, bad


def always_in_front(kt) -> L.Formula:
    return resolve_property(kt.theory, parse_formula("G bot_in_front"))


def test_the_copy_has_the_theorem_and_the_paper_theory_does_not(paper_and_copy):
    paper, bad = paper_and_copy
    claim = always_in_front(bad)
    th = K.assumption(bad, Sequent.closed(claim), "(bad)")
    assert isinstance(th, Theorem) and th.formula == claim and th.context == bad.context
    assert not isinstance(R.state_validity(paper, claim.arg), Theorem)
    with pytest.raises(RuleError, match="no assumption"):
        K.assumption(paper, Sequent.closed(always_in_front(paper)), "(bad)")
    assert verify_property(paper.theory, always_in_front(paper), bound=3).status == "refuted"


def test_a_rule_given_a_bare_context_and_another_theorys_encoding_raises(paper_and_copy):
    paper, bad = paper_and_copy
    body = always_in_front(bad).arg
    # the calls of the kernel before: (context, encoding, ...) and (context, target, theory, label)
    with pytest.raises(SoundnessError, match="KernelTheory"):
        R.state_validity(paper.context, bad.encoding(), body)
    with pytest.raises(SoundnessError, match="KernelTheory"):
        R.k_induction(paper.context, bad.encoding(), always_in_front(bad), 1)
    with pytest.raises(SoundnessError, match="KernelTheory"):
        K.assumption(paper.context, Sequent.closed(always_in_front(paper)), "(bad)")
    with pytest.raises(SoundnessError, match="KernelTheory"):
        K.local(bad.encoding(), Sequent((), (), Fact(body, Pos.zero())), ["(bad)"])
    with pytest.raises(SoundnessError, match="KernelTheory"):
        Theorem(_KERNEL, paper.context, always_in_front(paper), rule="forged")


def test_a_kernel_theory_cannot_be_assembled_or_changed_by_a_caller(paper_and_copy):
    paper, bad = paper_and_copy
    with pytest.raises(SoundnessError):
        KernelTheory(object(), paper.theory, paper.task, ())
    with pytest.raises(SoundnessError):
        paper.context = bad.context
    with pytest.raises(SoundnessError):
        paper.theory = bad.theory
    assert paper.context != bad.context  # the fingerprint covers the source text


def test_a_premise_from_another_kernel_theory_raises(paper_and_copy):
    paper, bad = paper_and_copy
    claim = always_in_front(bad)
    from_copy = K.assumption(bad, Sequent.closed(claim), "(bad)")
    # G(true => bot_in_front) in the copy, then a stronger antecedent in the paper's theory
    imp = K.sorry(bad, Sequent.closed(L.Always(L.Implies(L.BoolConst(True), claim.arg))))
    with pytest.raises(SoundnessError, match="another theory"):
        R.weaken_antecedent(paper, imp, L.BoolConst(True))
    # a two-premise rule mixing the kernel theories
    target = Sequent.closed(claim)
    mine = K.sorry(paper, Sequent.closed(L.Implies(claim, claim)))
    with pytest.raises(SoundnessError, match="another theory"):
        K.modus_ponens(target, mine, from_copy)
    # the same theory loaded twice is two kernel theories: their theorems do not mix either
    again = KernelTheory.load(paper.theory)
    with pytest.raises(SoundnessError, match="another theory"):
        K.modus_ponens(target, K.sorry(again, Sequent.closed(L.Implies(claim, claim))), K.sorry(paper, target))
