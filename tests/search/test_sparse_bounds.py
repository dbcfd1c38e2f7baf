"""Sparse bounds in verify's lasso search (tr_proofs/search/lasso.py, leap):
after bound 3 only the probes 6, 12, … and the bound are checked, a probe that
is not unsat sends the search back to every bound after the last empty one,
so the counterexample is still a shortest one; a search whose encoding is not
monotone in the bound checks every bound."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tr_proofs.diagnostics import InternalError
from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.kernel.oracle import SolverSettings
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory, theory_from_modules
from tr_proofs.report.trace import replay
from tr_proofs.search.lasso import BoundVerdict, incremental, leap, probes
from tr_proofs.syntax.parser import parse_formula, parse_theory_text
from tr_proofs.verify import verify_property

REPO = Path(__file__).resolve().parents[2]

# pos must go p0, p1, p2, p3, p4: G F pos = p0 fails on a lasso of 5 states,
# and on none shorter
WALK = """\
def place ::= p0 | p1 | p2 | p3 | p4
percept seen(place)
durative go(place)
tel walk()
walk() {
    seen(P) ~> go(P)
    true ~> ()
}
env pos : place
assume (a) system: G(pos = p0 => X(pos = p1))
assume (b) system: G(pos = p1 => X(pos = p2))
assume (c) system: G(pos = p2 => X(pos = p3))
assume (d) system: G(pos = p3 => X(pos = p4))
init pos = p0
task walk()
"""

# a committed rule: the history between states makes the encoding depend on
# more than the trace, so no bound may be skipped
COMMITTED = WALK.replace("seen(P) ~> go(P)", "seen(P) commit_while seen(P) ~> go(P)")


def text_theory(text: str):
    return theory_from_modules("<sparse>", [parse_theory_text(text, "<sparse>")])


def checked_bounds(theory, formula: str, bound: int, tmp_path) -> tuple[object, list[int]]:
    """The result of verify and the bounds its lasso search checked, in order
    (one SMT-LIB dump per check)."""
    prop = resolve_property(theory, parse_formula(formula))
    result = verify_property(theory, prop, bound=bound, progress=False, vacuity=False,
                             settings=SolverSettings(smt2_dir=str(tmp_path)))
    dumps = sorted(tmp_path.glob("lasso_violating_the_property*.smt2"), key=lambda p: p.stat().st_mtime_ns)
    bounds = []
    for path in dumps:
        m = re.search(r"incremental lasso search, bound (\d+):", path.read_text().splitlines()[0])
        bounds.append(int(m.group(1)))
    return result, bounds


def test_the_probes_double_then_end_at_the_bound():
    assert probes(3, 20) == [6, 12, 20]
    assert probes(3, 80) == [6, 12, 24, 48, 80]
    assert probes(3, 12) == [6, 12]
    assert probes(3, 5) == [5]
    assert probes(3, 3) == []
    assert probes(0, 2) == [2]


def test_a_property_that_holds_is_checked_at_the_probes_only(tmp_path):
    theory = load_theory(str(REPO / "theories" / "bottle_robot.tr"))
    formula = "G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))"
    result, bounds = checked_bounds(theory, formula, 20, tmp_path)
    assert result.status == "unknown"
    assert result.notes[0].startswith("no counterexample up to bound 20")
    assert bounds == [1, 2, 3, 6, 12, 20]


@pytest.mark.parametrize("bound, after_the_probe", [(20, [6, 4, 5]), (5, [5, 4, 5]), (8, [6, 4, 5])])
def test_a_probe_with_a_lasso_sends_the_search_back_to_every_bound(tmp_path, bound, after_the_probe):
    theory = text_theory(WALK)
    result, bounds = checked_bounds(theory, "G F pos = p0", bound, tmp_path)
    assert result.status == "refuted"
    assert result.method == "bounded model checking (lasso of 5 states)"
    assert len(result.counterexample.trace.states) == 5
    assert len(replay(theory, theory.task, result.counterexample.trace)) == 5
    assert bounds == [1, 2, 3] + after_the_probe


def test_no_lasso_up_to_a_bound_below_the_shortest(tmp_path):
    result, bounds = checked_bounds(text_theory(WALK), "G F pos = p0", 4, tmp_path)
    assert result.status == "unknown" and result.notes[0].startswith("no counterexample up to bound 4")
    assert bounds == [1, 2, 3, 4]


def test_a_committed_rule_keeps_every_bound(tmp_path):
    theory = text_theory(COMMITTED)
    result, bounds = checked_bounds(theory, "G F pos = p0", 20, tmp_path)
    assert result.method == "bounded model checking (lasso of 5 states)"
    assert sorted(set(bounds)) == [1, 2, 3, 4, 5]
    prop = resolve_property(theory, parse_formula("G F pos = p0"))
    search = incremental(TraceEncoder(KernelTheory.load(theory, None, formulas=[prop]).encoding()), prop)
    search.extend()
    assert not search.monotone()
    with pytest.raises(InternalError):
        leap(search, 20)


def test_an_unknown_probe_proves_nothing_about_the_bounds_before_it():
    theory = load_theory(str(REPO / "theories" / "bottle_robot.tr"))
    prop = resolve_property(theory, parse_formula("G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))"))
    search = incremental(TraceEncoder(KernelTheory.load(theory, None, formulas=[prop]).encoding()), prop)
    for _ in range(3):
        search.extend()
    checked = []
    real_check = search.check

    def check(**kw):
        checked.append(search.k)
        v = real_check(**kw)
        return BoundVerdict("unknown", v.k, v.seconds, reason="timeout") if search.k == 12 else v

    search.check = check
    back = leap(search, 20)
    assert checked == [6, 12]
    assert back is not search and back.k == 6  # every bound from 7 on is still to check
