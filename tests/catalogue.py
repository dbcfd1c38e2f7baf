"""A catalogue of theories and properties with their expected verdicts, for
every layer's tests (``from catalogue import CASES, verify_case, assert_proved``).

Each :class:`Case` names a theory (a file under ``theories/`` or a text
below), optionally with assumptions deleted, a property, and what
``tr-prove verify`` must say about it, in the domain's words: *proved* using
at least these assumptions, *refuted* by a lasso of so many states, or
*unknown* with a note that says why.  The first four are the done-when list
of issue 4 on the paper's bottle robot.

The asserts take a :class:`~tr_proofs.verify.VerifyResult` (the library) or
the ``--json`` document of ``tr-prove verify`` (the CLI), so that the same
expectations are checked at both layers.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Optional, Union

REPO = Path(__file__).resolve().parent.parent
THEORIES = REPO / "theories"

BOTTLE = "bottle_robot.tr"

# A robot that goes where it sees something, with a position it keeps from
# one step to the next (7)-style, and an init: small enough to enumerate.
SHUTTLE = """\
def place ::= dock | bay
percept seen(place)
durative go(place)
tel shuttle(place)
shuttle(Home) {
    seen(P) & P \\= Home ~> go(Home)
    true ~> ()
}
env pos : place, busy : bool
actuated pos
assume (go) action: forall P. do go(P) |- pos = P
assume (idle) action: not (exists P. do go(P)) |- pos = dock
assume (keep) system: forall K. G(pos' = K => X(pos = K))
init pos = dock
task shuttle(dock)
"""

# A percept with a num argument: represented with fact slots, so the
# encoding is bounded and a proof on it is not a proof.
RANGER = """\
def side ::= port | starboard
percept range(side, num)
durative steer(side)
tel avoid(side)
avoid(S) {
    range(S, D) & D < 1.0 ~> steer(S)
    true ~> ()
}
env near : bool
assume (n) sensor: near |- exists D. bel range(port, D)
task avoid(port)
"""

# Contradictory sensors: no consistent state has the flag set, and physics
# says it is set forever: no consistent trace at all.
CONTRADICTION = """\
def c ::= a | b
percept p(c)
durative go(c)
tel main(c)
main(X) {
    p(X) ~> go(X)
    true ~> ()
}
env flag : bool
assume (yes) sensor: flag |- bel p(a)
assume (no) sensor: flag |- not bel p(a)
assume (always) physics: G flag
task main(a)
"""

# A rule with several possible actions: which one fires depends on the order
# in which the percept facts arrived (the first inferable instance).
CHOOSER = """\
def c ::= a | b
percept p(c)
durative go(c)
tel main(c)
main(X) {
    p(V) ~> go(V)
    true ~> ()
}
env e : bool
task main(a)
"""

TEXTS = {"shuttle.tr": SHUTTLE, "ranger.tr": RANGER, "contradiction.tr": CONTRADICTION, "chooser.tr": CHOOSER}

REGRESSION_4 = "G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))"


@dataclass(frozen=True)
class Case:
    name: str
    theory: str  # a file in theories/ or a key of TEXTS
    prop: str
    expected: str  # proved | refuted | unknown
    bound: int = 20
    without: tuple[str, ...] = ()  # labels of assumptions deleted
    using: tuple[str, ...] = ()  # proved: labels that must be among the assumptions used
    method: str = ""  # a fragment of the method
    states: Optional[int] = None  # refuted: the lasso has exactly this many states
    loop_start: Optional[int] = None  # refuted: 0-based loop start
    note: str = ""  # unknown: a fragment of the notes
    why: str = ""
    physics: bool = True  # False: bounded model checking and k-induction only (verify --no-physics)

    def __str__(self) -> str:
        return self.name


CASES = [
    Case("bottle: no move when the bottle is close and centred", BOTTLE,
         "G(bel see(bottle, close, centre) => not (exists S. do move(S)))", "proved",
         using=("(Action)",), method="state validity",
         why="rule 1 of get_close_to fires and its action is (): the closed world of do"),
    Case("bottle: it does move sometimes", BOTTLE, "G(not (exists S. do move(S)))", "refuted", states=1, loop_start=0,
         why="one state in which a far or near bottle is seen is enough"),
    Case("bottle: spinning brings a bottle into view (by bounded search alone, up to bound 20)", BOTTLE,
         "G(active(get_close_to(bottle), 4) => F (exists D, R. bel see(bottle, D, R)))", "unknown",
         note="no counterexample up to bound 20", physics=False,
         why="true by the paper's Section 4.3 argument, which BMC cannot close: unknown, never proved"),
    Case("bottle: spinning brings a bottle into view (by the paper's argument)", BOTTLE,
         "G(active(get_close_to(bottle), 4) => F (exists D, R. bel see(bottle, D, R)))", "proved",
         using=("(4)", "(Action)", "(1)", "(2)", "(7)", "(5)", "(frame)"), method="physics progress by (4), then stronger antecedent",
         why="physics progress for R = no bottle seen, and rule 4 active implies R"),
    Case("bottle without (4): spinning forever in an empty world", BOTTLE,
         "G(active(get_close_to(bottle), 4) => F (exists D, R. bel see(bottle, D, R)))", "refuted", without=("4",),
         why="without the physics assumption the robot may spin forever and see nothing"),
    Case("bottle: rule-4 regression is not refuted by bounded search", BOTTLE, REGRESSION_4, "unknown", bound=10,
         note="no counterexample up to bound 10", physics=False),
    Case("bottle: rule-4 regression by the paper's argument", BOTTLE, REGRESSION_4, "proved", bound=10,
         using=("(4)", "(Action)", "(1)", "(2)", "(7)", "(5)", "(frame)"), method="physics progress by (4)"),
    Case("bottle without (4): rule 4 need not regress", BOTTLE, REGRESSION_4, "refuted", without=("4",), states=1),
    Case("bottle: the task is always executing", BOTTLE, "G(do get_close_to(bottle))", "proved", using=("(Action)",)),
    Case("bottle: an eventually-always that fails", BOTTLE, "F G (exists D, R. bel see(bottle, D, R))", "refuted"),
    Case("shuttle: it is at the dock at every step (k-induction)", "shuttle.tr", "G(pos = dock)", "proved",
         using=("(init)", "(keep)"), method="k-induction"),
    Case("shuttle without init: it may start in the bay", "shuttle.tr", "G(pos = dock)", "refuted", without=("init",),
         states=2, loop_start=1, why="a one-state lasso keeps pos = pos' = dock by (keep) around its loop"),
    Case("shuttle: going home means being at home next", "shuttle.tr", "G(do go(dock) => X(pos = dock))", "proved",
         using=("(go)", "(keep)")),
    Case("shuttle: it never goes to the bay", "shuttle.tr", "G(not do go(bay))", "proved", method="state validity",
         why="no rule of shuttle(dock) can have go(bay) as its action, so no do fact matches: nothing to cite"),
    Case("shuttle: it does not always go home", "shuttle.tr", "G F do go(dock)", "refuted", states=1),
    Case("chooser: with p(a) and p(b) both seen it may go to b", "chooser.tr", "G(bel p(a) & bel p(b) => not do go(b))",
         "refuted", states=1, why="the counterexample's store must deliver p(b) before p(a), and replays so"),
    Case("chooser: it goes where it sees something", "chooser.tr", "G(forall V. do go(V) => bel p(V))", "proved",
         using=("(Action)",)),
    Case("contradiction: no trace at all, so G false holds", "contradiction.tr", "G(false)", "proved",
         bound=3, using=("(yes)", "(no)", "(always)"), method="fair-cycle freedom",
         why="the assumptions admit no trace: the fair product has no run (k-induction alone, whose base case uses "
             "no physics, left it unknown before issue 11)"),
    Case("ranger: a true invariant on a bounded encoding is unknown", "ranger.tr", "G(not do steer(starboard))", "unknown",
         bound=2, note="fact slots", why="range(side, num) is represented with 2 fact slots per state: the bound is named"),
    Case("ranger: a refutation on a bounded encoding is still real", "ranger.tr", "G(not do steer(port))", "refuted",
         states=1, why="the lasso is confirmed by the reference semantics, which has no bound"),
]


def case(name_fragment: str) -> Case:
    found = [c for c in CASES if name_fragment in c.name]
    if len(found) != 1:
        raise KeyError(f"{len(found)} cases match {name_fragment!r}")
    return found[0]


# ------------------------------------------------------------------ theories


def theory_text(c: Case) -> str:
    """The theory's source with the deleted assumptions (and ``init`` for
    ``without=("init",)``) removed."""
    text = TEXTS[c.theory] if c.theory in TEXTS else (THEORIES / c.theory).read_text(encoding="utf-8")
    lines = []
    for line in text.splitlines():
        words = line.split()
        if words[:2] and words[0] == "assume" and words[1].strip("()") in c.without:
            continue
        if words[:1] == ["init"] and "init" in c.without:
            continue
        lines.append(line)
    return "\n".join(lines) + "\n"


def theory_file(c: Case, directory: Path) -> Path:
    """The case's theory as a file (the original when nothing is deleted)."""
    if c.theory not in TEXTS and not c.without:
        return THEORIES / c.theory
    path = Path(directory) / (c.theory if not c.without else c.theory.replace(".tr", "-without-" + "-".join(c.without) + ".tr"))
    path.write_text(theory_text(c), encoding="utf-8")
    return path


