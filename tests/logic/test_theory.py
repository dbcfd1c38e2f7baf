"""Loading theories (tr_proofs.logic.theory): imports, labels, the task, and
the contract later layers rely on (env variables are EnvRef, bool ones Prop,
every quantified variable typed)."""

from __future__ import annotations

from pathlib import Path

import pytest

from tr_proofs.diagnostics import InputError, Source, Span
from tr_proofs.lang import ast as A
from tr_proofs.lang import formula as L
from tr_proofs.logic.theory import check_theory_file, load_theory, word_span

PROGRAM = """\
def thing ::= bottle | drop | ...
def dir ::= left | centre | right
percept see(thing, dir)
durative move(num), turn(dir, num)
tel find(thing)
find(Th) {
    see(Th, centre) ~> ()
    see(Th, Dir) ~> turn(Dir, 0.5)
    true ~> move(1.0)
}
"""


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path


def test_the_bottle_robot_theory(bottle_theory_path):
    t = load_theory(str(bottle_theory_path))
    assert t.labels() == ["(1)", "(2)", "(4)", "(5)", "(6)", "(7)"]
    assert [a.kind for a in t.assumptions] == ["action", "action", "physics", "sensor", "sensor", "system"]
    assert t.actuated == ("rot_spd", "fwd_spd") and t.actuated_declared
    assert t.env_type("bot_in_front") == A.TypeName("bool")
    assert t.task == A.Compound("get_close_to", (A.Atom("bottle"),))
    assert t.warnings == []


def _env_names_are_resolved(f: L.Formula, theory) -> None:
    """Every env variable of a formula is an EnvRef (or a Prop when it stands
    alone, and then it is a bool); every quantified variable has a type."""
    for g in L.subformulas(f):
        if isinstance(g, (L.Forall, L.Exists)):
            assert all(v.type is not None for v in g.vars)
        if isinstance(g, L.Prop):
            assert theory.env_type(g.name) == A.TypeName("bool")
        if isinstance(g, L.Compare):
            for t in (g.left, g.right):
                stack = [t]
                while stack:
                    x = stack.pop()
                    if isinstance(x, A.Atom):
                        assert x.name not in theory.env, f"{x.name} left as an atom"
                    elif isinstance(x, A.BinOp):
                        stack += [x.left, x.right]
                    elif isinstance(x, A.UnOp):
                        stack.append(x.arg)


def test_resolution_contract(bottle_theory_path):
    t = load_theory(str(bottle_theory_path))
    for a in t.assumptions:
        _env_names_are_resolved(a.formula, t)
    refs = [x for a in t.assumptions for g in L.subformulas(a.formula) if isinstance(g, L.Compare)
            for x in (g.left, g.right) if isinstance(x, L.EnvRef)]
    assert {r.name for r in refs} == {"rot_spd", "fwd_spd"}


def test_imports_are_relative_and_loaded_once(tmp_path):
    write(tmp_path, "lib/robot.qlg", PROGRAM)
    write(tmp_path, "lib/both.tr", 'import "robot.qlg"\nenv seen : bool\n')
    main = write(tmp_path, "main.tr", 'import "lib/robot.qlg"\nimport "lib/both.tr"\n'
                 "assume (s) sensor: seen |- exists D. bel see(bottle, D)\ntask find(bottle)\n")
    t = load_theory(str(main))
    assert [Path(m.path).name for m in t.modules] == ["robot.qlg", "both.tr", "main.tr"]
    assert "find" in t.program.procedures and "seen" in t.env


def test_an_import_cycle_is_an_error(tmp_path):
    write(tmp_path, "a.tr", 'import "b.tr"\n')
    write(tmp_path, "b.tr", 'import "a.tr"\n')
    with pytest.raises(InputError) as info:
        load_theory(str(tmp_path / "a.tr"))
    assert "import cycle: a.tr -> b.tr -> a.tr" in str(info.value)


def test_a_missing_import_points_at_the_import(tmp_path):
    main = write(tmp_path, "main.tr", 'import "nowhere.qlg"\n')
    with pytest.raises(InputError) as info:
        load_theory(str(main))
    d = info.value.diagnostics[0]
    assert "no such file" in d.message and d.span.line == 1


