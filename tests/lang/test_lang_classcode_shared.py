"""The shared table of dataclass methods (lang/classcode.py's ``dataclass``,
used by the encoder, checker, runtime and program model): a warm table
compiles nothing and gives the code ``dataclasses`` compiles itself; a changed
class compiles its new texts and the table drops its old ones, keeping the
other modules'; a corrupt table is ignored; the classes of every module using
it are the same cold, warm and without any table."""

from __future__ import annotations

import dataclasses
import json
import marshal
import os
import subprocess
import sys
from pathlib import Path
from typing import Optional

import pytest

from tr_proofs import diskcache
from tr_proofs.lang import classcode

REPO = Path(__file__).resolve().parents[2]

METHODS = ("__init__", "__repr__", "__eq__", "__hash__", "__setattr__", "__delattr__")


def code_of(cls) -> list:
    out = []
    for name in METHODS:
        f = cls.__dict__.get(name)
        if f is None:
            continue
        f = getattr(f, "__wrapped__", f)
        c = f.__code__
        out.append((name, c.co_code, c.co_consts, c.co_names, c.co_varnames, c.co_freevars, c.co_flags, c.co_qualname))
    return out


def make(decorate, module: str, extra: bool = False):
    """A frozen class of ``module`` (its ``__module__`` set before decorating, as
    a class statement in that module would); ``extra`` adds a field."""
    ns = {"__annotations__": {"name": str, "span": Optional[str]},
          "span": dataclasses.field(default=None, compare=False)}
    if extra:
        ns["__annotations__"]["more"] = int
        ns["more"] = 0
    ns["__module__"] = module
    return decorate(type("Node", (), ns), dict(frozen=True))


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(tmp_path / "tr-proofs"))
    return tmp_path / "tr-proofs"


def plain(cls, options):
    return dataclasses.dataclass(cls, **options)


def test_a_warm_table_compiles_nothing_and_gives_dataclasses_own_code(cache):
    cold = classcode.SharedClassCode("sample")
    cold_cls = make(cold.dataclass, "m1")
    assert cold.compiled > 0 and cold.stale()
    cold.save()
    warm = classcode.SharedClassCode("sample")
    warm_cls = make(warm.dataclass, "m1")
    assert warm.compiled == 0 and not warm.stale()
    assert code_of(warm_cls) == code_of(cold_cls) == code_of(make(plain, "m1"))
    a = warm_cls("x", span="here")
    assert a == warm_cls("x") and hash(a) == hash(warm_cls("x")) and repr(a) == "Node(name='x', span='here')"
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.name = "y"
    assert "exec" not in vars(dataclasses)  # the hook is gone after each class


def test_a_changed_class_compiles_its_new_texts_and_drops_its_old_ones(cache):
    first = classcode.SharedClassCode("sample")
    make(first.dataclass, "m1")
    make(first.dataclass, "m2")
    first.save()
    old_m1 = set(first.used["m1"])
    changed = classcode.SharedClassCode("sample")
    cls = make(changed.dataclass, "m1", extra=True)  # m1's class has a new field; m2 is not imported
    assert changed.compiled > 0  # its new __init__ (and friends) are compiled, not looked up
    assert cls("x", more=2).more == 2 and code_of(cls) == code_of(make(plain, "m1", extra=True))
    changed.save()
    table = diskcache.read_table(changed.path, classcode.FORMAT, changed.key)
    assert set(table) == {"m1", "m2"}
    assert set(table["m1"]) == set(changed.used["m1"]) != old_m1  # m1's old texts dropped
    assert set(table["m2"]) == set(first.used["m2"])  # m2's kept, though not used here


def test_a_text_is_the_key_of_its_code(cache):
    """A table entry is used only for exactly its text: a code planted for one
    text is given for that text (so the key is what guards it) and never for
    another."""
    probe = classcode.SharedClassCode("sample")
    make(probe.dataclass, "m1")
    repr_text = next(t for t in probe.used["m1"] if "__repr__" in t)
    planted = compile("def __create_fn__(*a, **k):\n    def __repr__(self):\n        return 'planted'\n    return __repr__\n",
                      "<string>", "exec", dont_inherit=True)
    payload = marshal.dumps({"m1": {repr_text: planted}})
    diskcache.write_checked(probe.path, classcode.FORMAT, probe.key, payload)
    same = classcode.SharedClassCode("sample")
    assert repr(make(same.dataclass, "m1")("x")) == "planted"
    other = classcode.SharedClassCode("sample")
    assert repr(make(other.dataclass, "m1", extra=True)("x")) == "Node(name='x', span=None, more=0)"


@pytest.mark.parametrize("damage", ["truncate", "garbage", "not-a-table", "not-code"])
def test_a_corrupt_table_is_ignored(cache, damage):
    table = classcode.SharedClassCode("sample")
    make(table.dataclass, "m1")
    table.save()
    data = open(table.path, "rb").read()
    if damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "garbage":
        data = data[:-50] + bytes(50)
    else:
        payload = marshal.dumps(["a list"] if damage == "not-a-table" else {"m1": {t: "not code" for t in table.used["m1"]}})
        data = b"\n".join([classcode.FORMAT, table.key.encode(), diskcache.checksum(payload), payload])
    with open(table.path, "wb") as fh:
        fh.write(data)
    again = classcode.SharedClassCode("sample")
    cls = make(again.dataclass, "m1")
    assert again.compiled == table.compiled
    assert code_of(cls) == code_of(make(plain, "m1"))


PROBE = """
import dataclasses, hashlib, json, sys
from tr_proofs.lang import classcode
if sys.argv[1] == "plain":
    classcode.SharedClassCode.dataclass = lambda self, cls, options: dataclasses.dataclass(cls, **options)
import tr_proofs.proof.checker, tr_proofs.commands.check, tr_proofs.commands.lint  # the cold proof's and lint's modules
sys.path.insert(0, sys.argv[2])
from test_lang_classcode_shared import code_of
digest, count = hashlib.sha256(), 0
for name, module in sorted(sys.modules.items()):
    if not name.startswith("tr_proofs.") or getattr(module, "dataclass", None) is not classcode.dataclass:
        continue
    for cname, cls in sorted(vars(module).items()):
        if isinstance(cls, type) and cls.__module__ == name and dataclasses.is_dataclass(cls):
            digest.update(repr((name, cname, code_of(cls))).encode())
            count += 1
shared = classcode._shared
print(json.dumps({"compiled": shared.compiled if shared else None, "classes": count, "digest": digest.hexdigest()}))
"""


def test_the_classes_of_the_modules_using_it_are_the_same_cold_warm_and_without_the_table(cache):
    env = dict(os.environ, PYTHONPATH=str(REPO), TR_PROOFS_CACHE_DIR=str(cache))

    def run(mode: str) -> dict:
        done = subprocess.run([sys.executable, "-c", PROBE, mode, str(Path(__file__).parent)], cwd=REPO, env=env,
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    cold, warm, plain_run = run("table"), run("table"), run("plain")
    assert cold["classes"] >= 50 and cold["compiled"] > 150 and warm["compiled"] == 0
    assert cold["digest"] == warm["digest"] == plain_run["digest"]
    assert cold["classes"] == warm["classes"] == plain_run["classes"]
