"""The first solution of a sub-query over one percept, in arrival order
(encode/fact_order.py), against the runtime.

The runtime tries a percept's facts in the order they arrived, so
``f() :: p(X) -> X`` is the X of the earliest p fact.  The encoding gives each
fact of a state an arrival rank; these tests check, on every store of a small
universe:

* in each order of the store's facts (ranks pinned to places by pin_trace),
  the encoding's active rules, do facts and raises are the runtime's
  (lasso_oracle.compare_one_step);
* over the facts as a set (ranks left open), every behaviour the encoding
  allows is the runtime's in some order of those facts, and every order's
  behaviour is allowed: exact, not an over-approximation;

and end to end, that a false claim resting on the order is refuted by a
counterexample the runtime replays (it was refused as "not encoded" before),
that a true one is proved, that two queries of one percept in one state see
one order, and that shapes whose solutions do not follow one percept's facts
are still refused.
"""

from __future__ import annotations

import itertools
import json

import pytest
import z3

from catalogue import write
from lasso_oracle import StateSpace, compare_one_step
from tr_proofs.cli import main
from tr_proofs.diagnostics import RuntimeEvalError, UnsupportedError
from tr_proofs.encode.program import value_key
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState, value_equal
from tr_proofs.logic.theory import load_theory
from tr_proofs.syntax.parser import parse_term

FIRST_SEEN = """def side ::= left | right | ahead
percept p(side), q()
durative go(side), stop()
fun f() -> side
f() :: p(X) & not (X = ahead) -> X
tel t()
t() {
  q() & f() = left ~> go(left)
  f() = right ~> go(right)
  true ~> stop()
}
task t()
"""

# two functions over one percept: in one store they see one order
TWO_READERS = """def side ::= left | right
percept p(side)
durative go(side), stop()
fun f() -> side
f() :: p(X) -> X
fun g() -> side
g() :: p(Y) -> Y
tel t()
t() {
  p(_) & not (f() = g()) ~> go(left)
  true ~> stop()
}
task t()
"""

# a num percept (fact slots) read through a function, as the corpus wall follower does
SCAN = """percept front(num)
durative drive(num)
fun scan() -> num
scan() :: front(D) -> D
tel t()
t() {
  scan() > 1 ~> drive(1)
  true ~> drive(0)
}
task t()
"""


def verify(capsys, path, formula: str, *extra) -> dict:
    """``tr-prove verify PATH --ltl FORMULA --json``, with no traceback."""
    main(["verify", str(path), "--ltl", formula, *extra, "--json"])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err and "internal error" not in out + err
    return json.loads(out)


def first_store(data: dict) -> list:
    """The percept facts of a counterexample's first step, in their order."""
    return [parse_term(f) for f in data["counterexample"]["steps"][0]["percepts"]]


def firings(theory, store):
    """The runtime's active rules on ``store``, or "stops"."""
    try:
        ev = TraceSemantics(theory, theory.task, LassoTrace((TraceState({}, tuple(store), {}),), 0)).evaluation(0)
    except RuntimeEvalError:
        return "stops"
    return frozenset((value_key(f.call), f.rule) for f in ev.firings)


def encoded_firings(enc, facts) -> set:
    """Every set of active rules the encoding allows on the store holding
    ``facts`` (presence pinned, arrival ranks open)."""
    st = enc.state(0)
    s = z3.Solver()
    s.add(*st.typing, *st.action_constraints, enc.history_start())
    for (name, inst), present in st.percepts.present.items():
        s.add(present == z3.BoolVal(any(value_equal(A.Compound(name, inst), f) for f in facts)))
    seen = set()
    while s.check() == z3.sat:
        m = s.model()
        fired = frozenset(k for k, v in st.active.items() if z3.is_true(m.eval(v, model_completion=True)))
        seen.add(fired)
        s.add(z3.Or(*[v != m.eval(v, model_completion=True) for v in st.active.values()]))
    return seen


@pytest.mark.parametrize("text", [FIRST_SEEN, TWO_READERS], ids=["first-seen", "two-readers"])
def test_every_ordered_store_gives_the_runtime_s_rules(tmp_path, text):
    theory = load_theory(str(write(tmp_path, "t.tr", text)))
    space = StateSpace(theory)
    result = compare_one_step(space, TheoryEncoding(theory))
    assert result.problems == []
    assert result.stores == sum(1 for _ in space.all_stores()) and result.unrepresented == 0


@pytest.mark.parametrize("text, order_matters", [(FIRST_SEEN, True), (TWO_READERS, False)], ids=["first-seen", "two-readers"])
def test_with_the_order_open_the_encoding_allows_exactly_the_runtime_s_orders(tmp_path, text, order_matters):
    theory = load_theory(str(write(tmp_path, "t.tr", text)))
    enc = TheoryEncoding(theory)
    facts = StateSpace(theory).instances
    several = 0
    for n in range(len(facts) + 1):
        for subset in itertools.combinations(facts, n):
            runtime = {firings(theory, order) for order in itertools.permutations(subset)}
            if "stops" in runtime:
                # whether it stops does not depend on the order here (compare_one_step checks raises)
                assert runtime == {"stops"}
                continue
            assert encoded_firings(enc, subset) == runtime, [str(f) for f in subset]
            several += len(runtime) > 1
    # first-seen: some stores' rules depend on the order; two-readers: none do
    assert (several > 0) == order_matters


