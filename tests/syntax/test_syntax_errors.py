"""Syntax errors read as TeleoR: FILE:LINE:COL: error: message, the line, a caret."""

from __future__ import annotations

import re

import pytest

from tr_proofs.diagnostics import Diagnostic, InputError
from tr_proofs.lang import ast as A
from tr_proofs.syntax.parser import parse_formula, parse_module_file, parse_program, parse_theory_text

PARSERS = {"program": parse_program, "theory": parse_theory_text, "formula": parse_formula}
LARK_WORDS = re.compile(r"__ANON|\bLPAR\b|\bRPAR\b|\bVBAR\b|\bLBRACE\b|\bRBRACE\b|\$END|Token\(|\bNAME\b|\bVAR\b")


def syntax_error(text: str, kind: str = "program", path: str = "robot.qlg") -> Diagnostic:
    with pytest.raises(InputError) as caught:
        PARSERS[kind](text, path)
    (diagnostic,) = caught.value.diagnostics
    return diagnostic


def at(d: Diagnostic) -> tuple[int, int]:
    return d.span.line, d.span.column


# (id, kind, text, (line, column), words the message must contain)
MISTAKES = [
    ("missing arrow before a call", "program",
     "tel p()\np() {\n    see(X) move(1)\n}\n", (3, 12), ["missing '~>'", "'move'"]),
    ("missing arrow after a comparison", "program",
     "tel p()\np() {\n    true ~> ()\n    see(X, D) & D < 2 turn(left)\n}\n", (4, 23), ["missing '~>'"]),
    ("missing arrow before ()", "program",
     "tel p()\np() {\n    see(X) & X > 2 ()\n}\n", (4, 1), ["missing '~>'"]),
    ("-> instead of ~>", "program",
     "tel p()\np() {\n    see(X) -> move(1)\n}\n", (3, 12), ["'~>'", "not '->'"]),
    ("unclosed { before the next item", "program",
     "tel p()\np() {\n    see(X) ~> move(1)\n\ntel q()\nq() {\n  true ~> ()\n}\n", (5, 1),
     ["unclosed '{'", "line 2, column 5", "'tel'"]),
    ("unclosed { at the end of the file", "program",
     "tel p()\np() {\n    see(X) ~> move(1)\n", (2, 5), ["unclosed '{'", "file ends"]),
    ("unclosed ( in a guard", "program",
     "rel r(int)\nr(X) <= foo(X & bar(X)\n", (2, 15), ["'(' at line 2, column 12 is not closed", "')'"]),
    ("unclosed ( in a declaration", "program",
     "percept see(thing, dist\ndurative move(num)\n", (2, 1), ["'(' at line 1, column 12 is not closed"]),
    ("unclosed [ in a list", "program",
     "rel r(int)\nr(X) <= X = [a, b\nrel q(int)\n", (3, 1), ["'[' at line 2, column 13 is not closed", "']'"]),
    ("missing ) before ~>", "program",
     "tel p()\np() {\n    see(X, Y ~> move(1)\n}\n", (3, 14), ["'(' at line 3, column 8 is not closed", "')'"]),
    ("unclosed ( at the end of the file", "program",
     "percept see(thing, dist, dir\n", (1, 12), ["unclosed '('", "')'"]),
    ("| for || in a macro type", "program",
     "def table ::= t1 | t2\ndef loc == table | block\n", (2, 18), ["'||'", "not '|'"]),
    ("| for || after a compound type", "program",
     "def loc == list(block) | table\n", (1, 24), ["'||'"]),
    ("| in a condition", "program",
     "rel r(int)\nr(X) <= a(X) | b(X)\n", (2, 14), ["no 'or'"]),
    ("or in a condition", "program",
     "rel r(int)\nr(X) <= a(X) or b(X)\n", (2, 14), ["no 'or'"]),
    ("Prolog :-", "program", "r(X) :- a(X)\n", (1, 6), ["<="]),
    ("= in a type definition", "program", "def dir = left | right\n", (1, 9), ["::=", "=="]),
    ("extra }", "program", "tel p()\np() {\n    true ~> ()\n}\n}\n", (5, 1), ["'}'"]),
    ("X as a variable", "formula", "exists X. bel see(X) & X = 1", (1, 24), ["'X'", "temporal operator next", "variable"]),
    ("F as a variable", "formula", "forall F. F > 0.5", (1, 11), ["'F'", "eventually"]),
    ("G as a variable in a theory", "theory",
     "env x : num\nassume (s) system: forall G. G + 1 = x\n", (2, 30), ["'G'", "always"]),
    ("assumption without ':'", "theory", "assume (1) sensor bot |- bel see(a)\n", (1, 19), ["':'", "assume (label) kind: formula"]),
    ("assumption without a label", "theory", "assume sensor: bot |- bel see(a)\n", (1, 8), ["label"]),
    ("env without ':'", "theory", "env rot_spd num\n", (1, 13), ["':'", "env"]),
    ("missing arrow in a theory file", "theory",
     "env x : num\ntel p()\np() {\n    see(X) move(1)\n}\n", (4, 12), ["missing '~>'"]),
    ("| for || in a theory file", "theory", "def loc == table | block\n", (1, 18), ["'||'"]),
    ("formula cut short", "formula", "p &", (1, 4), ["end of file", "expected a formula"]),
    ("exists at the start of a guard", "program",
     "tel p()\np() {\n    exists D see(D) ~> ()\n}\n", (3, 5), ["'exists' cannot start a condition", "(exists D"]),
    ("exists inside a rule body", "program", "r(X) <= a(X) & exists Y b(Y)\n", (1, 16), ["'exists'"]),
    ("a bracket read as a call's arguments", "program",
     "tel p()\np() {\n    x ~> stop\n    (a & b) & c ~> go\n}\n", (4, 8),
     ["'(' at line 4, column 5 is not closed", "continuing the line before", "true &"]),
    ("stray character", "program", "tel p()\np() {\n    true ~> ()\n}\n€\n", (5, 1), ["'€'"]),
    ("unicode connective in a guard", "program", "rel r(int)\nr(X) <= a(X) ∧ b(X)\n", (2, 14), ["'&'"]),
    ("unterminated string", "program", 'rel r(string)\nr("abc)\n', (2, 3), ["unterminated string"]),
    ("a call as a formula", "formula", "G(see(bottle, near, centre) => F bot)", (1, 3),
     ["see(...) is a call", "formula cannot use one"]),
    ("a built-in function in a formula", "formula", "G(abs(x) >= 0)", (1, 3), ["abs(...) is a call"]),
    ("a call in an assumption", "theory", "env bot : bool\nassume (5) sensor: bot |- see(bottle, near, centre)\n", (2, 27),
     ["see(...) is a call"]),
]


