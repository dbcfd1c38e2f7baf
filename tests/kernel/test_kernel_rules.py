"""The kernel's rules: each proves what it should and refuses a misuse.

Theorems come only from the kernel; a rule applied to the wrong premises
raises RuleError, naming the rule, and a forged or changed theorem, or premises
of two kernel theories, SoundnessError (never an assert, so this holds under
python -O too).
"""

from __future__ import annotations

import pytest
import z3

from tr_proofs.diagnostics import RuleError, SoundnessError
from tr_proofs.kernel import proof_rules as K
from tr_proofs.kernel import rules as R
from tr_proofs.kernel.oracle import SolverQuery, SolverSettings, discharge
from tr_proofs.kernel.sequent import ENV, STATE, Fact, Index, OrFact, Pos, Sequent, geq
from tr_proofs.kernel.theorem import Theorem
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.lang import formula as L
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula

from conftest import THEORIES


@pytest.fixture(scope="module")
def paper():
    theory = load_theory(str(THEORIES / "bottle_robot.tr"))
    ctx = KernelTheory.load(theory)
    return theory, ctx.encoding(), ctx


def f(theory, text):
    return resolve_property(theory, parse_formula(text))


def at(index, offset=0):
    return Pos(STATE, index, offset)


def env(index, offset=0, post=False):
    return Pos(ENV, index, offset, 1 if post else 0)


# ------------------------------------------------------------ the theorem type


def test_only_the_kernel_makes_theorems(paper):
    theory, enc, ctx = paper
    with pytest.raises(SoundnessError):
        Theorem(object(), ctx, L.BoolConst(True), rule="forged")


def test_theorems_are_immutable(paper):
    theory, enc, ctx = paper
    th = K.sorry(ctx, Sequent.closed(L.BoolConst(True)))
    with pytest.raises(SoundnessError):
        th.rule = "something else"


def test_premises_about_different_theories_do_not_mix(paper):
    theory, enc, ctx = paper
    other = KernelTheory.load(theory)  # loaded apart: another kernel theory
    a, b = L.Prop("p"), L.Prop("q")
    seq = Sequent((), (), Fact(b, at(None)))
    imp = K.sorry(ctx, seq.with_goal(Fact(L.Implies(a, b), at(None))))
    arg = K.sorry(other, seq.with_goal(Fact(a, at(None))))
    with pytest.raises(SoundnessError, match="another theory"):
        K.modus_ponens(seq, imp, arg)
    # a rule with one premise concludes about the premise's theory, never another
    g = K.sorry(other, Sequent.closed(L.Always(L.BoolConst(True))))
    th = K.g_elim(Sequent((Index("i"),), (), Fact(L.BoolConst(True), at("i"))), g)
    assert th.origin is other and th.admitted  # and it rests on a sorry, and says so


# ------------------------------------------------------------------ ordering


def test_positions_are_ordered_through_index_bounds():
    seq = Sequent((Index("i"), Index("j", at("i")), Index("k", at("j", 1))), (), Fact(L.BoolConst(True), at(None)))
    assert geq(seq, at("k"), at("i", 1))
    assert not geq(seq, at("i"), at("j"))
    assert geq(seq, env("j", post=True), env("i"))
    assert geq(seq, env("k"), env("i", 1))
    assert not geq(seq, env("i"), env("i", post=True))
    assert not geq(seq, at("i"), env("i"))  # another sequence


# ------------------------------------------------------------- local steps


def test_a_local_step_proves_with_the_cited_labels_only(paper):
    theory, enc, ctx = paper
    turning = Fact(f(theory, "active(get_close_to(bottle), 4)"), at("i"))
    acting = Fact(f(theory, "do turn(right, 0.5) & not (exists S. do move(S))"), at("i"))
    seq = Sequent((Index("i"),), (("turning", turning),), acting)
    step = K.local(ctx, seq, ["(Action)"])
    assert step.theorem is not None and step.theorem.labels == ("(Action)",) and step.hyps_used == ["turning"]
    step = K.local(ctx, seq, ["(1)"])  # without the Action formula it does not follow
    assert step.theorem is None and step.verdict.status == "sat"