def test_a_false_claim_resting_on_the_order_is_refuted_and_replays(tmp_path, capsys):
    # with p(right) arriving before p(left), f() is right and the robot goes
    # right although p(left) is seen: G(bel p(left) => not do go(right)) is
    # false.  Before, the function was "not encoded" (exit 2).
    path = write(tmp_path, "first.tr", FIRST_SEEN)
    data = verify(capsys, path, "G(bel p(left) => not do go(right))")
    assert data["status"] == "refuted", data
    store = first_store(data)
    theory = load_theory(str(path))
    assert ("t()", 2) in firings(theory, store)
    shown = [print_term(f) for f in store]
    assert shown.index("p(right)") < shown.index("p(left)")
    # the same facts, p(left) first: the robot does not go right (the order is the cause)
    again = [parse_term("p(left)")] + [f for f in store if print_term(f) != "p(left)"]
    assert ("t()", 2) not in firings(theory, again)


def test_a_true_claim_about_the_first_fact_is_proved(tmp_path, capsys):
    path = write(tmp_path, "first.tr", FIRST_SEEN)
    # with p(left) the only side seen, f() is left whatever the order
    assert verify(capsys, path, "G(bel p(left) & not bel p(right) => not do go(right))")["status"] == "proved"


def test_two_functions_over_one_percept_see_one_order(tmp_path, capsys):
    # the runtime's f() and g() read the same first fact: rule 1 never fires.
    # With a rank per query instead of per fact this would be refuted.
    path = write(tmp_path, "two.tr", TWO_READERS)
    assert verify(capsys, path, "G(not do go(left))")["status"] == "proved"


def test_a_num_percept_read_through_a_function_is_refuted_with_its_order(tmp_path, capsys):
    path = write(tmp_path, "scan.tr", SCAN)
    # two readings: the first to arrive decides; `G(bel front(0) => do drive(0))` is false
    data = verify(capsys, path, "G(bel front(0) => do drive(0))")
    assert data["status"] == "refuted", data
    assert ("t()", 1) in firings(load_theory(str(path)), first_store(data))


@pytest.mark.parametrize("guard", ["p(X) & p(Y) & X = Y", "p(X) & r(X)", "X in [left, right] & p(X)"],
                         ids=["two-queries", "relation", "member"])
def test_guards_whose_solutions_do_not_follow_one_percept_stay_refused(tmp_path, guard):
    text = FIRST_SEEN.replace("f() :: p(X) & not (X = ahead) -> X", f"f() :: {guard} -> X")
    text = text.replace("fun f() -> side", "rel r(?side)\nr(left)\nr(right)\nfun f() -> side")
    theory = load_theory(str(write(tmp_path, "t.tr", text)))
    with pytest.raises(UnsupportedError, match="the function f"):
        TheoryEncoding(theory)


LOOP_BACK = """def side ::= left | right
percept p(side)
durative go(side), stop()
fun f() -> side
f() :: p(X) -> X
f() -> right
tel t()
t() {
  f() = left ~> go(left)
  true ~> stop()
}
task t()
assume (flip) system: G(bel (f() = left) => X bel (f() = right))
"""


def test_the_state_a_lasso_loops_back_to_reads_its_own_order(tmp_path, capsys):
    # (flip) read from the last state into the loop target must see that
    # state's ranks: one state cannot loop to itself with f() = left, so the
    # counterexample has two.  With ranks of its own the loop target took
    # [p(left), p(right)] as f() = right and a 1-state lasso that (flip)
    # forbids was found (the reference semantics refused it: internal error).
    path = write(tmp_path, "loop.tr", LOOP_BACK)
    data = verify(capsys, path, "G(not do go(left))", "--bound", "4")
    assert data["status"] == "refuted" and len(data["counterexample"]["steps"]) == 2, data


def test_the_corpus_wall_follower_s_regressions_are_refuted_by_runs_that_do_not_stop(corpus_dir, capsys):
    # rule 3 (scan(front) < 0.7) is active only where scan(left_front) has a
    # reading; the search looks first for lassos on which no evaluation stops
    # (TheoryEncoding.plain), so it does not keep finding the store without
    # one, on which the runtime stops and which it cannot replay (unknown before)
    main(["obligations", str(corpus_dir / "tr_follower__follower.qlg"), "--task", "wall_follower()",
          "--bound", "1", "--jobs", "1", "--json"])
    data = json.loads(capsys.readouterr().out)
    status = {(o["kind"], o.get("rule")): o["status"] for o in data["obligations"]}
    assert status[("regression", 3)] == "refuted" and status[("live_rule", 3)] == "proved", status
