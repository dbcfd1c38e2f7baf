"""Static checks of TeleoR programs (tr_proofs.program.check).

Each test writes a small program with one mistake and requires the error (or
warning) at the right line, naming the offending thing; the good programs must
check clean.
"""

from __future__ import annotations

import re
import textwrap

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tr_proofs.diagnostics import DiagnosticSink, InputError
from tr_proofs.lang import ast as A
from tr_proofs.program.check import (
    Types,
    called_procedures,
    check_program,
    external_sources,
    reachable_procedures,
    term_fits_type,
)
from tr_proofs.program.model import build_program
from tr_proofs.syntax.parser import parse_program, parse_term

HEADER = """\
def thing ::= bottle | drop | ...
def dir ::= left | centre | right
def dist ::= close | near | far
def block ::= (1 .. 16)
percept see(thing, dist, dir), on(block, block), holding()
durative move(num), turn(dir, num)
discrete grab(), steps(int)
"""
HEADER_LINES = HEADER.count("\n")


def diagnostics(source: str, header: str = HEADER):
    text = header + textwrap.dedent(source)
    sink = DiagnosticSink()
    program = build_program([parse_program(text, "prog.qlg")], sink)
    check_program(program, sink)
    return sink


def errors_of(source: str, header: str = HEADER):
    return diagnostics(source, header).errors


def line(n: int) -> int:
    """Line ``n`` of a test body (counting from 1 after its leading newline)."""
    return HEADER_LINES + n


def where(source: str, fragment: str, header: str = HEADER) -> int:
    """The line of the program (header and body) that holds ``fragment``."""
    text = header + textwrap.dedent(source)
    for number, text_line in enumerate(text.splitlines(), 1):
        if fragment in text_line:
            return number
    raise ValueError(fragment)


def assert_error(errors, at_line: int, *fragments: str):
    for e in errors:
        if e.span is not None and e.span.line == at_line and all(f in e.message for f in fragments):
            return e
    shown = "\n".join(f"{e.span.line if e.span else '?'}: {e.message}" for e in errors)
    raise AssertionError(f"no error at line {at_line} with {fragments}; errors:\n{shown}")


def assert_clean(source: str, header: str = HEADER):
    sink = diagnostics(source, header)
    assert sink.errors == [], "\n".join(e.render() for e in sink.errors)


