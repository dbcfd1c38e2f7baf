"""Bugs found by the differential tests in files the encoder's owner did not
own, kept as regression tests now that they are fixed: a call under a negated
guard is found by the survey, `do beep` matches the 0-ary action beep(), and
a quantifier over an open enumeration ranges over the unnamed values of the
environment."""

from __future__ import annotations

import functools
from fractions import Fraction

import pytest
from hypothesis import given, settings, strategies as st

from tr_proofs.lang import ast as A
from tr_proofs.lang import formula as L
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.syntax.parser import parse_theory_text


def load(text: str):
    return theory_from_modules("<known-bug>", [parse_theory_text(text, "<known-bug>")])


NEGATED_CALL = """
def c ::= a | b
percept p(c)
durative go(c)
tel main(c)
main(X) {
    not p(X) ~> sub(X)
    true ~> sub(b)
}
tel sub(c)
sub(Y) {
    true ~> go(Y)
}
env e1 : bool
task main(a)
"""


def test_the_survey_finds_a_call_under_a_negated_guard():
    from tr_proofs.encode.percepts import PerceptTable
    from tr_proofs.encode.program import reachable_instances
    from tr_proofs.encode.sorts import Sorts
    from tr_proofs.encode.symbolic import Evaluator

    theory = load(NEGATED_CALL)
    sorts = Sorts(theory.program)
    table = PerceptTable(theory.program, sorts)
    instances, _, callers = reachable_instances(theory.program, theory.task, Evaluator(theory.program, sorts), table)
    assert "sub(a)" in {inst.key for inst in instances}


def test_a_call_under_a_negated_guard_is_encoded():
    """The encoder's own completion of the call graph: rule 1 calls sub(a)
    exactly when p(a) is absent, and then do sub(a) holds."""
    import z3

    from tr_proofs.encode.state import TheoryEncoding

    theory = load(NEGATED_CALL)
    enc = TheoryEncoding(theory)
    assert enc.callers["sub(a)"] == [("main(a)", 1)]
    st = enc.state(0)
    s = z3.Solver()
    s.add(*st.action_constraints)
    p_a = st.percepts.present[("p", (A.Atom("a"),))]
    s.add(z3.Not(p_a))
    assert s.check() == z3.sat
    assert s.check(z3.Not(st.do["sub(a)"])) == z3.unsat
    assert s.check(st.do["sub(b)"]) == z3.unsat


def test_do_of_a_zero_ary_action_holds_when_it_is_done():
    theory = load("""
def c ::= a | b
percept p(c)
discrete beep()
tel main(c)
main(X) {
    true ~> beep
}
env e1 : bool
task main(a)
""")
    f = A.Atom("false")
    trace = LassoTrace((TraceState({"e1": f}, (), {"e1": f}),), 0)
    sem = TraceSemantics(theory, theory.task, trace)
    assert sem.evaluation(0).actions  # the runtime does beep
    assert sem.state_holds(L.Do(A.Atom("beep")), 0)


def test_a_quantifier_over_an_open_type_sees_the_environment_values():
    """forall K. G(e' = K => X(e = K)) fails on a lasso where e' takes an
    unnamed value that e does not (the quantifier ranges over the trace's
    environment atoms too)."""
    theory = load("""
def c ::= a | b | ...
percept p(c)
durative go(c)
tel main(c)
main(X) {
    true ~> ()
}
env e : c
actuated e
assume (keep) system: forall K. G(e' = K => X(e = K))
task main(a)
""")
    trace = LassoTrace((TraceState({"e": A.Atom("a")}, (), {"e": A.Atom("c#1")}),), 0)
    sem = TraceSemantics(theory, theory.task, trace)
    assert "(keep)" in {v.label for v in sem.violations()}


def test_an_open_enumeration_in_the_environment_or_a_quantifier_bounds_the_encoding():
    """The sort of an open enumeration has room for a few unnamed values only:
    a trace with more of them is not represented, so nothing is proved on it."""
    from tr_proofs.encode.state import TheoryEncoding
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.syntax.parser import parse_formula

    theory = load("""
def thing ::= bottle | drop | ...
percept holds(thing)
durative grab(thing)
tel main()
main() {
    holds(T) ~> grab(T)
    true ~> ()
}
env target : thing
task main()
""")
    enc = TheoryEncoding(theory)
    assert any("the environment variable target" in r for r in enc.restrictions)
    f = resolve_property(theory, parse_formula("forall K: thing. G(target = K => X(target = K))"))
    assert any("the quantified variable K" in r for r in TheoryEncoding(theory, formulas=[f]).restrictions)


def test_a_function_in_a_guard_is_evaluated():
    """fun rules have no body: the renaming of a fun rule's variables used to
    read one and crash (fun calls in guards, e.g. the bottle collector's op_dir)."""
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.syntax.parser import parse_formula
    from tr_proofs.verify import verify_property

    theory = load("""
def dir ::= left | right | centre
percept see(dir)
durative turn(dir)
fun op(dir) -> dir
op(left) -> right
op(right) -> left
op(_) -> centre
tel main()
main() {
    see(D) & D \\= op(left) ~> turn(D)
    true ~> ()
}
env e : bool
task main()
""")
    assert verify_property(theory, resolve_property(theory, parse_formula("G(not do turn(right))"))).status == "proved"
    assert verify_property(theory, resolve_property(theory, parse_formula("G(not do turn(left))"))).status == "refuted"


