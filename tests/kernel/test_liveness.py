"""Kernel rule fair-cycle freedom (kernel/liveness.py): it proves what holds on
every fair lasso, names the assumptions it used, and refuses a claim that
some consistent fair lasso violates, even when Spacer's invariant is replaced
by a forged one."""

from __future__ import annotations

import z3

from tr_proofs.kernel.liveness import fair_cycle_freedom, reduction
from tr_proofs.kernel.rules import Failure
from tr_proofs.kernel.theorem import Theorem
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.syntax.parser import parse_formula, parse_theory_text

BASE = """
percept p0(), p1()
durative a0(), a1()
tel main()
main() {
    p0() ~> a0()
    p1() ~> a1()
    true ~> ()
}
env e0 : bool, e1 : bool
actuated e1
assume (s0) sensor: e0 |- bel p0()
assume (s1) sensor: not e0 |- not bel p0()
"""

# the world alternates e0 from one state to the next (a loop of two states)
ALTERNATING = BASE + """
assume (y0) system: G(e0' => X not e0)
assume (y1) system: G(not e0' => X e0)
task main()
"""


def kernel(text: str, prop: str):
    theory = theory_from_modules("<test>", [parse_theory_text(text, "<test>")])
    f = resolve_property(theory, parse_formula(prop, "<property>"))
    return KernelTheory.load(theory, formulas=[f]), f


def assert_proved(text: str, prop: str) -> Theorem:
    kt, f = kernel(text, prop)
    thm = fair_cycle_freedom(kt, f)
    assert isinstance(thm, Theorem), thm.reason
    assert thm.formula == f
    return thm


def assert_not_proved(text: str, prop: str, invariant=None) -> Failure:
    kt, f = kernel(text, prop)
    r = fair_cycle_freedom(kt, f, invariant=invariant)
    assert isinstance(r, Failure), f"{prop} was proved by {r.rule}"
    return r


def test_physics_fairness_proves_a_recurrence_and_is_named():
    text = BASE + "assume (h0) physics: G F e0\ntask main()\n"
    thm = assert_proved(text, "G F do a0()")
    assert "(h0)" in thm.labels and "(s0)" in thm.labels


def test_without_the_fairness_the_recurrence_is_refused():
    # a fair lasso with e0 false forever (so p0 never) violates it
    r = assert_not_proved(BASE + "task main()\n", "G F do a0()")
    assert "reachable" in r.reason


def test_a_weak_until_physics_assumption_gives_progress():
    text = BASE + "assume (h0) physics: G((not e0 W e0) => F e0)\ntask main()\n"
    thm = assert_proved(text, "G(active(main(), 3) => F active(main(), 1))")
    assert "(h0)" in thm.labels


def test_a_lasso_of_two_states_refutes_a_true_looking_persistence():
    # F G e0 looks like it could hold (e0 comes back at every other state),
    # but the only consistent traces alternate: the rule must refuse it
    assert_not_proved(ALTERNATING, "F G do a0()")
    assert_not_proved(ALTERNATING, "G(do a0() => X do a0())")
    assert_proved(ALTERNATING, "G(do a0() => X not do a0())")
    assert_proved(ALTERNATING, "G F do a0()")


def test_a_forged_invariant_is_checked_not_trusted():
    # True excludes no fair lasso; False does not hold at the start
    assert "excludes a fair lasso" in assert_not_proved(BASE + "task main()\n", "G F do a0()", invariant=z3.BoolVal(True)).reason
    assert "first state" in assert_not_proved(BASE + "task main()\n", "G F do a0()", invariant=z3.BoolVal(False)).reason


def test_an_invariant_that_is_not_kept_by_a_step_is_refused():
    kt, f = kernel(BASE + "task main()\n", "G F do a0()")
    red = reduction(kt, f)
    saved = next(v for v in red.current if str(v) == "l2s saved@1")
    # "never saved" holds at the start and excludes Bad, but a step may save
    r = fair_cycle_freedom(kt, f, invariant=z3.Not(saved))
    assert isinstance(r, Failure) and "kept by every step" in r.reason


def test_inconsistent_assumptions_only_visible_on_infinite_traces():
    # every prefix is fine, but no infinite trace meets G(true => F false)
    thm = assert_proved(BASE + "assume (y9) system: G(true => F false)\ntask main()\n", "G false")
    assert "(y9)" in thm.labels


def test_an_infinite_state_space_is_refused_with_the_reason():
    # the world carries speed from one state to the next: a step reads it
    text = (BASE.replace("env e0 : bool, e1 : bool", "env e0 : bool, e1 : bool, speed : num")
            + "assume (y5) system: forall V. G(speed' = V => X speed = V)\ntask main()\n")
    r = assert_not_proved(text, "G F true")
    assert "finite state space" in r.reason


def test_a_number_no_step_reads_is_left_out_of_the_state():
    # speed is sensed afresh in every state and nothing links two states'
    # values: leaving it out of the vector only admits more runs
    text = BASE.replace("env e0 : bool, e1 : bool", "env e0 : bool, e1 : bool, speed : num") + "task main()\n"
    kt, f = kernel(text, "G F true")
    red = reduction(kt, f)
    assert {"speed'@ei", "speed@ei"} <= set(red.local) and not any("speed" in str(v) for v in red.current)
    assert_proved(text, "G F true")
