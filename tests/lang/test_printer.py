"""The printer writes TeleoR as a person would: the fewest parentheses the
grammar needs, terms as ``turn(right, 0.5)``, Unicode on request."""

from __future__ import annotations

from fractions import Fraction
from pathlib import Path

import pytest

from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import (
    print_condition,
    print_formula,
    print_item,
    print_module,
    print_number,
    print_qactions,
    print_tel_action,
    print_term,
    print_type,
)
from tr_proofs.lang import formula as L
from tr_proofs.syntax.parser import parse_formula, parse_module_file, parse_program, parse_term, parse_theory_text

DATA = Path(__file__).resolve().parent.parent / "data"


@pytest.mark.parametrize("text,printed", [
    ("((p & q) | r)", "p & q or r"),
    ("p & (q | r)", "p & (q or r)"),
    ("(p => q) => r", "(p => q) => r"),
    ("p => (q => r)", "p => q => r"),
    ("(p <=> q) <=> r", "(p <=> q) <=> r"),
    ("(p |- q) & r", "(p |- q) & r"),
    ("(a U b) U c", "(a U b) U c"),
    ("a U (b W c)", "a U b W c"),
    ("(not a) U b", "not a U b"),
    ("not (a U b)", "not (a U b)"),
    ("(forall X. p) & q", "(forall X. p) & q"),
    ("q & (forall X. p)", "q & forall X. p"),
    ("q & (forall X. p) | r", "q & (forall X. p) or r"),
    ("not (forall X. p & q)", "not forall X. p & q"),
    ("(not (forall X. p)) & q", "not (forall X. p) & q"),
    ("G (p => F q)", "G(p => F q)"),
    ("G (F (X p))", "G F X p"),
    ("forall S. (do turn(right, S)) |- rot_spd = S", "forall S. do turn(right, S) |- rot_spd = S"),
    ("not (exists S. do move(S)) |- fwd_spd = 0", "not (exists S. do move(S)) |- fwd_spd = 0"),
    ("x + (y * 2) = 3", "x + y * 2 = 3"),
    ("(x + y) * 2 = 3", "(x + y) * 2 = 3"),
    ("x - (y - z) = 0", "x - (y - z) = 0"),
    ("(x - y) - z = 0", "x - y - z = 0"),
    ("x = - 1", "x = -1"),
    ("rot_spd' = K", "rot_spd' = K"),
    ("forall S: num, K. S = K", "forall S: num, K. S = K"),
    ("bel (see(X))", "bel see(X)"),
    ("bel (a & not b)", "bel (a & not b)"),
    ("bel (exists D see(D))", "bel (exists D see(D))"),
    ("active(get_close_to(bottle), 4)", "active(get_close_to(bottle), 4)"),
    ("x != 1", "x \\= 1"),
])
def test_formulas_print_with_the_fewest_parentheses(text, printed):
    assert print_formula(parse_formula(text)) == printed


@pytest.mark.parametrize("text,printed", [
    ("forall S. do turn(right, S) |- rot_spd = S", "∀S. do turn(right, S) ⊢ rot_spd = S"),
    ("not p & q | r => s <=> t", "¬p ∧ q ∨ r ⇒ s ⇔ t"),
    ("exists D, R. bel see(bottle, D, R)", "∃D, R. bel see(bottle, D, R)"),
    ("x \\= 1 & y =< 2 & z >= 3", "x ≠ 1 ∧ y ≤ 2 ∧ z ≥ 3"),
    ("G(((rot_spd = 0.5 & fwd_spd = 0) W bot_in_front) => F bot_in_front)",
     "G((rot_spd = 0.5 ∧ fwd_spd = 0) W bot_in_front ⇒ F bot_in_front)"),
])
def test_unicode_printing(text, printed):
    f = parse_formula(text)
    assert print_formula(f, unicode=True) == printed
    assert parse_formula(printed) == f


def test_resolved_env_references_print_as_names():
    f = L.And(L.Compare("=", L.EnvRef("rot_spd", True), A.Var("K")), L.Compare("<", L.EnvRef("fwd_spd"), A.Num.of(1)))
    assert print_formula(f) == "rot_spd' = K & fwd_spd < 1"
    assert print_term(L.EnvRef("rot_spd", True)) == "rot_spd'"


