"""Differential tests of the Z3 encoding of TeleoR traces against the reference
semantics (tr_proofs.logic.semantics), on random small theories over finite
domains (tests/encode/finite_theories.py) and random properties.

(a) on random explicit lassos, the encoding with the lasso's values pinned
    (decode.pin_trace) gives every assumption, the frame, init and the
    property the reference semantics' truth value, and the do facts and
    active rules are the runtime's;
(b) when bounded model checking says sat at bound k, the decoded lasso is
    confirmed by the reference semantics (decode.confirm);
(c) when it says unsat at bound k, no lasso of exactly k states of the
    finite domain is consistent and violates the property (brute force);
(d) when verify_property proves a property (through the kernel), brute force
    finds no consistent lasso violating it.

(e) one step, on every ordered belief store of the theory's small universe,
    the encoding's active rules, do facts and raises are the runtime's
    (lasso_oracle.compare_one_step).

Theories are drawn without the generator's parts that find open bugs
(finite_theories.KNOWN_BUGS, empty today); the bugs found so far have fixed
cases below.  A theory the encoder refuses ("not encoded") is an event, never an agreement.

The incremental search (IncrementalLasso) and the one-shot query
(TraceEncoder.lasso_query) must also give the same verdict at every bound.
Brute force is exhaustive only where the lassos number at most LIMIT; above
that the bound is skipped for (c) and (d) (never counted as agreement).
"""

from __future__ import annotations

import os
import re

import pytest
import z3
from hypothesis import HealthCheck, Phase, event, given, reject, settings
from hypothesis import strategies as st

from finite_theories import KNOWN_BUGS, OPEN_VALUE, properties, theory_specs
from lasso_oracle import StateSpace, compare_one_step
from tr_proofs.diagnostics import UnsupportedError
from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.encode.program import value_key
from tr_proofs.encode.state import INIT, TheoryEncoding
from tr_proofs.kernel.oracle import discharge
from tr_proofs.lang import ast as A
from tr_proofs.lang.printer import print_term
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.semantics import LassoTrace, TraceSemantics, TraceState, value_equal
from tr_proofs.logic.theory import ACTION, FRAME, theory_from_modules
from tr_proofs.search.decode import confirm, decode_lasso, pin_trace
from tr_proofs.search.lasso import incremental
from tr_proofs.syntax.parser import parse_formula, parse_theory_text
from tr_proofs.verify import verify_property

LIMIT = 3000
MAX_K = 3

# CI runs a fixed, derandomised sample; a bug hunt sets TR_PROOFS_DIFF_EXAMPLES=2000
# (and TR_PROOFS_DIFF_RANDOM=1 for fresh examples each run)
EXAMPLES = int(os.environ.get("TR_PROOFS_DIFF_EXAMPLES", "50"))
FAST = settings(max_examples=EXAMPLES, deadline=None, derandomize=not os.environ.get("TR_PROOFS_DIFF_RANDOM"), database=None,
                phases=(Phase.explicit, Phase.reuse, Phase.generate, Phase.shrink),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large, HealthCheck.filter_too_much])


def load(spec):
    text = spec if isinstance(spec, str) else spec.text
    return theory_from_modules("<generated>", [parse_theory_text(text, "<generated>")])


def draw_case(data):
    spec = data.draw(theory_specs(without=frozenset(KNOWN_BUGS)), label="theory")
    theory = load(spec)
    text = data.draw(properties(spec), label="property")
    return spec, theory, resolve_property(theory, parse_formula(text, "<property>")), text


def space_for(theory, *texts) -> StateSpace:
    named = (OPEN_VALUE,) if any(re.search(rf"\b{OPEN_VALUE}\b", t) for t in texts) else ()
    return StateSpace(theory, named=named)


def encoding(theory, prop=None) -> TheoryEncoding | None:
    """The encoding, or None when it refuses the theory ("not encoded": sound,
    and counted by the bench); a refusal is an event, never an agreement."""
    try:
        enc = TheoryEncoding(theory, formulas=[prop] if prop is not None else [])
        enc.state(0)
    except UnsupportedError as exc:
        event(f"refused: {str(exc).splitlines()[0][:60]}")
        return None
    return enc


def held_pins(enc, sem, k: int) -> list:
    """The runtime's history: which rules commit_while or or_while kept active."""
    out = []
    for i in range(k):
        ev = sem.evaluation(i)
        for (key, j), h in enc.state(i).held.items():
            call = enc.by_key[key].call
            kept = z3.BoolVal(any(f.held and f.rule == j and value_equal(f.call, call) for f in ev.firings))
            # the runtime marks an or_while rule kept also when its guard holds
            # again (then the encoding need not hold it)
            rule = enc.schemas[key][j - 1].rule
            out.append(h == kept if rule.while_kind == "commit_while" else z3.Implies(h, kept))
    return out


