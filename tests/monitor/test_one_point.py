"""The monitor's shortcuts agree with the reference semantics: the one-point
rule for ∀ (assertions and window assumptions) and the position-by-position
reading of X give what TraceSemantics gives for the whole formula."""

from __future__ import annotations

import random

from conftest import REPO
from tr_proofs.lang import ast as A
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.shapes import window_assumption
from tr_proofs.logic.theory import load_theory
from tr_proofs.monitor.check import _Assertion, _GivenStates, _Window
from tr_proofs.runtime.evaluate import evaluate_call
from tr_proofs.runtime.solve import Solver
from tr_proofs.runtime.store import BeliefStore
from tr_proofs.syntax.parser import parse_term

THEORY = load_theory(str(REPO / "theories" / "bottle_robot.tr"))
SPEEDS = [A.Num.of(x) for x in ("0", "0.4", "0.5", "3.0", "4.5")]
BATCHES = [(), ("see(bottle, far, right)",), ("see(bottle, near, centre)",), ("see(bottle, close, left)",)]


def random_state(rng) -> tuple:
    percepts = tuple(parse_term(p) for p in rng.choice(BATCHES))
    def table():
        return {"rot_spd": rng.choice(SPEEDS), "fwd_spd": rng.choice(SPEEDS),
                "bot_in_front": A.Atom(rng.choice(("true", "false")))}
    pre = table()
    post = dict(table(), bot_in_front=pre["bot_in_front"])
    st = TraceState(pre, percepts, post)
    ev = evaluate_call(THEORY.program, THEORY.task, BeliefStore(THEORY.program, percepts), allow_incomplete=True)
    return st, ev


def test_assertions_by_the_one_point_rule_agree_with_the_semantics():
    rng = random.Random(7)
    solver = Solver(THEORY.program)
    seen: dict = {}
    for _ in range(60):
        st, ev = random_state(rng)
        reference = TraceSemantics(THEORY, THEORY.task, LassoTrace((st,), 0))
        broken = {v.label for v in reference.violations()}
        for a in THEORY.assumptions:
            if a.kind not in ("sensor", "action"):
                continue
            mine = _Assertion(THEORY.program, a.formula, a.kind)
            sem = _GivenStates(THEORY, THEORY.task, (st,), (ev,), solver)
            verdict = mine.holds(sem, ev, st)
            assert verdict == (a.tag not in broken), (a.tag, st)
            seen.setdefault(a.tag, set()).add(verdict)
    assert seen == {tag: {True, False} for tag in ("(1)", "(2)", "(5)", "(6)")}


def test_the_window_assumption_7_by_the_one_point_rule_agrees_with_the_semantics():
    rng = random.Random(11)
    solver = Solver(THEORY.program)
    seven = THEORY.assumption("7")
    vs, body = window_assumption(seven.formula)
    window = _Window(THEORY.program, tuple(vs), body)
    assert window.binders is not None  # the one-point rule applies to (7)
    outcomes = set()
    for _ in range(60):
        (s0, e0), (s1, e1) = random_state(rng), random_state(rng)
        if rng.random() < 0.5:  # make (7) hold now and then
            s1 = TraceState({**s1.env, "rot_spd": s0.post["rot_spd"], "fwd_spd": s0.post["fwd_spd"]}, s1.percepts, s1.post)
        sem = _GivenStates(THEORY, THEORY.task, (s0, s1), (e0, e1), solver)
        whole = sem.holds(window.whole)
        assert window.holds(sem, e0, s0.env, s0.post, "states") == whole
        outcomes.add(whole)
    assert outcomes == {True, False}
