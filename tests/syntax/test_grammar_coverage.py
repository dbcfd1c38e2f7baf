"""Every production of the manual's EBNF grammar (Appendix C), with programs
that use it, parsed and printed back.

The productions are read from the grammar page itself, so a production this
table does not name fails the test.  The interpreter's own input (``query``,
``basic_query`` and the ``atom_seq`` of its commands) is not program text;
the conditions a query may be are covered under the condition productions."""

from __future__ import annotations

import re

import pytest

from test_manual_examples import MANUAL
from tr_proofs.lang.printer import print_module
from tr_proofs.syntax.parser import parse_program

#: production -> programs that use it (alternatives where they differ), or
#: the reason it has none
EXAMPLES: dict[str, object] = {
    "anynum": ("p(3)\np(-2.5)\np(1.0e3)",),
    "query": "interpreter input: the shell's queries (N of, Vars ::, exists) and commands; "
             "the N of forms are covered under exists_conditions",
    "basic_query": "interpreter input: shell commands such as consult, types, watch",
    "atom_seq": "interpreter input: the atoms of shell commands (types a, b)",
    "program_item": ("?- go(1)", "def d ::= a | b", "def t == list(d)", "rel r(?int)", "r(1) <= true", "a() ~> {}",
                     "f(X) -> X", "p() {\n  true ~> ()\n}"),
    "enum_definition": ("def d ::= a | b \"a doc\"",),
    "macro_definition": ("def t == list(int) \"a doc\"",),
    "definition_head": ("def d ::= a | b", "def tree(T) ::= empty() | tr(tree(T), T, tree(T))", "def d() ::= a | b"),
    "enum_type": ("def r ::= 1 .. 9", "def r ::= -10 .. -1", "def d ::= a | b | c", "def s ::= \"x\" | \"y\"",
                  "def n ::= 1 | 2.5 | 3", "def f ::= p(atom) | ~(f) | ==>(f, f)", "def c ::= c(int)",
                  "def d ::= (a | b)"),
    "macro_type": ("def t == a || b(int) || c",),
    "macro_type_expression": ("def t == pair(int, atom)", "def t == atom", "def t == (int, atom)",
                              "def t == rel(int)"),
    "type_expression": ("def t == fun(T) -> T", "def t == list(T)", "def t == ((int, atom))", "def t == (int, (atom, num))"),
    "code_type_expression": ("def t == fun(int) -> int", "def t == dyn(int)", "def t == rel(?int)", "def t == act(!int)",
                             "def t == tel(int)"),
    "fun_type_expression": ("def t == fun(int, num) -> num",),
    "rel_type_expression": ("def t == rel(!int, ?num)",),
    "dyn_type_expression": ("def t == dyn(int, atom)",),
    "act_type_expression": ("def t == act(@term)",),
    "tel_type_expression": ("def t == tel(atom)",),
    "bracketed_type_seq": ("def t == dyn()", "def t == tel(int, atom)"),
    "mode_annotation": ("rel r(!int, ?int, ??int, @term)",),
    "bracketed_annotated_type_seq": ("def t == rel()", "def t == rel(?int, !atom)"),
    "annotated_type_expression": ("rel r(?)", "rel r(?int)", "rel r(int)"),
    "inner_annotated_type_expression": ("rel r(list(?int))", "rel r(!list(??term))"),
    "declaration": ("fun f(int) -> int, g() -> num \"doc\"", "act a(int), b() \"doc\"", "rel r(?int) \"doc\"",
                    "dyn d(int)", "mrel m(?int)", "mfun mf(int) -> int", "tel p(int)", "tel_start s()",
                    "tel_atomic at()", "tel_percept see(int), holding()", "tel_action move(num), stop()",
                    "int count := 0", "old : act(string, ?nat)"),
    "fun_declaration": ("fun f(X: int, num) -> num",),
    "unannotated_declaration": ("tel_percept p()", "dyn d(N: int default 0, atom)"),
    "annotated_declaration": ("act w(@term, stream_type default stdout)", "rel r(X: ?int default 1, ?num)"),
    "global_num_declaration": ("int count := 3", "num speed := 0.5"),
    "rel_rule_body": ("r(1)", "r(X) :: X > 0", "r(X) <= s(X)", "r(X) :: X > 0 <= s(X)"),
    "act_rule_body": ("a(X) ~> b(X)", "a(X) :: X > 0 ~> b(X) ; c"),
    "fun_rule_body": ("f(X) -> X + 1", "f(X) :: X > 0 -> X"),
    "tel_procedure_body": ("p() {\n  a ~> b\n  true ~> ()\n}",),
    "conditions": ("r <= a & b & c",),
    "a_condition": ("r <= forall X (p(X) => q(X))", "r <= not p(1)", "r <= not (p(1) & q(1))", "r <= once p(X)",
                    "r <= once (p(X) & q(X))", "r <= (2 of X: int :: p(X)) query_at db@host",
                    "r <= (X: int :: p(X)) query_at db", "r <= p(1) query_at db:main@host", "r <= p(1)"),
    "exists_a_condition": ("r <= not exists X p(X)", "r <= not p(1)"),
    "exists_conditions": ("r <= forall X (exists Y p(X, Y) => q(X))", "r <= (2 of X :: p(X))",
                          "r <= (2 of p(X) & q(X))", "r <= (2 of exists Y p(X, Y) & q(Y))"),
    "simple_condition": ("r <= (a & b)", "r <= true", "r <= false", "r(X) <= type(X, nat)",
                         "r(L) <= listof(X, L :: p(X))", "r <= p(X)", "r(L) <= L =? X <>? Y", "r(X) <= X > 1"),
    "qeqrhs": ("r(S) <= S =? A ++? B ++? C", "r(L) <= L =? X <>? Y <>? Z"),
    "qeqrhs_string_term": ("r(S) <= S =? A/\"\\\\w*\" :: p(A) ++? B", "r(S) <= S =? \"a\" ++? B"),
    "qeqrhs_list_term": ("r(L) <= L =? X :: (#X = 1) <>? [a] <>? Y",),
    "action_seq": ("a ~> b ; c ; d",),
    "action": ("a ~> forall X {p(X) ~> q(X)}", "a ~> {}", "a ~> {b ; c}", "a ~> atomic_action b",
               "a ~> case {p(1) ~> b  true ~> c}", "a ~> wait(p(X) & X > 1)",
               "a ~> wait_case {p(1) ~> b  timeout 2 ~> c}", "a ~> receive {M from A ~> b(M)  timeout 2 ~> c}",
               "a ~> try b except {E ~> c(E)}", "a ~> repeat b until p(1)", "a ~> ?(p(X))",
               "a ~> M from ag@host :: p(M)", "a ~> M from_thread th:main@host", "a ~> b to ag"),
    "case_alt": ("a ~> case {p(X) & X > 1 ~> b ; c}",),
    "receive_alt": ("a ~> receive {M from A :: p(M) ~> b  M from_thread T ~> c  query Q from_thread T :: q(Q) ~> d}",),
    "except_alt": ("a ~> try b except {E :: p(E) ~> c  _ ~> d}",),
    "tel_rule": ("p() {\n  a ~+> x := 1\n  b ~> c\n}",),
    "tr_rule_LHS": ("p() {\n  a commit_while b ~> c\n  a or_while b ~> c\n}",),
    "while_commit": ("p() {\n  a commit_while b ~> c\n  a or_while min_time 3 ~> c\n  a commit_while b min_time 2 ~> c\n}",),
    "tr_rule_RHS": ("p() {\n  a ~> b ++ x := 1\n}",),
    "tr_action": ("p() {\n  a ~> ()\n  b ~> c(1), d\n  e ~> (c(1), d)\n  f ~> [c(1):2, d:1]\n}",),
    "tr_timed_seq": ("p() {\n  a ~> [c(1):2, d:1, e]\n}",),
    "simple_tr_action": ("p(A) {\n  a ~> A\n  b ~> c(1)\n}",),
    "tr_pp_action": ("p() {\n  a ~+> x := 1 ; y +:= 2\n}",),
    "simple_tr_pp_action": ("p() {\n  a ~+> m to ag@host\n  b ~+> m to_thread th:main@host\n  c ~+> x -:= 1\n  d ~+> q(1)\n}",),
    "term": ("p(X <> Y)", "p(S ++ T ++ U)", "p(A union B diff C inter D)", "p(X + Y * Z - W)"),
    "simple_term": ("p(X, a, 1, \"s\", f(1), ag@host, (X), (1, 2), $g, {1, 2}, {X :: q(X)}, [1], [X :: q(X)], -X, #L)",),
    "set_comprehension": ("r(S) <= S = {X :: exists Y p(X, Y)}",),
    "list_comprehension": ("r(L) <= L = [X :: p(X) & X > 1]",),
    "var_seq": ("r <= forall X, Y (p(X, Y) => q(X))", "r <= forall (X, Y) (p(X, Y) => q(X))"),
    "var_type_seq": ("r <= (X: int, Y: atom :: p(X, Y)) query_at db",),
    "atom_or_simple_compound": ("def t == a || b(int)",),
    "simple_compound": ("def d ::= c(int) | e(atom)",),
    "simple_type_compound": ("def t == pair(int, list(atom))",),
    "compound_term": ("p(f(1))", "r(G) <= G(1)", "r <= f(1)(2)"),
    "bracketed_arg_seq": ("p(f())", "p(f(1, 2))"),
    "bracketed_type_arg_seq": ("def t == pair(int, atom)",),
    "tuple": ("p(())", "p((1, 2, 3))"),
    "bracketed_var_seq": ("def t() ::= a | b", "def t(A, B) == pair(A, B)"),
    "arg_seq": ("p(1, X, a)",),
    "test_op": ("r(X, Y) <= X = Y & X == Y & X \\= Y & X =@ Y & X > 1 & X < 2 & X >= 1 & X =< 2 & X @> Y & "
                "X @< Y & X @>= Y & X @=< Y & X in [1]",),
    "global_num_op": ("a ~> x := 1 ; x +:= 1 ; x -:= 1",),
    "simple_string_term": ("r(S) <= S =? X ++? V/\"a\" ++? W/U ++? f(Z)",),
    "simple_list_term": ("r(L) <= L =? X <>? f(Y) <>? [a,..Z] <>? [V :: p(V)]",),
    "set_term": ("p({})", "p({1, 2})"),
    "list_term": ("p([])", "p([1, 2])"),
    "list_tail": ("p([1])", "p([1 | T])", "p([1,..])", "p([1,..T])", "p([1, 2, 3])"),
    "pedro_handle": ("a ~> M from_thread th", "a ~> M from_thread th:main", "a ~> M from_thread Th:main@Host"),
    "agent_handle": ("a ~> M from ag", "a ~> M from ag@host"),
    "set_op": ("p(A union B)", "p(A diff B)", "p(A inter B)"),
    "arith_op": ("p(A ** B, A * B, A + B, A - B, A / B, A // B, A >> B, A << B, A mod B, A rem B, A /\\ B, A \\/ B)",),
}