def sat(solver: z3.Solver, *extra) -> bool:
    r = solver.check(*extra)
    if r == z3.unknown:
        raise AssertionError(f"Z3 answered unknown on a finite query: {solver.reason_unknown()}")
    return r == z3.sat


# ----------------------------------------------------------------------- (a)


@pytest.mark.slow
@FAST
@given(st.data())
def test_on_pinned_lassos_every_assumption_and_the_property_have_the_reference_value(data):
    spec, theory, prop, text = draw_case(data)
    enc = encoding(theory, prop)
    if enc is None:
        return
    space = space_for(theory, spec.text, text)
    every = list(space.states())
    if not every:
        # the runtime stops on every belief store of this theory (e.g. a guard
        # `not p(W)` with W unbound): there is no lasso to pin
        event("no state the runtime can evaluate")
        reject()
    consistent = space.consistent_states()
    k = data.draw(st.integers(1, MAX_K), label="k")
    pools = [every] + ([consistent] if consistent else [])
    seq = tuple(data.draw(st.sampled_from(data.draw(st.sampled_from(pools)))) for _ in range(k))
    loop = data.draw(st.integers(0, k - 1), label="loop")
    trace = LassoTrace(seq, loop)

    te = TraceEncoder(enc)
    lq = te.lasso_query(prop, k)
    sem = TraceSemantics(theory, theory.task, trace)
    violated = {v.label for v in sem.violations()}
    try:
        pins = pin_trace(enc, trace) + [lq.loop.choose(loop)]
        pins += held_pins(enc, sem, k)
    except UnsupportedError:
        # a fact with an unnamed value of an open enumeration at a position no
        # query leaves open: the encoding does not represent such stores (they
        # cannot matter; the brute-force test below tries them)
        reject()

    s = z3.Solver()
    s.add(*lq.query.background, *pins)
    s.add(*[c for label, c in lq.query.labelled if label == ACTION])
    assert sat(s), "the encoding excludes the runtime's own belief stores on this lasso"
    # the Action formula determines do and active, and they are the runtime's
    m = s.model()
    for i in range(k):
        st_i, ev = enc.state(i), sem.evaluation(i)
        fired = {(value_key(f.call), f.rule) for f in ev.firings}
        calls = {value_key(c) for c in ev.calls}
        for key, act in st_i.active.items():
            want = key in fired
            assert z3.is_true(m.eval(act, model_completion=True)) == want, f"state {i}: active{key} should be {want}"
            assert not sat(s, act != z3.BoolVal(want)), f"state {i}: active{key} is not determined"
        for key, do in st_i.do.items():
            want = key in calls
            assert not sat(s, do != z3.BoolVal(want)), f"state {i}: do {key} should be {want}"
    labels = [a.tag for a in theory.assumptions] + [FRAME] + ([INIT] if theory.init else [])
    for label in labels:
        cs = [c for lab, c in lq.query.labelled if lab == label]
        want = label not in violated
        assert sat(s, *cs) == want, f"{label} should {'hold' if want else 'fail'} on the lasso (reference: {sorted(violated)})"
    holds = sem.holds(prop)
    assert sat(s, *lq.query.goal) == (not holds), f"the property {text} should {'hold' if holds else 'fail'}"

    # the incremental search, pinned to the same lasso: each assumption alone
    # (with the Action formula), then all of them and the negated property
    free = incremental(te, None)
    for _ in range(k):
        free.extend()
    extra = tuple(pin_trace(enc, trace)) + tuple(held_pins(enc, sem, k)) + (free.loop_choice(loop),)
    for label in labels:
        want = "sat" if label not in violated else "unsat"
        assert free.check(extra=extra, labels=(ACTION, label)).status == want, f"incremental: {label} should give {want}"
    assert free.check(extra=extra).status == ("sat" if not violated else "unsat")
    search = incremental(te, prop)
    for _ in range(k):
        search.extend()
    v = search.check(extra=tuple(pin_trace(enc, trace)) + tuple(held_pins(enc, sem, k)) + (search.loop_choice(loop),))
    want = "sat" if not violated and not holds else "unsat"
    assert v.status == want
    event(f"pinned lasso: {'consistent' if not violated else 'inconsistent'}, property {'holds' if holds else 'fails'}")


# ------------------------------------------------------------- (b) (c) (d)