def test_a_local_step_refuses_a_label_the_theory_lacks(paper):
    theory, enc, ctx = paper
    seq = Sequent((Index("i"),), (), Fact(L.BoolConst(True), at("i")))
    with pytest.raises(RuleError, match="no assumption"):
        K.local(ctx, seq, ["(9)"])


def test_a_local_step_refuses_a_temporal_goal_and_a_physics_label(paper):
    theory, enc, ctx = paper
    seq = Sequent((Index("i"),), (), Fact(f(theory, "F bot_in_front"), env("i")))
    with pytest.raises(RuleError):
        K.local(ctx, seq, ["(5)"])
    seq = Sequent((Index("i"),), (), Fact(f(theory, "bot_in_front"), env("i")))
    with pytest.raises(RuleError, match="physics"):
        K.local(ctx, seq, ["(4)"])


def test_a_local_window_step_uses_the_system_assumption(paper):
    theory, enc, ctx = paper
    spin = f(theory, "rot_spd = 0.5 & fwd_spd = 0")
    seq = Sequent((Index("j"),), (("before", Fact(spin, env("j", post=True))),), Fact(spin, env("j", 1)))
    th = K.local(ctx, seq, ["(7)"]).theorem
    assert th is not None and th.labels == ("(7)",)
    th = K.local(ctx, seq, ["(frame)"]).theorem  # the frame does not carry actuated variables
    assert th is None


# ------------------------------------------------------------------ G and F


def test_g_elimination_needs_a_later_position(paper):
    theory, enc, ctx = paper
    phi = f(theory, "bot_in_front")
    g = Fact(L.Always(phi), env("i"))
    seq = Sequent((Index("i"), Index("j", at("i"))), (("g", g),), Fact(phi, env("j", post=True)))
    hyp = K.hypothesis(ctx, seq.with_goal(g), "g")
    assert K.g_elim(seq, hyp).sequent.goal == Fact(phi, env("j", post=True))
    earlier = Sequent(seq.indices, seq.hyps, Fact(phi, env(None)))
    with pytest.raises(RuleError, match="not known to be at or after"):
        K.g_elim(earlier, hyp)


def test_g_introduction_needs_a_fresh_index_and_every_position(paper):
    theory, enc, ctx = paper
    phi = f(theory, "bot_in_front")
    target = Sequent((Index("i"),), (), Fact(L.Always(phi), env("i", post=True)))
    positions, ix = K.intro_positions(target.goal.pos, "j")
    assert positions == [env("j", post=True), env("j", 1)]
    inner = target.with_index(ix)
    premises = [K.sorry(ctx, inner.with_goal(Fact(phi, p))) for p in positions]
    th = K.g_intro(target, "j", premises)
    assert th.sequent.goal == target.goal
    with pytest.raises(RuleError, match="premises"):
        K.g_intro(target, "j", premises[:1])
    with pytest.raises(RuleError, match="not fresh"):
        K.g_intro(target, "i", premises)
    wrong = [K.sorry(ctx, inner.with_goal(Fact(phi, env("j")))), premises[1]]
    with pytest.raises(RuleError, match="does not prove"):
        K.g_intro(target, "j", wrong)


def test_f_introduction_and_elimination(paper):
    theory, enc, ctx = paper
    p = f(theory, "bot_in_front")
    seq = Sequent((Index("i"), Index("j", at("i"))), (), Fact(L.Eventually(p), env("i")))
    hit = K.sorry(ctx, seq.with_goal(Fact(p, env("j", post=True))))
    assert K.f_intro(seq, hit).sequent.goal == seq.goal
    before = Sequent(seq.indices, (), Fact(L.Eventually(p), env("j", 1)))
    with pytest.raises(RuleError):
        K.f_intro(before, hit)
    # elimination: the hit is at e(k) or e'(k) for a fresh k ≥ i
    outer = Sequent((Index("i"),), (), Fact(L.BoolConst(True), at("i")))
    ev = K.sorry(ctx, outer.with_goal(Fact(L.Eventually(p), env("i"))))
    positions, ix = K.f_elim_positions(env("i"), "k")
    alt = OrFact(tuple(Fact(p, q) for q in positions))
    case = K.sorry(ctx, outer.with_index(ix).with_hyp("h", alt))
    assert K.f_elim(outer, ev, "k", "h", case).sequent == outer
    bad = K.sorry(ctx, outer.with_index(ix).with_hyp("h", Fact(p, env("k"))))
    with pytest.raises(RuleError):
        K.f_elim(outer, ev, "k", "h", bad)