def ebnf_productions() -> list[str]:
    text = (MANUAL / "EBNF-Grammar-for-QuLog-TeleoR.md").read_text(encoding="utf-8")
    return re.findall(r"^([A-Za-z_]+)\s*=", text, re.M)


@pytest.mark.skipif(MANUAL is None, reason="the reference manual (../shared/reference) is not on this machine")
def test_every_ebnf_production_is_listed():
    productions = ebnf_productions()
    assert len(productions) > 70
    assert set(productions) == set(EXAMPLES), (sorted(set(productions) - set(EXAMPLES)), sorted(set(EXAMPLES) - set(productions)))


CASES = [(name, text) for name, examples in EXAMPLES.items() if isinstance(examples, tuple) for text in examples]


@pytest.mark.parametrize("production, text", CASES, ids=[f"{n}:{t[:30]}" for n, t in CASES])
def test_each_production_has_an_example_that_parses_and_prints_back(production, text):
    items = parse_program(text + "\n", f"<{production}>").items
    assert items, f"{production}: nothing parsed"
    printed = print_module(items)
    assert parse_program(printed, "<printed>").items == items, printed


def test_the_productions_without_examples_are_the_interpreters():
    reasons = {name: why for name, why in EXAMPLES.items() if isinstance(why, str)}
    assert set(reasons) == {"query", "basic_query", "atom_seq"}
    assert all(why.startswith("interpreter input") for why in reasons.values())
