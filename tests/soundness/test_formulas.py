"""Formulas mean one thing in the encoding and in the reference semantics.

Division by zero (docs/language.md, "Arithmetic in formulas"): a comparison
with a division by zero on either side is false, whatever its operator, in
properties and in every kind of assumption alike.  Z3's division is total
(``x / 0`` is some number, so ``x / 0 = x / 0`` would be true); the encoding
makes each comparison false where one of its divisors is 0, and the reference
semantics (logic/semantics.py) evaluates it so on explicit lassos.  Guards are
not formulas: there a division by zero stops the robot, as the runtime does.
"""

from __future__ import annotations

import itertools
import json
import re
from fractions import Fraction

import pytest
import z3

from tr_proofs.cli import main
from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.search.decode import pin_trace
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.lang import ast as A
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import ACTION, theory_from_modules
from tr_proofs.syntax.parser import parse_formula, parse_theory_text

PROGRAM = """\
def dir ::= left | right
percept p(dir)
durative go(dir)
env x : num, y : num
actuated x
tel t()
t() {
    p(D) ~> go(D)
    true ~> ()
}
task t()
"""


def verify_json(capsys, tmp_path, text: str, prop: str, *extra: str) -> tuple[int, dict]:
    path = tmp_path / "division.tr"
    path.write_text(text)
    code = main(["verify", str(path), "--ltl", prop, "--bound", "4", "--json", *extra])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    return code, json.loads(out)


def test_x_over_zero_equal_to_itself_is_not_proved(capsys, tmp_path):
    # Z3's total division made this "proved"; x / 0 is no number, so the
    # comparison is false and every state refutes it
    code, doc = verify_json(capsys, tmp_path, PROGRAM, "G(x / 0 = x / 0)")
    assert (code, doc["status"]) == (1, "refuted"), doc
    assert doc["counterexample"] is not None


def test_x_over_zero_differs_from_itself_is_not_proved_either(capsys, tmp_path):
    # every operator is false on an undefined side, \= included
    code, doc = verify_json(capsys, tmp_path, PROGRAM, "G(x / 0 \\= x / 0)")
    assert (code, doc["status"]) == (1, "refuted"), doc


def test_cancelling_a_division_fails_where_the_divisor_is_zero(capsys, tmp_path):
    code, doc = verify_json(capsys, tmp_path, PROGRAM, "G(x / y * y = x)")
    assert (code, doc["status"]) == (1, "refuted"), doc
    env = doc["counterexample"]["steps"][0]["env"]
    assert Fraction(str(env["y"])) == 0, env


def test_cancelling_a_division_by_a_non_zero_divisor_is_proved(capsys, tmp_path):
    code, doc = verify_json(capsys, tmp_path, PROGRAM, "G(y \\= 0 => x / y * y = x)")
    assert (code, doc["status"]) == (0, "proved"), doc
    code, doc = verify_json(capsys, tmp_path, PROGRAM, "G(not (x / 0 = 1))")
    assert (code, doc["status"]) == (0, "proved"), doc


def test_an_assumption_that_divides_by_the_sensed_value_rules_its_zero_out(capsys, tmp_path):
    # the assumption is false wherever y = 0, so it says y is never 0; with
    # Z3's total division it said nothing and the lasso with y = 0 that BMC
    # found was one the reference semantics rejected (unknown)
    theory = PROGRAM + "assume (nz) system: G(1 / y > 0)\n"
    code, doc = verify_json(capsys, tmp_path, theory, "G(y > 0)")
    assert (code, doc["status"]) == (0, "proved"), doc
    assert "(nz)" in doc["assumptions_used"]


# ------------------------------------------------- the encoding against the semantics

FORMULAS = [
    "x / 0 = x / 0", "x / 0 \\= x / 0", "not (x / 0 = x / 0)", "x / y = 1", "x / y \\= 1", "x / y < 1",
    "x / y >= 0", "x / (y - 1) = 2", "x / (y / x) = y", "(x / y) / (y - x) > 0", "-(x / y) =< x'", "x' / y' = y / x'",
    # under a negation a forgotten divisor shows: undefined, the comparison is
    # false and its negation true, which a free Z3 quotient need not give
    "not (x / (y / x) = y)",
]
ASSUMED = [
    "assume (s) system: G(x / y > 0)",
    "assume (f) physics: G(x / (y - 1) \\= 1)",
    "assume (w) system: forall K. G(x' = y / x => X(x = K))",
    "assume (a) action: do go(left) |- x / y = 2",
]
VALUES = [Fraction(0), Fraction(1), Fraction(-2), Fraction(1, 2)]


def _load(text: str):
    return theory_from_modules("<division>", [parse_theory_text(text, "<division>")])


#: each formula is checked on every STRIDE-th of the 4,096 two-state lassos,
#: from its own offset, so that the formulas together see 950 lassos (at 84,
#: a third of 28's, every formula still fails when the encoder forgets every
#: divisor, and the last one when it keeps only a comparison's first)
STRIDE = 56