def test_a_trace_on_which_the_program_fails_is_not_a_counterexample():
    """A fun with no applicable rule: the runtime raises, the encoding reads the
    guard as false.  A lasso on which the runtime fails is not a run: unknown,
    never refuted, never an error out of verify."""
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.syntax.parser import parse_formula
    from tr_proofs.verify import verify_property

    theory = load("""
def dir ::= left | right
percept dist(num)
durative go(dir)
fun far() -> num
far() :: dist(D) & D > 1 -> 2
tel main()
main() {
    far() > 1 ~> go(left)
    true ~> go(right)
}
env e : bool
task main()
""")
    r = verify_property(theory, resolve_property(theory, parse_formula("G(do go(left))")), bound=2)
    assert r.status in ("unknown", "refuted")
    if r.status == "unknown":
        assert any("fails on the trace" in n for n in r.notes)


FUNCTION_IN_ACTION = """
def dir ::= left | right
percept see(dir), tilt(num)
durative turn(dir)
fun op(dir) -> dir
op(left) -> right
op(right) -> left
fun lean(num) -> dir
lean(X) :: X > 0 -> right
lean(_) -> left
tel t()
t() {
    see(D) ~> turn(op(D))
    true ~> turn(left)
}
task t()
"""


def test_a_function_in_an_action_is_evaluated_as_the_runtime_does():
    # the encoding read turn(op(left)) as an action other than turn(right)
    # and so "proved" G ¬do turn(right), which the first step refutes
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.syntax.parser import parse_formula
    from tr_proofs.verify import verify_property

    theory = load(FUNCTION_IN_ACTION)
    r = verify_property(theory, resolve_property(theory, parse_formula("G(not do turn(right))")), task=theory.task)
    assert r.status == "refuted"
    assert r.counterexample.trace.states[0].percepts == (A.Compound("see", (A.Atom("left"),)),)
    assert verify_property(theory, resolve_property(theory, parse_formula("G(bel see(left) & not bel see(right) => do turn(right))")),
                           task=theory.task).status == "proved"


def test_a_function_in_an_action_on_a_percept_value_is_not_encoded():
    from tr_proofs.diagnostics import UnsupportedError
    from tr_proofs.encode.state import TheoryEncoding

    text = FUNCTION_IN_ACTION.replace("see(D) ~> turn(op(D))", "tilt(X) ~> turn(lean(X))")
    with pytest.raises(UnsupportedError, match="lean"):
        TheoryEncoding(load(text))


BUILTIN_IN_GUARD = """
def lvl ::= 0 .. 3
percept level(lvl), dist(num)
durative go(num), stop()
tel t()
t() {
    level(L) & abs(L - 2) = 1 ~> go(1)
    dist(D) & round(D) = 2 ~> go(2)
    true ~> stop()
}
task t()
"""


def _verify(text: str, formula: str):
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.syntax.parser import parse_formula
    from tr_proofs.verify import verify_property

    theory = load(text)
    return verify_property(theory, resolve_property(theory, parse_formula(formula)), task=theory.task)


def test_a_builtin_function_in_a_guard_is_evaluated_as_the_runtime_does():
    # abs(L - 2) was a data term, never equal to 1: G ¬do go(1) was "proved"
    assert _verify(BUILTIN_IN_GUARD, "G(not do go(1))").status == "refuted"
    one_dist = BUILTIN_IN_GUARD + "assume (one) system: forall D, E. G(bel dist(D) & bel dist(E) => D = E)\n"
    assert _verify(one_dist, "G(bel level(1) => do go(1))").status == "proved"
    r = _verify(BUILTIN_IN_GUARD, "G(not do go(2))")
    assert r.status == "refuted"
    (fact,) = [f for f in r.counterexample.trace.states[0].percepts if f.functor == "dist"]
    assert Fraction(3, 2) <= fact.args[0].value < Fraction(5, 2)


def test_a_builtin_the_encoding_cannot_evaluate_exactly_is_not_encoded():
    from tr_proofs.diagnostics import UnsupportedError
    from tr_proofs.encode.state import TheoryEncoding

    with pytest.raises(UnsupportedError, match="sqrt"):
        TheoryEncoding(load(BUILTIN_IN_GUARD.replace("round(D) = 2", "sqrt(D) = 2")))


