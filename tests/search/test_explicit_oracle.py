"""The explicit-state oracle of kernel rule fair-cycle freedom
(search/explicit.py): its strengthening (the reachable world states and the
order of their SCCs) restricts Spacer's system, and the kernel checks the
strengthening and Spacer's invariant together.  A true calling-rule
regression (tests/data/two_stage.tr) is proved with it, as Spacer alone
proves it; a false one is not, whatever the oracle says; a strengthening that
leaves out a reachable world state, or says false, is rejected by the
kernel's premises."""

from __future__ import annotations

import z3

from conftest import REPO
from tr_proofs.kernel.liveness import fair_cycle_freedom, reduction
from tr_proofs.kernel.rules import Failure
from tr_proofs.kernel.theorem import Theorem
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.search.explicit import (_topological_sccs, explicit_oracle, explicit_strengthening, restricted_spacer,
                                      strengthening, world_graph)
from tr_proofs.solver import SolverSettings
from tr_proofs.syntax.parser import parse_formula, parse_theory_text
from tr_proofs.verify import verify_property

THEORY = REPO / "tests" / "data" / "two_stage.tr"
REGRESSION = "G(active(main(), 2) => F not active(main(), 2))"
SETTINGS = SolverSettings(timeout=60)


def two_stage(without: str = ""):
    text = THEORY.read_text()
    if without:
        text = "\n".join(line for line in text.splitlines() if not line.startswith(f"assume ({without})"))
    theory = theory_from_modules(str(THEORY), [parse_theory_text(text, str(THEORY))])
    f = resolve_property(theory, parse_formula(REGRESSION, "<property>"))
    return theory, KernelTheory.load(theory, formulas=[f]), f


def test_the_strengthened_system_proves_what_spacer_alone_proves():
    _, kt, f = two_stage()
    alone = fair_cycle_freedom(kt, f, SETTINGS)
    helped = fair_cycle_freedom(kt, f, SETTINGS, oracle=explicit_oracle)
    assert isinstance(alone, Theorem) and isinstance(helped, Theorem), getattr(helped, "reason", alone)
    assert helped.formula == f and "the world graph's strengthening (3 world states" in helped.note
    # the stage's bound is a premise of either proof
    assert "(w_where)" in helped.labels and "(w_where)" in alone.labels


def test_the_world_graph_is_every_reachable_world_state_in_scc_order():
    _, kt, f = two_stage()
    red = reduction(kt, f)
    g, why = world_graph(red, SETTINGS)
    assert g is not None, why
    names = [str(red.current[k]) for k in g.vars]
    # what a step reads from the state before, besides the tableau bits
    assert names == ["arm'@e1", "stage'@e1"]
    stage = names.index("stage'@e1")
    # act1 at stage 0, act2 at stage 1, idle at stage 2
    assert sorted((str(s[0]), s[1].as_long()) for s in g.states) == [("first", 0), ("idle", 2), ("second", 1)]
    for a, successors in g.edges.items():
        for b in successors:
            assert g.topo[a] <= g.topo[b]
            # "stage does not go back" (w_still)
            assert g.states[a][stage].as_long() <= g.states[b][stage].as_long()


def test_a_false_regression_is_not_proved_with_the_oracle_and_bmc_refutes_it():
    for label in ("w_still", "p2"):
        theory, kt, f = two_stage(without=label)
        r = fair_cycle_freedom(kt, f, SETTINGS, oracle=explicit_oracle)
        assert isinstance(r, Failure), f"without ({label}) the regression was proved by {r.rule}"
        assert "reachable" in r.reason
    v = verify_property(theory, f, bound=3, settings=SETTINGS, kernel=kt, vacuity=False)
    assert v.status == "refuted" and v.counterexample is not None


def test_a_strengthening_without_a_reachable_state_is_rejected():
    _, kt, f = two_stage()

    def dropping_a_first_state(red, settings):
        g, _ = world_graph(red, settings)
        # the first state found is one the first state of the product can be
        g.states, g.topo = g.states[1:], g.topo[1:]
        return restricted_spacer(red, strengthening(red, g), "one state short", settings)

    r = fair_cycle_freedom(kt, f, SETTINGS, oracle=dropping_a_first_state)
    assert isinstance(r, Failure) and "first state" in r.reason


def test_an_oracle_that_says_false_proves_nothing():
    _, kt, f = two_stage(without="p2")
    r = fair_cycle_freedom(kt, f, SETTINGS, oracle=lambda red, settings: (z3.BoolVal(False), ""))
    assert isinstance(r, Failure) and "first state" in r.reason


def test_past_the_state_limit_there_is_no_strengthening():
    _, kt, f = two_stage()
    red = reduction(kt, f)
    assert explicit_strengthening(red, SETTINGS, limit=2)[0] is None
    g, why = world_graph(red, SETTINGS, limit=2)
    assert g is None and "more than 2" in why


def test_scc_numbers_never_decrease_along_an_edge():
    # 0 -> 1 <-> 2 -> 3, 0 -> 3, 4 -> 0
    edges = {0: {1, 3}, 1: {2}, 2: {1, 3}, 3: set(), 4: {0}}
    topo = _topological_sccs(5, edges)
    assert topo[1] == topo[2] and len(set(topo)) == 4
    assert all(topo[a] <= topo[b] for a, bs in edges.items() for b in bs)
    assert topo[4] < topo[0] < topo[1] < topo[3]


def test_the_dead_rule_check_can_leave_fair_cycle_freedom_out():
    # the regression holds, but only fair-cycle freedom proves it: without
    # it, verify says unknown (and says so quickly), never proved
    theory, kt, f = two_stage()
    quick = verify_property(theory, f, bound=1, settings=SETTINGS, kernel=kt, progress=False, vacuity=False,
                            liveness=False)
    assert quick.status == "unknown"
    full = verify_property(theory, f, bound=1, settings=SETTINGS, kernel=kt, progress=False, vacuity=False)
    assert full.status == "proved"