@pytest.mark.parametrize("kind,text,where,words", [m[1:] for m in MISTAKES], ids=[m[0] for m in MISTAKES])
def test_usual_mistakes_are_named(kind, text, where, words):
    d = syntax_error(text, kind)
    assert d.severity == "error"
    assert at(d) == where, d.render()
    rendered = d.render()
    for word in words:
        assert word in rendered, rendered
    assert not LARK_WORDS.search(rendered), rendered


def test_a_diagnostic_renders_file_line_column_source_and_caret():
    d = syntax_error("tel p()\np() {\n    see(X) move(1)\n}\n", path="robots/bad.qlg")
    lines = d.render().splitlines()
    assert lines[0].startswith("robots/bad.qlg:3:12: error: missing '~>'")
    assert lines[1] == "        see(X) move(1)"
    assert lines[2] == "    " + " " * 11 + "^~~~"


def test_the_error_is_reported_in_the_rule_where_it_is_not_only_the_first():
    text = "tel p()\np() {\n    a ~> b\n    c ~> d\n    e(X) f(X)\n}\n"
    d = syntax_error(text)
    assert at(d) == (5, 10) and "missing '~>'" in d.message


def test_temporal_letters_stay_variables_outside_formulas():
    # in programs G, F, X, U, W are ordinary variables, and inside bel/do too
    program = parse_program("rel at(int)\nok(G, F, X, U, W) <= at(G) & at(F) & X = U & W = 1\n")
    assert len(program.items) == 2
    formula = parse_formula("bel at_floor(G) & do go(X, F)")
    assert formula is not None


