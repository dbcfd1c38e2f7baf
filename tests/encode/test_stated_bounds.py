"""A bound the theory states: a system assumption that a percept has at most
one fact per belief store makes its fact slots exact, so proofs on the slot
encoding are proofs, and they name that assumption."""

from __future__ import annotations

import pytest

from catalogue import write
from tr_proofs.encode.state import TheoryEncoding, uniqueness_assumption
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations import discharge as D
from tr_proofs.obligations.generate import obligations
from tr_proofs.verify import verify_property
from tr_proofs.syntax.parser import parse_formula

PROGRAM = """percept front(num), side(num)
durative drive(num)

tel f()
f() {
  front(D) & side(E) & D < E ~> drive(0)
  front(D) ~> drive(1)
  true ~> drive(2)
}
task f()
"""

ONE_FRONT = "assume (one) system: forall D, E. G(bel front(D) & bel front(E) => D = E)\n"
ONE_SIDE = "assume (one_side) system: G(forall D, E. bel side(D) & bel side(E) => E = D)\n"


def completeness(path):
    theory = load_theory(str(path))
    ob = next(o for o in obligations(theory, theory.task) if o.kind == "completeness")
    return D.discharge_obligation(ob, D.Workspace(theory, theory.task))


def test_without_a_stated_bound_the_proof_rests_on_the_slots_and_is_unknown(tmp_path):
    out = completeness(write(tmp_path, "f.tr", PROGRAM))
    assert out.status == "unknown" and "fact slots" in " ".join(out.notes)


def test_one_bound_of_two_is_not_enough(tmp_path):
    out = completeness(write(tmp_path, "f.tr", PROGRAM + ONE_FRONT))
    assert out.status == "unknown" and "side/1" in " ".join(out.notes) and "front/1" not in " ".join(out.notes)


def test_with_both_bounds_stated_completeness_is_proved_and_names_them(tmp_path):
    out = completeness(write(tmp_path, "f.tr", PROGRAM + ONE_FRONT + ONE_SIDE))
    assert out.status == "proved"
    assert {"(one)", "(one_side)"} <= set(out.labels)
    assert set(out.theorem.labels) >= {"(one)", "(one_side)"}


def test_a_property_false_only_on_two_facts_is_proved_with_the_bound_and_refuted_without(tmp_path):
    prop = "G(forall D, E. bel front(D) & bel front(E) => D = E)"
    bounded = load_theory(str(write(tmp_path, "b.tr", PROGRAM + ONE_FRONT + ONE_SIDE)))
    r = verify_property(bounded, parse_formula_in(bounded, prop), task=bounded.task)
    assert r.status == "proved" and "(one)" in r.labels
    free = load_theory(str(write(tmp_path, "free.tr", PROGRAM)))
    assert verify_property(free, parse_formula_in(free, prop), task=free.task).status == "refuted"


def parse_formula_in(theory, text):
    from tr_proofs.logic.resolve import resolve_property

    return resolve_property(theory, parse_formula(text))


@pytest.mark.parametrize("line, expected", [
    (ONE_FRONT, ("front", ())),
    (ONE_SIDE, ("side", ())),
    ("assume (a) system: G(forall D: num, E: num. bel front(D) & bel front(E) => D = E)\n", ("front", ())),
    # not a uniqueness assumption
    ("assume (a) system: G(forall D: int, E: int. bel front(D) & bel front(E) => D = E)\n", None),   # ints only
    ("assume (a) system: G(forall D, E. bel front(D) & bel side(E) => D = E)\n", None),              # two percepts
    ("assume (a) system: G(forall D, E. bel front(D) & bel front(E) => D =< E)\n", None),            # not =
    ("assume (a) system: G(forall D. bel front(D) & bel front(D) => D = D)\n", None),                # nothing equated
    ("assume (a) system: G(G(forall D, E. bel front(D) & bel front(E) => D = E))\n", None),          # two G
    ("assume (a) system: forall D, E. bel front(D) & bel front(E) => D = E\n", None),                # no G: state 0 only
])
def test_the_shape_of_a_uniqueness_assumption(tmp_path, line, expected):
    theory = load_theory(str(write(tmp_path, "u.tr", PROGRAM + line)))
    (a,) = theory.assumptions
    assert uniqueness_assumption(a, theory.program) == expected


def test_the_encoding_lists_what_is_still_bounded(tmp_path):
    enc = TheoryEncoding(load_theory(str(write(tmp_path, "f.tr", PROGRAM + ONE_SIDE))))
    assert enc.stated_bounds == {"side": "(one_side)"}
    assert enc.bound_labels == ("(one_side)",)
    assert [r for r in enc.restrictions if "front/1" in r] and not [r for r in enc.restrictions if "side/1" in r]


RANGER = """def side ::= port | starboard
percept range(side, num)
durative steer(side), cruise()

tel avoid()
avoid() {
  range(S, D) & range(T, E) & D < E ~> steer(S)
  true ~> cruise()
}
task avoid()
"""

PER_SIDE = "assume (per_side) system: forall S, D, E. G(bel range(S, D) & bel range(S, E) => D = E)\n"


def test_a_key_bounds_the_facts_by_its_values(tmp_path):
    theory = load_theory(str(write(tmp_path, "r.tr", RANGER + PER_SIDE)))
    (a,) = theory.assumptions
    assert uniqueness_assumption(a, theory.program) == ("range", (0,))
    # one range fact per side, two sides, two slots: exact
    enc = TheoryEncoding(theory)
    assert enc.stated_bounds == {"range": "(per_side)"} and enc.restrictions == []
    assert completeness(tmp_path / "r.tr").status == "proved"


def test_a_key_with_more_values_than_slots_leaves_the_bound(tmp_path):
    text = RANGER.replace("port | starboard", "port | starboard | ahead")
    enc = TheoryEncoding(load_theory(str(write(tmp_path, "r3.tr", text + PER_SIDE))))
    assert enc.stated_bounds == {} and any("range/2" in r for r in enc.restrictions)


def test_the_rangers_invariant_of_the_docs(tmp_path):
    from catalogue import RANGER

    theory = load_theory(str(write(tmp_path, "ranger.tr", RANGER + PER_SIDE)))
    r = verify_property(theory, parse_formula_in(theory, "G(not do steer(starboard))"), task=theory.task)
    assert r.status == "proved" and r.labels == ("(per_side)",)