@pytest.mark.slow
@FAST
@given(st.data())
def test_bounded_verdicts_and_proofs_agree_with_brute_force(data):
    spec, theory, prop, text = draw_case(data)
    enc = encoding(theory, prop)
    if enc is None:
        return
    space = space_for(theory, spec.text, text)
    te = TraceEncoder(enc)
    search = incremental(te, prop)
    feasible = [k for k in range(1, MAX_K + 1) if space.count_lassos(k) <= LIMIT]
    for k in range(1, MAX_K + 1):
        search.extend()
        v = search.check()
        lq = te.lasso_query(prop, k)
        one = discharge(lq.query)
        assert v.status in ("sat", "unsat") and one.status == v.status, f"bound {k}: incremental {v.status}, one-shot {one.status}"
        if v.status == "sat":
            for decoded in (decode_lasso(enc, search, v.model), decode_lasso(enc, lq, one.model)):
                c = confirm(enc, decoded, prop)
                assert len(decoded.trace.states) == k
                if not c.ok and (c.choice_mismatch or search.weakened or enc.weakenings):
                    # an over-approximation (history, solution order): verify
                    # never reports such a lasso, it looks further (as here)
                    event("bmc: sat, not a run of the runtime (over-approximation)")
                    continue
                assert c.ok, f"bound {k}: the decoded lasso is not confirmed: {c.problems}"
                event("bmc: sat")
        elif k in feasible:
            witness = space.violating_lasso(prop, k)
            assert witness is None, f"bound {k}: BMC says unsat but this lasso is consistent and violates {text}: {witness}"
            event("bmc: unsat, checked by brute force")
        else:
            event("bmc: unsat, too many lassos to enumerate")
    r = verify_property(theory, prop, bound=MAX_K)
    event(f"verify: {r.status}")
    if r.status == "proved":
        assert r.theorem is not None
        for k in feasible:
            witness = space.violating_lasso(prop, k)
            assert witness is None, f"proved by {r.method}, but this lasso is consistent and violates {text}: {witness}"
    elif r.status == "refuted":
        sem = TraceSemantics(theory, theory.task, r.counterexample.trace)
        assert not sem.violations() and not sem.holds(prop)


# ------------------------------------------------- every lasso, exhaustively

WINDOWED = """\
def c ::= a | b
percept bump()
durative go(c)
tel main(c)
main(X) {
    bump() ~> go(b)
    true ~> go(X)
}
env e : c
actuated e
assume (go) action: forall Z. do go(Z) |- e = Z
assume (keep) system: forall K. G(e' = K => X(e = K))
assume (later) system: G(bel bump() => F not bel bump())
task main(a)
"""


@pytest.mark.slow
def test_every_small_lasso_pinned_gets_the_reference_verdict_for_each_assumption():
    """Exhaustive, for the window assumption from the last state back to the
    loop target (the LoopTarget view of the incremental search) and an LTL
    system assumption: every lasso of 1 or 2 states over a tiny domain, and
    every lasso of 3 states whose states satisfy the per-state constraints."""
    theory = theory_from_modules("<windowed>", [parse_theory_text(WINDOWED, "<windowed>")])
    prop = resolve_property(theory, parse_formula("G(e = a)", "<property>"))
    space = StateSpace(theory)
    states = list(space.states())
    enc = TheoryEncoding(theory, formulas=[prop])
    te = TraceEncoder(enc)
    free = incremental(te, None)
    search = incremental(te, prop)
    labels = [a.tag for a in theory.assumptions] + [FRAME]
    checked = 0
    for k in range(1, 4):
        free.extend()
        search.extend()
        for trace in space.lassos(k, states if k < 3 else space.consistent_states()):
            sem = space.semantics(trace)
            violated = {v.label for v in sem.violations()}
            pins = tuple(pin_trace(enc, trace))
            extra = pins + (free.loop_choice(trace.loop_start),)
            for label in labels:
                want = "sat" if label not in violated else "unsat"
                assert free.check(extra=extra, labels=(ACTION, label)).status == want, (label, trace)
            want = "sat" if not violated and not sem.holds(prop) else "unsat"
            assert search.check(extra=pins + (search.loop_choice(trace.loop_start),)).status == want, trace
            checked += 1
    assert checked == 8 + 8 ** 2 * 2 + len(space.consistent_states()) ** 3 * 3


# ------------------------------------------- one step, on every belief store

