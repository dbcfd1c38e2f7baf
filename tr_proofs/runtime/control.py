"""Control actions: what the agent sends the robot when the action tuple changes.

DESIGN.md (Semantics: control actions), between the last tuple and the new
one, matching actions by functor/arity and comparing arguments by value:

    a in new, no action of a's functor in old        start(a)
    b in old, no action of b's functor in new        stop(b)
    b in old, a in new, same functor, b ≠ a          mod(b, a)
    a in old and in new, equal by value              continue(a)

>>> from tr_proofs.syntax.parser import parse_term
>>> from tr_proofs.program.model import Program
>>> old = (parse_term("move(3.0)"),)
>>> new = (parse_term("move(4.5)"), parse_term("turn(right, 0.5)"))
>>> [str(c) for c in control_actions(old, new, Program())]
['mod(move(3.0), move(4.5))', 'start(turn(right, 0.5))']

Durative actions run until stopped.  A *discrete* action is sent once, when it
is started; it never runs, so:

* a discrete action that stays in the tuple with the same arguments (its rule
  stays fired) is not sent again: it *continues* and nothing is sent;
* a discrete action that leaves the tuple is not stopped (there is nothing to
  stop): no control action;
* a discrete action whose arguments change is a new discrete action: it is
  *started* (sent once) with the new arguments, never ``mod``-ified.

An action the program does not declare is treated as durative.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Sequence

from ..lang import ast as A
from ..program.model import Program
from ..lang.printer import print_term
from .terms import term_key

KINDS = ("start", "stop", "mod", "continue")


@dataclass(frozen=True)
class ControlAction:
    """``kind`` is start, stop, mod or continue; ``old`` is the action of the
    old tuple (None for start), ``new`` that of the new tuple (None for stop)."""

    kind: str
    old: Optional[A.Term]
    new: Optional[A.Term]

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"not a control action kind: {self.kind!r}")

    @property
    def sent(self) -> bool:
        """Whether a message goes to the robot (start, stop, mod)."""
        return self.kind != "continue"

    def __str__(self) -> str:
        if self.kind == "start":
            return f"start({print_term(self.new)})"
        if self.kind == "stop":
            return f"stop({print_term(self.old)})"
        if self.kind == "mod":
            return f"mod({print_term(self.old)}, {print_term(self.new)})"
        return f"continue({print_term(self.new)})"


def _functor(t: A.Term) -> tuple[str, int]:
    return A.call_key(t)


def _durative(program: Program, t: A.Term) -> bool:
    info = program.actions.get(_functor(t)[0])
    return True if info is None else info.durative


def control_actions(old_tuple: Sequence[A.Term], new_tuple: Sequence[A.Term], program: Program) -> list[ControlAction]:
    """The control actions that take the robot from ``old_tuple`` to
    ``new_tuple``: those for the new tuple in its order, then the stops."""
    old_by_functor = {_functor(t): t for t in old_tuple}
    new_functors = {_functor(t) for t in new_tuple}
    out: list[ControlAction] = []
    for action in new_tuple:
        before = old_by_functor.get(_functor(action))
        durative = _durative(program, action)
        if before is None:
            out.append(ControlAction("start", None, action))
        elif term_key(before) == term_key(action):
            out.append(ControlAction("continue", before, action))
        elif durative:
            out.append(ControlAction("mod", before, action))
        else:
            out.append(ControlAction("start", None, action))
    for action in old_tuple:
        if _functor(action) not in new_functors and _durative(program, action):
            out.append(ControlAction("stop", action, None))
    return out
