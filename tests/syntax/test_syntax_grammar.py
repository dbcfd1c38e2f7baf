"""What the grammar reads, node by node: formulas, precedence, the keyword
generations, the paper's notation."""

from __future__ import annotations

from fractions import Fraction

import pytest

from tr_proofs.diagnostics import InputError
from tr_proofs.lang import ast as A
from tr_proofs.lang import formula as L
from tr_proofs.syntax.parser import parse_formula, parse_program, parse_term, parse_theory_text

p, q, r = L.Prop("p"), L.Prop("q"), L.Prop("r")


def V(name):
    return A.Var(name)


def N(value):
    return A.Num.of(value)


def call(name, *args):
    return A.Compound(name, tuple(args))


# ------------------------------------------------------------------ formulas


def test_a_leading_forall_covers_both_sides_of_entails():
    f = parse_formula("forall S. do turn(right, S) |- rot_spd = S")
    assert f == L.Forall((L.QVar("S"),), L.Entails(L.Do(call("turn", A.Atom("right"), V("S"))),
                                                   L.Compare("=", A.Atom("rot_spd"), V("S"))))


def test_temporal_letters_are_plain_variables_inside_bel_and_do():
    assert parse_formula("bel at_floor(G)") == L.Bel(A.Query(call("at_floor", V("G"))))
    assert parse_formula("do go(X, F, U, W)") == L.Do(call("go", V("X"), V("F"), V("U"), V("W")))
    assert parse_formula("active(serve(G), 2)") == L.Active(call("serve", V("G")), 2)


def test_primed_env_variables():
    assert parse_formula("rot_spd' = K") == L.Compare("=", L.EnvRef("rot_spd", True), V("K"))
    assert parse_formula("bumped'") == L.Prop("bumped", True)
    assert parse_formula("x = y'") == L.Compare("=", A.Atom("x"), L.EnvRef("y", True))


@pytest.mark.parametrize("text,expected", [
    ("p & q | r", L.Or(L.And(p, q), r)),
    ("p | q & r", L.Or(p, L.And(q, r))),
    ("p => q => r", L.Implies(p, L.Implies(q, r))),
    ("p | q => r", L.Implies(L.Or(p, q), r)),
    ("p => q <=> r", L.Iff(L.Implies(p, q), r)),
    ("p <=> q |- r", L.Entails(L.Iff(p, q), r)),
    ("p U q U r", L.Until(p, L.Until(q, r))),
    ("p U q W r", L.Until(p, L.Unless(q, r))),
    ("p W q & r", L.And(L.Unless(p, q), r)),
    ("not p U q", L.Until(L.Not(p), q)),
    ("G p & q", L.And(L.Always(p), q)),
    ("G F X p", L.Always(L.Eventually(L.Next(p)))),
    ("not G p", L.Not(L.Always(p))),
    ("forall X. p & q", L.Forall((L.QVar("X"),), L.And(p, q))),
    ("p & forall Y. q | r", L.And(p, L.Forall((L.QVar("Y"),), L.Or(q, r)))),
    ("(forall Y. q) | r", L.Or(L.Forall((L.QVar("Y"),), q), r)),
    ("exists D, R. bel see(bottle, D, R)",
     L.Exists((L.QVar("D"), L.QVar("R")), L.Bel(A.Query(call("see", A.Atom("bottle"), V("D"), V("R")))))),
    ("forall S: num, K. p", L.Forall((L.QVar("S", A.TypeName("num")), L.QVar("K")), p)),
    ("x + 1 * 2 = y", L.Compare("=", A.BinOp("+", A.Atom("x"), A.BinOp("*", N(1), N(2))), A.Atom("y"))),
    ("(x + 1) * 2 = y", L.Compare("=", A.BinOp("*", A.BinOp("+", A.Atom("x"), N(1)), N(2)), A.Atom("y"))),
    ("x - y - z >= 0", L.Compare(">=", A.BinOp("-", A.BinOp("-", A.Atom("x"), A.Atom("y")), A.Atom("z")), N(0))),
    ("-x < -1", L.Compare("<", A.UnOp("-", A.Atom("x")), N(-1))),
    ("(p)", p),
    ("((p & q))", L.And(p, q)),
    ("true & false", L.And(L.BoolConst(True), L.BoolConst(False))),
    ("do ()", L.Do(A.TupleTerm(()))),
    ("bel holding", L.Bel(A.Query(A.Atom("holding")))),
    ("bel (see(X, near, _) & not holding)",
     L.Bel(A.Conj((A.Query(call("see", V("X"), A.Atom("near"), V("_"))), A.Negation(A.Query(A.Atom("holding"))))))),
    ("bel (exists D see(bottle, D, _))", L.Bel(A.ExistsCond(("D",), A.Query(call("see", A.Atom("bottle"), V("D"), V("_")))))),
])
def test_formula_structure(text, expected):
    assert parse_formula(text) == expected


