"""Theory formulas: names, types of quantified variables, and the parts each
kind of assumption may hold (tr_proofs.logic.resolve)."""

from __future__ import annotations

import pytest

from tr_proofs.diagnostics import DiagnosticSink, InputError
from tr_proofs.lang import ast as A
from tr_proofs.lang import formula as L
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.syntax.parser import parse_formula, parse_theory_text

PROGRAM = """\
def thing ::= bottle | drop | ...
def dir ::= left | centre | right
def dist ::= close | near | far
percept see(thing, dist, dir)
durative move(num), turn(dir, num)
tel get_close_to(thing)
get_close_to(Th) {
    see(Th, close, _) ~> ()
    see(Th, _, Dir) ~> approach(Th, Dir)
    true ~> turn(right, 0.5)
}
tel approach(thing, dir)
approach(Th, Dir) { true ~> move(1.0), turn(Dir, 0.5) }
tel spare()
spare() { true ~> () }
env rot_spd : num, fwd_spd : num, bot_in_front : bool, count : int, heading : dir
"""
PROGRAM_LINES = PROGRAM.count("\n")


def resolved(extra: str):
    """The theory PROGRAM + ``extra`` and its diagnostics (nothing raised)."""
    module = parse_theory_text(PROGRAM + extra, "t.tr")
    sink = DiagnosticSink()
    theory = theory_from_modules("t.tr", [module], sink=sink)
    return theory, sink


def errors(extra: str):
    return resolved(extra)[1].errors


def warnings(extra: str):
    return resolved(extra)[1].warnings


def assert_message(diags, *fragments, line=None):
    for d in diags:
        if all(f in d.message for f in fragments) and (line is None or d.span.line == line):
            return d
    raise AssertionError(f"no diagnostic with {fragments} in {[d.message for d in diags]}")


LAST = PROGRAM_LINES + 1  # the line of a one-line ``extra``


# ------------------------------------------------------------ parts per kind


@pytest.mark.parametrize("assumption", [
    "assume (s) sensor: bot_in_front |- exists D, R. bel see(bottle, D, R)",
    "assume (s) sensor: rot_spd > 0 & heading = left |- bel see(drop, near, left)",
    "assume (a) action: forall S. do turn(right, S) |- rot_spd = S",
    "assume (a) action: not (exists S. do move(S)) |- fwd_spd = 0",
    "assume (a) action: bel see(bottle, close, centre) & do move(1.0) |- fwd_spd = 1.0",
    "assume (a) action: active(get_close_to(bottle), 3) |- bot_in_front",
    "assume (p) physics: G(rot_spd = 0.5 => F bot_in_front)",
    "assume (p) physics: (fwd_spd = 0) U bot_in_front",
    "assume (y) system: forall K. G(rot_spd' = K => X(rot_spd = K))",
    "assume (y) system: G(do turn(right, 0.5) => F bel see(bottle, near, centre))",
    "init rot_spd = 0 & fwd_spd = 0",
])
def test_allowed_parts(assumption):
    assert errors(assumption) == []


@pytest.mark.parametrize("assumption, fragment", [
    ("assume (s) sensor: bel see(bottle, near, left) |- bot_in_front", "bel is not allowed in the left of a sensor assertion"),
    ("assume (s) sensor: bot_in_front |- rot_spd = 0", "not allowed in the right of a sensor assertion"),
    ("assume (s) sensor: do move(1.0) |- bel see(bottle, near, left)", "do is not allowed in the left of a sensor"),
    ("assume (s) sensor: bot_in_front", "a sensor assumption has the form E |- P"),
    ("assume (a) action: rot_spd = 0 |- fwd_spd = 0", "not allowed in the left of an action assertion"),
    ("assume (a) action: do move(1.0) |- bel see(bottle, near, left)", "bel is not allowed in the right of an action"),
    ("assume (a) action: do move(1.0) |- fwd_spd' = 1.0", "a primed variable (fwd_spd') is not allowed"),
    ("assume (a) action: do move(1.0) |- G(fwd_spd = 1.0)", "a temporal operator is not allowed"),
    ("assume (p) physics: G(bel see(bottle, near, left))", "bel is not allowed in physics"),
    ("assume (p) physics: G(do move(1.0) => bot_in_front)", "do is not allowed in physics"),
    ("assume (p) physics: G(rot_spd' = 0)", "a primed variable (rot_spd') is not allowed in physics"),
    ("assume (y) system: bot_in_front |- bel see(bottle, near, left)", "|- belongs to sensor and action assumptions only"),
    ("assume (z) wishful: G(bot_in_front)", "unknown assumption kind 'wishful'"),
])
def test_forbidden_parts(assumption, fragment):
    assert_message(errors(assumption), fragment)


# ------------------------------------------------------------ names


