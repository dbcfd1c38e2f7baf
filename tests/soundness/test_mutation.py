"""Mutants of the paper's theory and proof never leave a false theorem proved.

Each mutant is theories/bottle_robot.tr and proofs/turn_regression.trp with one
or two changes (an assumption deleted, a guard weakened or strengthened, a
constant changed, two rules swapped, a citation dropped, a definition or a
statement changed).  The proof script is checked by the library's checker;
for every theorem it reports proved, bounded model checking looks for a lasso
of the mutant theory that violates the theorem's statement, and a lasso the
reference semantics confirms is a false theorem proved: the test fails.
Many mutants break the proof (the checker must then fail a step); the ones
that keep it (a changed constant the proof never uses) must keep a true
theorem.  Hypothesis draws a few mutants; the explicit examples always run.
"""

from __future__ import annotations

import re
from dataclasses import fields, replace
from pathlib import Path

from hypothesis import HealthCheck, event, example, given, settings
from hypothesis import strategies as st

from conftest import PROOFS, THEORIES
from tr_proofs.diagnostics import InputError, UnsupportedError
from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.lang import formula as L
from tr_proofs.logic.resolve import resolve_property
from tr_proofs.logic.theory import load_theory
from tr_proofs.proof.checker import check_script
from tr_proofs.search.decode import confirm, decode_lasso
from tr_proofs.search.lasso import incremental
from tr_proofs.syntax.parser import parse_formula

THEORY = (THEORIES / "bottle_robot.tr").read_text(encoding="utf-8")
PROOF = (PROOFS / "turn_regression.trp").read_text(encoding="utf-8")
BOUND = 5


def _delete_assumption(label: str):
    def mutate(theory: str, proof: str):
        return re.sub(rf"^assume \({label}\).*\n", "", theory, flags=re.M), proof
    return f"delete assumption ({label})", mutate


def _theory(old: str, new: str, what: str):
    def mutate(theory: str, proof: str):
        if old not in theory:
            raise AssertionError(f"the paper's theory has no {old!r}")
        return theory.replace(old, new, 1), proof
    return what, mutate


def _proof(old: str, new: str, what: str):
    def mutate(theory: str, proof: str):
        if old not in proof:
            raise AssertionError(f"the paper's proof has no {old!r}")
        return theory, proof.replace(old, new, 1)
    return what, mutate


def _swap_rules(a: str, b: str):
    def mutate(theory: str, proof: str):
        lines = theory.splitlines(keepends=True)
        i = next(n for n, line in enumerate(lines) if line.strip().startswith(a))
        j = next(n for n, line in enumerate(lines) if line.strip().startswith(b))
        lines[i], lines[j] = lines[j], lines[i]
        return "".join(lines), proof
    return f"swap the rules {a}... and {b}...", mutate


MUTATIONS = dict([
    *(_delete_assumption(label) for label in ("1", "2", "4", "5", "6", "7")),
    # guards weakened or strengthened
    _theory("see(Th, close, _) ~> ()", "see(Th, _, _) ~> ()", "weaken the guard of rule 1"),
    _theory("see(Th, far, _) ~>", "see(_, far, _) ~>", "weaken the guard of rule 3"),
    _theory("true ~> turn(right, 0.5)", "see(drop, _, _) ~> turn(right, 0.5)", "strengthen the guard of rule 4"),
    _theory("see(Th, _, centre) ~> move(Fs)", "see(_, _, centre) ~> move(Fs)", "weaken a guard of approach_until"),
    # constants changed
    _theory("true ~> turn(right, 0.5)", "true ~> turn(right, 0.25)", "turn at 0.25 in rule 4"),
    _theory("true ~> turn(right, 0.5)", "true ~> turn(left, 0.5)", "turn left in rule 4"),
    _theory("G(((rot_spd = 0.5", "G(((rot_spd = 0.25", "(4) about spinning at 0.25"),
    _theory("|- fwd_spd = 0", "|- fwd_spd = 1", "(2) gives forward speed 1"),
    _theory("bot_in_front |- exists D, R. bel see(bottle, D, R)", "bot_in_front |- exists D, R. bel see(drop, D, R)",
            "(5) sees a drop"),
    _theory("see(Th, near, _) ~> approach_until(close, Th, 3.0, 1.0)",
            "see(Th, near, _) ~> approach_until(close, Th, 3, 1)", "spell the call's numbers 3 and 1"),
    # rules swapped
    _swap_rules("see(Th, close, _)", "true ~> turn"),
    _swap_rules("see(Th, near, _)", "see(Th, far, _)"),
    # the proof changed
    _proof("by (5), (frame)", "by (5)", "drop (frame) from a step"),
    _proof("show not sees_bottle at j by (6)", "show not sees_bottle at j by (5)", "cite (5) for (6)"),
    _proof("define spinning = rot_spd = 0.5", "define spinning = rot_spd = 0.25", "spinning at 0.25"),
    _proof("theorem turn_sees_bottle: G(active(get_close_to(bottle), 4)",
           "theorem turn_sees_bottle: G(active(get_close_to(bottle), 3)", "state the lemma for rule 3"),
    _proof("theorem rule4_regresses: G(active(get_close_to(bottle), 4) => F not",
           "theorem rule4_regresses: G(active(get_close_to(bottle), 4) => G not", "F weakened to G in the theorem"),
])


