"""The constructs that bench/bench_corpus.py reports as refused by the runtime
too (its RUNTIME_REFUSES): the runtime gives each no meaning (it raises
UnsupportedError when it meets one), so no encoding of them can be exact and
they stay "not encoded"."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest
from rt_support import evaluate, program

from tr_proofs.diagnostics import UnsupportedError

BENCH = Path(__file__).resolve().parent.parent.parent / "bench" / "bench_corpus.py"

USES = {
    "min_time": "true commit_while min_time 3 ~> go(1)",
    "timed action sequence": "true ~> [go(1):2, go(2)]",
    "task/2": "task(_, p()) ~> go(1)",
    "random_int": "random_int(0, 1) = 0 ~> go(1)",
}


def _bench():
    spec = importlib.util.spec_from_file_location("bench_corpus", BENCH)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_bench_names_exactly_these_constructs():
    assert [construct for construct, _ in _bench().RUNTIME_REFUSES] == list(USES)


@pytest.mark.parametrize("construct", list(USES))
def test_the_runtime_refuses_each_when_it_meets_it(construct):
    prog = program(f"percept seen(int)\ndurative go(int)\np() {{\n seen(0) ~> ()\n {USES[construct]}\n}}")
    assert evaluate(prog, "p()", "seen(0)").actions == ()  # not reached: fine
    with pytest.raises(UnsupportedError, match=construct.replace("(", r"\(")):
        evaluate(prog, "p()")


def test_a_reason_is_marked_only_for_those_constructs():
    bench = _bench()
    assert bench.runtime_refuses("not encoded: min_time") is not None
    assert bench.runtime_refuses("not encoded: the function random_int") is not None
    assert bench.runtime_refuses("not encoded: the function scan: a guard with several solutions") is None
    assert bench.runtime_refuses("no counterexample up to bound K") is None