def load_case(c: Case):
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.logic.theory import theory_from_modules
    from tr_proofs.syntax.parser import parse_formula, parse_theory_text

    path = str(THEORIES / c.theory) if c.theory not in TEXTS else c.theory
    theory = theory_from_modules(path, [parse_theory_text(theory_text(c), path)])
    return theory, resolve_property(theory, parse_formula(c.prop, "<property>"))


def verify_case(c: Case, **kwargs):
    from tr_proofs.verify import verify_property

    theory, prop = load_case(c)
    kwargs.setdefault("progress", c.physics)
    return verify_property(theory, prop, bound=kwargs.pop("bound", c.bound), **kwargs)


# -------------------------------------------------------------------- asserts

Result = Union["VerifyResult", dict]  # noqa: F821


def _get(result, name: str):
    if isinstance(result, dict):
        return {"labels": result.get("assumptions_used")}.get(name, result.get(name))
    return getattr(result, name)


def _describe(result) -> str:
    return f"status {_get(result, 'status')} by {_get(result, 'method')}; notes: {_get(result, 'notes')}"


def assert_proved(result, *, using: tuple[str, ...] = (), method: str = "") -> None:
    """The kernel proved it, resting on (at least) the assumptions ``using``."""
    assert _get(result, "status") == "proved", _describe(result)
    labels = list(_get(result, "labels"))
    missing = [x for x in using if x not in labels]
    assert not missing, f"proved without citing {missing}: it used {labels}"
    assert method in _get(result, "method"), _describe(result)
    if not isinstance(result, dict):
        assert result.theorem is not None, "proved without a theorem"
        assert result.counterexample is None


