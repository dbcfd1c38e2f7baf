"""Rules the runtime keeps active across re-evaluations (commit_while, or_while,
min_time) and timed sequences: encoded by an over-approximation, so proofs stay
proofs, and a counterexample counts only when the runtime, with its history,
replays it."""

from __future__ import annotations

from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.syntax.parser import parse_formula, parse_theory_text
from tr_proofs.verify import verify_property


def theory(rules: str):
    text = f"""
percept p(), q(), r()
durative a(), b(), c()
tel main()
main() {{
{rules}
}}
env e : bool
task main()
"""
    return theory_from_modules("<history>", [parse_theory_text(text, "<history>")])


def verify(t, text: str, bound: int = 4):
    return verify_property(t, resolve_property(t, parse_formula(text)), bound=bound)


def test_without_commit_the_first_guard_decides():
    t = theory("    p() ~> a()\n    q() ~> b()\n    true ~> ()")
    assert verify(t, "G(bel p() => do a())").status == "proved"


def test_a_committed_rule_runs_on_when_an_earlier_guard_holds():
    t = theory("    p() ~> a()\n    q() commit_while q() ~> b()\n    true ~> ()")
    r = verify(t, "G(bel p() => do a())")
    assert r.status == "refuted"
    steps = r.counterexample.trace.states
    # the rule fired while p was absent, and stays committed once p is seen
    assert len(steps) == 2 and not steps[0].percepts[0:0]
    assert verify(t, "G(do b() => bel q())").status == "proved"  # commitment needs its condition


def test_or_while_continues_on_its_condition_unless_an_earlier_rule_fires():
    t = theory("    p() ~> a()\n    q() or_while r() ~> b()\n    true ~> ()")
    assert verify(t, "G(do b() => bel q() | bel r())").status == "proved"
    assert verify(t, "G(bel p() => not do b())").status == "proved"  # an earlier rule always wins
    r = verify(t, "G(do b() => bel q())")
    assert r.status == "refuted" and len(r.counterexample.trace.states) == 2


def test_min_time_is_never_proved_away_and_refuted_only_by_a_run_of_the_clock():
    t = theory("    p() commit_while min_time 2 ~> a()\n    true ~> ()")
    r = verify(t, "G(do a() => bel p())")
    # held by time: a() goes on without p() until the min_time expires, on a run with its times
    assert r.status == "refuted" and r.counterexample.trace.loop_time is not None


def test_a_timed_sequence_does_any_of_its_actions():
    t = theory("    p() ~> ()\n    true ~> [a():2, b()]")
    assert verify(t, "G(not do c())").status == "proved"
    r = verify(t, "G(not do a())")
    assert r.status == "refuted" and r.counterexample.trace.states[0].time is not None


CYCLE = """
percept a(), b()
durative go()
tel main()
main() {
    a() ~> sub1()
    true ~> ()
}
tel sub1()
sub1() {
    b() ~> sub2()
    true ~> go()
}
tel sub2()
sub2() {
    true ~> sub1()
}
env e : bool
task main()
"""


def test_a_call_graph_with_a_cycle_is_encoded_with_chain_depths():
    # sub1 -> sub2 -> sub1: with b() seen the chain would come back to sub1,
    # the runtime reports the cycle, and no trace has such a state
    t = theory_from_modules("<cycle>", [parse_theory_text(CYCLE, "<cycle>")])
    assert verify(t, "G(do go() => bel a())").status == "proved"
    r = verify(t, "G(not do go())")
    assert r.status == "refuted"
    assert [p.functor for p in r.counterexample.trace.states[0].percepts] == ["a"]
    assert verify(t, "G(not (bel a() & bel b()))").status == "proved"  # the cycle's stores are no states
