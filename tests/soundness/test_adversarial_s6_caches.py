"""Adversarial review, session 6 (the three run-level findings were on d7fbdcf; fixed in tr_proofs/cache): the caches on disk (the proof cache's run
level, the syntax trees of parsed files, the parser's tables, the compiled
dataclass code) must never give back what the files no longer say."""

from __future__ import annotations

import os
from pathlib import Path


REPO = Path(__file__).resolve().parents[2]

# tests/data/two_rules.tr without its action assumption (bx), which the
# imported file gives: with x = 1, `G x' = 1` holds; with x = 2 it does not
PROGRAM = (REPO / "tests" / "data" / "two_rules.tr").read_text(encoding="utf-8")
MAIN = PROGRAM.replace("assume (bx) action: do b() |- x = 1\n", "").replace("task t()", 'import "bx.tr"\ntask t()')
BX_TRUE = "assume (bx) action: do b() |- x = 1\n"
BX_FALSE = "assume (bx) action: do b() |- x = 2\n"



def _script(theory: str, value: int) -> str:
    """A proof script of `G x' = VALUE` from the actions' assertions (ax), (bx)."""
    return (f'theory "{theory}"\n\ntheorem always_{value}: G x\' = {value}\nproof\n  fix i\n'
            f"  have acts: (do a() or do b()) at i by (Action)\n  show x' = {value} at i by (ax), (bx)\nqed\n")


def _point(link: Path, target: str) -> None:
    """Make the symlink ``link`` name ``target`` (made or retargeted)."""
    if os.path.lexists(link):
        os.unlink(link)
    os.symlink(target, link)


def _cached_env(tmp_path: Path) -> dict:
    return {"TR_PROOFS_NO_CACHE": None, "TR_PROOFS_CACHE_DIR": tmp_path / "cache",
            "XDG_CACHE_HOME": tmp_path / "xdg"}


def test_a_retargeted_symlinked_import_is_not_replayed(tmp_path, cli):
    assert "assume (bx)" not in MAIN
    (tmp_path / "main.tr").write_text(MAIN, encoding="utf-8")
    (tmp_path / "bx_true.tr").write_text(BX_TRUE, encoding="utf-8")
    (tmp_path / "bx_false.tr").write_text(BX_FALSE, encoding="utf-8")
    _point(tmp_path / "bx.tr", "bx_true.tr")
    (tmp_path / "s.trp").write_text(_script("main.tr", 1), encoding="utf-8")
    env = _cached_env(tmp_path)
    first = cli("check", tmp_path / "s.trp", env=env)
    assert first.returncode == 0, first.stdout + first.stderr
    # the same file name now leads to the false assumption
    _point(tmp_path / "bx.tr", "bx_false.tr")
    fresh = cli("check", "--no-cache", tmp_path / "s.trp", env=env)
    assert fresh.returncode == 1, fresh.stdout + fresh.stderr
    again = cli("check", tmp_path / "s.trp", env=env)
    assert again.returncode == 1, again.stdout + again.stderr


def test_a_replayed_error_names_the_script_as_this_run_spells_it(tmp_path, cli):
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "t.tr").write_text(PROGRAM, encoding="utf-8")
    (sub / "s.trp").write_text(_script("t.tr", 2), encoding="utf-8")
    env = _cached_env(tmp_path)
    first = cli("check", "s.trp", env=env, cwd=sub)
    assert first.returncode == 1 and "s.trp:7:20: error:" in first.stdout + first.stderr
    again = cli("check", os.path.join("sub", "s.trp"), env=env, cwd=tmp_path)
    assert again.returncode == 1
    located = [line for line in (again.stdout + again.stderr).splitlines() if ": error:" in line]
    assert located and all(line.startswith(os.path.join("sub", "s.trp") + ":") for line in located), located


# the same theory with a system assumption that carries x' to the next x:
# with (bx) x = 1 the regression of rule 2 is refuted at once, with x = 7 the
# sensor assertion (seen) makes rule 1 active after b() and no lasso refutes it
CARRY = "assume (carry) system: forall K. G(x' = K => X(x = K))\n"
BX_SEVEN = "assume (bx) action: do b() |- x = 7\n"


def test_obligations_after_a_retargeted_symlinked_import_are_not_replayed(tmp_path, cli):
    import json

    (tmp_path / "main.tr").write_text(MAIN.replace('import "bx.tr"', CARRY + 'import "bx.tr"'), encoding="utf-8")
    (tmp_path / "bx_one.tr").write_text(BX_TRUE, encoding="utf-8")
    (tmp_path / "bx_seven.tr").write_text(BX_SEVEN, encoding="utf-8")
    _point(tmp_path / "bx.tr", "bx_one.tr")
    env = _cached_env(tmp_path)

    def statuses(*extra):
        ran = cli("obligations", tmp_path / "main.tr", "--json", "--jobs", "1", *extra, env=env)
        assert ran.returncode in (0, 1), ran.stderr
        return {o["id"]: o["status"] for o in json.loads(ran.stdout)["obligations"]}

    before = statuses()
    _point(tmp_path / "bx.tr", "bx_seven.tr")
    fresh = statuses("--no-cache")
    assert fresh != before  # the retargeted import changes a verdict
    assert statuses() == fresh


def test_an_import_two_levels_down_edited_in_place_is_read_again(tmp_path, monkeypatch):
    """The kept syntax trees are keyed by text: an edit of the same size that
    keeps the modification time, two imports down, and a symlink retargeted
    under the same name are both seen (held on main d7fbdcf)."""
    from tr_proofs.lang.printer import print_formula
    from tr_proofs.logic.theory import load_theory

    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(tmp_path / "cache"))
    (tmp_path / "main.tr").write_text(MAIN.replace('import "bx.tr"', 'import "mid.tr"'), encoding="utf-8")
    (tmp_path / "mid.tr").write_text('import "bx.tr"\n', encoding="utf-8")
    bx = tmp_path / "bx.tr"
    bx.write_text(BX_TRUE, encoding="utf-8")

    def bx_formula():
        (a,) = [a for a in load_theory(str(tmp_path / "main.tr")).assumptions if a.tag == "(bx)"]
        return print_formula(a.formula)

    assert "x = 1" in bx_formula()
    stat = os.stat(bx)
    bx.write_text(BX_TRUE.replace("x = 1", "x = 3"), encoding="utf-8")  # the same size
    os.utime(bx, ns=(stat.st_atime_ns, stat.st_mtime_ns))
    assert os.stat(bx).st_size == stat.st_size
    assert "x = 3" in bx_formula()
    (tmp_path / "bx_seven.tr").write_text(BX_SEVEN, encoding="utf-8")
    _point(bx, "bx_seven.tr")
    assert "x = 7" in bx_formula()