@pytest.mark.parametrize("unicode_text,ascii_text", [
    ("¬p ∧ q ∨ r", "not p & q or r"),
    ("~p", "not p"),
    ("p | q", "p or q"),
    ("p ⇒ q ⇔ r", "p => q <=> r"),
    ("∀S. do turn(right, S) ⊢ rot_spd = S", "forall S. do turn(right, S) |- rot_spd = S"),
    ("∃D. bel see(D)", "exists D. bel see(D)"),
    ("x ≠ 1 ∧ y ≤ 2 ∧ z ≥ 3", "x \\= 1 & y =< 2 & z >= 3"),
    ("x != 1", "x \\= 1"),
    ("always eventually next p", "G F X p"),
    ("p until q unless r", "p U q W r"),
])
def test_unicode_and_word_forms(unicode_text, ascii_text):
    assert parse_formula(unicode_text) == parse_formula(ascii_text)


@pytest.mark.parametrize("text,words", [
    ("p <=> q <=> r", "unexpected '<=>'"),
    ("p |- q |- r", "unexpected '|-'"),
    ("forall S. S", "the variable S is not a formula"),
    ("x + 1", "an arithmetic expression is not a formula"),
])
def test_formulas_that_are_rejected(text, words):
    with pytest.raises(InputError) as caught:
        parse_formula(text)
    assert words in str(caught.value)


# --------------------------------------------------------------------- terms


@pytest.mark.parametrize("text,expected", [
    ("A + B * C", A.BinOp("+", V("A"), A.BinOp("*", V("B"), V("C")))),
    ("A - B - C", A.BinOp("-", A.BinOp("-", V("A"), V("B")), V("C"))),
    ("A <> B <> C", A.BinOp("<>", V("A"), A.BinOp("<>", V("B"), V("C")))),
    ("A ++ B + C", A.BinOp("++", V("A"), A.BinOp("+", V("B"), V("C")))),
    ("X union Y inter Z", A.BinOp("union", V("X"), A.BinOp("inter", V("Y"), V("Z")))),
    ("X diff Y union Z", A.BinOp("union", A.BinOp("diff", V("X"), V("Y")), V("Z"))),
    ("X /\\ Y + Z", A.BinOp("+", A.BinOp("/\\", V("X"), V("Y")), V("Z"))),
    ("2 ** 3 ** 2", A.BinOp("**", N(2), A.BinOp("**", N(3), N(2)))),
    ("-X ** 2", A.UnOp("-", A.BinOp("**", V("X"), N(2)))),
    ("X ** -Y", A.BinOp("**", V("X"), A.UnOp("-", V("Y")))),
    ("#L ** 2", A.BinOp("**", A.UnOp("#", V("L")), N(2))),
    ("-X * Y", A.BinOp("*", A.UnOp("-", V("X")), V("Y"))),
    ("(Dir + 180) mod 360", A.BinOp("mod", A.BinOp("+", V("Dir"), N(180)), N(360))),
    ("-3", N(-3)),
    ("- 0.5", A.Num(Fraction(-1, 2), False, "-0.5")),
    ("$laps + 1", A.BinOp("+", A.UnOp("$", A.Atom("laps")), N(1))),
    ("robo@localhost", A.AgentHandle(A.Atom("robo"), None, A.Atom("localhost"))),
    ("[B,..Bs]", A.ListTerm((V("B"),), V("Bs"))),
    ("[B,..]", A.ListTerm((V("B"),), V("_"))),
    ("[B1, B2 | Bs]", A.ListTerm((V("B1"), V("B2")), V("Bs"))),
    ("f(a)(b)", A.Apply(call("f", A.Atom("a")), (A.Atom("b"),))),
    ("GraphR(N, M)", A.Apply(V("GraphR"), (V("N"), V("M")))),
    ("(a, b)", A.TupleTerm((A.Atom("a"), A.Atom("b")))),
    ("'Hello world'", A.Atom("Hello world")),
    ('"a \\"quoted\\" line\\n"', A.Str('a "quoted" line\n')),
    ("[X :: p(X)]", A.Comprehension("list", V("X"), A.Query(call("p", V("X"))))),
])
def test_term_structure(text, expected):
    assert parse_term(text) == expected


def test_an_open_list_is_read_from_its_tokens_not_its_text():
    assert parse_term("[a, b,.. % the rest\n ]") == A.ListTerm((A.Atom("a"), A.Atom("b")), V("_"))
    assert parse_term("[a,.. /* rest */ T]") == A.ListTerm((A.Atom("a"),), V("T"))


@pytest.mark.parametrize("target,expected", [
    ("bob", A.Atom("bob")),
    ("bob:main", A.AgentHandle(A.Atom("bob"), A.Atom("main"), None)),
    ("bob@host", A.AgentHandle(A.Atom("bob"), None, A.Atom("host"))),
    ("bob:main@host", A.AgentHandle(A.Atom("bob"), A.Atom("main"), A.Atom("host"))),
    ("Agent % who\n : T", A.AgentHandle(V("Agent"), V("T"), None)),
])
def test_message_targets(target, expected):
    (rule,) = parse_program(f"go() ~> hello to {target}").items
    assert rule.body.actions[0] == A.QSend(A.Atom("hello"), "to", expected)


