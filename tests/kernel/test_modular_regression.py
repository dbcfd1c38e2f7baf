"""The modular regression rule (kernel/modular.py): calling rules of a
procedure proved for every list parameter at once, from the callee's
contract.  Each test that must not prove names the side condition that
stops it; dropping that condition from the rule makes the test fail."""

from pathlib import Path

import pytest

from tr_proofs.diagnostics import RuleError, SoundnessError, UnsupportedError
from tr_proofs.kernel.modular import ModularTheorem, callee_goal_regression
from tr_proofs.kernel.rules import Failure
from tr_proofs.lang.printer import print_formula
from tr_proofs.logic.theory import load_theory

ROOT = Path(__file__).resolve().parents[2]
CORPUS = ROOT.parent / "shared" / "corpus" / "qulog-examples" / "towers__towerBuilder.qlg"
needs_corpus = pytest.mark.skipif(not CORPUS.exists(), reason="the corpus is not beside the repository")


@pytest.fixture(scope="module")
def towers():
    return load_theory(str(ROOT / "theories" / "tower_builder.tr"))


def _theory(tmp_path, program_text):
    (tmp_path / "prog.qlg").write_text(program_text)
    (tmp_path / "t.tr").write_text('import "prog.qlg"\n')
    return load_theory(str(tmp_path / "t.tr"))


def _mutated(tmp_path, old, new):
    """The corpus tower builder with one rule changed (written in tmp_path,
    never into the project)."""
    text = CORPUS.read_text()
    assert text.count(old) == 1
    return _theory(tmp_path, text.replace(old, new))


@needs_corpus
@pytest.mark.parametrize("rule, callee, goal", [
    (2, "unpile(Block)", "clear(Block)"),
    (3, "move_to_block(Block1, Block2)", "on(Block1, Block2)"),
    (4, "move_to_table(Block)", "on_table(Block)"),
    (5, "makeTower(Rest)", "tower(Rest)"),
])
def test_every_calling_rule_of_makeTower_regresses_from_its_callees_contract(towers, rule, callee, goal):
    th = callee_goal_regression(towers, "makeTower", rule, 4)
    assert isinstance(th, ModularTheorem), th.reason
    assert not th.distinct_covered and th.item_type == "block"
    assert print_formula(th.statement) == f"G(active(makeTower(Blocks), {rule}) => F not active(makeTower(Blocks), {rule}))"
    (premise,) = th.premises
    assert premise.name == f"contract {callee}"
    assert print_formula(premise.formula) == f"G(do {callee} W bel {goal} => F bel {goal})"
    assert th.labels == ("(Action)",)
    assert bool(th.measure) == (rule == 5)


@needs_corpus
def test_a_rule_that_calls_the_wrong_block_is_not_proved(tmp_path):
    # (L2): the callee's goal on(Block2, Block1) does not end rule 3
    theory = _mutated(tmp_path, "move_to_block(Block1,Block2) \n", "move_to_block(Block2,Block1) \n")
    r = callee_goal_regression(theory, "makeTower", 3, 3)
    assert isinstance(r, Failure) and r.countermodel
    assert r.reason.startswith("(L2)") and "makeTower([" in r.reason


@needs_corpus
def test_a_recursive_call_on_the_same_list_fails_the_measure(tmp_path):
    # (M): makeTower(Blocks) in rule 5 is its own contract; (L2) holds
    # (tower(Blocks) is rule 1's guard), so only the measure stops it
    theory = _mutated(tmp_path, "Blocks = [_,..Rest] ~> makeTower(Rest)", "Blocks = [_,..Rest] ~> makeTower(Blocks)")
    r = callee_goal_regression(theory, "makeTower", 5, 3)
    assert isinstance(r, Failure) and not r.countermodel
    assert "(M)" in r.reason


PROGRAM = """
def block ::= (1 .. 4)
tel_percept on(block, block), holding(block)
tel_action pickup(block)
rel clear(block)
clear(B) <= not on(_, B)
tel unpile(block)
unpile(B) {
    clear(B) ~> ()
    true ~> pickup(B)
}
tel peel(block)
peel(B) {
    clear(B) ~> ()
    on(X, B) & on(Y, X) ~> unpile(X)
    true ~> pickup(B)
}
"""


