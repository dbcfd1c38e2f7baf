"""min_time and timed sequences under the runtime's clock.

The encoding keeps no clock: it over-approximates these rules (a held rule
may stay held, any element of a timed sequence may be current).  So (1) every
run of the runtime with times is a trace of the encoding (differential, on
small traces with times); (2) a counterexample is reported only as a run of
the clock, with its times, on which the reference semantics confirms it; (3)
a claim that holds only when time diverges is neither proved nor refuted
without an assumption saying so: no Zeno run is a counterexample, and the
encoding, which admits Zeno runs, proves nothing that needs divergence."""

from __future__ import annotations

import itertools
from fractions import Fraction

import z3

from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.encode.program import value_key
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.lang import ast as A
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import ACTION, theory_from_modules
from tr_proofs.runtime.simulate import simulate
from tr_proofs.search.decode import pin_trace
from tr_proofs.syntax.parser import parse_formula, parse_theory_text
from tr_proofs.verify import verify_property

PROGRAM = """
percept p(), q()
durative a(), b(), c()
tel main()
main() {{
{rules}
}}
task main()
"""

RULES = {
    "commit_while min_time": "    q() ~> c()\n    p() commit_while min_time 2 ~> a()\n    true ~> b()",
    "or_while min_time": "    q() ~> c()\n    p() or_while min_time 2 ~> a()\n    true ~> b()",
    "timed sequence": "    q() ~> c()\n    true ~> [a():1, b():2]",
    "timed sequence, last persists": "    q() ~> ()\n    p() ~> [a():1, b()]\n    true ~> c()",
}


def theory(rules: str):
    return theory_from_modules("<clock>", [parse_theory_text(PROGRAM.format(rules=rules), "<clock>")])


def verify(t, text: str, bound: int = 3):
    return verify_property(t, resolve_property(t, parse_formula(text)), bound=bound)


def clocked_runs(t, length: int = 3):
    """Runs of the runtime with times: every percept sequence of the length
    over {p, q}, with gaps of 1/2 or 2 (a run that would skip a timeout is
    no run and is left out)."""
    stores = [(), (A.Compound("p", ()),), (A.Compound("q", ()),)]
    for seq in itertools.product(stores, repeat=length):
        for gaps in itertools.product([Fraction(1, 2), Fraction(2)], repeat=length - 1):
            times = [Fraction(0)] + list(itertools.accumulate(gaps))
            try:
                steps = simulate(t.program, t.task, seq, times=times)
            except Exception as exc:  # noqa: BLE001 - skipped timeout: no run
                if "skips the timeout" in str(exc):
                    continue
                raise
            yield seq, times, steps


def test_every_run_of_the_clock_is_a_trace_of_the_encoding():
    checked = 0
    for name, rules in RULES.items():
        t = theory(rules)
        enc = TheoryEncoding(t, formulas=[])
        te = TraceEncoder(enc)
        lq = te.lasso_query(None, 3)
        s = z3.Solver()
        s.add(*lq.query.background)
        s.add(*[c for label, c in lq.query.labelled if label == ACTION])
        for seq, times, steps in clocked_runs(t):
            trace = LassoTrace(tuple(TraceState({}, s, {}, tm) for s, tm in zip(seq, times)), 2)
            sem = TraceSemantics(t, t.task, trace)
            s.push()
            # pin_trace pins each rule's outcome to the runtime's actions (the current element of a timed sequence)
            s.add(*pin_trace(enc, trace))
            for i, step in enumerate(steps):
                assert [f.rule for f in sem.evaluation(i).firings] == [f.rule for f in step.firings]
                fired = {(value_key(f.call), f.rule) for f in step.firings}
                for key, act in enc.state(i).active.items():
                    s.add(act == z3.BoolVal(key in fired))
            assert s.check() == z3.sat, f"{name}: the encoding excludes the run {seq} at times {times}"
            s.pop()
            checked += 1
    assert checked > 100


def test_a_min_time_counterexample_is_a_run_of_the_clock_with_its_times():
    t = theory(RULES["commit_while min_time"])
    r = verify(t, "G(do a() => bel p())")
    assert r.status == "refuted"
    states = r.counterexample.trace.states
    assert all(s.time is not None for s in states) and r.counterexample.trace.loop_time > states[-1].time
    # a() is done without p(): the rule is held by its min_time, less than 2 after it fired
    sem = TraceSemantics(t, t.task, r.counterexample.trace)
    assert not sem.violations()
    late = [i for i, s in enumerate(states) if not s.percepts and sem.evaluation(i).actions]
    assert any(sem.evaluation(i).firings[0].rule == 2 and states[i].time - sem.evaluation(i).firings[0].fired_at < 2 for i in late)


def test_the_current_action_of_a_timed_sequence_follows_the_clock():
    t = theory(RULES["timed sequence"])
    r = verify(t, "G(not do b())")
    assert r.status == "refuted" and r.counterexample.trace.loop_time is not None
    assert verify(t, "G(not do c() | bel q())").status == "proved"


def test_a_claim_that_needs_time_to_diverge_is_neither_proved_nor_refuted():
    # without q(), once p() is gone the committed rule ends when its min_time
    # expires: true on every run whose time diverges, false on the Zeno run
    # that stays below 2 for ever; no assumption says time diverges
    t = theory(RULES["commit_while min_time"])
    r = verify(t, "G(do a() & X G(not bel p() & not bel q()) => F not do a())", bound=3)
    assert r.status == "unknown", (r.status, r.notes)
    # the same shape of claim without the min_time is proved: it is the clock that leaves it open
    plain = theory("    q() ~> c()\n    p() ~> a()\n    true ~> b()")
    assert verify(plain, "G(do a() & X G(not bel p() & not bel q()) => F not do a())").status == "proved"
