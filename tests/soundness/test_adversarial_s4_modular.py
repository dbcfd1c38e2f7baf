"""Adversarial review, session 4: modular regression (branch h-pm,
tr_proofs/kernel/modular.py, tr_proofs/encode/parametric.py).

Each test states a claim the kernel must not make, with the runtime (or
verify's confirmed counterexample) as the oracle that the claim is false.
All five fail on the head of h-pm (8436fdc) and on main with every branch
merged (h-tw, h-co, h-pm, h-lg, h-ob, h-st, h-su: there the first, second,
fourth and fifth stop with a TypeError, see the last test); the file is
skipped where tr_proofs/kernel/modular.py does not exist."""

from __future__ import annotations

import os

import pytest

# the modular rule is on branch h-pm: without it there is nothing to test
modular = pytest.importorskip("tr_proofs.kernel.modular")

from tr_proofs.cli import main  # noqa: E402
from tr_proofs.diagnostics import RuleError  # noqa: E402
from tr_proofs.kernel.liveness import fair_cycle_freedom  # noqa: E402
from tr_proofs.kernel.theorem import Theorem  # noqa: E402
from tr_proofs.kernel.theory import KernelTheory  # noqa: E402
from tr_proofs.lang import formula as L  # noqa: E402
from tr_proofs.lang.printer import print_formula  # noqa: E402
from tr_proofs.logic.resolve import resolve_property  # noqa: E402
from tr_proofs.logic.theory import load_theory  # noqa: E402
from tr_proofs.runtime.simulate import simulate  # noqa: E402
from tr_proofs.runtime.solve import Solver  # noqa: E402
from tr_proofs.runtime.store import BeliefStore  # noqa: E402
from tr_proofs.syntax.parser import parse_formula, parse_term  # noqa: E402
from tr_proofs.verify import verify_property  # noqa: E402

callee_goal_regression = modular.callee_goal_regression
instance_regression = getattr(modular, "instance_regression", None)

DATA = os.path.join(os.path.dirname(__file__), "data")


def _runtime_chain(path, batches):
    theory = load_theory(path)
    return theory, [s.evaluation.chain for s in simulate(theory, None, batches)]


def test_modular_once_over_a_relation_keeps_the_prolog_order_of_its_solutions():
    """h-pm: ``merge`` (encode/parametric.py) joins r's first and third
    solutions (both X = ta) at the first one's place, so under ``once`` the
    encoding takes ta as the first solution where the runtime's first is tb
    (rule 2 of r).  For L = [b2] the runtime keeps rule 2 of p active for
    ever while q's goal r(L, ta) holds: the contract of q holds and
    G(active(p(L), 2) => F not active(p(L), 2)) is false, yet the modular
    rule proved it."""
    path = os.path.join(DATA, "adv_s4_once_order.tr")
    theory, chains = _runtime_chain(path, [[], [], []])
    # the oracle: rule 2 of p([b2]) is active at every step, and q([b2]) is
    # at its goal (rule 1), so bel r([b2], ta) holds throughout
    assert chains == ["p([b2])#2 > q([b2])#1"] * 3
    result = callee_goal_regression(theory, "p", 2, 2)
    assert not hasattr(result, "premises"), "a false modular regression was proved:\n" + result.render()


def test_modular_fun_guard_over_a_relation_keeps_the_prolog_order_of_its_solutions():
    """h-pm: the same reordering through a ``fun`` whose ``::`` guard's first
    solution is its value: f([b2]) is tb in the runtime (rule 2 of r comes
    before rule 3), so rule 2 of p is active for ever at q's goal, yet the
    encoding evaluates f([b2]) to ta and the modular rule proved regression."""
    path = os.path.join(DATA, "adv_s4_fun_order.tr")
    theory, chains = _runtime_chain(path, [[], [], []])
    assert chains == ["p([b2])#2 > q([b2])#1"] * 3
    result = callee_goal_regression(theory, "p", 2, 2)
    assert not hasattr(result, "premises"), "a false modular regression was proved:\n" + result.render()