EXAMPLE_1 = """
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


def test_the_papers_example_checks_clean():
    assert_clean(EXAMPLE_1)


# ------------------------------------------------------------ references


def test_unknown_percept_in_a_guard_is_an_error_naming_it():
    errors = errors_of("""
    tel p()
    p() { seen(bottle, near, left) ~> () }
    """)
    e = assert_error(errors, line(3), "undefined percept or relation seen/3")
    assert e.hint and "see" in e.hint


def test_an_action_used_as_a_condition_is_an_error():
    assert_error(errors_of("""
    tel p()
    p() { move(1) ~> () }
    """), line(3), "move is an action", "not a percept or a relation")


def test_undefined_action_or_procedure():
    assert_error(errors_of("""
    tel p()
    p() { true ~> fly(3) }
    """), line(3), "undefined action or procedure fly/1", "rule 1 of p")


def test_a_relation_in_a_rule_action_is_an_error():
    assert_error(errors_of("""
    rel r(?num)
    r(1)
    tel p()
    p() { true ~> r(1) }
    """), line(5), "r is a relation", "not a primitive action")


def test_procedure_declared_but_not_defined_and_defined_but_not_declared():
    errors = errors_of("""
    tel orphan(num)
    helper(X) { true ~> move(X) }
    """)
    assert_error(errors, line(2), "procedure orphan is declared but not defined")
    assert_error(errors, line(3), "procedure helper is defined but not declared")


def test_procedure_arity_disagrees_with_its_declaration():
    assert_error(errors_of("""
    tel p(num)
    p(X, Y) { true ~> move(X) }
    """), line(3), "declared with 1 argument but defined with 2")


def test_undefined_type_in_a_declaration():
    assert_error(errors_of("""
    rel r(widget)
    r(_)
    """), line(2), "undefined type widget")


def test_relation_defined_but_not_declared():
    assert_error(errors_of("""
    helper(X) <= see(X, _, _)
    """), line(2), "relation helper is defined but not declared")


def test_a_name_with_two_kinds_is_an_error():
    assert_error(errors_of("""
    rel see(?thing, ?dist, ?dir)
    """), line(2), "see is both a percept and a relation")


def test_undefined_global():
    assert_error(errors_of("""
    tel p()
    p() { $count > 2 ~> () }
    """), line(3), "undefined global count")


def test_names_from_a_consulted_file_are_warnings_not_errors():
    sink = diagnostics("""
    ?- consult(robot_lib)
    tel p()
    p() { ready(X) ~> go_to(X) }
    """)
    assert sink.errors == []
    messages = [w.message for w in sink.warnings]
    assert any("ready/1" in m for m in messages)
    assert any("go_to/1" in m for m in messages)
    assert all("robot_lib" in (w.hint or "") for w in sink.warnings)


@pytest.mark.parametrize("directive, files", [
    ("?- consult(ev3)", ["ev3"]),
    ("?- pconsult(lift_eg_support).", ["lift_eg_support"]),
    ("?- [graphPath]", ["graphPath"]),
    ("?- [a, b]", ["a", "b"]),
])
def test_external_sources_are_the_files_a_program_loads(directive, files):
    program = build_program([parse_program(directive + "\n")], DiagnosticSink())
    assert external_sources(program) == files


def test_system_hooks_may_be_defined_without_a_declaration():
    assert_clean("""
    def message ::= hello(num)
    handle_message(hello(N), _) ~> remember_for([seen_value(N)], 3)
    dyn seen_value(num)
    poll_sensors(P) :: P = [holding()] ~> {}
    """)


# ------------------------------------------------------------ arity and types


def test_wrong_arity_of_a_percept():
    assert_error(errors_of("""
    tel p()
    p() { see(bottle, near) ~> () }
    """), line(3), "percept see takes 3 arguments, not 2")


def test_wrong_arity_of_a_procedure_call_and_of_an_action():
    source = EXAMPLE_1 + """
    tel q()
    q() { holding() ~> approach_until(near, bottle, 1.0)
          true ~> turn(left) }
    """
    errors = errors_of(source)
    assert_error(errors, where(source, "bottle, 1.0)"), "procedure approach_until takes 4 arguments, not 3")
    assert_error(errors, where(source, "turn(left)"), "action turn takes 2 arguments, not 1")


def test_value_outside_a_closed_enumeration():
    e = assert_error(errors_of("""
    tel p()
    p() { see(bottle, nearby, left) ~> () }
    """), line(3), "nearby is not a value of type dist")
    assert "close | near | far" in e.message
    assert e.span.column == len("p() { see(bottle, ") + 1


def test_an_open_enumeration_admits_other_atoms():
    assert_clean("""
    tel p()
    p() { see(cup, near, left) ~> () }
    """)


def test_int_is_within_num_but_a_fraction_is_not_an_int():
    errors = errors_of("""
    tel p()
    p() { holding() ~> move(2)
          true ~> steps(0.5) }
    """)
    assert len(errors) == 1
    assert_error(errors, line(4), "0.5 is not an int")


def test_range_bounds():
    errors = errors_of("""
    tel p()
    p() { on(0, 16) ~> () }
    """)
    assert_error(errors, line(3), "0 is not in the range 1 .. 16 of type block")
    assert len(errors) == 1


def test_a_variable_used_at_two_disjoint_types():
    assert_error(errors_of("""
    tel p()
    p() { see(_, D, _) ~> turn(D, 1) }
    """), line(3), "D is used at two types", "dist", "dir")


def test_comparison_with_a_value_outside_the_variables_type():
    assert_error(errors_of("""
    tel p()
    p() { see(_, _, Dir) & Dir = up ~> () }
    """), line(3), "up is not a value of type dir")


def test_arithmetic_comparison_of_an_enumeration_value():
    assert_error(errors_of("""
    tel p()
    p() { see(_, _, Dir) & Dir < 3 ~> () }
    """), line(3), "Dir is a dir", "< compares numbers")


def test_function_arity_and_argument_types():
    errors = errors_of("""
    fun op(dir) -> dir
    op(left) -> right
    op(_) -> left
    tel p()
    p() { see(_, _, D) & op(D, D) = left ~> turn(op(up), 1) }
    """)
    assert_error(errors, line(6), "function op takes 1 argument, not 2")
    assert_error(errors, line(6), "argument 1 of op: up is not a value of type dir")


def test_constructor_types_and_lists():
    header = HEADER + "def task ::= build(list(block)) | idle()\ntel go(task)\n"
    source = """
    go(T) { T = build([1, 2, 30]) ~> () }
    """
    sink = diagnostics(source, header)
    assert_error(sink.errors, where(source, "go(T)", header), "30 is not in the range 1 .. 16")


def test_macro_types_admit_any_alternative():
    header = HEADER + "def place == block || thing\nrel at(?place)\nat(3)\nat(bottle)\n"
    sink = diagnostics("at(0.5)\n", header)
    assert len(sink.errors) == 1
    assert "0.5 is not of type place" in sink.errors[0].message


# ------------------------------------------------------------ action shape


def test_an_action_tuple_may_not_mix_a_procedure_call_with_actions():
    source = EXAMPLE_1 + """
    tel q()
    q() { true ~> turn(left, 1), approach_until(near, bottle, 1.0, 1.0) }
    """
    assert_error(errors_of(source), where(source, "q() {"), "mixes the procedure call approach_until", "rule 1 of q")


def test_the_same_primitive_action_twice_in_a_tuple():
    assert_error(errors_of("""
    tel p()
    p() { true ~> move(1), turn(left, 1), move(2) }
    """), line(3), "rule 1 of p has move twice")


def test_timed_sequences_check_their_items_and_durations():
    errors = errors_of("""
    tel p()
    p() { true ~> [turn(left, 0.5):left, fly():2, move(1)] }
    """)
    assert_error(errors, line(3), "duration", "left is not a number")
    assert_error(errors, line(3), "undefined action or procedure fly/0")


# ------------------------------------------------------------ modes and ground actions


def test_ungrounded_action_variable_names_the_variable_and_the_rule():
    e = assert_error(errors_of("""
    tel p()
    p() { see(Th, _, _) ~> turn(Dir, 1) }
    """), line(3), "variable Dir of the action turn(Dir, 1)", "rule 1 of p")
    assert e.span.column == len("p() { see(Th, _, _) ~> turn(") + 1


def test_negation_and_forall_bind_nothing():
    errors = errors_of("""
    tel p()
    p() { not see(_, _, D) ~> turn(D, 1)
          forall X (see(X, near, _) => on(1, 2)) ~> grab() ++ remember_for([X], 1)
          forall D (see(_, near, D) => holding()) ~> turn(D, 1) }
    """)
    assert_error(errors, line(3), "variable D", "rule 1 of p")
    assert_error(errors, line(5), "variable D", "rule 3 of p")


def test_a_bang_argument_must_be_bound_when_reached_left_to_right():
    errors = errors_of("""
    rel near_to(!thing, ?dir)
    near_to(T, D) <= see(T, near, D)
    tel p()
    p() { near_to(T, D) & see(T, _, _) ~> turn(D, 1)
          see(T, _, _) & near_to(T, D) ~> turn(D, 1) }
    """)
    assert_error(errors, line(5), "T is not bound when near_to(T, D) is reached", "argument 1")
    assert not any(e.span.line == line(6) for e in errors)


def test_undeclared_modes_are_inputs():
    assert_error(errors_of("""
    rel far_thing(thing)
    far_thing(T) <= see(T, far, _)
    tel p()
    p() { far_thing(T) ~> () }
    """), line(5), "T is not bound when far_thing(T) is reached")


def test_equality_binds_when_the_other_side_is_ground():
    errors = errors_of("""
    tel p(num)
    p(S) { see(_, _, D) & X = S & Y = Z ~> turn(D, X), move(Y) }
    """)
    assert len(errors) == 1
    assert_error(errors, line(3), "variable Y of the action move(Y)")


def test_arithmetic_needs_bound_operands():
    assert_error(errors_of("""
    tel p()
    p() { holding() & X = Y + 1 ~> move(X) }
    """), line(3), "Y is not bound when Y + 1 is evaluated")


def test_relation_outputs_must_be_bound_when_a_rule_succeeds():
    assert_error(errors_of("""
    rel d(?num)
    d(X) <= holding()
    """), line(3), "X is not bound when this rule of d succeeds")


def test_function_results_must_be_bound():
    assert_error(errors_of("""
    fun f(num) -> num
    f(X) -> Y
    """), line(3), "Y is not bound")


def test_remember_changes_dyn_facts_only():
    errors = errors_of("""
    dyn seen_at(num)
    rel r(num)
    r(1)
    act note(num)
    note(N) ~> remember([seen_at(N), r(N)])
    """)
    assert_error(errors, line(6), "r is not a dyn relation")
    assert len(errors) == 1


# ------------------------------------------------------------ the type helper


@pytest.mark.parametrize("term, type_, problem", [
    ("3", "int", None),
    ("3", "num", None),
    ("0.5", "int", "0.5 is not an int"),
    ("-1", "nat", "-1 is not a nat"),
    ("left", "num", "left is not a number"),
    ("left", "dir", None),
    ("up", "dir", "up is not a value of type dir"),
    ("cup", "thing", None),
    ("16", "block", None),
    ("17", "block", "not in the range 1 .. 16"),
    ("[1, 2]", "list(block)", None),
    ("[1, 20]", "list(block)", "20 is not in the range"),
    ("left", "list(dir)", "left is not a list"),
    ('"hi"', "string", None),
    ("hi", "string", "hi is not a string"),
    ("X", "dir", None),
    ("f(left)", "term", None),
])
def test_term_fits_type(term, type_, problem):
    program = build_program([parse_program(HEADER)], DiagnosticSink())
    t = parse_program(f"rel r({type_})").items[0].signatures[0].params[0].type
    found = term_fits_type(program, parse_term(term), t)
    if problem is None:
        assert found is None
    else:
        assert found is not None and problem in found


def test_disjoint_types():
    program = build_program([parse_program(HEADER)], DiagnosticSink())
    types = Types(program)
    assert types.disjoint(A.TypeName("dir"), A.TypeName("dist"))
    assert types.disjoint(A.TypeName("dir"), A.TypeName("num"))
    assert not types.disjoint(A.TypeName("block"), A.TypeName("int"))
    assert not types.disjoint(A.TypeName("thing"), A.TypeName("dir"))  # open: may hold left
    assert not types.disjoint(A.TypeName("list", (A.TypeName("dir"),)), A.TypeName("list", (A.TypeName("dist"),)))


def test_call_graph():
    program = build_program([parse_program(HEADER + EXAMPLE_1)], DiagnosticSink())
    assert called_procedures(program, "get_close_to") == ["approach_until"]
    assert reachable_procedures(program, "get_close_to") == ["get_close_to", "approach_until"]
    assert reachable_procedures(program, "approach_until") == ["approach_until"]


def test_robotic_action_constructors_are_primitive_actions():
    header = """\
