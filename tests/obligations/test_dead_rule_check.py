"""The regression strategy's dead-rule check (obligations/discharge.py,
step 1: ``G not active(C, j)``) does not try kernel rule fair-cycle freedom:
on a live rule that attempt spent its whole timeout.  A calling-rule
regression that only fair-cycle freedom proves (tests/data/two_stage.tr)
is still proved, by one attempt, not two, and not vacuously."""

from __future__ import annotations

from conftest import REPO
from tr_proofs import verify as V
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations import discharge as D
from tr_proofs.obligations.generate import obligations

THEORY = REPO / "tests" / "data" / "two_stage.tr"


def test_the_dead_rule_check_leaves_fair_cycle_freedom_to_the_regression_itself(monkeypatch):
    theory = load_theory(str(THEORY))
    ob = next(o for o in obligations(theory, theory.task) if o.kind == "regression" and o.call == "main()" and o.rule == 2)
    asked = []
    real = V.liveness_theorem

    def counting(kt, prop, settings):
        asked.append(prop)
        return real(kt, prop, settings)

    monkeypatch.setattr(V, "liveness_theorem", counting)
    out = D.discharge_obligation(ob, D.Workspace(theory, theory.task, bound=2))
    assert out.status == "proved" and not out.vacuous, out.notes
    assert "fair-cycle freedom" in out.method
    # once, for the regression; never for G not active(main(), 2)
    assert asked == [ob.formula]
