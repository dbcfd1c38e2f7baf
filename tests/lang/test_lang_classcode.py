"""The dataclass methods kept on disk (lang/classcode.py), per module and in
the shared table: a warm table compiles nothing and gives the very code, and
so the very classes, that ``dataclasses`` compiles itself; a corrupt table is
ignored."""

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


def make_classes(decorate):
    """Two classes shaped like the AST's (frozen, a span that is not compared
    and keyword-only, a field with a default that is not compared)."""

    @decorate(frozen=True)
    class Node:
        span: Optional[str] = dataclasses.field(default=None, compare=False, repr=False, kw_only=True)

    @decorate(frozen=True)
    class Leaf(Node):
        name: str
        text: str = dataclasses.field(default="", compare=False)

    return Node, Leaf


def code_of(cls) -> list:
    out = []
    for name in METHODS:
        f = cls.__dict__.get(name)
        if f is None:  # a class that is not frozen has no __setattr__ of its own
            out.append((name, None))
            continue
        f = getattr(f, "__wrapped__", f)  # __repr__ is wrapped by reprlib's recursion guard
        code = f.__code__
        out.append((name, code.co_code, code.co_consts, code.co_names, code.co_varnames, code.co_freevars,
                    code.co_flags, code.co_filename, code.co_qualname, code.co_linetable,
                    repr(f.__annotations__), repr(f.__defaults__), repr(f.__kwdefaults__)))
    return out


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TR_PROOFS_CACHE_DIR", str(tmp_path / "tr-proofs"))
    return tmp_path / "tr-proofs"


def test_a_warm_table_compiles_nothing_and_gives_dataclasses_own_code(cache):
    cold = classcode.ClassCode("sample")
    cold_classes = make_classes(cold.dataclass)
    assert cold.compiled == 2 * len(METHODS)
    cold.save()
    warm = classcode.ClassCode("sample")
    warm_classes = make_classes(warm.dataclass)
    assert warm.compiled == 0
    plain_classes = make_classes(dataclasses.dataclass)
    for cold_cls, warm_cls, plain_cls in zip(cold_classes, warm_classes, plain_classes):
        assert code_of(warm_cls) == code_of(cold_cls) == code_of(plain_cls)
    assert "exec" not in vars(dataclasses)  # the hook is gone after each class


def test_the_classes_behave_as_dataclasses_make_them(cache):
    table = classcode.ClassCode("sample")
    make_classes(table.dataclass)
    table.save()
    _, Leaf = make_classes(classcode.ClassCode("sample").dataclass)
    _, PlainLeaf = make_classes(dataclasses.dataclass)
    a, b = Leaf("x", "1", span="here"), Leaf("x", "2")
    assert a == b and hash(a) == hash(b) == hash(PlainLeaf("x")) and a != Leaf("y")
    assert repr(a) == repr(PlainLeaf("x", "1", span="here")) == "make_classes.<locals>.Leaf(name='x', text='1')"
    with pytest.raises(dataclasses.FrozenInstanceError):
        a.name = "z"
    assert dataclasses.replace(a, name="y") == Leaf("y") and [f.name for f in dataclasses.fields(a)] == ["span", "name", "text"]


def damage_file(path: str, key: str, damage: str, bad_table) -> None:
    """Truncate the table file, overwrite its end, or give it a valid header
    over ``bad_table`` marshalled (a payload that is not a table of code)."""
    data = open(path, "rb").read()
    if damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "garbage":
        data = data[:-50] + bytes(50)
    else:
        payload = marshal.dumps(bad_table)
        data = b"\n".join([classcode.FORMAT, key.encode(), diskcache.checksum(payload), payload])
    with open(path, "wb") as fh:
        fh.write(data)


@pytest.mark.parametrize("damage", ["truncate", "garbage", "not-a-table"])
def test_a_corrupt_table_is_ignored(cache, damage):
    table = classcode.ClassCode("sample")
    make_classes(table.dataclass)
    table.save()
    damage_file(table.path, table.key, damage, ["a list, not a table"])
    again = classcode.ClassCode("sample")
    classes = make_classes(again.dataclass)
    assert again.compiled == 2 * len(METHODS)
    assert code_of(classes[1]) == code_of(make_classes(dataclasses.dataclass)[1])