STORES = settings(FAST, max_examples=max(EXAMPLES // 3, 1))


def assert_one_step_agrees(theory):
    enc = encoding(theory)
    if enc is None:
        return None
    report = compare_one_step(StateSpace(theory), enc)
    assert not report.problems, "the encoding differs from the runtime:\n" + "\n".join(report.problems[:8])
    return report


@pytest.mark.slow
@STORES
@given(theory_specs(without=frozenset(KNOWN_BUGS)))
def test_one_step_on_every_store_the_encoding_is_the_runtime(spec):
    """State 0 on every ordered belief store of the small universe: the
    active rules, the do facts (calls and primitive actions) and the places the
    run stops are the runtime's."""
    report = assert_one_step_agrees(load(spec))
    if report is not None:
        event(f"one step: {'some store stops the run' if report.raising else 'no store stops the run'}")


# ------------------------------------------------------ fixed cases (issue 9)
# The smallest theories the generator's parts found bugs on.  Each must now
# agree with the runtime, or be refused ("not encoded"): never disagree.


def assert_agrees_or_is_refused(text: str) -> str:
    theory = load(text)
    try:
        TheoryEncoding(theory).state(0)
    except UnsupportedError:
        return "refused"
    assert_one_step_agrees(theory)
    return "agrees"

COMMITTED_RELATION = """\
def c ::= a | b
percept p(c)
durative go(c)
rel ok(?c)
ok(U) :: p(U) <= false
ok(U) <= U = b
tel main(c)
main(X) {
    ok(V1) ~> go(V1)
    true ~> ()
}
task main(a)
"""

SEVERAL_SOLUTIONS_FUN = """\
def c ::= a | b
percept p(c)
durative go(c)
fun pick() -> c
pick() :: p(Y) -> Y
pick() -> a
tel main(c)
main(X) {
    not pick() = b ~> go(a)
    true ~> ()
}
task main(a)
"""

ONE_CALL_TWO_SPELLINGS = """\
def c ::= a | b
def n ::= 0 .. 2
percept m(n)
durative go(c)
tel main(c)
main(X) {
    m(1) ~> calc(1)
    true ~> calc(1.0)
}
tel calc(num)
calc(K) {
    m(0) ~> go(a)
    true ~> go(b)
}
task main(a)
"""

UNBOUND_NEGATION = """\
def c ::= a | b
percept p(c)
durative go(c)
tel main(c)
main(X) {
    not p(W) ~> go(a)
    true ~> ()
}
task main(a)
"""


def test_a_committed_relation_rule_that_fails_is_not_followed_by_the_next():
    # with p(a) the runtime commits to the first rule of ok and fails: rule 2
    # fires; which p fact commits depends on the facts' order, which was
    # refused and is now encoded by arrival ranks (encode/fact_order.py)
    assert assert_agrees_or_is_refused(COMMITTED_RELATION) == "agrees"


def test_a_function_takes_the_first_solution_of_its_guard():
    # with [p(a), p(b)] pick() is a: not pick() = b holds and go(a) is done;
    # the first solution depends on the facts' order, which was refused and is
    # now encoded by arrival ranks (encode/fact_order.py)
    assert assert_agrees_or_is_refused(SEVERAL_SOLUTIONS_FUN) == "agrees"


def test_calc_1_and_calc_1_0_are_one_call():
    # with [] the runtime runs calc(1.0), the call value calc(1) is
    assert assert_agrees_or_is_refused(ONE_CALL_TWO_SPELLINGS) == "agrees"


def test_a_negation_of_an_unbound_goal_is_a_place_the_run_stops():
    assert assert_agrees_or_is_refused(UNBOUND_NEGATION) == "agrees"


OPEN_VALUE_IN_INIT = """\
def c ::= a | b | ...
percept p(c)
durative go(c)
tel main(c)
main(X) {
    true ~> ()
}
env e1 : bool
init bel p(z)
assume (s) system: G(e1' => X e1)
task main(a)
"""

OPEN_EXISTS = """\
def c ::= a | b | ...
percept p(c)
durative go(c)
tel main(c)
main(X) {
    true ~> ()
}
env e1 : bool
task main(a)
"""


def verify_text(text: str, prop_text: str, bound: int = 2):
    theory = load(text)
    prop = resolve_property(theory, parse_formula(prop_text, "<property>"))
    return theory, prop, verify_property(theory, prop, bound=bound)


def test_an_open_enumeration_value_named_in_init_is_a_value_not_false():
    # init bel p(z) holds on [p(z)]; with e1 false there G(e1) fails, and the
    # run is consistent: proving G(e1) (by k-induction, the base case vacuous) is false
    theory, prop, r = verify_text(OPEN_VALUE_IN_INIT, "G(e1)")
    witness = space_for(theory, OPEN_VALUE_IN_INIT).violating_lasso(prop, 1)
    assert witness is not None and witness.states[0].percepts == (A.Compound("p", (A.Atom("z"),)),)
    assert r.status != "proved"


def test_an_exists_over_an_open_enumeration_has_a_value_no_store_names():
    # a finite store leaves some value of c without a p fact: the property holds
    _, _, r = verify_text(OPEN_EXISTS, "exists Y: c. G(bel p(Y) => e1)")
    assert r.status != "refuted"


# ------------------------------------- W on the loop (a fast exhaustive case)
# p W q is the greatest solution of its expansion law: on a loop where p holds
# everywhere and q nowhere it is true, and only the loop closing
# (□p ⇒ ⟦p W q⟧ at the last position, encode/ltl.py) rules out false there.

UNLESS = """\
def c ::= a | b
percept p(), q()
durative go(c)
tel main(c)
main(X) {
    p() ~> go(a)
    true ~> go(b)
}
assume (w) system: G(bel q() => (bel q() W bel p()))
task main(a)
"""

UNLESS_PROPERTIES = ("bel p() W bel q()", "G(bel p() => (bel p() W bel q()))", "not (bel q() W bel p())")


def test_every_small_lasso_gets_the_reference_verdict_for_w_in_the_property_and_an_assumption():
    """Every lasso of 1 or 2 states over the stores of p() and q(), pinned:
    the W assumption is satisfiable exactly where the reference semantics says
    it holds, and each W property is violated exactly where it fails."""
    theory = load(UNLESS)
    props = [resolve_property(theory, parse_formula(t, "<property>")) for t in UNLESS_PROPERTIES]
    space = StateSpace(theory)
    states = list(space.states())
    enc = TheoryEncoding(theory, formulas=props)
    te = TraceEncoder(enc)
    free = incremental(te, None)
    searches = [incremental(te, prop) for prop in props]
    seen = set()
    for k in (1, 2):
        for search in (free, *searches):
            search.extend()
        for trace in space.lassos(k, states):
            sem = space.semantics(trace)
            pins = tuple(pin_trace(enc, trace))
            violated = {v.label for v in sem.violations()}
            want = "unsat" if "w" in violated else "sat"
            assert free.check(extra=pins + (free.loop_choice(trace.loop_start),), labels=(ACTION, "w")).status == want, trace
            for text, prop, search in zip(UNLESS_PROPERTIES, props, searches):
                holds = sem.holds(prop)
                want = "sat" if not violated and not holds else "unsat"
                got = search.check(extra=pins + (search.loop_choice(trace.loop_start),)).status
                assert got == want, f"{text} on {trace}: {got}, the reference semantics: {'holds' if holds else 'fails'}"
                seen.add((text, holds))
    # both verdicts of every property occur, so neither answer alone passes
    assert seen == {(t, h) for t in UNLESS_PROPERTIES for h in (True, False)}


# --------------------- raises only where no earlier rule fired (one step)
# The runtime evaluates rule j's guard only when no earlier rule fired, so a
# run-time error in rule 2's guard stops no run on a store where rule 1 fires.
# compare_one_step checks one direction (where the runtime stops, raises(C)
# can hold); this is the other, on a theory where the encoding is exact.

EARLIER_RULE_FIRES = """\
def lvl ::= 0 .. 2
percept level(lvl), safe()
durative go(num), stop()
tel t()
t() {
    safe() ~> stop()
    level(L) & 6 / L > 1 ~> go(1)
    true ~> stop()
}
task t()
"""


def test_raises_cannot_hold_on_a_store_where_an_earlier_rule_fires():
    theory = load(EARLIER_RULE_FIRES)
    assert_one_step_agrees(theory)
    enc = TheoryEncoding(theory)
    st0 = enc.state(0)
    base = [*st0.typing, *st0.action_constraints, enc.history_start()]
    raises = st0.raises[enc.instances[0].key]
    space = StateSpace(theory)
    fired_first = stopped = 0
    for store in space.all_stores():
        trace = LassoTrace((TraceState({}, store, {}),), 0)
        if TraceSemantics(theory, theory.task, trace).raises(0, theory.task):
            stopped += 1
            continue
        if A.Compound("safe", ()) not in store:
            continue
        fired_first += 1
        s = z3.Solver()
        s.add(*base, *pin_trace(enc, trace))
        assert sat(s), store
        assert not sat(s, raises), f"raises(t()) can hold on {[print_term(f) for f in store]}, where rule 1 fires"
    # stores of both kinds exist: with level(0) first and without safe() the run stops
    assert fired_first > 0 and stopped > 0
