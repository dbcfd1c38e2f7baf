"""Parsed files kept on disk (syntax/astcache.py): an unchanged file is read
back, not parsed; an edited file, changed code, a corrupt, stale, foreign or
ill-typed entry is parsed again, never used; a syntax error is never kept."""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
from pathlib import Path

import pytest

from tr_proofs import diskcache
from tr_proofs.diagnostics import InputError
from tr_proofs.lang import ast as A
from tr_proofs.proof import script as S
from tr_proofs.syntax import astcache
from tr_proofs.syntax import parser as P

REPO = Path(__file__).resolve().parents[2]

THEORY = (REPO / "theories" / "bottle_robot.tr").read_text(encoding="utf-8")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


@pytest.fixture
def parses(monkeypatch):
    """How often a theory is really parsed (parser.parse_source called)."""
    calls = []
    real = P.parse_source

    def counting(source, start, *args, **kwargs):
        calls.append(source.path)
        return real(source, start, *args, **kwargs)

    monkeypatch.setattr(P, "parse_source", counting)
    return calls


def entries(cache: Path) -> list[Path]:
    return sorted(cache.glob("ast-*.bin")) if cache.is_dir() else []


def theory_file(tmp_path: Path, text: str = THEORY, name: str = "robot.tr") -> str:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return str(path)


def test_an_unchanged_file_is_read_back_not_parsed(tmp_path, cache, parses):
    path = theory_file(tmp_path)
    first = astcache.parse_module_file(path)
    assert parses == [path] and len(entries(cache)) == 1
    second = astcache.parse_module_file(path)
    assert parses == [path]  # not parsed again
    assert second == first and second.items == first.items
    assert second.span.source.text == THEORY and second.span.source.path == path


def test_an_edited_file_is_parsed_again_and_replaces_its_entry(tmp_path, cache, parses):
    path = theory_file(tmp_path)
    astcache.parse_module_file(path)
    edited = THEORY.replace("init", "init ", 1) + "\n% an edit\n"
    Path(path).write_text(edited, encoding="utf-8")
    tree = astcache.parse_module_file(path)
    assert len(parses) == 2
    assert tree.span.source.text == edited
    assert len(entries(cache)) == 1  # the edited file's entry replaced the old one


def test_an_entry_kept_for_other_text_at_the_same_path_is_not_used(tmp_path, cache, parses):
    """A stale entry: a valid file (header, checksum, owner) whose key is that
    of another text; the tree in it must never be given for this text."""
    path = theory_file(tmp_path)
    other = astcache.parse_module_file(theory_file(tmp_path, THEORY.replace("bottle", "cup"), "other.tr"))
    text = (REPO / "theories" / "bottle_robot.tr").read_text(encoding="utf-8")
    where = astcache.entry_path(text, path, "theory")
    stale_key = astcache.entry_key(text + "% older\n", path, "theory")
    diskcache.write_checked(where, astcache.FORMAT, stale_key, pickle.dumps(other))
    tree = astcache.parse_module_file(path)
    assert "cup" not in repr(tree.items) and tree.span.source.text == text
    assert len(parses) == 2


def test_a_forged_entry_under_the_right_key_is_what_is_read(tmp_path, cache):
    """The converse, showing the test above could fail: an entry under the
    right key is read back as it is (so only the key guards it)."""
    path = theory_file(tmp_path)
    other = astcache.parse_module_file(theory_file(tmp_path, THEORY.replace("bottle", "cup"), "other.tr"))
    where = astcache.entry_path(THEORY, path, "theory")
    diskcache.write_checked(where, astcache.FORMAT, astcache.entry_key(THEORY, path, "theory"), pickle.dumps(other))
    assert "cup" in repr(astcache.parse_module_file(path).items)


