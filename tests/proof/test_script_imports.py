"""`import "other.trp"` in a proof script: the other script is checked once,
its proved theorems about the same theory and task are citable by name, and
anything else (a cycle, another theory, an unproved theorem) is refused."""

from __future__ import annotations

from pathlib import Path

import pytest

from tr_proofs.cli import main
from tr_proofs.diagnostics import InputError
from tr_proofs.proof.checker import check_script

from conftest import PROOFS, THEORIES

PAPER = PROOFS / "turn_regression.trp"
BOTTLE = THEORIES / "bottle_robot.tr"


def lemma_script() -> str:
    """turn_regression.trp without its second theorem (rule4_regresses)."""
    text = PAPER.read_text().replace('"../theories/bottle_robot.tr"', f'"{BOTTLE}"')
    return text[:text.index("% The regression obligation itself")]


def regression_script(imports: str, theory: Path = BOTTLE) -> str:
    second = PAPER.read_text()
    second = second[second.index("theorem rule4_regresses"):]
    return f'theory "{theory}"\n{imports}\ndefine sees_bottle = exists D, R. bel see(bottle, D, R)\n\n' + second


def test_an_imported_theorem_is_cited_by_name(tmp_path):
    (tmp_path / "lemma.trp").write_text(lemma_script())
    main_script = tmp_path / "main.trp"
    main_script.write_text(regression_script('import "lemma.trp"'))
    result = check_script(str(main_script))
    assert result.ok(), [d.render() for d in result.errors]
    th = result.theorems[0]
    assert th.name == "rule4_regresses" and th.status == "proved"
    assert "(4)" in th.theorem.labels  # the imported proof's assumptions are the theorem's


def test_without_the_import_the_name_is_unknown(tmp_path):
    main_script = tmp_path / "main.trp"
    main_script.write_text(regression_script(""))
    result = check_script(str(main_script))
    assert not result.ok() and "no fact or theorem named turn_sees_bottle" in result.errors[0].message


def test_an_unproved_imported_theorem_cannot_be_cited(tmp_path):
    (tmp_path / "lemma.trp").write_text(lemma_script().replace("show not sees_bottle at j by (6)", "sorry"))
    main_script = tmp_path / "main.trp"
    main_script.write_text(regression_script('import "lemma.trp"'))
    result = check_script(str(main_script))
    assert not result.ok()
    assert "imported from lemma.trp, is sorry there, not proved" in result.errors[0].message
    assert any("does not prove turn_sees_bottle (sorry)" in w.message for w in result.warnings)


def test_an_import_cycle_is_bad_input(tmp_path, capsys):
    (tmp_path / "a.trp").write_text(f'theory "{BOTTLE}"\nimport "b.trp"\ntheorem ta: true\nproof\n  sorry\nqed\n')
    (tmp_path / "b.trp").write_text(f'theory "{BOTTLE}"\nimport "a.trp"\ntheorem tb: true\nproof\n  sorry\nqed\n')
    with pytest.raises(InputError) as exc:
        check_script(str(tmp_path / "a.trp"))
    assert "the imports form a cycle: a.trp -> b.trp -> a.trp" in str(exc.value)
    assert main(["check", str(tmp_path / "a.trp")]) == 2


def test_an_import_about_another_theory_is_bad_input(tmp_path):
    (tmp_path / "lemma.trp").write_text(lemma_script())
    main_script = tmp_path / "main.trp"
    main_script.write_text(regression_script('import "lemma.trp"', THEORIES / "bottle_approach.tr"))
    with pytest.raises(InputError) as exc:
        check_script(str(main_script))
    assert "a script imports theorems about its own theory and task only" in str(exc.value)


def test_a_script_imported_twice_is_checked_once(tmp_path, monkeypatch):
    from tr_proofs.proof import checker as C

    (tmp_path / "lemma.trp").write_text(lemma_script())
    (tmp_path / "mid.trp").write_text(f'theory "{BOTTLE}"\nimport "lemma.trp"\ntheorem mid: true\nproof\n  sorry\nqed\n')
    main_script = tmp_path / "main.trp"
    main_script.write_text(regression_script('import "lemma.trp"\nimport "mid.trp"'))
    seen = []
    original = C.Checker._check_import
    monkeypatch.setattr(C.Checker, "_check_import", lambda self, imp, path: seen.append(Path(path).name) or original(self, imp, path))
    result = check_script(str(main_script))
    assert result.theorems[0].status == "proved"
    assert sorted(seen) == ["lemma.trp", "mid.trp"]
