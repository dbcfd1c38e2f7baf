"""The vacuity check's kept witness (tr_proofs/search/witnesses.py): a kept
lasso replaces the search only when the kernel's witness rule accepts it; a
corrupt, stale, foreign or edited entry is rebuilt, never used, and never
turns an inconsistent theory into a proved one."""

from __future__ import annotations

import os

import pytest

from catalogue import INCONSISTENT_LABELS, INCONSISTENT_LINES, paper_text, with_assumptions, write
from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.kernel.theory import KernelTheory
from tr_proofs.logic.theory import load_theory
from tr_proofs.search import witnesses
from tr_proofs.solver import SolverSettings
from tr_proofs.strategies import theory_vacuity

SETTINGS = SolverSettings()


@pytest.fixture
def cache(tmp_path, monkeypatch):
    directory = tmp_path / "cache"
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(directory))
    return directory


@pytest.fixture
def searches(monkeypatch):
    """How many lasso queries the vacuity search encodes (0: the kept witness served)."""
    calls = []
    original = TraceEncoder.lasso_query

    def counted(self, *args, **kwargs):
        calls.append(args)
        return original(self, *args, **kwargs)

    monkeypatch.setattr(TraceEncoder, "lasso_query", counted)
    return calls


def theory_at(tmp_path, text: str, name: str = "robot.tr"):
    path = write(tmp_path, name, text)
    theory = load_theory(str(path))
    return theory, path


def vacuity(theory):
    return theory_vacuity(theory, theory.task, settings=SETTINGS)


def entries(cache) -> list[str]:
    return sorted(n for n in os.listdir(cache) if n.startswith("witness-")) if cache.is_dir() else []


def test_a_kept_witness_replaces_the_search_and_gives_the_same_verdict(tmp_path, cache, searches):
    theory, _ = theory_at(tmp_path, paper_text())
    first = vacuity(theory)
    assert first.status == "proved" and searches and len(entries(cache)) == 1
    searches.clear()
    again = vacuity(load_theory(theory.path))
    assert searches == []  # no lasso encoded: the kept one went to the kernel
    assert (again.status, again.method) == (first.status, first.method)
    assert again.theorem.rule == "witness" and again.theorem.exists


def test_a_corrupt_entry_is_rebuilt_not_used(tmp_path, cache, searches):
    theory, _ = theory_at(tmp_path, paper_text())
    vacuity(theory)
    [name] = entries(cache)
    path = cache / name
    data = bytearray(path.read_bytes())
    data[-10] ^= 0xFF  # the payload no longer matches its checksum
    path.write_bytes(bytes(data))
    searches.clear()
    out = vacuity(load_theory(theory.path))
    assert out.status == "proved" and searches  # searched again
    searches.clear()
    vacuity(load_theory(theory.path))
    assert searches == []  # and the entry was written again, whole


def test_a_kept_lasso_never_makes_inconsistent_assumptions_proved(tmp_path, cache, searches):
    good, _ = theory_at(tmp_path, paper_text(), "good.tr")
    assert vacuity(good).status == "proved"
    kept = witnesses.kept(KernelTheory.load(good, good.task), 20, SETTINGS)
    assert kept is not None
    bad, _ = theory_at(tmp_path, with_assumptions(paper_text(), *INCONSISTENT_LINES), "bad.tr")
    bad_kt = KernelTheory.load(bad, bad.task)
    # an entry that passes every check of the file (format, key, checksum) yet
    # holds a lasso of another theory: the kernel's witness rule rejects it
    witnesses.keep(bad_kt, 20, SETTINGS, *kept)
    assert witnesses.kept(bad_kt, 20, SETTINGS) is not None
    searches.clear()
    out = theory_vacuity(bad, bad.task, settings=SETTINGS, kernel=bad_kt)
    assert out.status == "refuted" and list(out.labels) == INCONSISTENT_LABELS
    assert searches  # the search ran


def test_an_edited_theory_misses_and_replaces_its_entry(tmp_path, cache, searches):
    theory, path = theory_at(tmp_path, paper_text())
    vacuity(theory)
    before = entries(cache)
    path.write_text(paper_text() + "\n% edited\n", encoding="utf-8")
    edited = load_theory(str(path))
    assert witnesses.kept(KernelTheory.load(edited, edited.task), 20, SETTINGS) is None
    searches.clear()
    assert vacuity(edited).status == "proved" and searches
    assert entries(cache) == before  # the same file, now holding the edited theory's lasso


def test_other_settings_miss_and_smt2_neither_reads_nor_writes(tmp_path, cache, searches):
    theory, _ = theory_at(tmp_path, paper_text())
    vacuity(theory)
    kt = KernelTheory.load(theory, theory.task)
    assert witnesses.kept(kt, 20, SETTINGS) is not None
    assert witnesses.kept(kt, 19, SETTINGS) is None
    assert witnesses.kept(kt, 20, SolverSettings(seed=1)) is None
    smt2 = SolverSettings(smt2_dir=str(tmp_path / "queries"))
    assert witnesses.kept(kt, 20, smt2) is None
    (tmp_path / "queries").mkdir()
    searches.clear()
    out = theory_vacuity(theory, theory.task, settings=smt2)
    assert out.status == "proved" and searches and os.listdir(tmp_path / "queries")
    assert len(entries(cache)) == 1


def test_an_unwritable_cache_directory_only_costs_the_search(tmp_path, monkeypatch, searches):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(blocker / "cache"))
    theory, _ = theory_at(tmp_path, paper_text())
    assert vacuity(theory).status == "proved"
    searches.clear()
    assert vacuity(load_theory(theory.path)).status == "proved" and searches
