"""verify_property on the catalogue (tests/catalogue.py): the done-when list of
issue 4 and the small theories, each with its expected verdict; the
incremental search against one-shot queries; unknown and timeouts never
passing; unsat cores naming the conflicting assumptions; linear growth."""

from __future__ import annotations

import pytest
import z3

from catalogue import CASES, assert_expected, assert_refuted_with, assert_unknown, case, load_case, verify_case
from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.kernel.oracle import SolverSettings, discharge
from tr_proofs.logic.semantics import TraceSemantics
from tr_proofs.report.trace import replay
from tr_proofs.lang.printer import print_term
from tr_proofs.search.decode import confirm, decode_lasso
from tr_proofs.search.lasso import incremental


@pytest.mark.parametrize("c", CASES, ids=str)
def test_the_catalogue_verdicts(c):
    result = verify_case(c)
    assert_expected(c, result)
    assert result.z3_version == z3.get_version_string()
    if result.status == "proved":
        theory, prop = load_case(c)
        assert result.theorem.formula == prop
        assert not result.theorem.exists


def test_the_done_when_list():
    """Issue 4, on theories/bottle_robot.tr, in one place."""
    assert_expected(case("close and centred"), verify_case(case("close and centred")))
    moving = verify_case(case("it does move sometimes"))
    assert_refuted_with(moving, states=1)
    # "not refuted at bound 20": bounded search leaves it unknown, the paper's
    # argument (physics progress, as tr-prove verify runs by default) proves it
    spin = case("spinning brings a bottle into view (by bounded search alone")
    assert_unknown(verify_case(spin, bound=20), note="no counterexample up to bound 20")
    assert_expected(case("spinning brings a bottle into view (by the paper's argument)"),
                    verify_case(case("spinning brings a bottle into view (by the paper's argument)")))
    assert_refuted_with(verify_case(case("without (4): spinning forever")))


@pytest.mark.parametrize("c", [c for c in CASES if c.expected == "refuted"], ids=str)
def test_counterexamples_are_confirmed_and_replay_in_the_simulator(c):
    result = verify_case(c)
    theory, prop = load_case(c)
    trace = result.counterexample.trace
    sem = TraceSemantics(theory, theory.task, trace)
    assert sem.violations() == []
    assert not sem.holds(prop)
    steps = replay(theory, theory.task, trace)
    for i, step in enumerate(steps):
        assert [(print_term(f.call), f.rule) for f in step.evaluation.firings] == result.counterexample.model_firings[i]


@pytest.mark.parametrize("c", CASES[:8] + [case("shuttle without init")], ids=str)
def test_the_incremental_search_agrees_with_one_shot_queries(c):
    theory, prop = load_case(c)
    enc = TheoryEncoding(theory, formulas=[prop])
    te = TraceEncoder(enc)
    search = incremental(te, prop)
    for k in range(1, 5):
        search.extend()
        v = search.check()
        lq = te.lasso_query(prop, k)
        one = discharge(lq.query)
        assert v.status == one.status, f"bound {k}"
        if v.status == "sat":
            assert confirm(enc, decode_lasso(enc, search, v.model), prop).ok
            break


def test_an_unsat_bound_names_the_conflicting_assumptions():
    theory, prop = load_case(case("contradiction"))
    search = incremental(TraceEncoder(TheoryEncoding(theory, formulas=[prop])), None)
    search.extend()
    v = search.check(minimise=True)
    assert v.status == "unsat"
    assert set(v.labels) == {"(yes)", "(no)", "(always)"}
    # without one of them a lasso exists
    assert search.check(labels=("(Action)", "(frame)", "(yes)", "(always)")).status == "sat"


def _forced_unknown(monkeypatch):
    real = z3.Solver.check

    def unknown(self, *args):
        real(self, *args)
        return z3.unknown

    monkeypatch.setattr(z3.Solver, "check", unknown)
    monkeypatch.setattr(z3.Solver, "reason_unknown", lambda self: "forced by the test")


@pytest.mark.parametrize("c", [case("close and centred"), case("it does move sometimes"), case("k-induction")], ids=str)
def test_a_solver_that_answers_unknown_never_proves_or_refutes(monkeypatch, c):
    _forced_unknown(monkeypatch)
    result = verify_case(c)
    assert_unknown(result, note="forced by the test")


def test_a_tiny_timeout_is_unknown_never_proved():
    result = verify_case(case("rule-4 regression is not refuted"), bound=80, settings=SolverSettings(timeout=0.001))
    assert_unknown(result, note="Z3 answered unknown")
    assert any("timeout" in n or "canceled" in n for n in result.notes), result.notes


def test_a_proof_on_a_bounded_encoding_names_the_bound():
    result = verify_case(case("ranger: a true invariant"))
    assert_unknown(result, note="range/2")
    assert "not proved" in " ".join(result.notes)


def test_the_encoding_grows_linearly_in_the_bound():
    theory, prop = load_case(case("rule-4 regression is not refuted"))
    search = incremental(TraceEncoder(TheoryEncoding(theory, formulas=[prop])), prop)
    sizes = {}
    for k in range(1, 31):
        search.extend()
        search.activate()
        if k % 10 == 0:
            sizes[k] = search.size()
    (a10, t10), (a20, t20), (a30, t30) = sizes[10], sizes[20], sizes[30]
    assert a20 - a10 == a30 - a20, sizes
    assert abs((t30 - t20) - (t20 - t10)) <= 0.02 * (t20 - t10), sizes


def test_the_regression_formula_is_not_refuted_at_bound_20():
    result = verify_case(case("rule-4 regression is not refuted"), bound=20)
    assert_unknown(result, note="no counterexample up to bound 20")
    c = case("rule-4 regression by the paper's argument")
    _, prop = load_case(c)
    proved = verify_case(c, bound=20)
    assert proved.status == "proved" and proved.theorem.formula == prop


def test_an_eventually_by_the_papers_argument(tmp_path):
    """F B: physics progress for R = ¬B, then kernel rule eventually."""
    from catalogue import ALL_PROVED, write
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.logic.theory import load_theory
    from tr_proofs.syntax.parser import parse_formula
    from tr_proofs.verify import verify_property

    theory = load_theory(str(write(tmp_path, "face.tr", ALL_PROVED)))
    prop = resolve_property(theory, parse_formula("F active(face(), 1)"))
    r = verify_property(theory, prop, task=theory.task)
    assert r.status == "proved" and r.theorem.formula == prop
    assert r.method.startswith("physics progress by (2)") and r.method.endswith("eventually (from progress)")
    assert "(2)" in r.labels
    # without the argument, bounded search cannot prove an F
    assert verify_property(theory, prop, task=theory.task, progress=False).status == "unknown"