@pytest.mark.parametrize("text,printed", [
    ("turn(right,0.5)", "turn(right, 0.5)"),
    ("(a - b) - c", "a - b - c"),
    ("a - (b - c)", "a - (b - c)"),
    ("a <> (b <> c)", "a <> b <> c"),
    ("(a <> b) <> c", "(a <> b) <> c"),
    ("2 ** 3 ** 2", "2 ** 3 ** 2"),
    ("(2 ** 3) ** 2", "(2 ** 3) ** 2"),
    ("-(X ** 2)", "-X ** 2"),
    ("(-X) ** 2", "(-X) ** 2"),
    ("(-3) + X", "(-3) + X"),
    ("X - (-3)", "X - (-3)"),
    ("(X union Y) inter Z", "(X union Y) inter Z"),
    ("#(L) * 2", "#L * 2"),
    ("#(-X)", "#(-X)"),
    ("[a, b,..T]", "[a, b,..T]"),
    ("[a,..]", "[a,..]"),
    ("[a | T]", "[a | T]"),
    ("[ X :: p(X) & X > 1 ]", "[X :: p(X) & X > 1]"),
    ("f(a)(b)", "f(a)(b)"),
    ("F(a, G)", "F(a, G)"),
    ("$laps+1", "$laps + 1"),
    ("robo @ localhost", "robo@localhost"),
    ("'Hello world'", "'Hello world'"),
    ("'it\\'s'", "'it\\'s'"),
    ('"two\\nlines"', '"two\\nlines"'),
    ("3.0", "3.0"),
    ("()", "()"),
])
def test_terms_print_as_teleor(text, printed):
    assert print_term(parse_term(text)) == printed


def test_numbers_from_the_solver():
    assert [print_number(Fraction(n, d)) for n, d in [(1, 2), (-3, 1), (1, 3), (7, 8), (-1, 20)]] == \
        ["0.5", "-3", "1/3", "0.875", "-0.05"]
    assert print_term(A.Num(Fraction(3), False)) == "3.0"


@pytest.mark.parametrize("guard,printed", [
    ("see(Th,near,_)&not holding", "see(Th, near, _) & not holding"),
    ("not exists D see(Th, D, _)", "not exists D see(Th, D, _)"),
    ("not exists D (see(Th, D, _) & D > 1)", "not exists D (see(Th, D, _) & D > 1)"),
    ("not (a & b)", "not (a & b)"),
    ("(a & b) & c", "(a & b) & c"),
    ("a & (b & c)", "a & (b & c)"),
    ("once (a & b)", "once (a & b)"),
    ("forall X (p(X) => exists Y q(X, Y))", "forall X (p(X) => exists Y q(X, Y))"),
    ("forall X (p(X) & r => q(X))", "forall X (p(X) & r => q(X))"),
    ("(exists Y b(Y)) & a", "(exists Y b(Y)) & a"),
    ("Path =? _ <>? [R, N] <>? _ & a", "Path =? _ <>? [R, N] <>? _ & a"),
])
def test_conditions_print_with_the_parentheses_they_need(guard, printed):
    (rule,) = parse_program(f"r <= {guard}").items
    assert print_condition(rule.body) == printed