def refuting_lasso(theory, statement):
    """A lasso of at most BOUND states, confirmed by the reference semantics,
    on which ``statement`` fails; None when bounded model checking finds none."""
    enc = TheoryEncoding(theory, formulas=[statement])
    search = incremental(TraceEncoder(enc), statement)
    for _ in range(BOUND):
        search.extend()
        v = search.check()
        if v.status == "unknown":
            raise AssertionError(f"Z3 answered unknown: {v.reason}")
        if v.status == "sat":
            decoded = decode_lasso(enc, search, v.model)
            if confirm(enc, decoded, statement).ok:
                return decoded
    return None


def expand(f: L.Formula, definitions: dict) -> L.Formula:
    if isinstance(f, L.Prop) and not f.primed and f.name in definitions:
        return definitions[f.name]
    changes = {fl.name: expand(getattr(f, fl.name), definitions) for fl in fields(f) if isinstance(getattr(f, fl.name), L.Formula)}
    return replace(f, **changes) if changes else f


def check_mutant(tmp_path: Path, names: list[str]) -> None:
    theory_text, proof_text = THEORY, PROOF
    for name in names:
        theory_text, proof_text = MUTATIONS[name](theory_text, proof_text)
    folder = tmp_path / f"mutant{len(list(tmp_path.iterdir()))}"
    folder.mkdir()
    (folder / "bottle_robot.tr").write_text(theory_text, encoding="utf-8")
    proof_text = re.sub(r'^theory "[^"]*"', 'theory "bottle_robot.tr"', proof_text, count=1, flags=re.M)
    (folder / "turn_regression.trp").write_text(proof_text, encoding="utf-8")
    try:
        result = check_script(str(folder / "turn_regression.trp"))
    except InputError:
        event("mutant: bad input")
        return
    proved = [t for t in result.theorems if t.status == "proved"]
    event(f"mutant: {len(proved)} of {len(result.theorems)} theorems proved")
    if not proved:
        return
    theory = load_theory(str(folder / "bottle_robot.tr"))
    for record in proved:
        # the statement as written, with the script's definitions put in (what
        # the user reads as proved; not the formula the kernel returned)
        statement = resolve_property(theory, expand(record.statement, result.definitions))
        try:
            lasso = refuting_lasso(theory, statement)
        except UnsupportedError:
            event("mutant: BMC refuses")
            continue
        assert lasso is None, (f"{' + '.join(names)}: theorem {record.name} is proved, but this lasso of the mutant "
                               f"theory violates it: {lasso.trace}")


@settings(max_examples=8, deadline=None, database=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(st.sampled_from(sorted(MUTATIONS)), min_size=1, max_size=2, unique=True))
@example(["turn at 0.25 in rule 4"])
@example(["delete assumption (6)"])
@example(["spell the call's numbers 3 and 1"])
@example(["(4) about spinning at 0.25", "spinning at 0.25"])
def test_no_mutant_of_the_papers_proof_proves_a_false_theorem(tmp_path, names):
    check_mutant(tmp_path, names)


def test_every_mutation_applies_to_the_paper():
    for name, mutate in MUTATIONS.items():
        theory, proof = mutate(THEORY, PROOF)
        assert (theory, proof) != (THEORY, PROOF), name


def test_bounded_search_refutes_the_regression_once_the_physics_is_gone(tmp_path):
    # the check above can fail: without (4) nothing brings a bottle in front,
    # and the search finds the robot spinning forever
    theory_text, _ = MUTATIONS["delete assumption (4)"](THEORY, PROOF)
    (tmp_path / "bottle_robot.tr").write_text(theory_text, encoding="utf-8")
    theory = load_theory(str(tmp_path / "bottle_robot.tr"))
    statement = resolve_property(theory, parse_formula(
        "G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))", "<statement>"))
    assert refuting_lasso(theory, statement) is not None
