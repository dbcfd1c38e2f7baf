"""The `ranked progress` step of proof scripts (checker.py, the kernel's
ranked-progress rule of kernel/ranking.py), on the toy of
tests/kernel/test_ranked_contract.py: rule 2 of p(1) runs q(1), whose modes
wb() then wa() only go down when a cleared flag stays clear (ONCE), and
alternate for ever when wb() sets it again (CYCLE)."""

from __future__ import annotations

import importlib.util
import os

import pytest

from tr_proofs.cli import main
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations.generate import obligations
from tr_proofs.proof.checker import check_script
from tr_proofs.proof.library import proved_statements
from tr_proofs.solver import SolverSettings

_spec = importlib.util.spec_from_file_location("toy_ranked", os.path.join(os.path.dirname(__file__), "..", "kernel",
                                                                       "test_ranked_contract.py"))
_toy = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_toy)

GOAL = "G(active(p(1), 2) => F not active(p(1), 2))"


def _script(tmp_path, theory_text, body, name="s"):
    (tmp_path / "toy.tr").write_text(theory_text)
    path = tmp_path / f"{name}.trp"
    path.write_text('theory "toy.tr"\n' + body)
    return str(path)


def _theorem(name, statement, step):
    return f"theorem {name}: {statement}\nproof\n  {step}\nqed\n"


def test_a_true_regression_is_proved_by_ranked_progress(tmp_path):
    path = _script(tmp_path, _toy.ONCE, _theorem("rule2", GOAL, "ranked progress modes do wb(); do wa()"))
    result = check_script(path)
    (t,) = result.theorems
    assert t.status == "proved", [s.message for s in t.steps]
    assert t.theorem.rule == "ranked progress" and {"(once)", "(pa)", "(pb)"} <= set(t.theorem.labels)
    # the order of the modes is the kernel's (rank) premise: wa() is followed by wb()
    wrong = check_script(_script(tmp_path, _toy.ONCE, _theorem("rule2", GOAL, "ranked progress modes do wa(); do wb()"), "w"))
    assert wrong.theorems[0].status == "failed" and "(rank)" in wrong.theorems[0].steps[0].message


def test_a_mode_may_cite_an_earlier_theorem_of_its_progress(tmp_path):
    body = (_theorem("wb_ends", "G(do wb() => F not do wb())", "auto")
            + _theorem("rule2", GOAL, "ranked progress modes do wb() from wb_ends; do wa()")
            + _theorem("wrong", GOAL, "ranked progress modes do wa() from wb_ends; do wb()"))
    result = check_script(_script(tmp_path, _toy.ONCE, body))
    assert [t.status for t in result.theorems] == ["proved", "proved", "failed"]
    assert "the progress of do wb(), not of the mode do wa()" in result.theorems[2].steps[0].message


def test_a_measure_that_can_increase_fails_and_is_not_counted(tmp_path):
    # wa() clears the flag: "not bel flag()" goes from 0 to 1, and the measure comes first in the rank
    bad = _theorem("rule2", GOAL, "ranked progress modes do wb(); do wa() measure not bel flag()")
    path = _script(tmp_path, _toy.ONCE, bad)
    (t,) = check_script(path).theorems
    assert t.status == "failed" and "(rank)" in t.steps[0].message and "countermodel" in t.steps[0].message
    theory = load_theory(str(tmp_path / "toy.tr"))
    found, _notes = proved_statements(theory, theory.task, str(tmp_path), SolverSettings())
    assert found == []
    # the modes alone, where the world lets them alternate, are refused the same way (the regression is false there)
    (c,) = check_script(_script(tmp_path, _toy.CYCLE, _theorem("rule2", GOAL, "ranked progress modes do wb(); do wa()"), "c")).theorems
    assert c.status == "failed" and "(rank)" in c.steps[0].message


def test_only_a_theorem_stating_the_obligation_exactly_is_counted(tmp_path):
    other = "G(active(p(1), 2) & true => F not (active(p(1), 2) & true))"
    body = _theorem("rule2", GOAL, "ranked progress modes do wb(); do wa()") + _theorem(
        "near", other, "ranked progress modes do wb(); do wa()")
    path = _script(tmp_path, _toy.ONCE, body)
    assert [t.status for t in check_script(path).theorems] == ["proved", "proved"]
    theory = load_theory(str(tmp_path / "toy.tr"))
    found, _notes = proved_statements(theory, theory.task, str(tmp_path), SolverSettings())
    wanted = {ob.formula for ob in obligations(theory, theory.task) if ob.kind == "regression"}
    counted = [f for f, _path, _th in found if f in wanted]
    assert len(found) == 2 and len(counted) == 1


@pytest.mark.parametrize("step, word", [
    ("ranked progress modes do wc(); do wa()", "wc"),
    ("ranked progress modes do wb(); do wa() measure bel done(7)", "7"),
    ("ranked progress modes for X: colour. do wb(); do wa()", "colour"),
])
def test_bad_modes_and_measures_are_located_errors(tmp_path, capsys, step, word):
    path = _script(tmp_path, _toy.ONCE, _theorem("rule2", GOAL, step))
    assert main(["check", path]) == 2
    err = capsys.readouterr().err
    assert f"{os.path.basename(path)}:4:" in err and "error:" in err and "^" in err and "Traceback" not in err, err


def test_a_measure_over_a_type_is_one_item_per_value(tmp_path):
    step = "ranked progress modes do wb(); do wa() measure for B: block. bel done(B)"
    (t,) = check_script(_script(tmp_path, _toy.ONCE, _theorem("rule2", GOAL, step))).theorems
    assert t.status == "proved" and "how many of bel done(1) hold" in t.theorem.note


def test_obligations_with_proofs_counts_the_ranked_theorem_and_only_it(tmp_path, capsys, monkeypatch):
    import json

    monkeypatch.chdir(tmp_path)
    good = _theorem("rule2", GOAL, "ranked progress modes do wb(); do wa()")
    increasing = _theorem("rule2", GOAL, "ranked progress modes do wb(); do wa() measure not bel flag()")
    near = _theorem("near", "G(active(p(1), 2) & true => F not (active(p(1), 2) & true))",
                    "ranked progress modes do wb(); do wa()")

    def method(*bodies):
        for old in tmp_path.glob("*.trp"):
            old.unlink()
        for n, body in enumerate(bodies):
            _script(tmp_path, _toy.ONCE, body, f"s{n}")
        main(["obligations", "toy.tr", "--proofs", ".", "--json"])
        rows = json.loads(capsys.readouterr().out)["obligations"]
        (row,) = [r for r in rows if r["id"] == "regression:p(1)#2"]
        return row["method"]

    assert method(good).startswith("proof script ./s0.trp")
    # both scripts in one run: either one counted would name itself here
    assert "proof script" not in method(increasing, near)
