"""Issue 17, W1: a reserved word declared as a name.  The contextual lexer
reads ``true`` as a name after ``env`` but as the constant in a formula, so
``env true : bool`` made every use of the variable the constant true, and a
refuted property was proved.  Every word the grammar reserves (a keyword the
parser accepts where it also accepts a name) is a located error wherever a name
is declared."""

from __future__ import annotations

import pytest

from reliability.support import BOTTLE, assert_input_error, in_process
from tr_proofs.syntax.parser import reserved_words

SEES_BOTTLE_ALWAYS = "G(exists D, R. bel see(bottle, D, R))"


def renamed(tmp_path, old: str, new: str, name: str = "renamed.tr"):
    path = tmp_path / name
    path.write_text(BOTTLE.read_text(encoding="utf-8").replace(old, new), encoding="utf-8")
    return path


def test_the_original_theory_refutes_the_property(capsys):
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", SEES_BOTTLE_ALWAYS)
    assert ran.code == 1 and "counterexample" in ran.text, ran


@pytest.mark.parametrize("word", ["true", "false", "until", "unless", "or"])
def test_an_env_variable_named_by_a_reserved_word_is_an_error_not_a_proof(capsys, tmp_path, word):
    theory = renamed(tmp_path, "bot_in_front", word)
    ran = in_process(capsys, "verify", theory, "--ltl", SEES_BOTTLE_ALWAYS)
    assert "proved" not in ran.out
    assert_input_error(ran, "renamed.tr:31:", f"'{word}' is a reserved word", "env variable")


def test_the_reserved_words_are_read_from_the_grammar():
    words = reserved_words()
    assert {"true", "false", "until", "unless", "or", "not", "bel", "do", "active", "forall", "exists",
            "always", "eventually", "next", "once", "mod", "in"} <= words
    assert "at" not in words and {"at", "define", "theorem", "e"} <= reserved_words("proof.lark")
    assert "bottle" not in words and "see" not in words


PROGRAM_DECLARATIONS = [
    ("percept", "percept see(thing, dist, dir)", "percept see(thing, dist, dir), true(num)"),
    ("action", "durative move(num), turn(dir, num)", "durative move(num), turn(dir, num), until(num)"),
    ("procedure", "tel get_close_to(thing)\nget_close_to(Th) {", "tel unless(thing)\nunless(Th) {"),
    ("type", "def dist ::= close | near | far", "def dist ::= close | near | far\ndef or ::= a | b"),
    ("enumeration value", "def dist ::= close | near | far", "def dist ::= close | near | false"),
    ("relation", "percept see(thing, dist, dir)", "percept see(thing, dist, dir)\nrel not(num)\nnot(X) <= X > 1"),
    ("global", "percept see(thing, dist, dir)", "percept see(thing, dist, dir)\nint once := 3"),
]


def test_a_label_may_be_any_word_since_it_is_always_in_brackets(capsys, tmp_path):
    # `(always)` and `(true)` are cited as labels, never read as formulas
    theory = renamed(tmp_path, "assume (5) sensor:", "assume (true) sensor:")
    assert in_process(capsys, "lint", theory).code == 0


@pytest.mark.parametrize("what,old,new", PROGRAM_DECLARATIONS, ids=[d[0] for d in PROGRAM_DECLARATIONS])
def test_a_reserved_word_cannot_be_declared_in_a_theory(capsys, tmp_path, what, old, new):
    assert old in BOTTLE.read_text(encoding="utf-8")
    theory = renamed(tmp_path, old, new)
    for command in (("lint", theory), ("verify", theory, "--ltl", "G true")):
        assert_input_error(in_process(capsys, *command), "renamed.tr:", "is a reserved word")


SCRIPT = '''theory "{theory}"
define {define} = exists D, R. bel see(bottle, D, R)
theorem {theorem}: G true
proof
  fix {state}
  have {fact}: true at {state}
  sorry
qed
'''


@pytest.mark.parametrize("field,word", [("define", "true"), ("define", "at"), ("theorem", "until"),
                                        ("state", "e"), ("state", "or"), ("fact", "false")])
def test_a_reserved_word_cannot_be_declared_in_a_proof_script(capsys, tmp_path, field, word):
    names = {"define": "sees", "theorem": "t", "state": "i", "fact": "h"}
    names[field] = word
    script = tmp_path / "names.trp"
    script.write_text(SCRIPT.format(theory=BOTTLE, **names), encoding="utf-8")
    ran = in_process(capsys, "check", script)
    assert "proved" not in ran.out
    # `at e` opens a position e(i): a state named e is misread at its use, a syntax error there
    assert_input_error(ran, "names.trp:", *(() if word == "e" else (f"'{word}' is a reserved word",)))


def test_a_quoted_reserved_word_is_still_reserved(capsys, tmp_path):
    theory = renamed(tmp_path, "bot_in_front :", "'true' :")
    assert_input_error(in_process(capsys, "lint", theory), "renamed.tr:31:", "'true' is a reserved word")


def test_a_temporal_letter_as_a_quantified_variable_is_an_error_where_it_is_read_as_the_operator(capsys):
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", "exists X. bel see(bottle, X, centre) & X = near")
    assert_input_error(ran, "--ltl:1:", "temporal operator next")