def assert_refuted_with(result, *, states: Optional[int] = None, loop_start: Optional[int] = None) -> None:
    """Refuted by a lasso (of ``states`` states looping back to ``loop_start``,
    0-based) that the reference semantics confirmed."""
    assert _get(result, "status") == "refuted", _describe(result)
    cex = _get(result, "counterexample")
    assert cex is not None, "refuted without a counterexample"
    if isinstance(result, dict):
        n, loop = len(cex["steps"]), cex["loop_start"] - 1
    else:
        n, loop = len(cex.trace.states), cex.trace.loop_start
        assert result.theorem is None
    if states is not None:
        assert n == states, f"a lasso of {n} states, expected {states}"
    if loop_start is not None:
        assert loop == loop_start, f"the lasso loops back to state {loop}, expected {loop_start}"


def assert_unknown(result, *, note: str = "") -> None:
    """Neither proved nor refuted, and the notes say why."""
    assert _get(result, "status") == "unknown", _describe(result)
    assert _get(result, "counterexample") is None
    if not isinstance(result, dict):
        assert result.theorem is None
    notes = " ".join(_get(result, "notes"))
    assert note in notes, f"notes {notes!r} do not mention {note!r}"


def assert_expected(c: Case, result) -> None:
    if c.expected == "proved":
        assert_proved(result, using=c.using, method=c.method)
    elif c.expected == "refuted":
        assert_refuted_with(result, states=c.states, loop_start=c.loop_start)
    elif c.expected == "unknown":
        assert_unknown(result, note=c.note)
    else:
        raise ValueError(f"unknown expectation {c.expected!r}")