def test_an_action_that_depends_on_the_belief_store_is_not_proved(tmp_path):
    # (L1): unpile(X)'s goal clear(X) contradicts on(Y, X) for every solution
    # (so L2 holds), but X is whichever block is on B: the action changes with
    # the store, and no one contract is kept
    theory = _theory(tmp_path, PROGRAM)
    r = callee_goal_regression(theory, "peel", 2, 0)
    assert isinstance(r, Failure) and r.countermodel
    assert r.reason.startswith("(L1)")


def test_a_guard_that_may_stop_the_run_is_not_proved(tmp_path):
    # (L3): f has no rule for blocks other than 1, so the runtime stops
    # evaluating rule 2's guard for p(2); rule 1 and (L1), (L2) hold
    theory = _theory(tmp_path, """
def block ::= (1 .. 4)
tel_percept done(block)
tel_action work(block)
fun f(block) -> block
f(1) -> 2
tel p(block)
p(B) {
    done(B) ~> ()
    f(B) = 2 ~> q(B)
}
tel q(block)
q(B) {
    done(B) ~> ()
    true ~> work(B)
}
""")
    r = callee_goal_regression(theory, "p", 2, 0)
    assert isinstance(r, Failure) and r.countermodel
    assert r.reason.startswith("(L3)")


def test_a_primitive_action_is_outside_the_rule(tmp_path):
    theory = _theory(tmp_path, PROGRAM)
    with pytest.raises(RuleError):
        callee_goal_regression(theory, "peel", 3, 0)
    with pytest.raises(RuleError):
        callee_goal_regression(theory, "peel", 1, 0)


def test_while_rules_are_not_encoded(tmp_path):
    theory = _theory(tmp_path, PROGRAM.replace("on(X, B) & on(Y, X) ~> unpile(X)", "on(X, B) & on(Y, X) while true ~> unpile(X)"))
    with pytest.raises(UnsupportedError):
        callee_goal_regression(theory, "peel", 2, 0)


def test_a_numeric_parameter_is_not_encoded(tmp_path):
    theory = _theory(tmp_path, """
tel_percept seen(num)
tel_action go(num)
tel wait_for(num)
wait_for(D) {
    seen(D) ~> ()
    true ~> wait_for2(D)
}
tel wait_for2(num)
wait_for2(D) {
    seen(D) ~> ()
    true ~> go(D)
}
""")
    with pytest.raises(UnsupportedError):
        callee_goal_regression(theory, "wait_for", 2, 0)


def test_modular_theorems_are_made_by_the_kernel_only():
    with pytest.raises(SoundnessError):
        ModularTheorem(object(), program_path="", fingerprint="", procedure=None, rule=2, max_length=0, statement=None,
                       premises=(), labels=(), checks=(), measure="", item_type=None, distinct_covered=False)


def test_the_premise_renames_the_callee_s_own_variables(tmp_path):
    # q's goal on(Y, X) has its own Y; the call q(Y) must not capture it
    theory = _theory(tmp_path, """
def block ::= (1 .. 3)
tel_percept on(block, block)
tel_action work(block)
tel p(block)
p(Y) {
    on(_, Y) ~> ()
    true ~> q(Y)
}
tel q(block)
q(X) {
    on(Y, X) ~> ()
    true ~> work(X)
}
""")
    th = callee_goal_regression(theory, "p", 2, 0)
    assert isinstance(th, ModularTheorem), th.reason
    assert print_formula(th.premises[0].formula) == "G(do q(Y) W bel on(Y_1, Y) => F bel on(Y_1, Y))"


def test_a_comparison_of_the_symbolic_list_is_not_encoded(tmp_path):
    # the runtime orders ground terms; a list of Z3 constants is none
    theory = _theory(tmp_path, """
def block ::= (1 .. 3)
tel_percept done(block)
tel_action work(block)
tel t(list(block))
t(L) {
    L @< [2] ~> ()
    true ~> u(L)
}
tel u(list(block))
u(L) {
    L @< [2] ~> ()
    true ~> work(1)
}
""")
    with pytest.raises(UnsupportedError, match="comparison @< on a list or structure of symbolic values"):
        callee_goal_regression(theory, "t", 2, 2)
