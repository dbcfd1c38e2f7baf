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


def semantics(tmp_path, percepts, times, loop_start=None):
    path = tmp_path / "clock.tr"
    path.write_text(THEORY)
    theory = load_theory(str(path))
    states = tuple(TraceState({}, p, {}, time) for p, time in zip(percepts, times))
    return TraceSemantics(theory, theory.task, LassoTrace(states, len(states) - 1 if loop_start is None else loop_start))


def test_states_with_times_evaluate_min_time_and_timed_sequences(tmp_path):
    a = (A.Compound("a", ()),)
    sem = semantics(tmp_path, [a, (), (), ()], [0, 1, 2, 3])
    assert [[print_term(x) for x in sem.evaluation(i).actions] for i in range(4)] == [["go(1)"], ["go(1)"], ["turn(1)"], ["go(0)"]]


def test_a_lasso_with_times_is_no_run_and_states_without_times_still_refuse(tmp_path):
    sem = semantics(tmp_path, [(), ()], [0, 1], loop_start=0)
    assert "repeats them" in sem.history_problem()
    with pytest.raises(UnsupportedError, match="timed action sequence"):
        semantics(tmp_path, [()], [None]).evaluation(0)
