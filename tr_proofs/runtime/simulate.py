"""Running a TeleoR program on a sequence of percept batches.

Each batch is the percept handler's comprehensive view of the world at one
step (the paper's Section 3): it *replaces* the percept facts of the step
before.  At each step the task call is re-evaluated against the new belief
store (:func:`~tr_proofs.runtime.evaluate.evaluate_call`, with the previous
step's evaluation so that ``commit_while`` and ``or_while`` rules persist as
the manual defines), and the control actions between the previous action
tuple and the new one are computed
(:func:`~tr_proofs.runtime.control.control_actions`).  Before the first step
the robot is doing nothing: the previous tuple is ``()``.

``min_time`` and timed action sequences need a clock: with ``times`` (one
number per batch, strictly increasing: when the percept handler delivered it,
or when a timeout made the agent re-evaluate with the same percepts) each
step is evaluated at its time.  The agent re-evaluates at every timeout (a
min_time expiring, the next element of a timed sequence), so a step's time
is at most the previous evaluation's ``next_timeout``: a trace that skips one
is no run, an :class:`~tr_proofs.diagnostics.InputError`.  Without times, a
step whose evaluation fires such a rule raises
:class:`~tr_proofs.diagnostics.UnsupportedError` ("not supported yet:
min_time at line N"), never ignoring them; ``++`` QuLog actions need effects
that the runtime does not model and are refused always.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from typing import Iterable, Iterator, Optional, Sequence

from ..diagnostics import InputError, RuntimeEvalError
from ..lang import ast as A
from ..program.model import Program
from ..lang.printer import print_term
from .control import ControlAction, control_actions
from .evaluate import Evaluation, Firing, check_task, evaluate_call, time_text
from .solve import Solver
from .store import BeliefStore


@dataclass(frozen=True)
class SimulationStep:
    """One step of a run: the batch (1-based ``index``), the belief store it
    gave (with its ``do`` facts), the evaluation and the control actions."""

    index: int
    percepts: tuple[A.Term, ...]
    evaluation: Evaluation
    control: tuple[ControlAction, ...]
    store: BeliefStore

    @property
    def time(self):
        """The step's time (None for a trace without times)."""
        return self.evaluation.now

    @property
    def firings(self) -> tuple[Firing, ...]:
        return self.evaluation.firings

    @property
    def actions(self) -> tuple[A.Term, ...]:
        return self.evaluation.actions

    @property
    def complete(self) -> bool:
        return self.evaluation.complete

    @property
    def sent(self) -> tuple[ControlAction, ...]:
        """The control actions sent to the robot (start, stop, mod)."""
        return tuple(c for c in self.control if c.sent)

    @property
    def continued(self) -> tuple[A.Term, ...]:
        return tuple(c.new for c in self.control if c.kind == "continue")

    def to_json(self) -> dict:
        """The step as the ``simulate --json`` document has it; terms are
        TeleoR source strings."""
        doc = {
            "step": self.index,
            "percepts": [print_term(t) for t in self.percepts],
            "firings": [
                {
                    "call": print_term(f.call),
                    "rule": f.rule,
                    "bindings": {name: print_term(value) for name, value in f.bindings.items()},
                    "held": f.held,
                }
                for f in self.firings
            ],
            "actions": [print_term(t) for t in self.actions],
            "control": [str(c) for c in self.sent],
            "continued": [print_term(t) for t in self.continued],
            "complete": self.complete,
            "stuck_call": None if self.evaluation.stuck_call is None else print_term(self.evaluation.stuck_call),
        }
        if self.time is not None:  # a trace with times: the step's time, as the percept file writes it
            doc["time"] = time_text(self.time)
        return doc


