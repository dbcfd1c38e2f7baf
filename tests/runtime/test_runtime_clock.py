"""The runtime's clock: min_time and timed sequences evaluated at the times a
percept trace carries (the manual's Semantics of TeleoR Procedures)."""

from __future__ import annotations

from fractions import Fraction

import pytest
from rt_support import program

from tr_proofs.diagnostics import InputError, UnsupportedError
from tr_proofs.lang.printer import print_term
from tr_proofs.runtime.percepts import format_percepts, parse_percepts
from tr_proofs.runtime.simulate import simulate
from tr_proofs.syntax.parser import parse_term

HEAD = "percept seen(int)\ndurative go(int), turn(int)\n"


def run(rules: str, batches, times):
    prog = program(HEAD + "p() {\n" + rules + "\n}")
    steps = simulate(prog, parse_term("p()"), [[parse_term(f) for f in b] for b in batches], times=times)
    return [(s.firings[-1].rule, [print_term(a) for a in s.actions]) for s in steps], steps


def test_commit_while_min_time_holds_the_rule_until_the_duration_expires():
    rules = " seen(0) ~> ()\n seen(1) commit_while min_time 3 ~> go(1)\n true ~> go(2)"
    shown, steps = run(rules, [["seen(1)"], [], ["seen(0)"], []], [0, 1, Fraction(5, 2), 3])
    # held at 1 and 2.5 (even over the earlier seen(0) rule: commit_while), released at 3
    assert shown == [(2, ["go(1)"]), (2, ["go(1)"]), (2, ["go(1)"]), (3, ["go(2)"])]
    assert [s.firings[-1].fired_at for s in steps[:3]] == [0, 0, 0]
    assert steps[0].evaluation.next_timeout == 3


def test_or_while_min_time_yields_to_an_earlier_rule():
    rules = " seen(0) ~> ()\n seen(1) or_while min_time 3 ~> go(1)\n true ~> go(2)"
    shown, _ = run(rules, [["seen(1)"], [], ["seen(0)"]], [0, 1, 2])
    assert shown == [(2, ["go(1)"]), (2, ["go(1)"]), (1, [])]


def test_a_timed_sequence_cycles_and_restarts_when_its_rule_is_refired():
    rules = " seen(0) ~> ()\n true ~> [go(2):2, turn(1):1]"
    shown, steps = run(rules, [[], [], [], [], ["seen(0)"], []], [0, 2, 3, 5, 6, 7])
    assert [a for _, a in shown] == [["go(2)"], ["turn(1)"], ["go(2)"], ["turn(1)"], [], ["go(2)"]]
    assert [s.evaluation.next_timeout for s in steps] == [2, 3, 5, 6, None, 9]


def test_the_last_action_of_a_timed_sequence_without_a_duration_persists():
    shown, steps = run(" true ~> [go(2):2, turn(1)]", [[], [], []], [0, 2, 100])
    assert [a for _, a in shown] == [["go(2)"], ["turn(1)"], ["turn(1)"]]
    assert steps[-1].evaluation.next_timeout is None


def test_a_rule_refired_with_other_bindings_is_fired_anew():
    rules = " seen(N) commit_while min_time 2 ~> go(N)"
    _, steps = run(rules, [["seen(1)"], ["seen(1)"], ["seen(2)"], ["seen(3)"]], [0, 1, 2, 3])
    # continued (same N) until 2, then refired with N = 2 at 2 and held over seen(3)
    assert [s.firings[-1].fired_at for s in steps] == [0, 0, 2, 2]
    assert [print_term(s.actions[0]) for s in steps] == ["go(1)", "go(1)", "go(2)", "go(2)"]


def test_a_trace_that_skips_a_timeout_or_goes_back_in_time_is_no_run():
    rules = " seen(1) commit_while min_time 3 ~> go(1)\n true ~> go(2)"
    with pytest.raises(InputError, match="skips the timeout at time 3"):
        run(rules, [["seen(1)"], []], [0, 4])
    with pytest.raises(InputError, match="not after step 1's time 1"):
        run(rules, [["seen(1)"], []], [1, 1])


