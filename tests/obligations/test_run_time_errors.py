"""Completeness and run-time errors: a guard that calls a ``fun`` with no rule
for its arguments (or divides by zero) stops the run, which the guards formula
reads as a false guard.  Completeness is proved only with ``G ¬raises(C)``,
refuted by a run the runtime stops, and unknown otherwise."""

from __future__ import annotations

import itertools
import json

import pytest
import z3

from catalogue import write
from tr_proofs.cli import main
from tr_proofs.diagnostics import RuntimeEvalError, SoundnessError
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.lang import ast as A
from tr_proofs.lang import formula as L
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations import discharge as D
from tr_proofs.obligations.generate import obligations
from tr_proofs.syntax.parser import parse_term
from tr_proofs.verify import verify_property

HEAD = """def thing ::= a | b
percept see(thing), safe()
durative go(num), stop()
fun val(thing) -> num
"""

PROCEDURE = """
tel t()
t() {
  see(X) & val(X) > 0 ~> go(1)
  true ~> stop()
}
task t()
"""

PARTIAL = HEAD + "val(a) -> 1\n" + PROCEDURE
TOTAL = HEAD + "val(a) -> 1\nval(b) -> 0\n" + PROCEDURE

# rule 1 fires whenever val(b) would be asked for: the run never stops
GUARDED = HEAD + """val(a) -> 1

tel t()
t() {
  safe() ~> stop()
  see(X) & val(X) > 0 ~> go(1)
  true ~> stop()
}
task t()
assume (s) system: G(bel see(b) => bel safe())
"""

DIVIDES = """def lvl ::= 0 .. 3
percept level(lvl)
durative go(num), stop()

tel t()
t() {
  level(L) & 6 / L > 1 ~> go(1)
  true ~> stop()
}
task t()
"""


def completeness(path):
    theory = load_theory(str(path))
    ws = D.Workspace(theory, theory.task)
    ob = next(o for o in obligations(theory, theory.task) if o.kind == "completeness")
    return ob, D.discharge_obligation(ob, ws)


def test_a_partial_function_in_a_guard_refutes_completeness_with_the_run_that_stops(tmp_path):
    ob, out = completeness(write(tmp_path, "partial.tr", PARTIAL))
    assert out.status == "refuted"
    assert "val(b)" in out.notes[0] and "[see(b)]" in out.notes[0]
    # the counterexample is a run the runtime really stops on
    trace = out.counterexample.trace
    sem = TraceSemantics(load_theory(str(tmp_path / "partial.tr")), parse_term("t()"), trace)
    assert any(sem.raises(i, parse_term("t()")) for i in range(len(trace.states)))


def test_without_the_raise_check_the_guards_formula_alone_is_valid(tmp_path):
    # what the check guards against: the formula reads val(b) as a false guard
    theory = load_theory(str(write(tmp_path, "partial.tr", PARTIAL)))
    ob = next(o for o in obligations(theory, theory.task) if o.kind == "completeness")
    assert verify_property(theory, ob.formula, task=theory.task).status == "proved"


def test_a_total_function_needs_no_side_theorem(tmp_path):
    _, out = completeness(write(tmp_path, "total.tr", TOTAL))
    assert out.status == "proved" and out.side_theorems == ()
    assert TheoryEncoding(load_theory(str(tmp_path / "total.tr"))).may_raise("t()") == []


def test_a_partial_function_that_is_never_reached_is_proved_with_the_assumption_that_keeps_it_away(tmp_path):
    _, out = completeness(write(tmp_path, "guarded.tr", GUARDED))
    assert out.status == "proved"
    assert "no run-time error" in out.method and "(s)" in out.labels
    (side,) = out.side_theorems
    assert side.formula == L.Always(L.Not(L.Raises(parse_term("t()"))))


def test_the_guarded_theory_without_its_assumption_is_refuted(tmp_path):
    _, out = completeness(write(tmp_path, "unguarded.tr", GUARDED.replace("assume (s) system: G(bel see(b) => bel safe())\n", "")))
    assert out.status == "refuted"


def test_division_by_a_percept_value_that_may_be_zero(tmp_path):
    _, out = completeness(write(tmp_path, "divides.tr", DIVIDES))
    assert out.status == "refuted"
    assert "division by zero" in out.notes[0] and "level(0)" in out.notes[0]


def test_a_proved_completeness_without_its_side_theorem_is_a_soundness_error(tmp_path):
    ob, out = completeness(write(tmp_path, "guarded.tr", GUARDED))
    out.side_theorems = (None,)
    with pytest.raises(SoundnessError):
        D._check_proved(ob, out)


