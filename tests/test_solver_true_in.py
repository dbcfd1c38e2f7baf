"""``solver.true_in``: a Boolean term's value in a model through the C API,
the value ``z3.is_true(model.eval(c, model_completion=True))`` gives; and
``solver.add_term``, an assertion through the C API."""

from __future__ import annotations

import z3

from tr_proofs.solver import add_term, true_in


def test_true_in_is_the_python_apis_value_with_model_completion():
    a, b, c = z3.Bools("ta tb tc")
    x = z3.Int("tx")
    s = z3.Solver()
    s.add(a, z3.Not(b), x == 3)
    assert s.check() == z3.sat
    m = s.model()
    terms = [a, b, c, z3.Not(c), z3.And(a, b), z3.Or(a, b), x == 3, x > 3, z3.BoolVal(True), z3.BoolVal(False)]
    assert [true_in(m, t) for t in terms] == [z3.is_true(m.eval(t, model_completion=True)) for t in terms]
    assert [true_in(m, t) for t in terms] == [True, False, False, True, False, True, True, False, True, False]


def test_true_in_of_a_term_of_another_context_asks_the_python_api():
    other = z3.Context()
    p = z3.Bool("tp", other)
    s = z3.Solver(ctx=other)
    s.add(p)
    assert s.check() == z3.sat
    assert true_in(s.model(), p)


def test_add_term_asserts_what_add_asserts():
    a = z3.Bool("ua")
    s = z3.Solver()
    add_term(s, a)
    add_term(s, z3.Not(a))
    assert s.check() == z3.unsat
    other = z3.Context()
    t = z3.Solver(ctx=other)
    add_term(t, z3.Bool("ub", other))
    assert t.check() == z3.sat and len(t.assertions()) == 1
