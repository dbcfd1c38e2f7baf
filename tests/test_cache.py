"""The proof cache (tr_proofs/cache.py): an unchanged theorem is taken from
the cache, every input of a verdict is in its key (an edited assumption, a
deleted label, a changed define, another encoding version each force a
re-check, and a claim made false is reported false), entries that do not read
are ignored, and the command line's run level replays only unchanged runs."""

from __future__ import annotations

import json
import threading
from pathlib import Path

import pytest

from tr_proofs import cache as C
from tr_proofs.cache import checking as CC
from tr_proofs.cache.checking import check_script_cached
from tr_proofs.solver import SolverSettings

REPO = Path(__file__).resolve().parent.parent

# two rules, an env variable and three assumptions (also the editor tests' theory)
THEORY = (REPO / "tests" / "data" / "two_rules.tr").read_text(encoding="utf-8")

SCRIPT = """\
theory "t.tr"

define one = x' = 1

theorem first_acts: G(active(t(), 1) => do a())
proof
  fix i
  assume h: active(t(), 1) at i
  show do a() at i by (Action)
qed

theorem always_one: G one
proof
  fix i
  have acts: (do a() or do b()) at i by (Action)
  show one at i by (ax), (bx)
qed
"""


@pytest.fixture
def work(tmp_path):
    (tmp_path / "t.tr").write_text(THEORY, encoding="utf-8")
    (tmp_path / "s.trp").write_text(SCRIPT, encoding="utf-8")
    return tmp_path


def check(work, store):
    result, files = check_script_cached(str(work / "s.trp"), SolverSettings(timeout=30), store)
    return {t.name: t.status for t in result.theorems}, set(result.reused), result


def edit(path: Path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new), encoding="utf-8")


def test_an_unchanged_script_is_not_re_proved(work, tmp_path, monkeypatch):
    store = C.ProofCache(tmp_path / "cache")
    assert check(work, store)[:2] == ({"first_acts": "proved", "always_one": "proved"}, set())
    proved = []
    real = CC.Checker.check_theorem
    monkeypatch.setattr(CC.Checker, "check_theorem", lambda self, spec: proved.append(spec.name) or real(self, spec))
    statuses, reused, result = check(work, store)
    assert statuses == {"first_acts": "proved", "always_one": "proved"}
    assert reused == {"first_acts", "always_one"} and proved == []
    # what the step table prints is what the kernel's run recorded
    rec = {t.name: t for t in result.theorems}["always_one"]
    assert list(rec.theorem.labels) == ["(Action)", "(ax)", "(bx)"]
    assert [s.line for s in rec.steps] == [14, 15, 16]


def test_editing_one_theorem_re_proves_only_that_one(work, tmp_path):
    store = C.ProofCache(tmp_path / "cache")
    check(work, store)
    edit(work / "s.trp", "  show one at i by (ax), (bx)", "  % a comment\n  show one at i by (ax), (bx)")
    statuses, reused, result = check(work, store)
    assert reused == {"first_acts"} and statuses["always_one"] == "proved"
    # a line added in the theorem above a cached one moves its records with it
    edit(work / "s.trp", "  fix i\n  assume h", "  % a comment\n  fix i\n  assume h")
    statuses, reused, result = check(work, store)
    assert reused == {"always_one"}
    rec = {t.name: t for t in result.theorems}["always_one"]
    assert rec.line == 13 and [s.line for s in rec.steps] == [15, 16, 18]


@pytest.mark.parametrize("where,old,new", [
    ("t.tr", "do a() |- x = 1", "do a() |- x = 2"),  # an assumption's text
    ("t.tr", "assume (bx) action: do b() |- x = 1\n", ""),  # a label deleted
    ("s.trp", "define one = x' = 1", "define one = x' = 2"),  # a define
], ids=["assumption", "label", "define"])
def test_a_changed_input_forces_a_re_check_and_a_false_claim_stays_false(work, tmp_path, where, old, new):
    store = C.ProofCache(tmp_path / "cache")
    assert check(work, store)[0]["always_one"] == "proved"
    edit(work / where, old, new)
    statuses, reused, _ = check(work, store)
    assert "always_one" not in reused
    assert statuses["always_one"] == "failed"


