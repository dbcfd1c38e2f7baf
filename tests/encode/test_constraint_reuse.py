"""One encoding, each assumption's constraint at each state built once: the
searches and local steps of a proof script or an obligations run that ask for
it again get the same Z3 term, and a different state a different one."""

from __future__ import annotations

from tr_proofs.encode.bmc import TraceEncoder
from tr_proofs.encode.state import TheoryEncoding
from tr_proofs.logic.theory import load_theory
from tr_proofs.search.lasso import IncrementalLasso
from tr_proofs.solver import SolverSettings


def encoder(path):
    return TraceEncoder(TheoryEncoding(load_theory(str(path))))


def test_an_assertion_at_a_state_is_built_once(bottle_theory_path, monkeypatch):
    te = encoder(bottle_theory_path)
    enc = te.enc
    sensor = next(a for a in te.per_state if a.kind == "sensor")
    first = enc.assertion_constraint(sensor, 1)
    calls = []
    real = enc._assertion
    monkeypatch.setattr(enc, "_assertion", lambda *args: calls.append(args) or real(*args))
    again = enc.assertion_constraint(sensor, 1)
    assert again.eq(first) and calls == []
    other = enc.assertion_constraint(sensor, 2)
    assert not other.eq(first) and len(calls) == 1


def test_a_window_between_two_states_is_built_once(bottle_theory_path, monkeypatch):
    te = encoder(bottle_theory_path)
    enc = te.enc
    a, vars_, body = te.windows[0]
    w01 = enc.window(vars_, body, 0, 1, {})
    calls = []
    real = enc.window_on
    monkeypatch.setattr(enc, "window_on", lambda *args: calls.append(args) or real(*args))
    assert enc.window(vars_, body, 0, 1, {}).eq(w01) and calls == []
    assert not enc.window(vars_, body, 1, 2, {}).eq(w01) and len(calls) == 1


def test_two_searches_on_one_encoding_answer_alike(bottle_theory_path):
    """The second search reads the constraints the first built: same answers."""
    te = encoder(bottle_theory_path)
    answers = []
    for _ in range(2):
        search = IncrementalLasso(te, None, SolverSettings(timeout=60))
        row = []
        for _k in range(3):
            search.extend()
            row.append(search.check().status)
        answers.append(row)
    assert answers[0] == answers[1] == ["sat", "sat", "sat"]
