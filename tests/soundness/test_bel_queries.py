"""A `bel` query in a formula means that the query has a solution in β; a
query whose evaluation may stop with a run-time error has no such meaning (the
runtime stops, the reference semantics raises), so the encoding refuses it
rather than reading it as false.  The guards of a generated completeness
obligation are the exception: there an error reads as no solution, because
the obligation also needs G ¬raises(C) (tests/obligations/test_run_time_errors.py).
"""

from __future__ import annotations

import json

import pytest

from tr_proofs.cli import main
from tr_proofs.diagnostics import RuntimeEvalError
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_formula, parse_term

THEORY = """\
def c ::= a | b
percept p(c), d(num)
durative go(c)
tel main(c)
main(X) {
    p(a) ~> go(a)
    true ~> ()
}
task main(a)
"""


def verify(tmp_path, capsys, formula: str) -> tuple[int, dict | None, str]:
    path = tmp_path / "t.tr"
    path.write_text(THEORY, encoding="utf-8")
    code = main(["verify", str(path), "--ltl", formula, "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    return code, (json.loads(out) if out.strip() else None), err


@pytest.mark.parametrize("formula, what", [
    ("G(not bel (not p(X)))", "negation as failure on an unbound variable"),
    ("G(not bel (d(X) & 1 / X > 2))", "division by zero"),
])
def test_a_bel_query_that_may_stop_is_not_encoded(tmp_path, capsys, formula, what):
    # G(not bel (not p(X))) was 'proved': the encoding read the stopping query as false
    code, doc, err = verify(tmp_path, capsys, formula)
    assert code == 2
    assert doc is None or doc.get("status") != "proved"
    assert "may stop with a run-time error" in err and what in err


def test_the_reference_semantics_raises_on_that_query(tmp_path):
    path = tmp_path / "t.tr"
    path.write_text(THEORY, encoding="utf-8")
    theory = load_theory(str(path))
    prop = resolve_property(theory, parse_formula("G(not bel (not p(X)))", "<property>"))
    state = TraceState(env={}, percepts=(parse_term("p(a)", "<t>"),), post={})
    sem = TraceSemantics(theory, theory.task, LassoTrace((state,), 0))
    with pytest.raises(RuntimeEvalError):
        sem.holds(prop)


def test_a_query_whose_error_is_ruled_out_before_it_is_encoded(tmp_path, capsys):
    # X > 0 is tested before 1 / X: the division cannot stop the query, and a
    # d(1) fact refutes the claim
    code, doc, _ = verify(tmp_path, capsys, "G(not bel (d(X) & X > 0 & 1 / X > 2))")
    assert (code, doc["status"]) == (1, "refuted")


def test_a_plain_query_is_unaffected(tmp_path, capsys):
    code, doc, _ = verify(tmp_path, capsys, "G(bel p(a) => do go(a))")
    assert (code, doc["status"]) == (0, "proved")