def test_excluded_middle_and_contradiction(paper):
    theory, enc, ctx = paper
    p = f(theory, "bot_in_front")
    target = Sequent((Index("i"),), (), Fact(L.BoolConst(False), at("i")))
    yes = K.sorry(ctx, target.with_hyp("a", Fact(L.Eventually(p), env("i"))))
    no = K.sorry(ctx, target.with_hyp("b", Fact(L.Always(L.Not(p)), env("i"))))
    assert K.excluded_middle(target, "a", yes, "b", no, p, env("i")).sequent == target
    with pytest.raises(RuleError):
        K.excluded_middle(target, "a", yes, "b", yes, p, env("i"))
    ev = K.sorry(ctx, target.with_goal(Fact(L.Eventually(p), env("i", post=True))))
    never = K.sorry(ctx, target.with_goal(Fact(L.Always(L.Not(p)), env("i"))))
    assert K.contradiction(target, ev, never).sequent == target
    with pytest.raises(RuleError, match="at or after"):
        K.contradiction(target, K.sorry(ctx, target.with_goal(Fact(L.Eventually(p), env(None)))), never)
    with pytest.raises(RuleError, match="G ¬P"):
        K.contradiction(target, ev, K.sorry(ctx, target.with_goal(Fact(L.Always(p), env("i")))))


def test_w_from_g_induction_and_monotonicity(paper):
    theory, enc, ctx = paper
    a, b = f(theory, "rot_spd = 0.5"), f(theory, "bot_in_front")
    base = Sequent((Index("i"),), (), Fact(L.Unless(a, b), env("i")))
    g = K.sorry(ctx, base.with_goal(Fact(L.Always(a), env("i"))))
    assert K.w_from_g(base, g).sequent.goal == base.goal
    with pytest.raises(RuleError):
        K.w_from_g(base, K.sorry(ctx, base.with_goal(Fact(L.Always(b), env("i")))))
    goal = Sequent((Index("i"),), (), Fact(L.Always(a), at("i")))
    b0 = K.sorry(ctx, goal.with_goal(Fact(a, at("i"))))
    step = K.sorry(ctx, goal.with_goal(Fact(L.Always(L.Implies(a, L.Next(a))), at("i"))))
    assert K.induction(goal, b0, step).sequent == goal
    with pytest.raises(RuleError, match="step"):
        K.induction(goal, b0, b0)


def test_modus_ponens_cut_and_implication(paper):
    theory, enc, ctx = paper
    a, b = f(theory, "bot_in_front"), f(theory, "rot_spd = 0.5")
    seq = Sequent((Index("i"),), (), Fact(b, at("i")))
    imp = K.sorry(ctx, seq.with_goal(Fact(L.Implies(a, b), at("i"))))
    arg = K.sorry(ctx, seq.with_goal(Fact(a, at("i"))))
    assert K.modus_ponens(seq, imp, arg).sequent == seq
    with pytest.raises(RuleError):
        K.modus_ponens(seq, arg, imp)
    body = K.sorry(ctx, seq.with_hyp("h", Fact(a, at("i"))))
    assert K.cut(arg, body, "h").sequent == seq
    with pytest.raises(RuleError):
        K.cut(imp, body, "h")
    intro = K.imp_intro(body, "h")
    assert intro.sequent.goal == Fact(L.Implies(a, b), at("i"))
    with pytest.raises(RuleError):
        K.imp_intro(body, "nothing")


def test_assumptions_are_stated_at_the_start_of_their_sequence(paper):
    theory, enc, ctx = paper
    four = theory.assumption("4")
    good = Sequent((), (), Fact(four.formula, env(None)))
    th = K.assumption(ctx, good, "(4)")
    assert th.labels == ("(4)",)
    with pytest.raises(RuleError):
        K.assumption(ctx, Sequent((), (), Fact(four.formula, at(None))), "(4)")
    with pytest.raises(RuleError, match="used in local steps"):
        K.assumption(ctx, good, "(5)")
    with pytest.raises(RuleError, match="no assumption"):
        K.assumption(ctx, good, "(9)")


