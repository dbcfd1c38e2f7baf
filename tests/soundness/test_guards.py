"""The guard evaluator (encode/symbolic.py) means what the runtime means, or
refuses: issue 9's items C (static arithmetic), D (committed choice ``::`` in
relation rules), E (a ``fun`` whose guard has several solutions) and I (every
run-time error of a guard is a raise site).

Each item has an end-to-end false claim that must not be proved (the runtime
shows it false) and a differential check: on every store of a small universe,
in every order of its facts, the runtime's behaviour (the do facts, or that it
stops) is one the encoding allows.

Run-time errors of guard evaluation, from the runtime's code
(``raise RuntimeEvalError`` in runtime/solve.py; runtime/terms.py and
runtime/store.py raise none while a guard is solved), and what the encoding
does with each:

=========================================================  ==========================================
runtime error (solve.py)                                   encoding
=========================================================  ==========================================
``not C`` with a variable of C unbound (negation)          raise site ("negation as failure ...")
``forall`` with another variable unbound                   raise site ("forall with an unbound ...")
no rule of a ``fun`` applies (call_function)               raise site
division by zero: ``/ // mod rem``, ``0 ** -n`` (_nonzero)  raise site (static or symbolic divisor)
not an integer: ``// mod rem << >> /\\ \\/ \\`` (_need_int)  raise site on static values; on percept
                                                           values those operators are not encoded
exponent too large (_power), a negative shift              raise site (the runtime's own function)
not a number / unbound in arithmetic (number)              raise site on a static non-number; an
                                                           unbound operand or a non-numeric percept
                                                           value: not encoded
``<>`` on a non-list, ``++`` on non-strings, sets ops,     raise site (the runtime's own operator);
``#`` of a non-list (binop, unop)                          on percept values: not encoded
``in`` over an unbound or partial list (_member)           not encoded (only a static list is)
a call of an unbound variable, "is not a condition"       not encoded (a variable as a condition)
a function called as a relation                            not encoded (undefined relation)
append, reverse, length, member/2, isa, type errors        not encoded, except member/2 over a
                                                           static list (built-in relations)
step limit, depth limit, "nests too deeply"                not modelled as raise sites: recursion
                                                           past the encoder's depth_limit (8, the
                                                           runtime's is 100) is marked bounded
=========================================================  ==========================================
"""

from __future__ import annotations

import itertools
import json

import pytest
import z3

