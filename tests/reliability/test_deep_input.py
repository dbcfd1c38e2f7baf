"""Issue 17, deep and wide input: a structure nested past what the walks over
the syntax tree can follow was a RecursionError (an internal error) in verify,
check and lint; a flat chain of `&` that lint accepted crashed verify.  Now
there is one stated limit, MAX_NESTING, for every command, reported as "nested
more than N deep" at the first construct past it, and a flat chain of `&` or
`or` of any length is read as a balanced tree and works."""

from __future__ import annotations

import pytest

from reliability.support import BOTTLE, assert_input_error, in_process
from tr_proofs.lang.ast import MAX_NESTING
from tr_proofs.lang import formula as L
from tr_proofs.syntax.parser import parse_formula

LIMIT = f"nested more than {MAX_NESTING} deep"
THEORY_TEXT = BOTTLE.read_text(encoding="utf-8")


def assert_located_script_error(ran, *words):
    """A definition in error is bad input (exit 2) with a located message,
    never an internal error; nothing is proved."""
    assert ran.code == 2 and "proved" not in ran.out, ran
    assert "internal error" not in ran.text
    for w in words:
        assert w in ran.err, (w, ran.err)


def depth(f) -> int:
    todo, deepest = [(f, 1)], 0
    while todo:
        g, d = todo.pop()
        deepest = max(deepest, d)
        todo.extend((c, d + 1) for c in L.children(g))
    return deepest


@pytest.mark.parametrize("op", ["=>", "U", "W", "<=>"])
def test_a_right_nested_chain_of_500_is_an_error_at_its_place(capsys, op):
    chain = f" {op} ".join(["true"] * 500) if op != "<=>" else "(true <=> " * 500 + "true" + ")" * 500
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", chain)
    assert_input_error(ran, "--ltl:1:", LIMIT)
    column = int(ran.err.split("--ltl:1:")[1].split(":")[0])
    assert column > 200, ran.err  # the place past the limit, not 1:1


def test_a_chain_within_the_limit_works(capsys):
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", "G(" + " => ".join(["true"] * 40) + ")")
    assert ran.code == 0 and "proved" in ran.out, ran


@pytest.mark.parametrize("op,word", [("&", "&"), ("|", "or"), ("or", "or")])
def test_a_flat_chain_of_1500_is_a_balanced_tree(op, word):
    # (was 5000; 1500 is past Python's recursion limit and far past MAX_NESTING,
    # so a chain left as the parser nests it is still refused or overflows)
    f = parse_formula("G(" + f" {op} ".join(f"rot_spd > {i}" for i in range(1500)) + ")")
    assert depth(f) < 20
    short = parse_formula(" & ".join(["p"] * 5))
    assert short == L.And(L.And(L.And(L.And(L.Prop("p"), L.Prop("p")), L.Prop("p")), L.Prop("p")), L.Prop("p"))


def test_a_system_assumption_of_400_conjuncts_that_lint_accepts_the_encoder_reads(capsys, tmp_path):
    # verify crashed in the encoder's window check (a RecursionError at encode/state.py)
    from tr_proofs.logic.shapes import window_assumption
    from tr_proofs.logic.theory import load_theory

    theory = tmp_path / "wide.tr"
    wide = " & ".join(f"rot_spd < {1000 + i}" for i in range(400))
    theory.write_text(THEORY_TEXT + f"\nassume (99) system: G({wide})\n", encoding="utf-8")
    assert in_process(capsys, "lint", theory).code == 0
    (assumption,) = [a for a in load_theory(str(theory)).assumptions if a.label == "99"]
    assert window_assumption(assumption.formula) is not None
    assert depth(assumption.formula) < 20
    # and verify uses it: a property that only the assumption gives is proved
    # from it, one that it does not give is refuted
    ran = in_process(capsys, "verify", theory, "--ltl", "G(rot_spd < 1000)")
    assert ran.code == 0 and "proved" in ran.out and "(99)" in ran.out, ran
    ran = in_process(capsys, "verify", theory, "--ltl", "G(rot_spd < 999)", "--bound", "2")
    assert ran.code == 1 and "counterexample" in ran.text, ran


def test_a_property_of_400_conjuncts_is_verified(capsys):
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", "G(" + " & ".join(f"rot_spd > {-i - 1}" for i in range(400)) + ")",
                     "--bound", "2")
    assert ran.code == 1 and "counterexample" in ran.text, ran


def test_lint_reports_the_same_limit_for_a_deep_term(capsys, tmp_path):
    program = tmp_path / "deep.qlg"
    program.write_text("rel r(int)\nr(X) <= X = " + "[" * 300 + "1" + "]" * 300 + "\n", encoding="utf-8")
    ran = in_process(capsys, "lint", program)
    assert_input_error(ran, "deep.qlg:2:", LIMIT)


def test_500_nested_haves_are_an_error_at_the_one_past_the_limit(capsys, tmp_path):
    script = tmp_path / "have.trp"
    text = f'theory "{BOTTLE}"\ntheorem t: G true\nproof\n'
    text += "".join(f"have h{i}: true at 0\nproof\n" for i in range(500))
    text += "sorry\n" + "qed\n" * 500 + "sorry\nqed\n"
    script.write_text(text, encoding="utf-8")
    ran = in_process(capsys, "check", script)
    assert_input_error(ran, LIMIT)
    line = int(ran.err.split("have.trp:")[1].split(":")[0])
    assert 150 < line < 220, ran.err  # at a `have` about MAX_NESTING levels down


