"""The canonical counterexample's preferences (tr_proofs/search/canonical.py):
``first`` keeps the option that trying each in turn with ``prefer`` keeps,
in fewer checks, and ``fewest`` reaches the least number of true flags."""

from __future__ import annotations

import itertools

import z3

from tr_proofs.search.canonical import _ModelSearch
from tr_proofs.solver import SolverQuery, SolverSettings


def _search(*constraints) -> _ModelSearch:
    q = SolverQuery("test", background=list(constraints))
    s = _ModelSearch(q, SolverSettings(), budget=60.0)
    assert s.start()
    return s


def _one_by_one(s: _ModelSearch, options):
    return next((n for n, c in enumerate(options) if s.prefer(c)), None)


def test_first_keeps_the_option_one_by_one_keeps():
    x = z3.Int("x")
    for allowed in itertools.combinations(range(6), 2):
        base = [z3.Or(*[x == v for v in allowed])]
        options = [x == v for v in range(6)]
        a, b = _search(*base), _search(*base)
        assert a.first(options) == _one_by_one(b, options) == allowed[0]
        assert a.model.eval(x).as_long() == allowed[0]


def test_first_with_no_allowed_option_keeps_none():
    x = z3.Int("x")
    s = _search(x > 10)
    assert s.first([x == 1, x == 2]) is None
    assert s.model.eval(x).as_long() > 10


def test_first_keeps_what_it_chose_for_later_preferences():
    x, y = z3.Int("x"), z3.Int("y")
    s = _search(z3.Or(x == 3, x == 5), y == x + 1)
    assert s.first([x == 5, x == 3]) == 0
    assert not s.prefer(y == 4)
    assert s.model.eval(y).as_long() == 6


def test_fewest_reaches_the_least_number_of_true_flags():
    fs = [z3.Bool(f"f{i}") for i in range(5)]
    s = _search(z3.Or(fs[0], fs[1]), z3.Or(fs[2], fs[3]), z3.Implies(fs[4], fs[0]), fs[4])
    s.fewest(fs)
    assert sum(z3.is_true(s.model.eval(f, model_completion=True)) for f in fs) == 3