def test_numbers_are_exact_and_keep_their_kind():
    three, three_point_0 = parse_term("3"), parse_term("3.0")
    assert three.value == three_point_0.value == 3
    assert three.is_int and not three_point_0.is_int


# ------------------------------------------------------------------ programs


def test_both_keyword_generations():
    old = parse_program("percept see(thing, dist, dir)\ndurative move(num)\ndiscrete beep()\n").items
    new = parse_program("tel_percept see(thing, dist, dir)\ntel_action move(num), beep()\n").items
    assert [d.kind for d in old] == ["percept", "durative", "discrete"]
    assert [d.kind for d in new] == ["tel_percept", "tel_action"]
    assert old[0].signatures == new[0].signatures


def test_the_papers_arrow_and_the_ascii_arrow_are_the_same():
    paper = parse_program("tel p()\np() {\n true ∼> turn(right, 0.5)\n}\n").items
    ascii_ = parse_program("tel p()\np() {\n true ~> turn(right, 0.5)\n}\n").items
    assert paper == ascii_


def test_an_open_enumeration():
    (td,) = parse_program("def thing ::= bottle | drop | ...").items
    assert td.body == A.EnumType((A.Atom("bottle"), A.Atom("drop")), open=True)


def test_ranges_constructors_and_macro_types():
    items = parse_program(
        "def block ::= (1 .. 16)\ndef slot ::= 0 .. 3\ndef msg ::= count(int) | stop()\ndef loc == table || block\n"
    ).items
    assert items[0].body == A.RangeType(1, 16) and items[1].body == A.RangeType(0, 3)
    assert items[2].body.values == (A.Compound("count", (A.Atom("int"),)), A.Compound("stop", ()))
    assert items[3].body == A.MacroType((A.TypeName("table"), A.TypeName("block")))


def test_a_teleor_rule_with_every_part():
    (proc,) = parse_program(
        "p(X) {\n  a(X) or_while b min_time 3 ~> [turn(left, 0.5):7, move(2)] ++ tell(X) ; n +:= 1\n"
        "  true ~+> msg(X) to bob\n}\n"
    ).items
    first, second = proc.rules
    assert first.while_kind == "or_while" and first.while_cond == A.Query(A.Atom("b")) and first.min_time == N(3)
    assert first.action.timed == ((call("turn", A.Atom("left"), N("0.5")), N(7)), (call("move", N(2)), None))
    assert first.pp == (A.QCall(call("tell", V("X"))), A.QAssign("n", "+:=", N(1)))
    assert second.pp_only and second.pp == (A.QSend(call("msg", V("X")), "to", A.Atom("bob")),)


def test_exists_in_a_guard_needs_parentheses():
    (rule,) = parse_program("r(X) <= a(X) & (exists Y b(X, Y))").items
    assert rule.body.items[1] == A.ExistsCond(("Y",), A.Query(call("b", V("X"), V("Y"))))


def test_conditions():
    (rule,) = parse_program(
        "r(X) <= not exists D see(X, D) & forall Y (p(Y) => q(X, Y)) & once (a & b) & X in [1, 2]"
    ).items
    neg, forall, once, member = rule.body.items
    assert neg == A.Negation(A.ExistsCond(("D",), A.Query(call("see", V("X"), V("D")))))
    assert forall == A.ForallCond(("Y",), A.Query(call("p", V("Y"))), A.Query(call("q", V("X"), V("Y"))))
    assert once == A.Once(A.Conj((A.Query(A.Atom("a")), A.Query(A.Atom("b")))))
    assert member == A.Comparison("in", V("X"), A.ListTerm((N(1), N(2))))


def test_comments_of_both_kinds():
    items = parse_program("% a line comment\ndef d ::= a | b /* a block\ncomment */ percept s(d) % trailing\n").items
    assert [type(i) for i in items] == [A.TypeDef, A.Declaration]


def test_theory_items():
    items = parse_theory_text(
        'import "robot.tr"\nenv rot_spd : num, bot : bool\nactuated rot_spd\ninit rot_spd = 0\n'
        "assume (frame) system: G p\nassume (Action) system: G q\nassume (ax_1) physics: F r\ntask go(bottle)\n"
    ).items
    assert items[0] == A.Import("robot.tr")
    assert items[1] == A.EnvDecl((A.EnvVar("rot_spd", A.TypeName("num")), A.EnvVar("bot", A.TypeName("bool"))))
    assert items[2] == A.Actuated(("rot_spd",))
    assert items[3] == A.Init(L.Compare("=", A.Atom("rot_spd"), N(0)))
    assert [(a.label, a.kind) for a in items[4:7]] == [("frame", "system"), ("Action", "system"), ("ax_1", "physics")]
    assert items[7] == A.Task(call("go", A.Atom("bottle")))