def test_environment_facts_may_not_mention_beliefs(paper):
    theory, enc, ctx = paper
    with pytest.raises(RuleError, match="environment"):
        K.sorry(ctx, Sequent((), (), Fact(f(theory, "exists D, R. bel see(bottle, D, R)"), env(None))))


# ------------------------------------------------------- trace-level rules


def test_k_induction_and_state_validity(paper):
    theory, enc, ctx = paper
    prop = f(theory, "G(bel see(bottle, close, centre) => not (exists S. do move(S)))")
    th = R.state_validity(ctx, prop.arg)
    assert isinstance(th, Theorem) and th.formula == prop and th.closed
    th = R.k_induction(ctx, prop, 1)
    assert isinstance(th, Theorem)
    with pytest.raises(RuleError):
        R.k_induction(ctx, prop, 0)
    with pytest.raises(RuleError):
        R.k_induction(ctx, f(theory, "F bot_in_front"), 1)
    refuted = R.state_validity(ctx, f(theory, "not (exists S. do move(S))"))
    assert isinstance(refuted, R.Failure) and refuted.countermodel


def test_physics_progress_proves_the_papers_regression(paper):
    theory, enc, ctx = paper
    active = f(theory, "active(get_close_to(bottle), 4)")
    th = R.physics_progress(ctx, "4", active)
    assert isinstance(th, Theorem)
    assert {"(1)", "(2)", "(4)", "(5)", "(7)"} <= set(th.labels)
    with pytest.raises(RuleError):
        R.physics_progress(ctx, "5", active)
    rule2 = R.physics_progress(ctx, "4", f(theory, "active(get_close_to(bottle), 2)"))
    assert isinstance(rule2, R.Failure)


def test_a_dead_rule_regresses_vacuously_only_from_g_not_active(paper):
    theory, enc, ctx = paper
    active = f(theory, "active(approach_until(close, bottle, 3.0, 1.0), 1)")
    dead = R.state_validity(ctx, L.Not(active))
    assert isinstance(dead, Theorem)
    th = R.dead_rule_regression(dead, active)
    assert th.formula == L.Always(L.Implies(active, L.Eventually(L.Not(active))))
    other = f(theory, "active(get_close_to(bottle), 2)")
    with pytest.raises(RuleError):
        R.dead_rule_regression(dead, other)


def test_a_witness_that_is_not_a_consistent_trace_is_refused(paper):
    from tr_proofs.lang import ast as A
    from tr_proofs.logic.semantics import LassoTrace, TraceState

    theory, enc, ctx = paper
    num = A.Num.of
    # bot_in_front but nothing seen: (5) fails
    state = TraceState({"rot_spd": num(0), "fwd_spd": num(0), "bot_in_front": A.Atom("true")}, (),
                       {"rot_spd": num(0.5), "fwd_spd": num(0), "bot_in_front": A.Atom("true")})
    out = R.witness(ctx, LassoTrace((state,), 0), None, "a trace")
    assert isinstance(out, R.Failure) and "(5)" in out.reason
    # a bottle close in front, seen: rule 1 fires, nothing moves, and (7) holds round the loop
    seen = (A.Compound("see", (A.Atom("bottle"), A.Atom("close"), A.Atom("centre"))),)
    ok = TraceState({"rot_spd": num(0), "fwd_spd": num(0), "bot_in_front": A.Atom("true")}, seen,
                    {"rot_spd": num(0), "fwd_spd": num(0), "bot_in_front": A.Atom("true")})
    th = R.witness(ctx, LassoTrace((ok,), 0), None, "a trace")
    assert isinstance(th, Theorem) and th.exists
    # a witness never supports a claim about every trace
    with pytest.raises(RuleError):
        K.suffix(Sequent.closed(L.BoolConst(True)), th)


# ----------------------------------------------------------------- discharge


def test_discharge_unsat_gives_a_minimal_core():
    x = z3.Int("x")
    q = SolverQuery("test")
    q.add("(a)", x > 3)
    q.add("(b)", x > 5)
    q.add("(c)", x < 10)
    q.goal.append(x <= 2)
    v = discharge(q)
    assert v.status == "unsat" and v.labels_used == ("(a)",)