def test_without_times_the_clock_constructs_are_still_refused():
    with pytest.raises(UnsupportedError, match="min_time"):
        run(" true commit_while min_time 3 ~> go(1)", [[]], None)
    with pytest.raises(UnsupportedError, match="timed action sequence"):
        run(" true ~> [go(1):2, go(2)]", [[]], None)


def test_percept_files_carry_times_and_write_them_back():
    trace = parse_percepts("% a run\ntime 0: [seen(1)]\ntime 1/2: []\ntime 2.5: [seen(0)]\n")
    assert trace.times == (0, Fraction(1, 2), Fraction(5, 2))
    assert [len(b) for b in trace.batches] == [1, 0, 1]
    text = format_percepts(trace.batches, times=trace.times)
    assert text == "time 0: [seen(1)]\ntime 1/2: []\ntime 5/2: [seen(0)]\n"
    assert parse_percepts(text).times == trace.times
    assert parse_percepts("[seen(1)]\n[]\n").times is None
    lasso = format_percepts(trace.batches, loop_start=2, times=trace.times, loop_time=4)
    assert "% loop from batch 2 again at time 4\ntime 1/2: []" in lasso
    again = parse_percepts(lasso)
    assert (again.loop_start, again.loop_time, again.times) == (2, 4, trace.times)


@pytest.mark.parametrize("text, message", [
    ("time 0: []\n[]\n", "this batch has no time, but others do"),
    ("time 1: []\ntime 1: []\n", "time 1 is not after the batch before's time 1"),
    ("time x: []\n", "a batch's time is a number, not x"),
    ("% loop from batch 1\ntime 0: []\n", "the loop of a percept file with times needs the time the run comes back"),
    ("% loop from batch 1 again at time 0\ntime 0: []\n", "the loop comes back at time 0, not after the last batch's time 0"),
    ("% loop from batch 1 again at time 2\n[]\n", "the loop marker gives a time, but the batches have none"),
])
def test_bad_times_are_located_errors(text, message):
    with pytest.raises(InputError, match=message) as err:
        parse_percepts(text, "t.percepts")
    assert err.value.diagnostics[0].span is not None



@pytest.mark.parametrize("duration, phases", [("2", [0, 2, 2]), ("1 + 1", [0, 2, 4])])
def test_the_phase_forgets_elapsed_time_only_where_no_store_can_change_the_duration(duration, phases):
    # an or_while rule continued by its guard after its min_time expired: with
    # a number the time since firing is capped at it (the future no longer
    # depends on it), with a computed duration it is kept exactly
    _, steps = run(f" seen(1) or_while min_time {duration} ~> go(1)\n true ~> go(2)", [["seen(1)"]] * 3, [0, 2, 4])
    assert [s.firings[-1].held for s in steps] == [None, "or_while", "or_while"]
    assert [s.firings[-1].phase[0] for s in steps] == phases


def test_simulate_runs_a_file_with_times_and_locates_a_skipped_timeout(tmp_path, capsys):
    from tr_proofs.cli import main

    prog = tmp_path / "p.qlg"
    prog.write_text(HEAD + "tel p()\np() {\n seen(1) commit_while min_time 3 ~> go(1)\n true ~> go(2)\n}\n")
    good = tmp_path / "good.percepts"
    good.write_text("time 0: [seen(1)]\ntime 3: []\n")
    assert main(["simulate", str(prog), "--task", "p()", "--percepts", str(good)]) == 0
    out = capsys.readouterr().out
    assert "1 @0" in out and "2 @3" in out and "mod(go(1), go(2))" in out
    bad = tmp_path / "bad.percepts"
    bad.write_text("time 0: [seen(1)]\ntime 4: []\n")
    assert main(["simulate", str(prog), "--task", "p()", "--percepts", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:2:1: error: step 2 at time 4: the trace skips the timeout at time 3" in err and "Traceback" not in err