def test_3000_chained_definitions_are_one_error_at_the_definition_past_the_limit(capsys, tmp_path):
    script = tmp_path / "defs.trp"
    text = f'theory "{BOTTLE}"\ndefine d0 = true\n' + "".join(f"define d{i + 1} = d{i}\n" for i in range(3000))
    script.write_text(text + "theorem t: G d3000\nproof\nsorry\nqed\n", encoding="utf-8")
    ran = in_process(capsys, "check", script)
    assert_located_script_error(ran, "defs.trp:103:", "definitions nested more than")
    assert ran.err.count("error:") == 1, ran.err  # the definition past the limit, not again at the theorem's use


def test_definitions_that_nest_a_formula_past_the_limit_are_an_error(capsys, tmp_path):
    script = tmp_path / "grow.trp"
    text = f'theory "{BOTTLE}"\ndefine d0 = true\n' + "".join(f"define d{i + 1} = not d{i}\n" for i in range(150))
    script.write_text(text + "theorem t: G d150\nproof\nsorry\nqed\n", encoding="utf-8")
    assert_located_script_error(in_process(capsys, "check", script), "grow.trp:", "nested more than")


def test_a_definition_cycle_is_reported_once_at_its_first_definition(capsys, tmp_path):
    script = tmp_path / "cycle.trp"
    script.write_text(f'theory "{BOTTLE}"\ndefine a = b\ndefine b = a\ntheorem t: G a\nproof\nsorry\nqed\n', encoding="utf-8")
    ran = in_process(capsys, "check", script)
    assert_input_error(ran, "cycle.trp:2:", "cycle")
    assert ran.err.count("error:") == 1, ran.err


def test_an_import_chain_of_1000_files_is_an_error_at_the_import_past_the_limit(capsys, tmp_path):
    for i in range(1000):
        (tmp_path / f"f{i}.tr").write_text(f'import "f{i + 1}.tr"\n' if i < 999 else "def far ::= a | b\n", encoding="utf-8")
    top = tmp_path / "top.tr"
    top.write_text('import "f0.tr"\n' + THEORY_TEXT, encoding="utf-8")
    for command in (("lint", top), ("verify", top, "--ltl", "G true")):
        ran = in_process(capsys, *command)
        assert_input_error(ran, "imports nested more than")
        assert f"f{MAX_NESTING - 2}.tr:1:1:" in ran.err or f"f{MAX_NESTING - 1}.tr:1:1:" in ran.err, ran.err


def test_an_import_chain_within_the_limit_works(capsys, tmp_path):
    for i in range(50):
        (tmp_path / f"f{i}.tr").write_text(f'import "f{i + 1}.tr"\n' if i < 49 else "def far ::= a | b\n", encoding="utf-8")
    top = tmp_path / "top.tr"
    top.write_text('import "f0.tr"\n' + THEORY_TEXT, encoding="utf-8")
    assert in_process(capsys, "lint", top).code == 0


def test_a_procedure_of_330_rules_is_handled(capsys, tmp_path):
    theory = tmp_path / "rules.tr"
    rules = "\n".join(f"    see(Th, close, left) & {i} > 0 ~> turn(right, 0.5)" for i in range(330))
    theory.write_text(THEORY_TEXT.replace("    true ~> turn(right, 0.5)", rules + "\n    true ~> turn(right, 0.5)", 1),
                      encoding="utf-8")
    assert in_process(capsys, "lint", theory).code == 0
    ran = in_process(capsys, "verify", theory, "--ltl", "G(bel see(bottle, close, centre) => not (exists S. do move(S)))")
    assert ran.code == 0 and "proved" in ran.out, ran


def _many_rules(tmp_path, n: int, guard: str):
    theory = tmp_path / f"rules{n}.tr"
    rules = "\n".join(f"    {guard} & {i} > 0 ~> turn(right, 0.5)" for i in range(n))
    theory.write_text(THEORY_TEXT.replace("    true ~> turn(right, 0.5)", rules + "\n    true ~> turn(right, 0.5)", 1),
                      encoding="utf-8")
    return theory


def test_the_completeness_obligation_of_many_rules_nests_as_a_balanced_tree(tmp_path):
    # its disjunction of guards, g1 or ... or gn, was nested n deep: the
    # encoder's walk over it recursed past Python's limit (a RecursionError
    # at encode/state.py for a procedure of some 330 rules and more)
    from tr_proofs.logic.theory import load_theory
    from tr_proofs.obligations.generate import obligations

    theory = load_theory(str(_many_rules(tmp_path, 400, "see(Th, close, left)")))
    (ob,) = [o for o in obligations(theory, theory.task) if o.id == "completeness:get_close_to(bottle)"]
    assert depth(ob.formula) < 20
    # the shape the parser gives the same disjunction written out, so that a
    # script stating the obligation proves exactly it
    assert parse_formula(" or ".join(["p"] * 40)) == L.disj([L.Prop("p")] * 40)


@pytest.mark.parametrize("guard", ["see(Th, close, left)", "see(Th, close, left) & see(Th, far, right)"],
                         ids=["one-percept", "two-percepts"])
def test_the_completeness_of_a_procedure_of_600_rules_is_discharged(tmp_path, guard):
    from tr_proofs.logic.theory import load_theory
    from tr_proofs.obligations.discharge import Workspace, discharge_obligation
    from tr_proofs.obligations.generate import obligations

    theory = load_theory(str(_many_rules(tmp_path, 600, guard)))
    (ob,) = [o for o in obligations(theory, theory.task) if o.id == "completeness:get_close_to(bottle)"]
    out = discharge_obligation(ob, Workspace(theory, theory.task))
    assert out.status == "proved", out
