"""The rest of TeleoR 1.0's syntax (issue 16): fullstop terminators, the older
``name : act(...)`` declarations, operator constructor names, signed ranges,
the ``@`` mode, ``dyn_term``, set terms, ``N of``, ``listof``, ``query_at``
and the QuLog actions ``wait``, ``wait_case``, ``receive``, ``from``,
``try``/``except``, ``repeat``/``until``, ``atomic_action``.

Each parses to its node, prints back as source that parses to the same tree,
and lint checks it; verification refuses what it does not encode."""

from __future__ import annotations

from pathlib import Path

import pytest

from tr_proofs.cli import main
from tr_proofs.diagnostics import UnsupportedError
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import print_module
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_module_file, parse_program

DATA = Path(__file__).resolve().parent / "data"


def items(text: str) -> tuple:
    return parse_program(text, "<test>").items


def round_trips(text: str) -> str:
    parsed = items(text)
    printed = print_module(parsed)
    assert items(printed) == parsed, printed
    return printed


def only(text: str):
    (item,) = items(text)
    return item


def body_action(text: str) -> A.QAction:
    """The one action of ``a() ~> ACTION``."""
    rule = only("a() ~> " + text)
    (q,) = rule.body.actions
    return q


def guard(text: str) -> A.Condition:
    return only("r(X) <= " + text).body


# --------------------------------------------------------------- fullstops


def test_fullstops_end_items_and_rules_and_are_dropped():
    with_stops = "def d ::= a | b.\nrel r(?d).\nr(a).\nregion_name(0, unknown).\np() {\n  r(X) ~> go(X).\n  true ~> ().\n}.\n?- p().\n"
    without = with_stops.replace(".\n", "\n")
    assert items(with_stops) == items(without)
    assert len(items(with_stops)[4].rules) == 2


def test_a_program_with_fullstop_terminators_lints_clean(capsys):
    assert main(["lint", str(DATA / "fullstops.qlg")]) == 0
    assert "0 errors, 0 warnings" in capsys.readouterr().out


def test_a_float_before_a_fullstop_is_still_a_float():
    (fact,) = items("p(2.5).")
    assert fact.head.args[0] == A.Num.of("2.5")
    (fact,) = items("p(2).")
    assert fact.head.args[0] == A.Num.of(2)


# ------------------------------------------------------------ declarations


def test_the_older_declaration_form_is_a_declaration():
    d = only("qlg_read : act(string, ?nat)")
    assert isinstance(d, A.Declaration) and d.kind == "act"
    (sig,) = d.signatures
    assert sig.name == "qlg_read" and [p.mode for p in sig.params] == ["!", "?"]
    assert round_trips("qlg_read : act(string, ?nat)").strip() == "qlg_read : act(string, ?nat)"
    f = only("double : fun(num) -> num")
    assert f.kind == "fun" and f.signatures[0].result == A.TypeName("num")


def test_the_at_mode_and_default_arguments():
    d = only("act qlg_write(@term, stream_type default stdout)")
    first, second = d.signatures[0].params
    assert first.mode == "@" and second.default == A.Atom("stdout")
    round_trips("act qlg_write(@term, stream_type default stdout)")


def test_an_at_argument_binds_nothing(capsys, tmp_path):
    # @ leaves its argument unchanged: X is still unbound when show succeeds
    path = tmp_path / "at.qlg"
    path.write_text("rel peek(@term)\npeek(_)\nrel show(?term)\nshow(X) <= peek(X)\n")
    assert main(["lint", str(path)]) == 2
    out = capsys.readouterr()
    assert "X is not bound when this rule of show succeeds" in out.out + out.err


# ------------------------------------------------------------------- types


def test_operator_constructor_names():
    d = only("def formula ::= p(atom) | ~(formula) | ==>(formula, formula)")
    assert [v.functor for v in d.body.values] == ["p", "~", "==>"]
    assert "| ~(formula) | ==>(formula, formula)" in round_trips("def formula ::= p(atom) | ~(formula) | ==>(formula, formula)")


@pytest.mark.parametrize("text, low, high", [("10..20", 10, 20), ("-10..-1", -10, -1), ("(-3 .. 4)", -3, 4)])
def test_signed_ranges(text, low, high):
    d = only(f"def r ::= {text}")
    assert (d.body.low, d.body.high) == (low, high)
    round_trips(f"def r ::= {text}")


def test_a_union_of_a_range_and_an_enumeration():
    printed = round_trips("def digit ::= 0..9\ndef range12 ::= 10..12\ndef small == digit || range12")
    assert "def small == digit || range12" in printed


def test_a_definition_head_may_have_empty_brackets():
    assert only("def t() ::= a | b") == only("def t ::= a | b")


def test_dyn_term_is_a_fact_of_a_dyn_relation(capsys, tmp_path):
    path = tmp_path / "dyn.qlg"
    path.write_text("dyn counter(int)\nrel fixed(?int)\nfixed(1)\nact note(dyn_term)\nnote(F) ~> remember([F])\n"
                    "act good(), bad()\ngood() ~> note(counter(0))\nbad() ~> note(fixed(1))\n")
    assert main(["lint", str(path)]) == 2
    err = capsys.readouterr()
    err = err.out + err.err
    assert "fixed(1) is not a fact of a dyn relation" in err and "counter(0)" not in err