@pytest.mark.parametrize("damage", ["flip a payload byte", "truncate", "garbage payload", "another kind", "another format"])
def test_a_corrupt_or_ill_typed_entry_is_rebuilt_never_used(tmp_path, cache, parses, damage):
    path = theory_file(tmp_path)
    fresh = astcache.parse_module_file(path)
    (where,) = entries(cache)
    key = astcache.entry_key(THEORY, path, "theory")
    data = where.read_bytes()
    if damage == "flip a payload byte":
        data = data[:-40] + bytes([data[-40] ^ 0x01]) + data[-39:]
        where.write_bytes(data)
    elif damage == "truncate":
        where.write_bytes(data[: len(data) // 2])
    elif damage == "garbage payload":  # passes the checksum, does not unpickle
        diskcache.write_checked(str(where), astcache.FORMAT, key, b"\x80\x05not a pickle")
    elif damage == "another kind":  # unpickles, but not as a module's tree
        diskcache.write_checked(str(where), astcache.FORMAT, key, pickle.dumps({"items": fresh.items}))
    else:
        diskcache.write_checked(str(where), b"tr-proofs-ast 0", key, pickle.dumps(fresh))
    tree = astcache.parse_module_file(path)
    assert len(parses) == 2  # parsed again
    assert tree == fresh and type(tree) is A.Module
    assert astcache._read(str(where), key, A.Module) == fresh  # and the entry rewritten, valid


def test_changed_code_misses(tmp_path, cache, parses, monkeypatch):
    path = theory_file(tmp_path)
    astcache.parse_module_file(path)
    monkeypatch.setattr(astcache, "code_fingerprint", lambda: "0" * 64)
    astcache.parse_module_file(path)
    assert len(parses) == 2


def test_the_fingerprint_reads_every_module_that_builds_a_tree(tmp_path):
    """Every tr_proofs module loaded while parsing a theory and a script is in
    the fingerprint (but the cache's own file layout, which builds nothing)."""
    code = (
        "import sys\n"
        "from tr_proofs.syntax import astcache\n"
        "from tr_proofs.proof import script as S\n"
        "astcache.parse_module_file('theories/bottle_robot.tr')\n"
        "S.parse_script_file('proofs/turn_regression.trp')\n"
        "print('\\n'.join(m.__file__ for n, m in sys.modules.items() if n.startswith('tr_proofs')))\n"
    )
    env = dict(os.environ, PYTHONPATH=str(REPO), TR_PROOFS_CACHE_DIR=str(tmp_path / "cache"))
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO, env=env, capture_output=True, text=True, check=True)
    loaded = {os.path.realpath(f) for f in done.stdout.split()}
    covered = {os.path.realpath(f) for f in astcache.fingerprinted_files()}
    assert os.path.realpath(diskcache.__file__) in loaded
    assert loaded - covered == {os.path.realpath(diskcache.__file__)}
    assert any(f.endswith("teleor.lark") for f in covered) and any(f.endswith("proof.lark") for f in covered)


def test_a_fingerprinted_file_changes_the_fingerprint(tmp_path, monkeypatch):
    package = tmp_path / "pkg"
    for f in astcache.fingerprinted_files():
        target = package / os.path.relpath(f, astcache._PACKAGE)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes(Path(f).read_bytes())
    monkeypatch.setattr(astcache, "_PACKAGE", str(package))
    astcache.code_fingerprint.cache_clear()
    try:
        before = astcache.code_fingerprint()
        grammar = package / "syntax" / "teleor.lark"
        grammar.write_text(grammar.read_text(encoding="utf-8") + "\n// changed\n", encoding="utf-8")
        astcache.code_fingerprint.cache_clear()
        assert astcache.code_fingerprint() != before
    finally:
        monkeypatch.undo()
        astcache.code_fingerprint.cache_clear()


def test_a_syntax_error_is_never_kept(tmp_path, cache, parses):
    path = theory_file(tmp_path, THEORY + "\nthis is not ( a theory\n")
    messages = []
    for _ in range(2):
        with pytest.raises(InputError) as err:
            astcache.parse_module_file(path)
        messages.append(str(err.value))
    assert len(parses) == 2 and messages[0] == messages[1]
    assert entries(cache) == []


def test_an_unwritable_cache_directory_only_costs_the_parse(tmp_path, monkeypatch, parses):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(blocker / "cache"))
    path = theory_file(tmp_path)
    assert astcache.parse_module_file(path) == astcache.parse_module_file(path)
    assert len(parses) == 2


def test_the_least_recently_used_entries_are_removed(tmp_path, cache, monkeypatch):
    monkeypatch.setattr(astcache, "MAX_ENTRIES", 2)
    paths = [theory_file(tmp_path, THEORY, f"t{i}.tr") for i in range(3)]
    for p in paths:
        astcache.parse_module_file(p)
    kept = entries(cache)
    assert len(kept) == 2
    assert not os.path.exists(astcache.entry_path(THEORY, paths[0], "theory"))


@pytest.mark.parametrize("name", sorted(p.name for p in (REPO / "proofs").glob("*.trp")))
def test_a_script_read_back_is_the_script_parsed(tmp_path, cache, monkeypatch, name):
    path = os.path.relpath(REPO / "proofs" / name)
    fresh = S.parse_script_file(path)

    def no_parse(*args, **kwargs):
        raise AssertionError("parsed again")

    monkeypatch.setattr(S, "parse_script_text", no_parse)
    kept = S.parse_script_file(path)
    assert type(kept) is S.ProofScript
    for f in ("path", "theory_path", "theory_span", "task", "items", "imports"):
        assert getattr(kept, f) == getattr(fresh, f), f
    assert kept.source.text == fresh.source.text and kept.source.path == fresh.source.path
    assert kept.theory_span.source is kept.source  # spans still share their source


@pytest.mark.parametrize("name", sorted(p.name for p in (REPO / "theories").glob("*.tr")))
def test_a_theory_read_back_is_the_theory_parsed(cache, parses, name):
    path = os.path.relpath(REPO / "theories" / name)
    fresh = astcache.parse_module_file(path)
    kept = astcache.parse_module_file(path)
    assert len(parses) == 1
    assert kept == fresh and kept.items == fresh.items
    assert repr(kept.items) == repr(fresh.items)