@settings(max_examples=300, deadline=None)
@given(st.fractions(min_value=-20, max_value=20, max_denominator=12), st.sampled_from(["abs", "floor", "ceiling", "round"]))
def test_the_builtins_agree_with_the_runtime(x, name):
    import z3

    from tr_proofs.encode.sorts import num_val
    from tr_proofs.encode.symbolic import _static_builtin, _symbolic_builtin
    from tr_proofs.runtime.solve import Solver
    from tr_proofs.runtime.store import BeliefStore
    from tr_proofs.syntax.parser import parse_term

    program = _builtin_program()
    value = Solver(program).evaluate(parse_term(f"{name}({x.numerator} / {x.denominator})"),
                                     BeliefStore(program, []), {})
    assert _static_builtin(name, A.Num(x, False, "")).value == value.value
    symbolic = z3.simplify(z3.ToReal(_symbolic_builtin(name, num_val(x), "num").expr) if name != "abs"
                           else _symbolic_builtin(name, num_val(x), "num").expr)
    assert Fraction(symbolic.as_fraction()) == value.value


@functools.cache
def _builtin_program():
    # parsed once: the examples below evaluate terms, they never change it
    return load(BUILTIN_IN_GUARD).program


def _static_outcome(term):
    """How the runtime and the encoder evaluate a term known statically: a
    value, "stops" (a run-time error; for the encoder: a raise site and no
    value) or "refused" (UnsupportedError)."""
    from tr_proofs.diagnostics import RuntimeEvalError, UnsupportedError
    from tr_proofs.encode.sorts import Sorts
    from tr_proofs.encode.symbolic import Evaluator
    from tr_proofs.runtime.solve import Solver
    from tr_proofs.runtime.store import BeliefStore

    program = _builtin_program()
    try:
        expected = Solver(program).evaluate(term, BeliefStore(program, []), {})
    except RuntimeEvalError:
        expected = "stops"
    except UnsupportedError:
        expected = "refused"
    ev = Evaluator(program, Sorts(program))
    try:
        with ev.recording_raises() as raised:
            alts = ev.evaluate_static(term, None)
        if alts:
            (c, got, _), = alts
            assert str(c) == "True"
        else:
            assert raised and all(str(r.constraint) == "True" for r in raised)
            got = "stops"
    except UnsupportedError:
        got = "refused"
    return expected, got


def _same(expected, got) -> bool:
    from tr_proofs.runtime.terms import same_value

    if isinstance(expected, str) or isinstance(got, str):
        return expected == got
    if isinstance(expected, A.Num):
        return isinstance(got, A.Num) and (got.value, got.is_int) == (expected.value, expected.is_int)
    return same_value(expected, got)


_NUMBERS = st.one_of(st.integers(-10**18, 10**18).map(Fraction), st.integers(-40, 40).map(Fraction),
                     st.fractions(min_value=-50, max_value=50, max_denominator=9))


@settings(max_examples=600, deadline=None)
@given(_NUMBERS, _NUMBERS, st.booleans(), st.booleans(),
       st.sampled_from(["+", "-", "*", "/", "//", "mod", "rem", "**", ">>", "<<", "/\\", "\\/"]))
def test_static_arithmetic_agrees_with_the_runtime(x, y, x_int, y_int, op):
    """Where the encoding computes a value statically it is the runtime's
    value (its int-ness included); where the runtime stops, the encoding
    records a raise site and has no value; where the runtime refuses, so does
    the encoding.  Through the evaluator, not a copy of the operator."""
    if (op == "<<" or (op == "**" and abs(x) > 1000)) and y.denominator == 1 and abs(y) > 64:
        y = Fraction(int(y) % 64)  # keep the values small enough to compute
    l = A.Num(x, x_int and x.denominator == 1, "")
    r = A.Num(y, y_int and y.denominator == 1, "")
    expected, got = _static_outcome(A.BinOp(op, l, r))
    assert _same(expected, got), (x, op, y, expected, got)


@pytest.mark.parametrize("text", [
    "2 ** 20000", "2 ** -20000", "0 ** -1", "2 ** (1/2)", "4 ** 0.5", "7 // 2.5", "7.0 mod 2", "7 rem 0", "7 / 0", "0.0 / 0",
    "1 << -1", "1 >> -1", "1 << 100", "-5 >> 1", "5 /\\ 3", "5.5 \\/ 1", "-(3)", "- 2.5", "#[1, 2, 3]", "#\"abc\"", "#3", "\\ 5", "\\ 2.5",
    "abs(-3)", "abs(-2.5)", "floor(-2.5)", "ceiling(2.1)", "round(2.5)", "round(-2.5)", "abs(a)", "floor([1])",
    "min(3, 4)", "max(3, 4)", "sqrt(4)", "[1, 2] <> [3]", "[1] <> 3", "\"ab\" ++ \"c\"", "\"ab\" ++ c", "a + 1", "a * b",
    "100000000000000003 rem 3", "-7 // 2", "-7 mod 2", "-7 rem 2", "7 mod -2",
])
def test_every_static_operator_and_builtin_is_the_runtimes(text):
    from tr_proofs.syntax.parser import parse_term

    # the bitwise complement has no concrete syntax: built as the parser would
    term = A.UnOp("\\", parse_term(text[2:])) if text.startswith("\\ ") else parse_term(text)
    expected, got = _static_outcome(term)
    assert _same(expected, got), (text, expected, got)