def turn_dir ::= left | right
percept at_centre()
def robotic_action ::= turn_at_centre(turn_dir) | forwards()
"""
    assert_clean("""
    tel go()
    go() { at_centre() ~> turn_at_centre(left)
           true ~> forwards() }
    """, header)
    source = """
    tel go()
    go() { at_centre() ~> turn_at_centre(up)
           true ~> forwards(1) }
    """
    errors = errors_of(source, header)
    assert_error(errors, where(source, "turn_at_centre(up)", header), "up is not a value of type turn_dir")
    assert_error(errors, where(source, "forwards(1)", header), "action forwards takes 0 arguments, not 1")


# The checks never fail with an exception, whatever parseable text they get:
# mutate Example 1 token by token and check the result.
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*|\d+(?:\.\d+)?")
_EXAMPLE_TEXT = HEADER + EXAMPLE_1
_TOKENS = sorted(set(_WORD.findall(_EXAMPLE_TEXT)))


@settings(max_examples=80, deadline=None)
@given(st.lists(st.tuples(st.integers(0, len(_EXAMPLE_TEXT) - 1),
                          st.sampled_from(_TOKENS + ["X", "_", "0.5", "-1", "[]", "foo(X)"])), min_size=1, max_size=3))
def test_checks_never_crash_on_mutated_programs(edits):
    text = _EXAMPLE_TEXT
    for at, replacement in edits:
        m = _WORD.search(text, min(at, len(text) - 1))
        if m is not None:
            text = text[:m.start()] + replacement + text[m.end():]
    try:
        module = parse_program(text, "mutant.qlg")
    except InputError:
        return
    sink = DiagnosticSink()
    check_program(build_program([module], sink), sink)
    for d in sink.items:
        assert d.severity in ("error", "warning") and d.message