@pytest.mark.parametrize("text", [PARTIAL, GUARDED, TOTAL], ids=["partial", "guarded", "total"])
def test_raises_over_approximates_the_runtime_on_every_store(tmp_path, text):
    """Every store on which the runtime stops in t()'s guards is one on which
    the encoding's raises(t()) can hold (with the facts in any order)."""
    theory = load_theory(str(write(tmp_path, "p.tr", text)))
    enc = TheoryEncoding(theory)
    st = enc.state(0)
    facts = [parse_term(t) for t in ("see(a)", "see(b)", "safe()")]
    for n in range(len(facts) + 1):
        for chosen in itertools.combinations(facts, n):
            for order in itertools.permutations(chosen):
                trace = LassoTrace((TraceState({}, tuple(order), {}),), 0)
                stops = TraceSemantics(theory, theory.task, trace).raises(0, theory.task)
                s = z3.Solver()
                s.add(*st.typing, *st.action_constraints)
                for (name, inst), present in st.percepts.present.items():
                    s.add(present == z3.BoolVal(A.Compound(name, inst) in order))
                s.add(L_raises(enc, st))
                if stops:
                    assert s.check() == z3.sat, order
                if "val(b) -> 0" in text:
                    assert not stops


def L_raises(enc, st):
    return enc.state_formula(L.Raises(parse_term("t()")), 0, {})


def test_the_cli_shows_where_the_run_stops(tmp_path, capsys):
    path = write(tmp_path, "partial.tr", PARTIAL)
    assert main(["obligations", str(path)]) == 1
    out = capsys.readouterr().out
    assert "percepts [see(b)], then the run stops at step 1" in out
    assert main(["obligations", str(path), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    (c,) = [o for o in data["obligations"] if o["kind"] == "completeness"]
    assert c["status"] == "refuted"
    assert c["counterexample"]["stops"] == {"step": 1, "percepts": ["see(b)"],
                                            "error": "no rule of the function val applies to val(b) at line 9"}


def test_the_runtime_names_the_call_it_was_evaluating(tmp_path):
    theory = load_theory(str(write(tmp_path, "partial.tr", PARTIAL)))
    trace = LassoTrace((TraceState({}, (parse_term("see(b)"),), {}),), 0)
    with pytest.raises(RuntimeEvalError) as info:
        TraceSemantics(theory, theory.task, trace).evaluation(0)
    assert info.value.evaluating == parse_term("t()")


def test_a_script_proving_the_guards_formula_does_not_make_it_complete(tmp_path, capsys):
    write(tmp_path, "partial.tr", PARTIAL)
    (tmp_path / "proofs").mkdir()
    write(tmp_path / "proofs", "guards.trp", 'theory "../partial.tr"\n\n'
          "theorem guards: G(do t() => bel (see(X) & val(X) > 0) or bel (true))\nproof\n  auto\nqed\n")
    # the user's own bel of a guard that may stop is not encoded (it has no
    # truth value where the runtime stops), so the script proves nothing
    assert main(["check", str(tmp_path / "proofs" / "guards.trp")]) == 1
    assert "may stop with a run-time error" in capsys.readouterr().err
    assert main(["obligations", str(tmp_path / "partial.tr"), "--proofs", str(tmp_path / "proofs"), "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    (c,) = [o for o in data["obligations"] if o["kind"] == "completeness"]
    assert c["status"] == "refuted" and c["proof_script"] is None


def test_the_corpus_wall_follower_stops_where_scan_has_no_reading(tmp_path, corpus_dir):
    # tr_follower's scan(left_front) :: left_front(D) -> D returns the first
    # left_front reading in the order the facts arrived.  That was not encoded
    # (completeness unknown, naming the function); the arrival order now is
    # (encode/fact_order.py), and completeness is refuted by a store without a
    # left_front reading, on which scan(left_front) has no rule and the
    # runtime stops.
    lines = [f'import "{corpus_dir / "tr_follower__follower.qlg"}"', "task wall_follower()"]
    for p in ("front", "front_left", "left_front", "front_right"):
        lines.append(f"assume ({p}) system: forall D, E. G(bel {p}(D) & bel {p}(E) => D = E)")
    path = write(tmp_path, "follower.tr", "\n".join(lines) + "\n")
    _, out = completeness(path)
    assert out.status == "refuted"
    assert "scan(left_front)" in out.notes[0]
    trace = out.counterexample.trace
    sem = TraceSemantics(load_theory(str(path)), parse_term("wall_follower()"), trace)
    stop = next(i for i in range(len(trace.states)) if sem.raises(i, parse_term("wall_follower()")))
    assert not any(print_term(f).startswith("left_front(") for f in trace.states[stop].percepts)


def test_a_stopped_robot_does_nothing_in_the_reference_semantics(tmp_path):
    theory = load_theory(str(write(tmp_path, "partial.tr", PARTIAL)))
    trace = LassoTrace((TraceState({}, (parse_term("see(b)"),), {}),), 0)
    sem = TraceSemantics(theory, theory.task, trace, stop_at_errors=True)
    ev = sem.evaluation(0)
    assert ev.actions == () and ev.error.startswith("no rule of the function val") and ev.stuck_call == theory.task
    assert sem.raises(0, theory.task)
    assert not sem.state_holds(parse_formula_in(theory, "do go(1) | do stop()"), 0)


def parse_formula_in(theory, text):
    from tr_proofs.logic.resolve import resolve_property
    from tr_proofs.syntax.parser import parse_formula

    return resolve_property(theory, parse_formula(text))
