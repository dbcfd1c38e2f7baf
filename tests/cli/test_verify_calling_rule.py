"""A calling rule's regression through the command line, the tower builder's
case in small (tests/data/two_stage.tr): main's rule 2 calls sub, which
reaches main's goal by act1 and then act2, so no single physics assumption
carries the whole rule (physics progress fails) and fair-cycle freedom over
the bounded int ``stage`` proves it, naming the assumption that bounds
``stage``.  Without the world's "stage does not go back" or without the
second action's physics the regression is false, and the command refutes it
with a lasso; the kernel rule, asked directly, refuses both."""

from __future__ import annotations

import json

from conftest import REPO
from tr_proofs.cli import main
from tr_proofs.kernel.liveness import fair_cycle_freedom
from tr_proofs.kernel.rules import Failure
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula

THEORY = REPO / "tests" / "data" / "two_stage.tr"
REGRESSION = "G(active(main(), 2) => F not active(main(), 2))"


def verify_json(capsys, path, *args):
    code = main(["verify", str(path), "--ltl", REGRESSION, "--json", *args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, json.loads(out)


def without(tmp_path, label: str):
    text = THEORY.read_text(encoding="utf-8")
    kept = [line for line in text.splitlines() if not line.startswith(f"assume ({label})")]
    assert len(kept) == len(text.splitlines()) - 1
    path = tmp_path / f"without_{label}.tr"
    path.write_text("\n".join(kept) + "\n", encoding="utf-8")
    return path


def test_the_calling_rule_regresses_by_fair_cycle_freedom(capsys):
    code, doc = verify_json(capsys, THEORY, "--bound", "2")
    assert code == 0 and doc["status"] == "proved", doc
    assert doc["method"].startswith("fair-cycle freedom")
    used = set(doc["assumptions_used"])
    # the bound on stage, the world, both actions' physics and the sensors that see them
    assert {"(w_where)", "(w_still)", "(p1)", "(p2)", "(s1)", "(s2)", "(a1)", "(a2)"} <= used


def test_a_world_that_undoes_the_first_stage_refutes_it(capsys, tmp_path):
    code, doc = verify_json(capsys, without(tmp_path, "w_still"), "--bound", "3")
    assert code == 1 and doc["status"] == "refuted", doc
    assert doc["counterexample"]["loop_start"] is not None


def test_without_the_second_actions_physics_it_is_refuted(capsys, tmp_path):
    code, doc = verify_json(capsys, without(tmp_path, "p2"), "--bound", "3")
    assert code == 1 and doc["status"] == "refuted", doc


def test_the_kernel_rule_refuses_the_false_variants(tmp_path):
    for label in ("w_still", "p2"):
        theory = load_theory(str(without(tmp_path, label)))
        f = resolve_property(theory, parse_formula(REGRESSION, "<property>"))
        r = fair_cycle_freedom(KernelTheory.load(theory, formulas=[f]), f)
        assert isinstance(r, Failure), f"without ({label}) the regression was proved by {r.rule}"
        assert "reachable" in r.reason
