"""Adversarial review, session 4: modular regression (branch h-pm,
tr_proofs/kernel/modular.py, tr_proofs/encode/parametric.py).

Each test states a claim the kernel must not make, with the runtime as the
oracle that the claim is false."""

from __future__ import annotations

import os

import pytest

DATA = os.path.join(os.path.dirname(__file__), "data")


def _runtime_chain(path, batches):
    from tr_proofs.logic.theory import load_theory
    from tr_proofs.runtime.simulate import simulate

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
    pytest.importorskip("tr_proofs.kernel.modular")
    from tr_proofs.kernel.modular import callee_goal_regression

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
    pytest.importorskip("tr_proofs.kernel.modular")
    from tr_proofs.kernel.modular import callee_goal_regression

    path = os.path.join(DATA, "adv_s4_fun_order.tr")
    theory, chains = _runtime_chain(path, [[], [], []])
    assert chains == ["p([b2])#2 > q([b2])#1"] * 3
    result = callee_goal_regression(theory, "p", 2, 2)
    assert not hasattr(result, "premises"), "a false modular regression was proved:\n" + result.render()