def test_another_encoding_version_forces_a_re_check(work, tmp_path, monkeypatch):
    from tr_proofs.encode.state import TheoryEncoding

    store = C.ProofCache(tmp_path / "cache")
    check(work, store)
    monkeypatch.setattr(TheoryEncoding, "VERSION", TheoryEncoding.VERSION + "-next")
    C.code_fingerprint.cache_clear()
    try:
        assert check(work, store)[1] == set()
    finally:
        monkeypatch.undo()
        C.code_fingerprint.cache_clear()
    assert check(work, store)[1] == {"first_acts", "always_one"}


def test_other_settings_are_another_key(work, tmp_path):
    store = C.ProofCache(tmp_path / "cache")
    check(work, store)
    result, _ = check_script_cached(str(work / "s.trp"), SolverSettings(timeout=31), store)
    assert result.reused == []


def test_corrupt_or_misfiled_entries_are_ignored(work, tmp_path):
    store = C.ProofCache(tmp_path / "cache")
    check(work, store)
    entries = sorted((tmp_path / "cache" / "theorem").rglob("*.json"))
    assert len(entries) == 2
    entries[0].write_text("{not json", encoding="utf-8")
    data = json.loads(entries[1].read_text(encoding="utf-8"))
    data["key"] = "0" * 64  # an entry stored under another key
    entries[1].write_text(json.dumps(data), encoding="utf-8")
    statuses, reused, _ = check(work, store)
    assert reused == set() and set(statuses.values()) == {"proved"}