from tr_proofs.cli import main
from tr_proofs.diagnostics import UnsupportedError
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.lang import ast as A
from tr_proofs.lang import formula as L
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula, parse_term


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def cli_json(capsys, *args) -> tuple[int, dict]:
    code = main([*map(str, args), "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    return code, json.loads(out)


def verify_status(capsys, path, formula: str) -> tuple[int, dict]:
    return cli_json(capsys, "verify", path, "--ltl", formula)


def completeness(capsys, path) -> dict:
    code, data = cli_json(capsys, "obligations", path)
    (c,) = [o for o in data["obligations"] if o["kind"] == "completeness"]
    return c


def runtime_behaviours_are_encoded(theory, facts: list[str], formulas: list[str]) -> int:
    """On every store over ``facts`` (every subset, every order): if the runtime
    stops, the encoding's raises(task) can hold; otherwise the encoding allows
    the runtime's truth value of every formula at once.  Returns the number of
    stores compared."""
    enc = TheoryEncoding(theory)
    st = enc.state(0)
    props = [resolve_property(theory, parse_formula(f)) for f in formulas]
    terms = [parse_term(t) for t in facts]
    compared = 0
    for n in range(len(terms) + 1):
        for chosen in itertools.combinations(terms, n):
            for order in itertools.permutations(chosen):
                trace = LassoTrace((TraceState({}, tuple(order), {}),), 0)
                sem = TraceSemantics(theory, theory.task, trace, stop_at_errors=True)
                s = z3.Solver()
                s.add(*st.typing, *st.action_constraints)
                for (name, inst), present in st.percepts.present.items():
                    s.add(present == z3.BoolVal(A.Compound(name, inst) in order))
                if sem.raises(0, theory.task):
                    s.add(enc.state_formula(L.Raises(theory.task), 0, {}))
                    what = "stops"
                else:
                    for f, text in zip(props, formulas):
                        s.add(enc.state_formula(f, 0, {}) == z3.BoolVal(sem.state_holds(f, 0)))
                    what = {text: sem.state_holds(f, 0) for f, text in zip(props, formulas)}
                assert s.check() == z3.sat, (list(map(str, order)), what)
                compared += 1
    return compared


# ------------------------------------------------------------------ C


POWER = """def lvl ::= 0 .. 2
percept level(lvl)
durative go(num), stop()
tel t()
t() {
  level(L) & L > 1 & 2 ** 20000 > 1 ~> go(1)
  true ~> stop()
}
task t()
"""


def test_a_huge_power_stops_the_run_and_is_not_a_number(tmp_path, capsys):
    # the runtime stops at 2 ** 20000 ("exponent 20000 is too large"): it must
    # be a place the run stops, not a value, nor a refusal of the whole theory
    path = write(tmp_path, "power.tr", POWER)
    c = completeness(capsys, path)
    assert c["status"] == "refuted"
    assert "too large" in c["counterexample"]["stops"]["error"]
    theory = load_theory(str(path))
    assert runtime_behaviours_are_encoded(theory, ["level(0)", "level(2)"], ["do go(1)", "do stop()"]) == 5


STATIC_ERRORS = """def lvl ::= 0 .. 2
percept level(lvl)
durative go(num), stop()
tel t()
t() {
  level(2) & 7 // 2.5 > 1 ~> go(1)
  level(1) & #3 > 1 ~> go(2)
  true ~> stop()
}
task t()
"""


def test_static_operators_that_the_runtime_rejects_are_places_the_run_stops(tmp_path, capsys):
    c = completeness(capsys, write(tmp_path, "static.tr", STATIC_ERRORS))
    assert c["status"] == "refuted"
    theory = load_theory(str(tmp_path / "static.tr"))
    assert runtime_behaviours_are_encoded(theory, ["level(1)", "level(2)"], ["do go(1)", "do go(2)", "do stop()"]) == 5


# ------------------------------------------------------------------ D


COMMITTED = """percept p()
durative go(num), stop()
rel safe()
safe() :: p() <= false
safe() <= true
tel t()
t() {
  safe() ~> go(1)
  true ~> stop()
}
task t()
"""

CANNOT_FIRE = COMMITTED.replace("  true ~> stop()\n", "")


def test_a_committed_relation_rule_is_never_followed_by_a_later_rule(tmp_path, capsys):
    # with p() the first rule commits and fails: safe() fails, the robot stops
    code, data = verify_status(capsys, write(tmp_path, "committed.tr", COMMITTED), "G(do go(1))")
    assert data["status"] == "refuted" and code == 1
    code, data = verify_status(capsys, tmp_path / "committed.tr", "G(bel p() => do stop())")
    assert data["status"] == "proved" and code == 0


def test_completeness_of_a_procedure_that_cannot_fire_under_a_commitment_is_refuted(tmp_path, capsys):
    c = completeness(capsys, write(tmp_path, "cannot.tr", CANNOT_FIRE))
    assert c["status"] == "refuted"


COMMITTED_CHOICES = """def side ::= left | right
percept p(side), q(side)
durative go(side), stop()
rel pick(?side)
pick(X) :: p(left) <= q(X)
pick(X) :: p(right) <= X = right
pick(left) <= true
tel t()
t() {
  pick(right) ~> go(right)
  pick(left) ~> go(left)
  true ~> stop()
}
task t()
"""


def test_committed_choice_agrees_with_the_runtime_on_every_store(tmp_path):
    theory = load_theory(str(write(tmp_path, "choices.tr", COMMITTED_CHOICES)))
    n = runtime_behaviours_are_encoded(theory, ["p(left)", "p(right)", "q(left)", "q(right)"],
                                       ["do go(right)", "do go(left)", "do stop()"])
    assert n == 65


COMMITTED_FIRST = """def side ::= left | right
percept p(side)
durative go(side), stop()
rel r(?side)
r(right)
r(left)
rel pick(?side)
pick(X) :: r(X) <= true
tel t()
t() {
  pick(Y) & Y = left ~> go(left)
  pick(left) ~> go(right)
  true ~> stop()
}
task t()
"""


def test_a_committed_guard_keeps_only_its_first_solution(tmp_path, capsys):
    # pick(Y) commits to r's first fact: Y is right, never left; pick(left)
    # holds (the head binds X = left, and r(left) is a fact)
    path = write(tmp_path, "first.tr", COMMITTED_FIRST)
    code, data = verify_status(capsys, path, "G(do go(left))")
    assert data["status"] == "refuted"
    code, data = verify_status(capsys, path, "G(do go(right))")
    assert data["status"] == "proved"
    theory = load_theory(str(path))
    assert runtime_behaviours_are_encoded(theory, ["p(left)"], ["do go(left)", "do go(right)", "do stop()"]) == 2


# ------------------------------------------------------------------ E


FIRST_OF_PERCEPTS = """def side ::= left | right
percept p(side)
durative go(side), stop()
fun f() -> side
f() :: p(X) -> X
tel t()
t() {
  p(_) & not (f() = left) ~> go(right)
  true ~> stop()
}
task t()
"""

FIRST_OF_FACTS = """def side ::= left | right
percept p(side)
durative go(side), stop()
rel q(?side)
q(right)
q(left)
fun f() -> side
f() :: q(X) -> X
tel t()
t() {
  not (f() = left) ~> go(right)
  true ~> stop()
}
task t()
"""


def test_a_function_whose_first_solution_depends_on_the_fact_order_is_refuted_in_that_order(tmp_path, capsys):
    # with p(right) then p(left) the runtime's f() is right and the robot goes
    # right: G(bel p(left) => do stop()) is false; it was "proved", then "not
    # encoded"; now the facts' arrival order is encoded (encode/fact_order.py,
    # tests/encode/test_fact_order.py) and the counterexample is in that order
    path = write(tmp_path, "percepts.tr", FIRST_OF_PERCEPTS)
    trace = LassoTrace((TraceState({}, (parse_term("p(right)"), parse_term("p(left)")), {}),), 0)
    theory = load_theory(str(path))
    assert TraceSemantics(theory, theory.task, trace).state_holds(resolve_property(theory, parse_formula("do go(right)")), 0)
    code, data = verify_status(capsys, path, "G(bel p(left) => do stop())")
    assert code == 1 and data["status"] == "refuted"
    assert data["counterexample"]["steps"][0]["percepts"] == ["p(right)", "p(left)"]
    assert runtime_behaviours_are_encoded(theory, ["p(left)", "p(right)"], ["do go(right)", "do stop()"]) == 5


def test_a_function_over_program_facts_returns_the_first_solution(tmp_path, capsys):
    # q's facts are in program order: f() is right, the robot always goes right
    path = write(tmp_path, "facts.tr", FIRST_OF_FACTS)
    code, data = verify_status(capsys, path, "G(do stop())")
    assert data["status"] == "refuted"
    code, data = verify_status(capsys, path, "G(do go(right))")
    assert data["status"] == "proved"
    theory = load_theory(str(path))
    assert runtime_behaviours_are_encoded(theory, ["p(left)"], ["do go(right)", "do stop()"]) == 2


FIRST_SAME_VALUE = """def side ::= left | right
percept p(side)
durative go(side), stop()
fun seen() -> side
seen() :: p(_) -> left
tel t()
t() {
  p(_) & not (seen() = right) ~> go(left)
  true ~> stop()
}
task t()
"""


def test_a_function_whose_solutions_agree_on_its_result_is_encoded(tmp_path):
    theory = load_theory(str(write(tmp_path, "same.tr", FIRST_SAME_VALUE)))
    assert runtime_behaviours_are_encoded(theory, ["p(left)", "p(right)"], ["do go(left)", "do stop()"]) == 5


ONCE_OVER_FACTS = """def side ::= left | right
percept p(side)
durative go(side), stop()
rel q(?side)
q(right)
q(left)
tel t()
t() {
  once q(X) & X = left ~> go(left)
  true ~> stop()
}
task t()
"""


def test_once_over_program_facts_keeps_the_first_solution(tmp_path, capsys):
    # once q(X) binds X to right, the first fact: the first rule never fires
    path = write(tmp_path, "once.tr", ONCE_OVER_FACTS)
    code, data = verify_status(capsys, path, "G(do stop())")
    assert data["status"] == "proved"
    theory = load_theory(str(path))
    assert runtime_behaviours_are_encoded(theory, ["p(left)"], ["do go(left)", "do stop()"]) == 2


# ------------------------------------------------------------------ I


UNBOUND_NEGATION = """def side ::= left | right
percept p(side)
durative go(side), stop()
tel t()
t() {
  not p(X) ~> stop()
  true ~> go(left)
}
task t()
"""

UNBOUND_FORALL = """def side ::= left | right
percept p(side), q(side)
durative go(side), stop()
tel t()
t() {
  p(left) & forall X (p(X) => q(Y)) ~> stop()
  true ~> go(left)
}
task t()
"""

BOUND_FORALL = """def side ::= left | right
percept p(side), q(side)
durative go(side), stop()
tel t()
t() {
  forall X, Y (p(X) => q(Y)) ~> stop()
  true ~> go(left)
}
task t()
"""


@pytest.mark.parametrize("text, facts", [(UNBOUND_NEGATION, ["p(left)"]), (UNBOUND_FORALL, ["p(left)", "q(left)"])],
                         ids=["not", "forall"])
def test_an_unbound_variable_under_negation_stops_the_run(tmp_path, capsys, text, facts):
    # the runtime stops ("needs a ground goal"): completeness was "proved"
    path = write(tmp_path, "unbound.tr", text)
    c = completeness(capsys, path)
    assert c["status"] == "refuted"
    assert "unbound" in c["counterexample"]["stops"]["error"]
    theory = load_theory(str(path))
    assert runtime_behaviours_are_encoded(theory, facts, ["do go(left)", "do stop()"]) > 0


def test_a_quantified_variable_of_forall_is_not_a_run_time_error(tmp_path, capsys):
    path = write(tmp_path, "bound.tr", BOUND_FORALL)
    assert TheoryEncoding(load_theory(str(path))).may_raise("t()") == []
    theory = load_theory(str(path))
    assert runtime_behaviours_are_encoded(theory, ["p(left)", "q(left)", "q(right)"], ["do go(left)", "do stop()"]) == 16


# ------------------------------------------- refuse, never approximate


def _evaluator(text: str):
    from tr_proofs.encode.sorts import Sorts
    from tr_proofs.encode.symbolic import Evaluator
    from tr_proofs.logic.theory import theory_from_modules
    from tr_proofs.syntax.parser import parse_theory_text

    program = theory_from_modules("<guards>", [parse_theory_text(text, "<guards>")]).program
    return Evaluator(program, Sorts(program))


SORTS = """def lvl ::= 0 .. 3
def colour ::= red | green
def light ::= green | amber
percept level(lvl), dist(num), c(colour), l(light)
durative go(num)
tel t()
t() {
  true ~> go(1)
}
task t()
"""


def test_a_range_value_and_a_number_are_equal_by_value():
    # 2 (of the range lvl) and 2.0 (a num) are the same value in the runtime;
    # their Z3 sorts differ (Int, Real) and the comparison was FALSE
    from tr_proofs.encode.symbolic import ZVal

    ev = _evaluator(SORTS)
    x, y = z3.Int("x"), z3.Real("y")
    eq = ev._zequal(ZVal(x, "lvl"), ZVal(y, "num"))
    s = z3.Solver()
    s.add(eq, x == 2, y == 2)
    assert s.check() == z3.sat
    s = z3.Solver()
    s.add(eq, x == 2, y == z3.RealVal("5/2"))
    assert s.check() == z3.unsat
    # the constant 2.0 (not an int, so not a member of lvl's values by ==)
    assert z3.is_true(z3.simplify(z3.substitute(ev._zequal(ZVal(x, "lvl"), A.Num.of("2.0")), (x, z3.IntVal(2)))))


def test_values_of_two_enumerations_are_equal_where_they_share_an_atom():
    from tr_proofs.encode.symbolic import ZVal

    ev = _evaluator(SORTS)
    c = z3.Const("c", ev.sorts.info("colour").sort)
    k = z3.Const("k", ev.sorts.info("light").sort)
    eq = ev._zequal(ZVal(c, "colour"), ZVal(k, "light"))
    s = z3.Solver()
    s.add(eq, c == ev.sorts.const(A.Atom("green"), "colour"), k == ev.sorts.const(A.Atom("green"), "light"))
    assert s.check() == z3.sat
    s = z3.Solver()
    s.add(eq, c == ev.sorts.const(A.Atom("red"), "colour"))
    assert s.check() == z3.unsat


def test_a_zero_ary_compound_pattern_matches_the_atom():
    # the runtime unifies beep() with beep (and term_key makes them one value)
    ev = _evaluator(SORTS)
    assert len(ev._unify(A.Compound("beep", ()), A.Atom("beep"), {})) == 1
    assert ev._unify(A.Compound("beep", ()), A.Atom("boop"), {}) == []
