"""The encoding makes each assertion, window and state formula at real states
once (``TheoryEncoding._memoised``): every search and kernel query of an
obligations run asks for the same ones.  The memo must tell formulas and
states apart (a constraint of one formula served for another would prove a
false claim), and must not hide a run-time error from a caller recording
them."""

from __future__ import annotations

import dataclasses

from catalogue import write
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula
from tr_proofs.verify import verify_property

THEORY = """def lvl ::= low | high
percept p(lvl)
durative go(num)

tel f()
f() {
  p(high) ~> go(1)
  true ~> go(0)
}

env speed : num
actuated speed
init speed = 0
assume (1) action: forall S. do go(S) |- speed = S
assume (2) system: forall K. G(speed' = K => X(speed = K))
task f()
"""


def _theory(tmp_path):
    return load_theory(str(write(tmp_path, "memo.tr", THEORY)))


def _verify(theory, kt, text, bound=3):
    prop = resolve_property(theory, parse_formula(text))
    return verify_property(theory, prop, task=theory.task, bound=bound, kernel=kt, progress=False, vacuity=False)


def test_the_memo_tells_formulas_at_the_same_state_apart(tmp_path):
    # init (speed = 0) and the property are both state formulas at state 0: a
    # memo keyed by the state alone would give the property init's constraint,
    # and "speed = 1" would be proved from init
    theory = _theory(tmp_path)
    kt = KernelTheory.load(theory)
    assert _verify(theory, kt, "speed = 0").status == "proved"
    assert _verify(theory, kt, "speed = 1").status == "refuted"
    assert _verify(theory, kt, "speed = 0").status == "proved"


def test_the_memo_tells_states_apart(tmp_path):
    # the speed at state i + 1 is what the action of state i set, by (1) and
    # (2): with state 0's constraints served for state 1, the step would not close
    theory = _theory(tmp_path)
    kt = KernelTheory.load(theory)
    r = _verify(theory, kt, "G(not bel p(high) => X(speed = 0))")
    assert r.status == "proved", r.notes
    assert "(1)" in r.labels and "(2)" in r.labels
    assert _verify(theory, kt, "G(X(speed = 0))").status == "refuted"


def test_the_memo_serves_the_same_constraint_and_keeps_states_apart(tmp_path):
    theory = _theory(tmp_path)
    enc = KernelTheory.load(theory).encoding()
    action = theory.assumption("(1)")
    first = enc.assertion_constraint(action, 0)
    assert enc.assertion_constraint(action, 0) is first
    later = enc.assertion_constraint(action, 1)
    assert "@e1" in later.sexpr() and "@e0" not in later.sexpr()


def test_a_recording_caller_sees_the_raise_sites_of_a_memoised_formula(tmp_path):
    # `not p(X)` with X unbound stops the runtime; as a guard (bel ... in a
    # completeness obligation) the evaluator records the site.  Asked again
    # while recording, the memo must not hand back the constraint and hide it.
    theory = _theory(tmp_path)
    enc = KernelTheory.load(theory).encoding()
    bel = resolve_property(theory, parse_formula("bel (not p(X))"))
    assert isinstance(bel, L.Bel)
    guard = dataclasses.replace(bel, guard=True)
    enc.state_formula(guard, 0, {})
    with enc.evaluator.recording_raises() as recorded:
        enc.state_formula(guard, 0, {})
    assert [r.what for r in recorded] == ["negation as failure on an unbound variable"]