# ---------------------------------------------------------------------------
# Obligations of the paper's theory and of small variants (tests/obligations, tests/cli)
#
# The theories the obligation tests run on, with the verdicts they must get.
#
# One catalogue for the library tests (tests/obligations/) and the end-to-end
# ones (tests/cli/test_obligations.py).  The paper's theory is
# theories/bottle_robot.tr; the others are small theories written here, each
# built to make one obligation come out one way, and written to tmp_path by the
# tests that use them.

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


__all__ = ["CASES", "Case", "assert_expected", "assert_proved", "assert_refuted_with", "assert_unknown", "case",
           "load_case", "theory_file", "theory_text", "verify_case"]


# ------------------------------------------------------------ broken scripts
#
# The proof author's usual mistakes (issue 13), each a one-place edit of a
# checked proof under proofs/.  The check must report exactly one error, at the
# line of the mistake, with the caret on the bad token (``caret``: the text
# the caret starts at) and, where the script or the theory has a near name, a
# "did you mean" for it.

PROOFS = REPO / "proofs"


@dataclass(frozen=True)
class BrokenScript:
    name: str
    proof: str  # a file under proofs/
    old: str
    new: str
    line: str  # a fragment of the line the error must be at
    message: str  # a fragment of the error message
    caret: str  # the text the caret points at (the start of the line's step when it is the keyword)
    did_you_mean: Optional[str] = None

    def text(self) -> str:
        source = (PROOFS / self.proof).read_text(encoding="utf-8")
        if self.old not in source:
            raise AssertionError(f"{self.name}: {self.old!r} is not in {self.proof}")
        return source.replace(self.old, self.new, 1)

    def write(self, directory: Path) -> Path:
        """The broken script beside a copy of proofs/ (its theory path is relative)."""
        (directory / "proofs").mkdir(exist_ok=True)
        path = directory / "proofs" / f"{self.name}.trp"
        path.write_text(self.text(), encoding="utf-8")
        return path


BROKEN_SCRIPTS = [
    BrokenScript("missing_case", "approach_regression.trp",
                 "  case stops:\n    show F not active(get_close_to(bottle), 2) at i from stops\n", "",
                 line="cases not active(get_close_to(bottle), 2) at i", message="case 2 has no `case NAME:`", caret="cases"),
    BrokenScript("wrong_label", "turn_regression.trp",
                 "have sees: sees_bottle at j by (5), (frame)", "have sees: sees_bottle at j by (55), (frame)",
                 line="have sees:", message="no assumption (55)", caret="(55)", did_you_mean="(5)"),
    BrokenScript("procedure_typo", "turn_regression.trp",
                 "  assume turning: active(get_close_to(bottle), 4) at i\n  % By the",
                 "  assume turning: active(get_close_too(bottle), 4) at i\n  % By the",
                 line="assume turning:", message="undefined procedure get_close_too", caret="get_close_too",
                 did_you_mean="get_close_to"),
    BrokenScript("obtain_shape", "turn_regression.trp",
                 "obtain j, front: bot_in_front at e(j) | e'(j) from seen", "obtain j, front: bot_in_front at e(j) from seen",
                 line="obtain j, front:", message="from seen the hit is", caret="obtain"),
    BrokenScript("env_typo", "turn_regression.trp",
                 "have no_front: not bot_in_front at e(j) from unseen", "have no_front: not bot_in_frnt at e(j) from unseen",
                 line="have no_front:", message="undeclared environment variable bot_in_frnt", caret="bot_in_frnt",
                 did_you_mean="bot_in_front"),
    BrokenScript("fact_typo", "turn_regression.trp",
                 "    show F sees_bottle at i from sees\n", "    show F sees_bottle at i from seess\n",
                 line="from seess", message="no fact or theorem named seess", caret="seess", did_you_mean="sees"),
    BrokenScript("index_typo", "turn_regression.trp",
                 "have sees: sees_bottle at j by", "have sees: sees_bottle at jj by",
                 line="have sees:", message="unknown index jj", caret="jj", did_you_mean="j"),
]