class SimulationError(RuntimeEvalError):
    """The program failed at a step (no fireable rule, a non-ground action,
    ...): the message says which step; ``steps`` are those completed before."""

    def __init__(self, step: int, cause: RuntimeEvalError, steps: Sequence[SimulationStep]):
        super().__init__(f"step {step}: {cause}", cause.span, cause.detail)
        self.step = step
        self.cause = cause
        self.steps = tuple(steps)

    def __reduce__(self):
        return (type(self), (self.step, self.cause, self.steps), self.__dict__)


def _program_of(theory_or_program) -> tuple[Program, Optional[A.Term]]:
    if isinstance(theory_or_program, Program):
        return theory_or_program, None
    program = getattr(theory_or_program, "program", None)
    if not isinstance(program, Program):
        raise TypeError("simulate needs a Theory or a Program")
    return program, getattr(theory_or_program, "task", None)


def iter_simulate(
    theory_or_program,
    task: Optional[A.Term],
    batches: Iterable[Iterable[A.Term]],
    *,
    solver: Optional[Solver] = None,
    allow_incomplete: bool = False,
    keep_steps: bool = True,
    times: Optional[Sequence] = None,
    locate=None,
) -> Iterator[SimulationStep]:
    """The steps of the run, one per batch, as they are computed.  ``task``
    None takes the theory's task.  A program failure at a step raises
    :class:`SimulationError` (with ``allow_incomplete``, a call with no
    fireable rule gives an incomplete step instead and the run goes on),
    with the steps before it unless ``keep_steps`` is False (a long run
    streamed holds none of them).  ``times``: one time per batch (see the
    module docstring); None runs without a clock.  ``locate(index)``: where
    batch ``index`` is written, for the message of a bad time."""
    program, theory_task = _program_of(theory_or_program)
    if task is None:
        task = theory_task
    if task is None:
        raise InputError.at(None, "no task to run: the theory has no `task` line", "give one with --task CALL")
    solver = solver or Solver(program)
    task = check_task(program, task, solver)
    previous: Optional[Evaluation] = None
    previous_actions: tuple[A.Term, ...] = ()
    done: list[SimulationStep] = []
    times = None if times is None else list(times)
    for index, batch in enumerate(batches, start=1):
        now = None
        if times is not None:
            if index > len(times):
                raise InputError.at(None, f"batch {index} has no time: the trace gives {len(times)} times")
            now = Fraction(times[index - 1])
            if previous is not None and not now > previous.now:
                raise InputError.at(locate and locate(index), f"step {index}: time {time_text(now)} is not after step {index - 1}'s time "
                                    f"{time_text(previous.now)}: times strictly increase")
            if previous is not None and previous.next_timeout is not None and now > previous.next_timeout:
                raise InputError.at(
                    locate and locate(index), f"step {index} at time {time_text(now)}: the trace skips the timeout at time "
                    f"{time_text(previous.next_timeout)}, where the agent re-evaluates (a min_time expires or a timed sequence moves on)",
                    f"add a step at time {time_text(previous.next_timeout)} with the percepts of step {index - 1}")
        store = BeliefStore(program, batch)
        try:
            evaluation = evaluate_call(program, task, store, solver, allow_incomplete=allow_incomplete, previous=previous, now=now)
        except RuntimeEvalError as exc:
            raise SimulationError(index, exc, done) from None
        control = tuple(control_actions(previous_actions, evaluation.actions, program))
        step = SimulationStep(index, store.percepts, evaluation, control, store.with_do(evaluation.do_facts))
        if keep_steps:
            done.append(step)
        yield step
        previous = evaluation
        previous_actions = evaluation.actions


def simulate(
    theory_or_program,
    task: Optional[A.Term],
    batches: Iterable[Iterable[A.Term]],
    *,
    solver: Optional[Solver] = None,
    allow_incomplete: bool = False,
    times: Optional[Sequence] = None,
) -> list[SimulationStep]:
    """``simulate(theory_or_program, task, batches) -> list[SimulationStep]``; see
    :func:`iter_simulate`."""
    return list(iter_simulate(theory_or_program, task, batches, solver=solver, allow_incomplete=allow_incomplete, times=times))