PROBE = """
import dataclasses, hashlib, json, sys
if sys.argv[1] == "plain":
    from tr_proofs.lang import classcode
    classcode.ClassCode.dataclass = lambda self, cls=None, /, **o: dataclasses.dataclass(cls, **o) if cls else dataclasses.dataclass(**o)
from tr_proofs.lang import ast, formula
sys.path.insert(0, sys.argv[2])
from test_lang_classcode import code_of
digest = hashlib.sha256()
for module in (ast, formula):
    for name, cls in sorted(vars(module).items()):
        if isinstance(cls, type) and cls.__module__ == module.__name__ and dataclasses.is_dataclass(cls):
            digest.update(repr((name, code_of(cls))).encode())
print(json.dumps({"compiled": ast._classes.compiled + formula._classes.compiled, "digest": digest.hexdigest()}))
"""


def run_probe(probe: str, mode: str, cache) -> dict:
    """The JSON ``probe`` prints, run in a fresh Python with ``mode`` ("table"
    or "plain") and this directory (for ``code_of``) as its arguments."""
    env = dict(os.environ, PYTHONPATH=str(REPO), TR_PROOFS_CACHE_DIR=str(cache))
    done = subprocess.run([sys.executable, "-c", probe, mode, str(Path(__file__).parent)], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)


def test_the_syntax_trees_classes_are_the_same_cold_warm_and_without_the_table(cache):
    cold, warm, plain = (run_probe(PROBE, mode, cache) for mode in ("table", "table", "plain"))
    assert cold["compiled"] > 500 and warm["compiled"] == 0
    assert cold["digest"] == warm["digest"] == plain["digest"]

# --------------------------------------------------------------------------
# the shared table (classcode.dataclass, used by the encoder, checker,
# runtime and program model): a warm table compiles nothing; a changed class
# compiles its new texts and the table drops its old ones, keeping the other
# modules'; a text is the key of its code; a corrupt table is ignored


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


def plain(cls, options):
    return dataclasses.dataclass(cls, **options)


def test_a_warm_shared_table_compiles_nothing_and_gives_dataclasses_own_code(cache):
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


def test_a_changed_class_compiles_its_new_texts_and_the_shared_table_drops_its_old_ones(cache):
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


def test_a_text_is_the_key_of_its_code_in_the_shared_table(cache):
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
def test_a_corrupt_shared_table_is_ignored(cache, damage):
    table = classcode.SharedClassCode("sample")
    make(table.dataclass, "m1")
    table.save()
    damage_file(table.path, table.key, damage,
                ["a list"] if damage == "not-a-table" else {"m1": {t: "not code" for t in table.used["m1"]}})
    again = classcode.SharedClassCode("sample")
    cls = make(again.dataclass, "m1")
    assert again.compiled == table.compiled
    assert code_of(cls) == code_of(make(plain, "m1"))


SHARED_PROBE = """
import dataclasses, hashlib, json, sys
from tr_proofs.lang import classcode
if sys.argv[1] == "plain":
    classcode.SharedClassCode.dataclass = lambda self, cls, options: dataclasses.dataclass(cls, **options)
import tr_proofs.proof.checker, tr_proofs.commands.check, tr_proofs.commands.lint  # the cold proof's and lint's modules
sys.path.insert(0, sys.argv[2])
from test_lang_classcode import code_of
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


def test_the_classes_of_the_modules_using_the_shared_table_are_the_same_cold_warm_and_without_it(cache):
    cold, warm, plain_run = (run_probe(SHARED_PROBE, mode, cache) for mode in ("table", "table", "plain"))
    assert cold["classes"] >= 50 and cold["compiled"] > 150 and warm["compiled"] == 0
    assert cold["digest"] == warm["digest"] == plain_run["digest"]
    assert cold["classes"] == warm["classes"] == plain_run["classes"]
