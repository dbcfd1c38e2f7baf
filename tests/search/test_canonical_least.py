"""The canonical search's cheaper preferences (tr_proofs/search/canonical.py):
``least`` keeps the bound on the number of true flags that ``start`` and
then ``fewest`` keep, and ``first_each`` keeps, group by group, what
``first`` on each group in turn keeps."""

from __future__ import annotations

import itertools

import z3

from tr_proofs.search import canonical
from tr_proofs.search.canonical import _AtMost, _ModelSearch
from tr_proofs.solver import SolverQuery, SolverSettings


class _Made:
    """The flags of a test, as :class:`canonical._Flags` holds a state's."""

    def __init__(self, flags):
        self.flags = flags
        self.count = z3.Sum([z3.If(f, 1, 0) for f in flags])
        self.at_most = _AtMost(flags)


def _search(*constraints) -> _ModelSearch:
    return _ModelSearch(SolverQuery("test", background=list(constraints)), SolverSettings(), budget=60.0)


def _true(s: _ModelSearch, flags) -> int:
    return sum(z3.is_true(s.model.eval(f, model_completion=True)) for f in flags)


def _constraints(fs, need: int):
    # at least `need` of the flags, and f0 only with f1
    return [z3.PbGe([(f, 1) for f in fs], need), z3.Implies(fs[0], fs[1])]


def test_least_keeps_the_bound_fewest_keeps():
    fs = [z3.Bool(f"g{i}") for i in range(12)]
    for need in (0, 1, 3, canonical.LEAST_TRIED + 2):  # the last one past the bounds tried from below
        a, b = _search(*_constraints(fs, need)), _search(*_constraints(fs, need))
        assert a.least(_Made(fs))
        assert b.start()
        b.fewest(fs)
        assert _true(a, fs) == _true(b, fs) == need
        # and it is kept: no later model has more
        assert not a.prefer(z3.PbGe([(f, 1) for f in fs], need + 1))


def test_least_of_a_query_without_a_model_is_false():
    fs = [z3.Bool(f"h{i}") for i in range(3)]
    assert not _search(fs[0], z3.Not(fs[0])).least(_Made(fs))


def test_least_without_flags_is_a_plain_start():
    x = z3.Int("x")
    s = _search(x > 3)
    assert s.least(None)
    assert s.model.eval(x).as_long() > 3


def _one_group_after_another(s: _ModelSearch, groups):
    return [s.first(g) for g in groups]


def test_first_each_keeps_what_first_keeps_group_by_group():
    x, y, z = z3.Int("x"), z3.Int("y"), z3.Int("z")
    groups = [[x == v for v in range(4)], [y == v for v in range(4)], [], [z == v for v in range(4)]]
    for xs, ys in itertools.product(itertools.combinations(range(4), 2), repeat=2):
        # y depends on x, z on y: a group's first option depends on what the groups before kept
        base = [z3.Or(*[x == v for v in xs]), z3.Or(*[y == v for v in ys]), y != x, z == y + x - 3]
        a, b = _search(*base), _search(*base)
        assert a.start() and b.start()
        kept = a.first_each(groups)
        assert kept == _one_group_after_another(b, groups)
        assert [a.model.eval(v).as_long() for v in (x, y, z)] == [b.model.eval(v).as_long() for v in (x, y, z)]


def test_first_each_with_no_allowed_option_keeps_none_for_that_group():
    x, y = z3.Int("x"), z3.Int("y")
    s = _search(x > 10, z3.Or(y == 2, y == 3))
    assert s.start()
    assert s.first_each([[x == 1, x == 2], [y == 1, y == 3, y == 2]]) == [None, 1]
    assert s.model.eval(y).as_long() == 3


def test_least_not_known_to_have_a_model_keeps_the_same_bound():
    fs = [z3.Bool(f"k{i}") for i in range(12)]
    for need in (0, 2, canonical.LEAST_TRIED, canonical.LEAST_TRIED + 2):
        a, b = _search(*_constraints(fs, need)), _search(*_constraints(fs, need))
        assert a.least(_Made(fs), known=False) and b.least(_Made(fs))
        assert _true(a, fs) == _true(b, fs) == need
    assert not _search(fs[0], z3.Not(fs[0])).least(_Made(fs), known=False)


def test_a_query_without_a_model_costs_two_checks_when_not_known_to_have_one():
    fs = [z3.Bool(f"n{i}") for i in range(4)]
    s = _search(fs[0], z3.Not(fs[0]))
    checks = []
    check = s.solver.check
    s.solver.check = lambda *a: checks.append(1) or check(*a)
    assert not s.least(_Made(fs), known=False)
    assert len(checks) == 2