def test_modular_premise_names_the_callees_goal_without_capturing_the_callers_variable():
    """h-pm: the contract premise is the callee's first guard with its
    parameter replaced by the caller's argument (A.substitute_condition),
    which captures: q(X)'s goal ``forall W (on(W, X) => W = b2)`` for the
    call q(W) becomes ``forall W (on(W, W) => W = b2)``, true in every store
    where no block is on itself.  On the constant run with on(b1, b3) and
    L = [b3], rule 2 of p is active for ever and q(b3) never reaches its goal
    (the runtime), yet the premise as stated holds: the theorem
    "premise => G(active(p(L), 2) => F not active(p(L), 2))" is false.  The
    premise's goal must mean the callee's goal for the caller's binding."""
    path = os.path.join(DATA, "adv_s4_premise_capture.tr")
    store = [parse_term("on(b1, b3)")]
    theory, chains = _runtime_chain(path, [store, store])
    # the oracle: p([b3]) stays at rule 2 and q(b3) is not at its goal
    assert chains == ["p([b3])#2 > q(b3)#2"] * 2
    result = callee_goal_regression(theory, "p", 2, 2)
    if not hasattr(result, "premises"):
        return  # not proved: nothing false is claimed
    (premise,) = result.premises
    goals = [g for g in L.subformulas(premise.formula) if isinstance(g, L.Bel)]
    assert goals
    program = theory.program
    solver = Solver(program)
    for g in goals:
        held = solver.first(g.query, BeliefStore(program, store), {"W": parse_term("b3")}) is not None
        assert not held, (f"the premise's goal {premise.show()} holds for W = b3 in the store on(b1, b3), "
                          "where q(b3) is not at its goal:\n" + result.render())


def test_modular_instance_rule_does_not_prove_a_regression_that_verify_refutes():
    """h-pm: end to end through the kernel.  The modular theorem of rule 2 of
    p (falsely proved, see the first test), the contract of q([b2]) proved by
    fair-cycle freedom (r([b2], ta) holds in every store), and the instance
    rule give a closed Theorem of G(active(p([b2]), 2) => F not
    active(p([b2]), 2)) in the very kernel theory where verify_property
    refutes it with a lasso of one state that the reference semantics
    confirms (the runtime keeps rule 2 active for ever)."""
    if instance_regression is None:
        pytest.skip("no instance rule on this branch")
    path = os.path.join(DATA, "adv_s4_once_order.tr")
    theory, _chains = _runtime_chain(path, [[]])
    contract = resolve_property(theory, parse_formula("G((do q([b2]) W bel r([b2], ta)) => F bel r([b2], ta))", "adv"))
    claim = resolve_property(theory, parse_formula("G(active(p([b2]), 2) => F not active(p([b2]), 2))", "adv"))
    kt = KernelTheory.load(theory, formulas=[contract, claim])
    oracle = verify_property(theory, claim, kernel=kt, progress=False, vacuity=False)
    assert oracle.status == "refuted"  # confirmed by the reference semantics before it is reported
    mt = callee_goal_regression(theory, "p", 2, 2)
    if not hasattr(mt, "premises"):
        return
    h = fair_cycle_freedom(kt, contract)
    if not isinstance(h, Theorem):
        return
    try:
        th = instance_regression(mt, kt, parse_term("p([b2])"), h)
    except RuleError:
        return
    assert not isinstance(th, Theorem), "the kernel proved a refuted property: " + print_formula(th.formula)


def test_modular_command_on_a_once_guard_is_a_verdict_not_an_internal_error(capsys):
    """h-pm with h-co merged (a clean textual merge): encode/symbolic.py calls
    ``self._first_solution(sols, used, what, span, cond, ps)`` and
    ListEvaluator (encode/parametric.py) overrides it with four parameters,
    so ``tr-prove modular`` on any guard with once, a fun or a :: guard stops
    with "internal error: TypeError" (exit 1, as if not proved).  On h-pm
    alone the same command wrongly says "proved" (exit 0).  The answer must
    be "not proved" (exit 1) or "not encoded" (exit 2), never an internal
    error."""
    code = main(["modular", os.path.join(DATA, "adv_s4_once_order.tr"), "--procedure", "p", "--max-length", "2"])
    out, err = capsys.readouterr()
    assert "internal error" not in out + err, err
    assert code in (1, 2), out + err
    if code == 1:
        assert "rule 2: not proved" in out, out
