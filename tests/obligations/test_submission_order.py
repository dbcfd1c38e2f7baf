"""The order the obligations pool is given its work units
(tr_proofs/obligations/run.py, submission_order): every obligation once,
the vacuity obligation first, the costliest units before the cheap ones,
the mode checks in batches; and the report in generation order all the same."""

from __future__ import annotations

from catalogue import PAPER
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations import run as R
from tr_proofs.obligations.generate import obligations


def test_units_are_given_the_costliest_first_and_each_obligation_once():
    theory = load_theory(str(PAPER))
    obs = obligations(theory, theory.task)
    units = R.work_units(obs)
    order = R.submission_order(obs, units)
    assert sorted(n for unit in order for n in unit) == list(range(len(obs)))
    assert [obs[n].kind for n in order[0]] == ["vacuity"]
    kinds = [{obs[n].kind for n in unit} for unit in order]
    last_costly = max(i for i, k in enumerate(kinds) if k & {"regression", "live_rule", "goal"})
    first_static = min(i for i, k in enumerate(kinds) if k == {"ground_action"})
    assert last_costly < first_static
    statics = [unit for unit, k in zip(order, kinds) if k == {"ground_action"}]
    assert all(len(unit) <= R.STATIC_BATCH for unit in statics)
    assert len(statics) == -(-sum(len(u) for u in statics) // R.STATIC_BATCH)  # full batches but the last
    # a regression stays with its live rule, and a unit's obligations keep their order
    for unit in order:
        assert unit == sorted(unit)
    assert {tuple(u) for u in units if len(u) > 1} <= {tuple(u) for u in order}