def test_concurrent_writers_never_leave_half_an_entry(tmp_path):
    store = C.ProofCache(tmp_path / "cache")
    big = {"blob": "x" * 200_000}
    seen_bad = []

    def writer():
        for _ in range(20):
            store.put("theorem", "ab" * 32, big)

    def reader():
        for _ in range(200):
            value = C.ProofCache(tmp_path / "cache").get("theorem", "ab" * 32)
            if value is not None and value != big:
                seen_bad.append(value)

    threads = [threading.Thread(target=writer) for _ in range(2)] + [threading.Thread(target=reader)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert seen_bad == [] and store.get("theorem", "ab" * 32) == big
    assert not [p for p in (tmp_path / "cache").rglob(".tmp-*")]


def test_the_cache_directory_follows_xdg(monkeypatch, tmp_path):
    monkeypatch.delenv("TR_PROOFS_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert C.cache_dir() == tmp_path / "tr-proofs"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert C.cache_dir() == tmp_path / "home" / ".cache" / "tr-proofs"


@pytest.fixture
def tr_prove(cli):
    """``tr-prove ARGS`` (in this process) with the proof cache on, in ``cache_dir``."""
    return lambda args, cache_dir: cli(*args, env={"TR_PROOFS_CACHE_DIR": cache_dir, "TR_PROOFS_NO_CACHE": None})


def test_the_command_replays_an_unchanged_run_and_no_cache_bypasses_it(work, tmp_path, tr_prove):
    cache_dir = tmp_path / "cache"
    script = str(work / "s.trp")
    none = tr_prove(["check", "--no-cache", script], cache_dir)
    # no verdict kept (the directory may hold the parser's tables, syntax/tables.py)
    assert none.returncode == 0 and not any((cache_dir / kind).exists() for kind in ("run", "theorem", "vacuity"))
    cold = tr_prove(["check", script], cache_dir)
    warm = tr_prove(["check", script], cache_dir)
    assert cold.returncode == warm.returncode == 0
    assert warm.stdout == cold.stdout and "from the proof cache" in warm.stderr
    edit(work / "t.tr", "do a() |- x = 1", "do a() |- x = 2")
    changed = tr_prove(["check", script], cache_dir)
    assert changed.returncode == 1 and "from the proof cache" not in changed.stderr
    assert "always_one (line 12): failed" in changed.stdout


def test_obligations_replays_an_unchanged_theory_only(work, tmp_path, tr_prove):
    cache_dir = tmp_path / "cache"
    theory = str(work / "t.tr")
    cold = tr_prove(["obligations", "--jobs", "1", theory], cache_dir)
    warm = tr_prove(["obligations", "--jobs", "1", theory], cache_dir)
    assert warm.returncode == cold.returncode and warm.stdout == cold.stdout and "from the proof cache" in warm.stderr
    other = tr_prove(["obligations", "--jobs", "1", "--bound", "5", theory], cache_dir)
    assert "from the proof cache" not in other.stderr
    edit(work / "t.tr", "assume (seen) sensor: x > 5 |- bel p()\n", "")
    changed = tr_prove(["obligations", "--jobs", "1", theory], cache_dir)
    # discharged again (the verdicts may be the same: only the times would differ)
    assert "from the proof cache" not in changed.stderr
    again = tr_prove(["obligations", "--jobs", "1", theory], cache_dir)
    assert "from the proof cache" in again.stderr and again.stdout == changed.stdout



def test_obligations_with_a_picture_or_a_page_is_run_not_replayed(work, tmp_path, tr_prove):
    # a replay prints the recorded run and writes no files: --graph and --html
    # must not be answered from the cache, or the second run writes nothing
    cache_dir = tmp_path / "cache"
    theory = str(work / "t.tr")
    assert tr_prove(["obligations", "--jobs", "1", theory], cache_dir).returncode in (0, 1)
    page = tmp_path / "page"
    again = tr_prove(["obligations", "--jobs", "1", "--html", str(page), theory], cache_dir)
    assert "from the proof cache" not in again.stderr and (page / "index.html").is_file()
    dot = tmp_path / "rules.dot"
    again = tr_prove(["obligations", "--jobs", "1", "--graph", str(dot), theory], cache_dir)
    assert "from the proof cache" not in again.stderr and dot.is_file()

CITING = """
theorem uses_first: G(active(t(), 1) => do a())
proof
  fix i
  assume h: active(t(), 1) at i
  have l: (active(t(), 1) => do a()) at i from first_acts
  show do a() at i from l, h
qed
"""


def test_a_theorem_that_names_a_cached_one_checks_it_again_or_takes_it_from_the_session(work, tmp_path):
    (work / "s.trp").write_text(SCRIPT + CITING, encoding="utf-8")
    store = C.ProofCache(tmp_path / "cache")
    assert check(work, store)[0] == {"first_acts": "proved", "always_one": "proved", "uses_first": "proved"}
    edit(work / "s.trp", "  show do a() at i from l, h", "  % again\n  show do a() at i from l, h")
    # without a session: first_acts is checked again, to be a kernel theorem uses_first can cite
    statuses, reused, _ = check(work, store)
    assert reused == {"always_one"} and statuses["uses_first"] == "proved"
    session: dict = {}
    run = lambda: check_script_cached(str(work / "s.trp"), SolverSettings(timeout=30), store, session=session)[0]
    run()  # everything from the cache: no kernel theorem in the session yet
    edit(work / "s.trp", "  % again\n", "  % and again\n")
    assert set(run().reused) == {"always_one"}  # first_acts checked again, its theorem kept in the session
    edit(work / "s.trp", "  % and again\n", "  % and once more\n")
    result = run()
    assert set(result.reused) == {"first_acts", "always_one"}
    assert {t.name: t.status for t in result.theorems}["uses_first"] == "proved"


def test_a_cancelled_check_stops_before_its_next_theorem(work, tmp_path):
    asked = []

    def cancelled():
        asked.append(1)
        return len(asked) > 1  # the document changed after the first theorem

    with pytest.raises(CC.Cancelled):
        check_script_cached(str(work / "s.trp"), SolverSettings(timeout=30), C.ProofCache(tmp_path / "cache"),
                            cancelled=cancelled)
    assert len(asked) == 2


def test_a_run_key_changes_with_z3_and_with_the_sources(work, monkeypatch):
    files = [str(work / "s.trp")]
    key = C.run_key("check", {}, files)
    assert key is not None and key == C.run_key("check", {}, files)
    monkeypatch.setattr(C, "installed_z3", lambda: "z3_solver-9.9.dist-info")
    assert C.run_key("check", {}, files) not in (None, key)
    monkeypatch.setattr(C, "installed_z3", lambda: None)
    assert C.run_key("check", {}, files) is None  # Z3 not identified: no run is replayed
    monkeypatch.undo()
    monkeypatch.setattr(C, "source_fingerprint", lambda: "another program")
    assert C.run_key("check", {}, files) != key
