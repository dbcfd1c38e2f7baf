"""The theories the obligation tests run on, with the verdicts they must get.

One catalogue for the library tests (tests/obligations/) and the end-to-end
ones (tests/cli/test_obligations.py).  The paper's theory is
theories/bottle_robot.tr; the others are small theories written here, each
built to make one obligation come out one way, and written to tmp_path by the
tests that use them."""

from __future__ import annotations

import re
from pathlib import Path

from conftest import THEORIES

PAPER = THEORIES / "bottle_robot.tr"
TASK = "get_close_to(bottle)"
NEAR = "approach_until(close, bottle, 3.0, 1.0)"  # called by rule 2 (bottle near)
FAR = "approach_until(near, bottle, 4.5, 0.5)"  # called by rule 3 (bottle far)

# The verdict of every obligation of the paper's theory under its assumptions
# (Section 4): rule 4 regresses by the Section 4.3 argument; rules 2 and 3 do not
# (nothing says that moving brings the bottle closer); the goal fails (the
# bottle may always stay out of reach); rule 1 of either approach_until is dead
# (get_close_to calls it only when the bottle is not already at that distance).
PAPER_VERDICTS = {
    "vacuity": "proved",
    f"completeness:{TASK}": "proved",
    **{f"ground_action:{TASK}#{j}": "proved" for j in (1, 2, 3, 4)},
    **{f"live_rule:{TASK}#{j}": "proved" for j in (1, 2, 3, 4)},
    f"regression:{TASK}#2": "refuted",
    f"regression:{TASK}#3": "refuted",
    f"regression:{TASK}#4": "proved",
    f"goal:{TASK}": "refuted",
    **{k: v for call in (NEAR, FAR) for k, v in {
        f"completeness:{call}": "proved",
        **{f"ground_action:{call}#{j}": "proved" for j in (1, 2, 3)},
        f"live_rule:{call}#1": "refuted",
        f"live_rule:{call}#2": "proved",
        f"live_rule:{call}#3": "proved",
        f"regression:{call}#2": "refuted",
        f"regression:{call}#3": "refuted",
    }.items()},
}

# The labels the paper's proof of regression(rule 4) cites (Section 4.3).
PAPER_RULE4_LABELS = {"(1)", "(2)", "(4)", "(5)", "(7)"}


def paper_text() -> str:
    return PAPER.read_text(encoding="utf-8")


def without_assumption(text: str, label: str) -> str:
    """The theory with the assumption ``(label)`` deleted (its line, and the
    lines that continue it, of which the paper's theory has none)."""
    pattern = re.compile(rf"^assume \({re.escape(label)}\).*\n", re.M)
    out, n = pattern.subn("", text)
    if n != 1:
        raise ValueError(f"assumption ({label}) appears {n} times")
    return out


def with_assumptions(text: str, *lines: str) -> str:
    """The theory with ``lines`` added before its task line."""
    head, task, tail = text.rpartition("\ntask ")
    if not task:
        raise ValueError("the theory has no task line")
    return head + "\n" + "\n".join(lines) + "\ntask " + tail


# A procedure without a default rule: when the robot sees nothing, no guard of
# look() is inferable (Nilsson's completeness fails).
NO_DEFAULT = """\
def dir ::= left | centre | right
percept see(dir)
durative turn(dir)

tel look()
look() {
    see(centre) ~> ()
    see(D) ~> turn(D)
}

task look()
"""

# Everything is proved: rule 2 is dead (rule 1 fires whenever its guard holds),
# so it regresses vacuously (a warning, not a failure); rules 3 and 4 turn at
# 0.5, and (2) says that turning at 0.5 until centred gets the robot centred,
# which (3) makes rule 1 fire: the paper's argument, through (1), (2), (3), (4)
# and the frame.  The same argument for R = ¬active(face(), 1) proves the goal.
ALL_PROVED = """\
def dir ::= left | centre | right
percept see(dir)
durative turn(dir, num)

tel face()
face() {
    see(centre) ~> ()
    see(centre) & see(left) ~> turn(left, 0.5)
    see(D) ~> turn(D, 0.5)
    true ~> turn(right, 0.5)
}

env rot : num, centred : bool
actuated rot
assume (1) action:  forall D, S. do turn(D, S) |- rot = S
assume (2) physics: G((rot = 0.5 W centred) => F centred)
assume (3) sensor:  centred |- bel see(centre)
assume (4) system:  forall K. G(rot' = K => X(rot = K))

task face()
"""

# Contradicting sensor assumptions: (9) and (10) cannot both hold in any state;
# (8) is consistent with each of them and must not be named.
INCONSISTENT_LINES = (
    "assume (8) sensor:  true |- exists D, R. bel see(bottle, D, R)",
    "assume (9) sensor:  true |- not (exists R. bel see(bottle, close, R))",
    "assume (10) sensor: true |- exists R. bel see(bottle, close, R)",
)
INCONSISTENT_LABELS = ["(9)", "(10)"]

# Consistent in one state, impossible in two: (a) and (b) disagree about e in the
# next state, so no trace has a second state (and there is no infinite trace).
TWO_STATE_CONFLICT = """\
percept p()
durative go()
tel t()
t() {
    p() ~> ()
    true ~> go()
}
env e : bool
assume (a) system: G(X e)
assume (b) system: G(X (not e))
assume (c) sensor: e |- bel p()
task t()
"""

# Consistent, but only three facts of dist/1 can satisfy (1)-(3) in one state and
# the encoding has two fact slots for a percept with a num argument (its value
# reaches an action, so no finite set of representatives will do): that the
# encoding finds no state is not a proof that the assumptions are inconsistent.
THREE_NUM_FACTS = """\
percept dist(num)
durative move(num)
tel go()
go() {
    dist(D) & D < 1 ~> move(D)
    true ~> move(1.0)
}
env e : bool
assume (1) sensor: true |- bel (dist(X) & X > 2)
assume (2) sensor: true |- bel (dist(X) & X < 1)
assume (3) sensor: true |- bel (dist(X) & X > 1 & X < 2)
task go()
"""


def unknown_rule4_text() -> str:
    """The paper's theory with (4) about the wrong speed (0.7, which nothing
    sets) and a system assumption that a bottle is always eventually seen: rule 4
    then regresses, but not through (4), and no lasso refutes it.  Its
    regression is unknown, and must say what was tried."""
    text = paper_text().replace("(rot_spd = 0.5 & fwd_spd = 0) W bot_in_front", "(rot_spd = 0.7 & fwd_spd = 0) W bot_in_front")
    if "rot_spd = 0.7" not in text:
        raise ValueError("the paper's (4) has changed")
    return with_assumptions(text, "assume (8) system: G F (exists D, R. bel see(bottle, D, R))")


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path