def _lassos(offset: int = 0):
    """Two-state lassos over the values, looping to state 0 or state 1."""
    num = lambda v: A.Num(v, v.denominator == 1)  # noqa: E731
    pairs = list(itertools.product(VALUES, repeat=2))
    for (a, b), (c, d), (e, f) in itertools.islice(itertools.product(pairs, repeat=3), offset, None, STRIDE):
        s0 = TraceState({"x": num(a), "y": num(b)}, (), {"x": num(c), "y": num(b)})
        s1 = TraceState({"x": num(e), "y": num(f)}, (A.Compound("p", (A.Atom("left"),)),), {"x": num(d), "y": num(f)})
        yield LassoTrace((s0, s1), (a + b + c) % 2 == 0 and 1 or 0)


def _sat(s: z3.Solver, *cs) -> bool:
    r = s.check(*cs)
    if r == z3.unknown:
        raise AssertionError(f"Z3 unknown on a pinned lasso: {s.reason_unknown()}")
    return r == z3.sat


@pytest.mark.slow
@pytest.mark.parametrize("text", FORMULAS)
def test_a_comparison_with_a_division_has_the_reference_value_on_explicit_lassos(text):
    theory = _load(PROGRAM + "\n".join(ASSUMED) + "\n")
    prop = resolve_property(theory, parse_formula(f"X({text})", "<property>"))
    enc = TheoryEncoding(theory, formulas=[prop])
    lq = TraceEncoder(enc).lasso_query(prop, 2)
    undefined = 0
    # one solver for the query, each lasso's pins in a scope of its own
    s = z3.Solver()
    s.add(*lq.query.background)
    s.add(*[c for label, c in lq.query.labelled if label == ACTION])
    for trace in _lassos(FORMULAS.index(text)):
        sem = TraceSemantics(theory, theory.task, trace)
        s.pop() if s.num_scopes() else None
        s.push()
        s.add(*pin_trace(enc, trace), lq.loop.choose(trace.loop_start))
        violated = {v.label for v in sem.violations()}
        for a in theory.assumptions:
            cs = [c for label, c in lq.query.labelled if label == a.tag]
            assert _sat(s, *cs) == (a.tag not in violated), f"{a.tag} on {trace}: reference says {sorted(violated)}"
        holds = sem.holds(prop)
        assert _sat(s, *lq.query.goal) == (not holds), f"X({text}) should {'hold' if holds else 'fail'} on {trace}"
        undefined += any(st.env["y"] == A.Num(Fraction(0), True) for st in trace.states)
    assert undefined  # the sample has divisors that are zero


# ------------------------------------------------------ unsupported input is an error

TYPED = """\
def dir ::= left | right
percept p(dir)
durative go(dir)
env x : num, lit : bool, d : dir
actuated x
tel t()
t() {
    p(D) ~> go(D)
    true ~> ()
}
task t()
"""


def _error(capsys, *args: str) -> tuple[int, str]:
    code = main([*map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    assert "internal error" not in out + err, err
    return code, err


@pytest.mark.parametrize("prop, what", [("G(d + 1 = x)", "arithmetic on dir: d is not a number"),
                                        ("G(x + left = 1)", "arithmetic on dir: left is not a number"),
                                        ("G(-d = x)", "arithmetic on dir"),
                                        ("forall K: dir. G(K * 2 = x)", "arithmetic on dir: K is not a number")])
def test_arithmetic_on_a_value_that_is_not_a_number_is_a_located_error(capsys, tmp_path, prop, what):
    # d + 1 with d of an enumeration type reached Z3 as a sort mismatch: "internal error"
    path = tmp_path / "typed.tr"
    path.write_text(TYPED)
    code, err = _error(capsys, "verify", path, "--ltl", prop)
    assert code == 2
    assert re.search(r"^--ltl:1:\d+: error: ", err, re.M) and what in err, err


def test_arithmetic_on_a_boolean_in_an_assumption_is_a_located_error(capsys, tmp_path):
    path = tmp_path / "typed.tr"
    path.write_text(TYPED + "assume (bad) physics: G(lit * 2 = x)\n")
    code, err = _error(capsys, "verify", path, "--ltl", "G(x = 1)")
    assert code == 2
    assert f"{path}:12:" in err and "arithmetic on bool: lit is not a number" in err, err


def test_a_quantifier_nested_around_a_temporal_formula_is_refused_at_its_place(capsys, tmp_path):
    # refused before too, but with no place: the negated property has no span
    path = tmp_path / "typed.tr"
    path.write_text(TYPED)
    code, err = _error(capsys, "verify", path, "--ltl", "G(forall K: dir. d = K => X(d = K))")
    assert code == 2
    assert err.startswith("--ltl:1:3: error: not supported yet: a quantifier around a temporal formula"), err