def test_discharge_sat_gives_a_model_and_unknown_is_not_a_pass(tmp_path):
    x = z3.Real("x")
    q = SolverQuery("sat")
    q.add("(a)", x > 3)
    v = discharge(q)
    assert v.status == "sat" and v.model is not None and not v.unsat
    # a nonlinear query with a tiny timeout: unknown, never unsat
    a, b, c = z3.Ints("a b c")
    hard = SolverQuery("hard")
    hard.goal.append(z3.And(a > 1, b > 1, c > 1, a * a * a + b * b * b == c * c * c + 7 * a * b * c + 1234567))
    v = discharge(hard, SolverSettings(timeout=0.001))
    assert v.status in ("unknown", "sat") and not v.unsat


def test_discharge_writes_smtlib2(tmp_path):
    x = z3.Int("x")
    q = SolverQuery("dump me")
    q.add("(a)", x > 3)
    q.goal.append(x < 0)
    v = discharge(q, SolverSettings(smt2_dir=str(tmp_path)))
    assert v.unsat and v.smt2_path
    text = open(v.smt2_path).read()
    assert "check-sat-assuming" in text and "(declare-fun x () Int)" in text


def test_eventually_from_progress(paper):
    theory, enc, ctx = paper
    active = f(theory, "active(get_close_to(bottle), 4)")
    progress = R.physics_progress(ctx, "4", active)
    th = R.eventually_from_progress(progress)
    assert th.formula == L.Eventually(L.Not(active)) and th.closed
    with pytest.raises(RuleError):
        R.eventually_from_progress(R.state_validity(ctx, L.Not(f(theory, "active(approach_until(close, bottle, 3.0, 1.0), 1)"))))


def test_a_stronger_antecedent_by_state_validity(paper):
    theory, enc, ctx = paper
    active4 = f(theory, "active(get_close_to(bottle), 4)")
    up = f(theory, "active(get_close_to(bottle), 1) | active(get_close_to(bottle), 2) | active(get_close_to(bottle), 3) | not do get_close_to(bottle)")
    progress = R.physics_progress(ctx, "4", L.Not(up))
    assert isinstance(progress, Theorem) and progress.formula == L.Always(L.Implies(L.Not(up), L.Eventually(up)))
    th = R.weaken_antecedent(ctx, progress, active4)
    assert isinstance(th, Theorem) and th.formula == L.Always(L.Implies(active4, L.Eventually(up)))
    assert "(Action)" in th.labels
    # an antecedent that is not stronger is refused by Z3, not accepted
    weaker = R.weaken_antecedent(ctx, progress, f(theory, "bot_in_front"))
    assert isinstance(weaker, R.Failure) and weaker.countermodel
    with pytest.raises(RuleError):
        R.weaken_antecedent(ctx, progress, f(theory, "F bot_in_front"))


# ------------------------------------------------------- one failure convention


def test_a_misapplied_rule_is_a_rule_error_that_names_the_rule(paper):
    theory, enc, ctx = paper
    g = K.sorry(ctx, Sequent((), (), Fact(L.Eventually(L.Prop("p")), at(None))))
    with pytest.raises(RuleError) as exc:
        K.g_elim(Sequent((), (), Fact(L.Prop("p"), at(None))), g)
    assert exc.value.rule == "G elimination" and str(exc.value) == "G elimination: the premise is not G φ"
    with pytest.raises(RuleError) as exc:
        R.physics_progress(ctx, "5", f(theory, "active(get_close_to(bottle), 4)"))
    assert exc.value.rule == "physics progress" and "not a physics assumption" in str(exc.value)
    # a step the user got wrong is not a broken invariant of the kernel
    assert not issubclass(RuleError, SoundnessError) and not issubclass(SoundnessError, RuleError)


def test_a_local_step_names_its_hypotheses_apart_from_its_labels(paper):
    theory, enc, ctx = paper
    never = Fact(f(theory, "bot_in_front"), env("i"))
    seq = Sequent((Index("i"),), (("front", never), ("back", Fact(f(theory, "not bot_in_front"), env("i")))),
                  Fact(L.BoolConst(False), env("i")))
    step = K.local(ctx, seq, ["(5)"])
    assert step.theorem is not None and step.hyps_used == ["front", "back"] and step.labels_used == []
    labels, hyps = step.conflict  # the context alone is unsatisfiable: it proves anything
    assert labels == [] and hyps == ["front", "back"]