def test_undeclared_environment_variable():
    d = assert_message(errors("assume (p) physics: G(speed = 0)"), "undeclared environment variable or value speed", line=LAST)
    assert "rot_spd" in d.hint


def test_undeclared_bare_name():
    assert_message(errors("assume (p) physics: G(bumped)"), "undeclared environment variable bumped", line=LAST)


def test_a_number_variable_cannot_stand_alone():
    assert_message(errors("assume (p) physics: G(rot_spd)"), "only a bool env variable can stand alone")


def test_env_variable_of_an_unknown_type():
    assert_message(errors("env weight : widget"), "environment variable weight has type widget")


def test_unknown_percept_in_bel():
    d = assert_message(errors("assume (s) sensor: bot_in_front |- bel sees(bottle, near, left)"),
                       "undefined percept or relation sees/3")
    assert "see" in d.hint


def test_builtins_in_bel():
    assert errors("assume (s) sensor: bot_in_front |- bel (see(bottle, D, R) & member(D, [near, close]))") == []
    assert_message(errors("assume (s) sensor: bot_in_front |- bel member(near)"), "built-in relation member takes 2 arguments")


def test_value_outside_an_enumeration_in_bel_and_do():
    assert_message(errors("assume (s) sensor: bot_in_front |- bel see(bottle, nearish, left)"),
                   "nearish is not a value of type dist")
    assert_message(errors("assume (a) action: do turn(up, 0.5) |- rot_spd = 0.5"), "up is not a value of type dir")


def test_active_rule_out_of_range_and_unreachable_calls():
    assert_message(errors("assume (y) system: G(active(get_close_to(bottle), 5) => bot_in_front)"),
                   "get_close_to has 3 rules; there is no rule 5")
    ws = warnings("task get_close_to(bottle)\nassume (y) system: G(active(spare(), 1) => bot_in_front)")
    assert_message(ws, "spare is not reachable from the task get_close_to")
    assert warnings("task get_close_to(bottle)\nassume (y) system: G(active(approach(bottle, left), 1) => bot_in_front)") == []


# ------------------------------------------------------------ quantified variables


def test_reserved_variable_names_have_a_hint():
    d = assert_message(errors("assume (y) system: forall G. G(rot_spd' = G => X(rot_spd = G))"),
                       "a quantified variable may not be named G")
    assert d.hint and "rename" in d.hint


@pytest.mark.parametrize("name", ["F", "X", "U", "W"])
def test_every_temporal_letter_is_reserved(name):
    assert_message(errors(f"assume (a) action: forall {name}: num. do turn(right, {name}) |- rot_spd = {name}"),
                   f"may not be named {name}")


def test_types_are_inferred():
    theory, sink = resolved(
        "assume (a) action: forall S. do turn(right, S) |- rot_spd = S\n"
        "assume (s) sensor: bot_in_front |- exists D, R. bel see(bottle, D, R)\n"
        "assume (y) system: forall K, N. G(rot_spd' = K & count = N => X(rot_spd = K))\n")
    assert sink.errors == []
    types = {}
    for a in theory.assumptions:
        for g in L.subformulas(a.formula):
            if isinstance(g, (L.Forall, L.Exists)):
                for v in g.vars:
                    types[v.name] = v.type
    assert types == {"S": A.TypeName("num"), "D": A.TypeName("dist"), "R": A.TypeName("dir"),
                     "K": A.TypeName("num"), "N": A.TypeName("int")}


def test_an_uninferable_type_says_how_to_annotate():
    d = assert_message(errors("assume (y) system: forall K. G(K = K)"), "cannot infer the type of K")
    assert "K: num" in d.hint
    assert errors("assume (y) system: forall K: num. G(K = K)") == []


def test_a_variable_used_at_two_types():
    assert_message(errors("assume (y) system: forall K. G(heading = K & rot_spd = K)"), "K is used at different types")


def test_a_physics_X_is_warned_about():
    ws = warnings("assume (p) physics: G(bot_in_front => X bot_in_front)")
    assert_message(ws, "X in a physics assumption is a half-step", line=LAST)
    assert warnings("assume (y) system: G(bot_in_front => X bot_in_front)") == []


# ------------------------------------------------------------ properties


def test_resolve_property():
    theory, sink = resolved("")
    f = resolve_property(theory, parse_formula("G(rot_spd' = 0 => F bot_in_front)"))
    refs = [t for g in L.subformulas(f) if isinstance(g, L.Compare) for t in (g.left, g.right) if isinstance(t, L.EnvRef)]
    assert [(r.name, r.primed) for r in refs] == [("rot_spd", True)]
    with pytest.raises(InputError) as info:
        resolve_property(theory, parse_formula("G(speed = 0)"))
    assert "speed" in str(info.value)