@pytest.mark.parametrize("text", ["p & & q", "G", "forall S.", "(p", "bel", "do", "active(c)", "x = ", "p q"])
def test_malformed_formulas_have_positions(text):
    d = syntax_error(text, "formula")
    assert d.span is not None and d.span.line == 1 and d.span.column >= 1
    assert not LARK_WORDS.search(d.render()), d.render()


# ----------------------------------------------------------- files that cannot be read


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.qlg"
    with pytest.raises(InputError) as caught:
        parse_module_file(str(path))
    assert caught.value.diagnostics[0].message == f"{path}: no such file"


def test_directory(tmp_path):
    with pytest.raises(InputError) as caught:
        parse_module_file(str(tmp_path))
    assert "is a directory" in caught.value.diagnostics[0].message


def test_invalid_utf8_names_its_line_and_column(tmp_path):
    path = tmp_path / "latin1.qlg"
    path.write_bytes(b"def dir ::= left | right\n% caf\xe9 ok\npercept see(dir)\n")
    with pytest.raises(InputError) as caught:
        parse_module_file(str(path))
    d = caught.value.diagnostics[0]
    assert "invalid UTF-8" in d.message and "0xe9" in d.message
    assert at(d) == (2, 6)
    assert d.render().startswith(f"{path}:2:6: error: invalid UTF-8")


def test_invalid_utf8_column_counts_characters_not_bytes(tmp_path):
    path = tmp_path / "mixed.qlg"
    path.write_bytes("% ∼> é\n".encode("utf-8") + b"% \xff\n")
    with pytest.raises(InputError) as caught:
        parse_module_file(str(path))
    assert at(caught.value.diagnostics[0]) == (2, 3)


@pytest.mark.parametrize("content", ["", "   \n\n", "\t"])
def test_empty_file(tmp_path, content):
    path = tmp_path / "empty.qlg"
    path.write_text(content)
    with pytest.raises(InputError) as caught:
        parse_module_file(str(path))
    d = caught.value.diagnostics[0]
    assert d.message == "the file is empty" and at(d) == (1, 1)


def test_a_file_of_comments_only_is_an_empty_program(tmp_path):
    path = tmp_path / "comments.qlg"
    path.write_text("% nothing here yet\n/* nor here */\n")
    assert parse_module_file(str(path)).items == ()


def test_absurd_numbers_are_rejected_not_computed():
    d = syntax_error("num big := 1e999999999\n")
    assert "out of range" in d.message and at(d) == (1, 12)


def test_deep_nesting_is_an_error_not_a_crash():
    text = "rel r(int)\nr(X) <= X = " + "[" * 3000 + "1" + "]" * 3000 + "\n"
    d = syntax_error(text)
    assert "nested more than 100 deep" in d.message and at(d)[0] == 2 and 100 < at(d)[1] < 115


def test_redundant_brackets_do_not_nest():
    text = "rel r(int)\nr(X) <= X = " + "(" * 3000 + "1" + ")" * 3000 + "\n"
    (_, rule) = parse_program(text).items
    assert rule.body.right == A.Num.of(1)



def test_the_hint_for_a_function_in_a_formula_says_formulas_have_no_function_calls():
    d = syntax_error("G(abs(x) >= 0)", "formula")
    assert "no function calls" in d.hint and "bel (" in d.hint
    assert "bel see(...)" in syntax_error("G(see(a) => F b)", "formula").hint
