"""Vacuity by fair-cycle freedom: assumptions that every finite prefix meets
but no infinite trace does are a refuted vacuity obligation (issue 11)."""

from __future__ import annotations

from tr_proofs.logic.theory import theory_from_modules
from tr_proofs.strategies import theory_vacuity
from tr_proofs.solver import SolverSettings
from tr_proofs.syntax.parser import parse_theory_text

# e0 comes back forever (y1), yet from some state on never holds (y2): every
# prefix can still meet both, no infinite trace can
ONLY_INFINITE = """
percept p0()
durative a0()
tel main()
main() {
    p0() ~> a0()
    true ~> ()
}
env e0 : bool
assume (y1) system: G F e0
assume (y2) system: F G not e0
task main()
"""


def vacuity(text: str):
    theory = theory_from_modules("<test>", [parse_theory_text(text, "<test>")])
    return theory_vacuity(theory, theory.task, bound=4, settings=SolverSettings(timeout=30))


def test_an_inconsistency_only_infinite_traces_show_is_refuted_with_its_labels():
    out = vacuity(ONLY_INFINITE)
    assert out.status == "refuted", out.notes
    assert "fair-cycle freedom" in out.method
    assert {"(y1)", "(y2)"} <= set(out.labels)


def test_without_one_of_them_there_is_a_trace():
    assert vacuity(ONLY_INFINITE.replace("assume (y2) system: F G not e0\n", "")).status == "proved"
