"""Mode analysis and the guarantee of ground actions (tr_proofs.program.modes)."""

from __future__ import annotations


import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tr_proofs.diagnostics import DiagnosticSink
from tr_proofs.lang import ast as A
from tr_proofs.program.model import build_program
from tr_proofs.program.modes import (
    ModeAnalysis,
    UngroundedActionVariable,
    action_terms,
    ground_action_violations,
    guard_bindings,
    guard_mode_problems,
    procedure_parameters,
    text_variables,
)
from tr_proofs.syntax.parser import parse_program

DECLS = """
def dir ::= left | centre | right
percept see(num, dir), holding(), pile(list(num))
durative move(num), turn(dir, num)
rel near_dir(?dir), dir_of(!num, ?dir), loose(??num), checked(!dir)
near_dir(D) <= see(N, D) & N < 3
dir_of(N, D) <= see(N, D)
loose(_)
checked(_)
dyn marker(num, dir)
fun twice(num) -> num
twice(X) -> 2 * X
"""


def program_with(procedures: str):
    sink = DiagnosticSink()
    program = build_program([parse_program(DECLS + procedures)], sink)
    assert sink.errors == []
    return program


def bound_after(guard: str, bound=()) -> frozenset[str]:
    program = program_with(f"tel p()\np() {{ {guard} ~> () }}\n")
    rule = program.procedures["p"].rules[0]
    return ModeAnalysis(program).condition(rule.guard, frozenset(bound))


def problems_of(guard: str, bound=()) -> list[str]:
    program = program_with(f"tel p()\np() {{ {guard} ~> () }}\n")
    rule = program.procedures["p"].rules[0]
    analysis = ModeAnalysis(program)
    analysis.condition(rule.guard, frozenset(bound))
    return [p.variable for p in analysis.problems]


@pytest.mark.parametrize("guard, bound", [
    ("see(D, Dir)", {"D", "Dir"}),                      # percept arguments are ?
    ("marker(N, Dir)", {"N", "Dir"}),                  # dyn arguments are ?
    ("near_dir(Dir)", {"Dir"}),                        # declared ?
    ("loose(N)", set()),                               # ?? binds nothing
    ("see(D, _) & dir_of(D, Dir)", {"D", "Dir"}),      # ! bound earlier, ? binds
    ("X = 3", {"X"}),                                  # = with a ground side
    ("see(D, _) & X = twice(D)", {"D", "X"}),
    ("X = Y", set()),                                  # neither side ground
    ("not see(D, Dir)", set()),                        # negation binds nothing
    ("forall D (see(D, left) => D > 1)", set()),       # forall binds nothing
    ("pile(L) & X in L", {"L", "X"}),                  # in binds the element
    ("pile(L) & L = [X, Y,..Rest]", {"L", "X", "Y", "Rest"}),
    ("append(A, B, [1, 2])", {"A", "B"}),              # the second mode of append
    ("see(_, D) & D = centre", {"D"}),
    ("see(N, D) & once (near_dir(D))", {"N", "D"}),
])
def test_guards_bind_left_to_right(guard, bound):
    assert bound_after(guard) == frozenset(bound)


@pytest.mark.parametrize("guard, missing", [
    ("dir_of(D, Dir)", ["D"]),                # ! argument not bound
    ("dir_of(D, Dir) & see(D, _)", ["D"]),    # bound too late
    ("checked(_)", ["_"]),                    # an anonymous variable is never bound
    ("X = Y + 1", ["Y"]),                     # arithmetic needs its operands
    ("X < 3", ["X"]),                         # so do arithmetic comparisons
    ("not dir_of(D, _)", ["D"]),              # requirements hold inside not
    ("L = [1, 2] & X in M", ["M"]),           # the list of `in`
    ("see(twice(Z), D)", ["Z"]),              # a function call in a ? position is evaluated
    ("L =? [X] <>? _", ["L"]),                # =? splits a ground list
])
def test_inputs_must_be_bound_when_reached(guard, missing):
    assert problems_of(guard) == missing


def test_parameters_are_bound_in_every_rule():
    program = program_with("tel p(num, dir)\np(S, D) { true ~> turn(D, S) }\n")
    info = program.procedures["p"]
    assert procedure_parameters(info) == {"S", "D"}
    assert ground_action_violations(program, info) == []


def test_opaque_conditions_may_bind_what_they_name():
    assert text_variables('L =? _ <>? [A, "Str B", \'Q\'] <>? Rest % C') == ["L", "A", "Rest"]
    bound = bound_after("pile(L) & L =? _ <>? [N, M] <>? _")
    assert {"N", "M"} <= bound


def test_ground_action_violations_report_procedure_rule_variable_and_span():
    program = program_with("""
tel p(num)
p(S) {
    see(D, Dir) ~> turn(Dir, D)
    holding() ~> turn(Dir, S)
    not see(X, _) ~> [move(X):2, turn(left, S):Y]
    see(_, Dir) ~> move(_)
}
""")
    found = ground_action_violations(program, program.procedures["p"])
    assert [(v.procedure, v.rule, v.variable) for v in found] == [
        ("p", 2, "Dir"), ("p", 3, "X"), ("p", 3, "Y"), ("p", 4, "_")]
    first = found[0]
    assert isinstance(first, UngroundedActionVariable)
    assert first.span.line == DECLS.count("\n") + 5 and first.span.column == len("    holding() ~> turn(") + 1
    assert "variable Dir of the action turn(Dir, S) is not bound" in first.message
    assert "rule 2 of p" in first.message


def test_min_time_must_be_ground():
    program = program_with("tel p()\np() { holding() commit_while see(T, _) min_time T ~> () }\n")
    assert [v.variable for v in ground_action_violations(program, program.procedures["p"])] == ["T"]


def test_guard_mode_problems_cover_while_conditions():
    program = program_with("tel p()\np() { see(N, D) or_while dir_of(M, D) ~> () }\n")
    found = guard_mode_problems(program, program.procedures["p"])
    assert [(rule, p.variable) for rule, p in found] == [(1, "M")]


def test_guard_bindings_and_action_terms():
    program = program_with("tel p()\np() { see(N, D) commit_while min_time 2 ~> [move(N):3, turn(D, 1)] }\n")
    info = program.procedures["p"]
    rule = info.rules[0]
    assert guard_bindings(program, info, rule) == {"N", "D"}
    assert len(action_terms(rule)) == 4  # two actions, one duration, the min_time


def test_relation_variables_lend_their_modes():
    program = program_with("""
rel path(First: num, Last: ?num, Edge: rel(?num, ?num))
path(F, L, E) <= E(F, L)
""")
    rule = program.relations["path"].rules[0]
    analysis = ModeAnalysis(program, lambda name: A.CodeType("rel", (A.ModedType("?", A.TypeName("num")),) * 2)
                            if name == "E" else None)
    assert analysis.condition(rule.body, frozenset({"F", "E"})) == {"F", "E", "L"}


# A property: a variable of the action that some percept in the guard names
# outside a negation is never reported; one named only under `not` always is.
_names = st.sampled_from(["A", "B", "C", "D"])


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.booleans(), _names), min_size=1, max_size=4), _names)
def test_percepts_bind_and_negations_do_not(conjuncts, action_var):
    guard = " & ".join(("not " if negated else "") + f"see({v}, _)" for negated, v in conjuncts)
    program = program_with(f"tel p()\np() {{ {guard} ~> move({action_var}) }}\n")
    reported = [v.variable for v in ground_action_violations(program, program.procedures["p"])]
    bound = {v for negated, v in conjuncts if not negated}
    assert (action_var in reported) == (action_var not in bound)