CANONICAL_ITEMS = [
    "def thing ::= bottle | drop | ...",
    "def block ::= (1 .. 16)",
    "def slot ::= 0 .. 3",
    "def msg ::= count(int) | stop() | f(list(?int), T, (a, b))",
    'def greeting ::= "hi" | "ho" "two ways to say hello"',
    "def loc == table || block",
    "def tree(T) == list(T)",
    "percept see(thing, dist, dir)",
    "tel_percept holding(arm, block), on(block, block)",
    "durative move(num), turn(dir, num)",
    "discrete beep()",
    "tel_action pickup(arm, block, table)",
    "teleor action wave(num)",
    "rel stack(?list(block), ?table), clear(!block)",
    'fun f(X: ?int default 3, fun(num) -> num) -> int "doc"',
    "dyn seen_at(thing, ??)",
    "int laps := 0",
    "num cruise := -1.5",
    "?- go()",
    "on_top(B)",
    "r(X) :: a(X) <= b(X)",
    "f(X) :: X > 0 -> X * 2",
    "f(a)(b) -> c",
    "go() ~> hello to bob@host ; n +:= 1 ; {} ; {a ; b} ; ?(exists X p(X)) ; forall X {p(X) ~> q(X)}",
    "go() ~> case {a ~> b  c & d ~> e ; f}",
    'import "robot.tr"',
    "env rot_spd : num, bot_in_front : bool",
    "actuated rot_spd, fwd_spd",
    "init rot_spd = 0 & not bot_in_front",
    "assume (1) action: forall S. do turn(right, S) |- rot_spd = S",
    "assume (frame) system: G rot_spd' = rot_spd",
    "task get_close_to(bottle)",
]


@pytest.mark.parametrize("source", CANONICAL_ITEMS)
def test_items_print_in_canonical_form(source):
    (item,) = parse_theory_text(source).items
    assert print_item(item) == source


def test_a_procedure_prints_one_rule_a_line():
    source = (
        "tel p(Th)\n"
        "p(Th) {\n"
        "    see(Th, close, _) ~> ()\n"
        "    >>>\n"
        "    bump commit_while not clear min_time 2 ~> [turn(left, 0.5):3, move(-0.5)]\n"
        "    <<<\n"
        "    see(Th, _, Dir) or_while min_time 1 ~> (move(1), turn(Dir, 0.5)) ++ tell(Th) ; n := 1\n"
        "    low(B) ~+> warn(B) to base\n"
        "    true ~> {beep ; flash}\n"
        "}\n"
    )
    source = source.replace("~> {beep ; flash}", "~> () ++ {beep ; flash}")
    assert print_module(parse_program(source).items) == source


def test_empty_and_trailing_reactive_blocks():
    (proc,) = parse_program("p() {\n a ~> b\n >>>\n <<<\n}\n").items
    assert proc.reactive == (1, 1)
    assert print_item(proc) == "p() {\n    a ~> b\n    >>>\n    <<<\n}"


def test_actions_alone():
    (proc,) = parse_program("p() {\n a ~> [x:1, y] ++ m to n ; k := 2\n b ~> ()\n}").items
    assert print_tel_action(proc.rules[0].action) == "[x:1, y]"
    assert print_qactions(proc.rules[0].pp) == "m to n ; k := 2"
    assert print_tel_action(proc.rules[1].action) == "()"


def test_types():
    assert print_type(A.CodeType("fun", (A.TypeName("num"),), A.TypeName("num"))) == "fun(num) -> num"
    assert print_type(A.ModedType("?", A.TypeName("list", (A.TypeName("int"),)))) == "?list(int)"
    assert print_type(A.ModedType("??", None)) == "??"


EXAMPLE1_PRINTED = """\
def thing ::= bottle | drop | ...
def dir ::= left | centre | right
def dist ::= close | near | far
percept see(thing, dist, dir)
durative move(num), turn(dir, num)

tel get_close_to(thing)
get_close_to(Th) {
    see(Th, close, _) ~> ()
    see(Th, near, _) ~> approach_until(close, Th, 3.0, 1.0)
    see(Th, far, _) ~> approach_until(near, Th, 4.5, 0.5)
    true ~> turn(right, 0.5)
}

tel approach_until(dist, thing, num, num)
approach_until(Dist, Th, Fs, Ts) {
    see(Th, Dist, _) ~> ()
    see(Th, _, centre) ~> move(Fs)
    see(Th, _, Dir) ~> move(Fs), turn(Dir, Ts)
}
"""


def test_the_papers_example_prints_as_a_program_file():
    assert print_module(parse_module_file(str(DATA / "example1_verbatim.qlg"))) == EXAMPLE1_PRINTED


def test_the_syntax_tour_round_trips_and_prints_stably():
    module = parse_module_file(str(DATA / "syntax_tour.tr"))
    text = print_module(module)
    again = parse_theory_text(text)
    assert again.items == module.items
    assert print_module(again) == text