# ------------------------------------------------------- terms, conditions


def test_set_terms_and_comprehensions():
    c = guard("S = {a, b} & T = {} & U = {Y :: p(Y)}")
    s, t, u = c.items
    assert s.right == A.SetTerm((A.Atom("a"), A.Atom("b")))
    assert t.right == A.SetTerm(())
    assert isinstance(u.right, A.Comprehension) and u.right.kind == "set"
    round_trips("r(X) <= S = {a, b} & T = {} & U = {Y :: p(Y)}")


@pytest.mark.parametrize("text, vars_", [("(2 of Y :: p(Y))", ("Y",)), ("(1 of p(X) & q(X))", ()),
                                          ("(3 of exists Y p(X, Y) & q(Y))", ())])
def test_n_of(text, vars_):
    c = guard(text)
    assert isinstance(c, A.NOf) and c.vars == vars_ and c.count == A.Num.of(int(text[1]))
    round_trips("r(X) <= " + text)


@pytest.mark.parametrize("text, construct", [
    ("listof(Y, L :: p(Y))", "listof"),
    ("p(X) query_at server", "query_at"),
    ("(Y: int :: p(Y)) query_at db:main@host", "query_at"),
    ("(2 of Y: int, Z: atom :: p(Y, Z)) query_at db@host", "query_at"),
])
def test_opaque_conditions_keep_their_text(text, construct):
    c = guard(text)
    assert isinstance(c, A.OpaqueCondition) and c.construct.startswith(construct) and c.text == text
    round_trips("r(X) <= " + text)


# ----------------------------------------------------------------- actions


@pytest.mark.parametrize("text, cls", [
    ("wait(p(X) & X > 1)", A.QWait),
    ("wait_case {p(1) ~> {}  p(2) ~> q(2)  timeout 5 ~> {}}", A.QCase),
    ("receive {M from A :: p(M) ~> q(M)  query Q from_thread T ~> {}  timeout 3 ~> {}}", A.QReceive),
    ("M from server :: p(M)", A.QFrom),
    ("M from_thread th:main@host", A.QFrom),
    ("try q(1) except {E :: p(E) ~> q(E)  _ ~> {}}", A.QTry),
    ("repeat {try {wait(p(X)) ; q(X)} except {E ~> q(E)}} until p(0)", A.QRepeat),
    ("repeat q(1)", A.QRepeat),
    ("atomic_action {q(1) ; q(2)}", A.QAtomic),
])
def test_qulog_actions(text, cls):
    assert isinstance(body_action(text), cls)
    printed = round_trips("a() ~> " + text)
    assert printed.strip() == "a() ~> " + text


def test_a_nested_repeat_keeps_its_until():
    # `repeat repeat go until done` would give the until to the inner repeat:
    # the printer puts the inner one in a block, which means the same
    inner = A.QRepeat(A.QCall(A.Atom("go")), None)
    outer = A.QRepeat(inner, A.Query(A.Atom("done")))
    rule = A.ActRule(A.Atom("a"), None, A.ActionSeq((outer,)))
    (reparsed,) = items(print_module([rule]))
    (q,) = reparsed.body.actions
    assert q.until == A.Query(A.Atom("done")) and q.body == A.QBlock(A.ActionSeq((inner,)))


def test_a_one_action_block_and_an_empty_block_are_blocks_not_sets():
    assert body_action("{q(1)}") == A.QBlock(A.ActionSeq((A.QCall(A.Compound("q", (A.Num.of(1),))),)))
    assert body_action("{}") == A.QBlock(None)


def test_a_set_of_several_actions_is_an_error():
    from tr_proofs.diagnostics import InputError
    with pytest.raises(InputError, match="a set is not an action"):
        items("a() ~> {q(1), q(2)}")


def test_a_program_using_each_construct_lints_clean_and_round_trips(capsys):
    path = DATA / "teleor10_constructs.qlg"
    assert main(["lint", str(path)]) == 0
    assert "0 errors, 0 warnings" in capsys.readouterr().out
    module = parse_module_file(str(path))
    printed = print_module(module)
    assert parse_program(printed, "<printed>").items == module.items


# ------------------------------------------------------ verification refuses


REFUSED = """tel_percept p(int), q(atom)
tel_action go(), stop()
tel t()
t() {
  GUARD ~> go()
  true ~> stop()
}
task t()
"""


@pytest.mark.parametrize("condition, construct", [
    ("(1 of X :: p(X))", "N of"),
    ("q(A) query_at server", "query_at"),
    ("listof(X, L :: p(X)) & L = [1]", "listof"),
])
def test_the_encoder_refuses_what_it_does_not_encode(tmp_path, condition, construct):
    path = tmp_path / "refused.tr"
    path.write_text(REFUSED.replace("GUARD", condition))
    theory = load_theory(str(path))
    with pytest.raises(UnsupportedError, match=construct):
        TheoryEncoding(theory)
