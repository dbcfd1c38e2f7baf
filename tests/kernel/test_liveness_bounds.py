"""Kernel rule fair-cycle freedom over Int state (kernel/liveness.py): an Int
of the state vector counts as finite only with a bound that every state
implies, proved by the kernel and named among the assumptions used; a
counter that grows for ever, which never comes back to a state and so has no
lasso, must not "prove" an eventuality that no trace meets."""

from __future__ import annotations

from tr_proofs.kernel.liveness import fair_cycle_freedom, reduction
from tr_proofs.kernel.rules import Failure
from tr_proofs.kernel.theorem import Theorem
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.syntax.parser import parse_formula, parse_theory_text

PROGRAM = """
percept p0()
durative a0()
tel main()
main() {
    p0() ~> ()
    true ~> a0()
}
env n : int, e0 : bool
assume (s0) sensor: e0 |- bel p0()
assume (s1) sensor: not e0 |- not bel p0()
assume (h0) physics: G F e0
"""

# n counts the states: 0 at the start, one more at each next state
COUNTER = PROGRAM + """
init n = 0
assume (y0) system: forall K. G(n' = K => X n = K + 1)
task main()
"""

# n steps round 0, 1, 2 and back (where a state can be is said)
WRAPPING = PROGRAM + """
init n = 0
assume (y0) system: forall K. G(n' = K & K < 2 => X n = K + 1)
assume (y1) system: G(n' = 2 => X n = 0)
assume (y2) system: G(n = 0 | n = 1 | n = 2)
task main()
"""


def kernel(text: str, prop: str):
    theory = theory_from_modules("<test>", [parse_theory_text(text, "<test>")])
    f = resolve_property(theory, parse_formula(prop, "<property>"))
    return KernelTheory.load(theory, formulas=[f]), f


def test_a_counter_that_grows_for_ever_proves_no_false_eventuality():
    # every trace has n = 0, 1, 2, ...: "n is negative some time" is false,
    # and its negation's fair product has no lasso at all (no state comes back);
    # only the bound premise keeps the rule from taking that as a proof
    kt, f = kernel(COUNTER, "F n < 0")
    r = fair_cycle_freedom(kt, f)
    assert isinstance(r, Failure), f"F n < 0 was proved by {r.rule}"
    assert "finite state space" in r.reason and "n@e1" in r.reason


def test_the_counter_is_in_the_state_vector_as_an_int():
    kt, f = kernel(COUNTER, "F n < 0")
    red = reduction(kt, f)
    assert not red.infinite
    assert sorted(str(red.current[k]) for k in red.integers) == ["n'@e1", "n@e1"]


def test_a_bounded_int_is_finite_and_its_bound_is_named():
    thm = fair_cycle_freedom(*kernel(WRAPPING, "G F n = 2"))
    assert isinstance(thm, Theorem), thm.reason
    # the bound on n comes from (y2): the theorem rests on it
    assert "(y2)" in thm.labels and "(y0)" in thm.labels


def test_without_the_bound_the_wrapping_counter_is_refused():
    text = WRAPPING.replace("assume (y2) system: G(n = 0 | n = 1 | n = 2)\n", "")
    r = fair_cycle_freedom(*kernel(text, "G F n = 2"))
    assert isinstance(r, Failure) and "finite state space" in r.reason
