"""The dataclass methods kept on disk (lang/classcode.py): a warm table
compiles nothing and gives the very code, and so the very classes, that
``dataclasses`` compiles itself; a corrupt table is ignored."""

from __future__ import annotations

import dataclasses
import json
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


@pytest.mark.parametrize("damage", ["truncate", "garbage", "not-a-table"])
def test_a_corrupt_table_is_ignored(cache, damage):
    table = classcode.ClassCode("sample")
    make_classes(table.dataclass)
    table.save()
    data = open(table.path, "rb").read()
    if damage == "truncate":
        data = data[: len(data) // 2]
    elif damage == "garbage":
        data = data[:-50] + bytes(50)
    else:
        import marshal

        payload = marshal.dumps(["a list, not a table"])
        data = b"\n".join([classcode.FORMAT, table.key.encode(), diskcache.checksum(payload), payload])
    with open(table.path, "wb") as fh:
        fh.write(data)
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


def test_the_syntax_trees_classes_are_the_same_cold_warm_and_without_the_table(cache):
    env = dict(os.environ, PYTHONPATH=str(REPO), TR_PROOFS_CACHE_DIR=str(cache))

    def run(mode: str) -> dict:
        done = subprocess.run([sys.executable, "-c", PROBE, mode, str(Path(__file__).parent)], cwd=REPO, env=env,
                              capture_output=True, text=True, timeout=120)
        assert done.returncode == 0, done.stderr
        return json.loads(done.stdout)

    cold, warm, plain = run("table"), run("table"), run("plain")
    assert cold["compiled"] > 500 and warm["compiled"] == 0
    assert cold["digest"] == warm["digest"] == plain["digest"]
