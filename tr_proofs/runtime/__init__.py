"""The executable semantics of TeleoR programs (DESIGN.md, "Semantics (pinned)").

Data flows through the modules in this order:

* :mod:`.store`: the belief store, typed ground percept facts in arrival order
  and ``do`` facts;
* :mod:`.solve`: QuLog queries in Prolog order against a store;
* :mod:`.evaluate`: a task call evaluated down to its primitive action tuple;
* :mod:`.control`: the control actions between consecutive tuples;
* :mod:`.percepts`: percept files, read and written;
* :mod:`.simulate`: a run over percept batches, one step per batch.

The Z3 encoding takes this runtime as its reference semantics.
"""

from .control import ControlAction, control_actions
from .evaluate import Evaluation, Firing, check_task, evaluate_call
from .percepts import PerceptTrace, format_percepts, parse_percepts, read_percepts, write_percepts
from .simulate import SimulationError, SimulationStep, iter_simulate, simulate
from .solve import Solver
from .store import BeliefStore

__all__ = [
    "BeliefStore",
    "Solver",
    "Firing",
    "Evaluation",
    "evaluate_call",
    "check_task",
    "ControlAction",
    "control_actions",
    "PerceptTrace",
    "read_percepts",
    "parse_percepts",
    "format_percepts",
    "write_percepts",
    "SimulationStep",
    "SimulationError",
    "simulate",
    "iter_simulate",
]