def test_duplicate_and_reserved_labels_point_at_the_label(tmp_path):
    main = write(tmp_path, "t.tr", PROGRAM + "env b : bool\n"
                 "assume (1) physics: G(b)\n"
                 "assume (1) physics: F(b)\n"
                 "assume (Action) physics: G(b)\n")
    with pytest.raises(InputError) as info:
        load_theory(str(main))
    ds = info.value.diagnostics
    dup = next(d for d in ds if "duplicate label (1)" in d.message)
    assert (dup.span.line, dup.span.column) == (13, 8)
    reserved = next(d for d in ds if "(Action) is reserved" in d.message)
    assert reserved.span.line == 14


def test_two_tasks_in_one_file(tmp_path):
    main = write(tmp_path, "t.tr", PROGRAM + "task find(bottle)\ntask find(drop)\n")
    with pytest.raises(InputError) as info:
        load_theory(str(main))
    assert "a theory file has one task" in str(info.value)


def test_the_task_must_be_a_ground_well_typed_call_of_a_procedure(tmp_path):
    for task, fragment in [("search(bottle)", "the task search is not a defined TeleoR procedure"),
                           ("find(X)", "the task must be ground"),
                           ("find(bottle, 2)", "find takes 1 argument, not 2"),
                           ("find(0.5)", "0.5 is not a value of type thing")]:
        main = write(tmp_path, "t.tr", PROGRAM + f"task {task}\n")
        with pytest.raises(InputError) as info:
            load_theory(str(main))
        assert fragment in str(info.value), task


def test_actuated_variables_are_inferred_from_action_assumptions(tmp_path):
    main = write(tmp_path, "t.tr", PROGRAM + "env speed : num, seen : bool\n"
                 "assume (a) action: forall S. do move(S) |- speed = S\n")
    t = load_theory(str(main))
    assert t.actuated == ("speed",) and not t.actuated_declared


def test_all_errors_of_a_file_are_reported(tmp_path):
    main = write(tmp_path, "t.tr", PROGRAM + "env b : bool\n"
                 "assume (1) physics: G(c)\n"
                 "assume (2) sensor: b |- bel look(bottle)\n"
                 "task find(bottel, 1)\n")
    with pytest.raises(InputError) as info:
        load_theory(str(main))
    lines = [d.span.line for d in info.value.diagnostics]
    assert lines == [12, 13, 14]


def test_check_theory_file_keeps_warnings_beside_errors(tmp_path):
    main = write(tmp_path, "t.tr", PROGRAM + "env b : bool\n"
                 "assume (1) physics: G(b => X b)\n"
                 "assume (2) physics: G(c)\n")
    result = check_theory_file(str(main))
    assert result.theory is not None
    assert [d.severity for d in result.diagnostics] == ["warning", "error"]
    assert result.errors[0].span.line == 13


def test_check_theory_file_on_a_file_that_does_not_parse(tmp_path):
    main = write(tmp_path, "t.tr", "tel p(\n")
    result = check_theory_file(str(main))
    assert result.theory is None and result.errors


def test_word_span():
    src = Source("x.tr", "actuated rot_spd, spd\n")
    whole = Span(src, 1, 1, 1, 22)
    assert (word_span(whole, "spd").column, word_span(whole, "spd").end_column) == (19, 22)
    assert word_span(whole, "rot_spd").column == 10
    assert word_span(whole, "missing") is whole


def test_robotic_action_constructors_can_be_done(tmp_path):
    main = write(tmp_path, "t.tr", "def robotic_action ::= forwards() | halt()\npercept clear()\n"
                 "tel go()\ngo() { clear() ~> forwards()\n true ~> halt() }\n"
                 "env speed : num\nassume (a) action: do forwards() |- speed = 1\ntask go()\n")
    t = load_theory(str(main))
    assert t.actuated == ("speed",)


def test_actuated_names_must_be_environment_variables(tmp_path):
    main = write(tmp_path, "t.tr", PROGRAM + "env speed : num\nactuated speed, sped\n")
    with pytest.raises(InputError) as info:
        load_theory(str(main))
    (d,) = info.value.diagnostics
    assert "actuated names sped" in d.message and (d.span.line, d.span.column) == (12, 17)
