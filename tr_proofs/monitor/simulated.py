"""Logged runs of the paper's robot (theories/bottle_robot.tr), made up: for
the examples of docs/monitor.md, the tests and bench/bench_monitor.py.

The world goes round a cycle: the robot spins with no bottle in front, a
bottle comes in front far to the right, it approaches (far centre, near
centre) until the bottle is close, stays, and the bottle is taken away.  The
robot's actions come from a table written out by hand from the program (not
from the runtime, which the monitor checks them against); the readings obey
assumptions (1), (2), (4)-(7) and the frame, unless a fault is asked for:

* ``slip_at=k``: at step k the robot, turning right at 0.5, rotates at 0.4
  (violates (1) there, and nothing else: (7) carries 0.4 to the next step);
* ``unseen_at=k``: at step k a bottle is in front but not seen (violates (5));
* ``noise=x``: the rotation measured is off by up to x times the speed
  asked for, at random (``seed``), so no two readings repeat: within
  the paper's tolerance ``rot_spd = S ± S * 0.1`` for x < 0.1;
* ``spin_at_end=k``: the log ends with k steps of spinning and no bottle
  (leaves (4) pending).

Steps are 0.1 s apart.  Records are the JSON Lines form of :mod:`.log`.
"""

from __future__ import annotations

import csv
import io
import json
import random
from typing import Iterator, Optional

DT = 0.1

#: percepts -> the program's action tuple (get_close_to(bottle), by hand)
ACTIONS = {
    (): ("turn(right, 0.5)",),
    ("see(bottle, far, right)",): ("move(4.5)", "turn(right, 0.5)"),
    ("see(bottle, far, centre)",): ("move(4.5)",),
    ("see(bottle, near, centre)",): ("move(3.0)",),
    ("see(bottle, close, centre)",): (),
}

#: (percepts, steps) of one cycle of the world
CYCLE = ((), 30), (("see(bottle, far, right)",), 5), (("see(bottle, far, centre)",), 10), \
    (("see(bottle, near, centre)",), 10), (("see(bottle, close, centre)",), 5)

CYCLE_LENGTH = sum(n for _, n in CYCLE)


def _speeds(actions: tuple) -> tuple:
    rot = 0.5 if "turn(right, 0.5)" in actions else 0.0
    fwd = 4.5 if "move(4.5)" in actions else 3.0 if "move(3.0)" in actions else 0.0
    return rot, fwd


def robot_run(steps: int, *, slip_at: Optional[int] = None, slip_speed: float = 0.4, unseen_at: Optional[int] = None,
              with_actions: bool = True, spin_at_end: int = 0, cycle=CYCLE, noise: float = 0.0,
              seed: int = 0) -> Iterator[dict]:
    """``steps`` records (steps numbered from 1) of the cycle (``cycle``:
    another one, as (percepts, steps) pairs), then
    ``spin_at_end`` more of the robot spinning with no bottle in front."""
    rng = random.Random(seed)
    phases = [p for p, n in cycle for _ in range(n)]
    rot, fwd = 0.0, 0.0
    for number in range(1, steps + spin_at_end + 1):
        percepts = phases[(number - 1) % len(phases)] if number <= steps else ()
        in_front = bool(percepts)
        if number == unseen_at:
            in_front, percepts = True, ()
        actions = ACTIONS[percepts]
        rot_after, fwd_after = _speeds(actions)
        if noise and rot_after:
            rot_after = round(rot_after * (1 + rng.uniform(-noise, noise)), 6)
        if number == slip_at:
            rot_after = slip_speed
        record = {"time": round((number - 1) * DT, 6), "percepts": list(percepts)}
        if with_actions:
            record["actions"] = list(actions)
        record["env"] = {"rot_spd": rot, "fwd_spd": fwd, "bot_in_front": in_front}
        record["env_after"] = {"rot_spd": rot_after, "fwd_spd": fwd_after, "bot_in_front": in_front}
        yield record
        rot, fwd = rot_after, fwd_after


def jsonl_text(records) -> str:
    return "".join(json.dumps(r) + "\n" for r in records)


def csv_text(records) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    names = ("rot_spd", "fwd_spd", "bot_in_front")
    w.writerow(("time", "percepts", "actions") + names + tuple(n + "'" for n in names))
    for r in records:
        def cell(v):
            return "true" if v is True else "false" if v is False else repr(v)
        w.writerow((repr(r["time"]), "[" + ", ".join(r["percepts"]) + "]", "[" + ", ".join(r["actions"]) + "]")
                   + tuple(cell(r["env"][n]) for n in names) + tuple(cell(r["env_after"][n]) for n in names))
    return out.getvalue()


#: a short cycle, for the examples in docs/monitor/
SHORT_CYCLE = ((), 3), (("see(bottle, far, right)",), 2), (("see(bottle, far, centre)",), 2), \
    (("see(bottle, near, centre)",), 2), (("see(bottle, close, centre)",), 1)
