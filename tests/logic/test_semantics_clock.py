"""The reference semantics evaluates rules with the runtime, so a state's time
gives min_time and timed sequences their meaning there too."""

from __future__ import annotations

import pytest

from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import load_theory
from tr_proofs.diagnostics import UnsupportedError

THEORY = """
percept a()
durative go(num), turn(num)

tel t()
t() {
    a() commit_while min_time 2 ~> go(1)
    true ~> [turn(1):1, go(0)]
}
task t()
"""


def semantics(tmp_path, percepts, times, loop_start=None, loop_time=None):
    path = tmp_path / "clock.tr"
    path.write_text(THEORY)
    theory = load_theory(str(path))
    states = tuple(TraceState({}, p, {}, time) for p, time in zip(percepts, times))
    return TraceSemantics(theory, theory.task, LassoTrace(states, len(states) - 1 if loop_start is None else loop_start, loop_time))


def test_states_with_times_evaluate_min_time_and_timed_sequences(tmp_path):
    a = (A.Compound("a", ()),)
    sem = semantics(tmp_path, [a, (), (), ()], [0, 1, 2, 3])
    assert [[print_term(x) for x in sem.evaluation(i).actions] for i in range(4)] == [["go(1)"], ["go(1)"], ["turn(1)"], ["go(0)"]]


def test_a_lasso_with_times_is_a_run_only_if_its_loop_repeats_shifted_in_time(tmp_path):
    a = (A.Compound("a", ()),)
    # go(0), the last action of the sequence, persists: coming back at 2 is as at 1
    assert semantics(tmp_path, [(), ()], [0, 1], loop_start=1, loop_time=2).history_problem() is None
    # a() held by min_time 2 on every lap: it would expire, so no run loops so (a Zeno lasso)
    assert "evaluated differently" in semantics(tmp_path, [a], [0], loop_start=0, loop_time=1).history_problem()
    # refired each lap (a() is gone at the lap's second state, when the min_time expires): a run
    assert semantics(tmp_path, [a, ()], [0, 2], loop_start=0, loop_time=3).history_problem() is None
    assert "needs a time" in semantics(tmp_path, [(), ()], [0, 1], loop_start=0).history_problem()
    assert "skips the timeout at time 1" in semantics(tmp_path, [(), ()], [0, 2], loop_start=1, loop_time=3).history_problem()


def test_states_without_times_still_refuse(tmp_path):
    with pytest.raises(UnsupportedError, match="timed action sequence"):
        semantics(tmp_path, [()], [None]).evaluation(0)
