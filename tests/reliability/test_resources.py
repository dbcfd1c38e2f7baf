"""Issue 17, resource blow-ups: work that grew exponentially, with the product
of the values of quantified variables, quadratically with a guard's length, or
without bound with a number, an enumeration or a run.

The reproducers count work (terms built, combinations tried) or compare the
time for n and 4n with a generous ratio, never a wall-clock threshold alone;
the few that run in a child process limit its memory, so a regression fails
the test instead of exhausting the machine."""

from __future__ import annotations

import json
import resource

import pytest

from reliability.support import BOTTLE, assert_input_error, in_process, tr_prove


def write(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def _limit_memory():
    # a regression must fail here, not take the machine's memory
    resource.setrlimit(resource.RLIMIT_AS, (1 << 30, 1 << 30))


# ------------------------------------------------------------- shifts

SHIFT = """def lvl ::= 0 .. 2
percept level(lvl)
durative go(num), stop()
tel t()
t() {
  level(L) & L > 1 & 1 << SHIFT > 1 ~> go(1)
  true ~> stop()
}
task t()
"""


def test_a_left_shift_by_ten_billion_bits_stops_the_run_at_its_place(tmp_path):
    from tr_proofs.runtime.solve import MAX_SHIFT

    theory = write(tmp_path, "shift.tr", SHIFT.replace("SHIFT", str(10**10)))
    run = write(tmp_path, "run.percepts", "[level(2)]\n")
    ran = tr_prove("simulate", theory, "--percepts", run, timeout=120, preexec_fn=_limit_memory)
    assert ran.code == 1, ran
    assert "shift.tr:6:22: error:" in ran.err and f"at most {MAX_SHIFT:,}" in ran.err, ran.err
    assert "internal error" not in ran.text and "MemoryError" not in ran.text


def test_the_encoder_and_the_runtime_stop_at_the_same_shift(tmp_path, capsys):
    from tr_proofs.runtime.solve import MAX_SHIFT

    run = write(tmp_path, "run.percepts", "[level(2)]\n")
    for shift, stops in ((MAX_SHIFT, False), (MAX_SHIFT + 1, True)):
        theory = write(tmp_path, f"shift{shift}.tr", SHIFT.replace("SHIFT", str(shift)))
        simulated = in_process(capsys, "simulate", theory, "--percepts", run)
        assert simulated.code == (1 if stops else 0), simulated
        # the completeness obligation is refuted exactly where the runtime stops
        ran = in_process(capsys, "obligations", theory, "--json")
        (c,) = [o for o in json.loads(ran.out)["obligations"] if o["kind"] == "completeness"]
        if stops:
            assert c["status"] == "refuted", c
            assert "too large" in c["counterexample"]["stops"]["error"]
        else:
            assert c["status"] == "proved", c


# ------------------------------------------------------- long guards


def _long_guard_theory(tmp_path, n: int):
    from tr_proofs.logic.theory import load_theory

    guard = " & ".join(["level(L)"] + [f"L > -{k}" for k in range(n)])
    text = SHIFT.replace("L > 1 & 1 << SHIFT > 1", guard.removeprefix("level(L) & "))
    return load_theory(str(write(tmp_path, f"guard{n}.tr", text)))


def test_a_guard_of_n_conjuncts_is_encoded_with_work_linear_in_n(tmp_path, monkeypatch):
    # 4000 conjuncts took 95 s: each conjunct gathered the variables of every
    # later one again.  Count that work: the variables of each conjunct are
    # read a bounded number of times, not once per earlier conjunct.
    from tr_proofs.encode import symbolic
    from tr_proofs.encode.state import TheoryEncoding

    reads = []
    real = symbolic.condition_vars
    monkeypatch.setattr(symbolic, "condition_vars", lambda c: reads.append(c) or real(c))
    counts = {}
    for n in (100, 400):
        theory = _long_guard_theory(tmp_path, n)
        reads.clear()
        TheoryEncoding(theory)
        counts[n] = len(reads)
    assert counts[400] < 8 * counts[100], counts


# ------------------------------------------- leftovers: the bound reached

FACTOR = """\
percept seen(), done()
durative go()
tel t()
t() {
  done() ~> ()
  seen() ~> go()
  true ~> ()
}
env a : int, b : int
assume (1) sensor: not (a > 1 & b > 1 & a * b = 999999999989 * 1000000000039) |- not bel seen()
task t()
"""


def test_a_regression_left_unknown_by_a_timeout_reports_the_bound_reached(capsys, tmp_path):
    # rule 2 is active only where Z3 must factor the product: it runs out at
    # lassos of 1 state, so no bound was searched through, let alone bound 3
    theory = write(tmp_path, "factor.tr", FACTOR)
    ran = in_process(capsys, "obligations", theory, "--timeout", "0.1", "--bound", "3", "--json")
    (reg,) = [o for o in json.loads(ran.out)["obligations"] if o["kind"] == "regression" and o["rule"] == 2]
    assert reg["status"] == "unknown", reg
    assert not any("up to bound 3" in n for n in reg["notes"]), reg["notes"]
    assert reg["notes"][0].startswith("no counterexample found and no proof"), reg["notes"]


# --------------------------------------- leftovers: percept file names

@pytest.mark.parametrize("name", ["run", "run.tr", "run.qlg", "run.trp", "run.txt", ".percepts", "a b é.percepts",
                                  "run.percepts.bak"])
def test_a_percept_file_of_any_name_is_read_the_same(capsys, tmp_path, name):
    # read_source checks suffixes only for source files; a percept file is
    # named as the user likes, and its name never changes what is read
    plain = write(tmp_path, "plain.percepts", "[see(bottle, close, centre)]\n[]\n")
    other = write(tmp_path, name, plain.read_text(encoding="utf-8"))
    first = in_process(capsys, "simulate", BOTTLE, "--percepts", plain, "--json")
    second = in_process(capsys, "simulate", BOTTLE, "--percepts", other, "--json")
    assert first.code == second.code == 0, second
    a, b = json.loads(first.out), json.loads(second.out)
    assert a.pop("percepts_file") != b.pop("percepts_file")
    assert a == b


def test_a_percept_file_given_as_the_theory_is_refused_by_its_name(capsys, tmp_path):
    run = write(tmp_path, "run.percepts", "[]\n")
    assert_input_error(in_process(capsys, "lint", run), "run.percepts", "not a source file name")


# ------------------------------- quantified assumptions on a counterexample

FOUR = """
assume (8) system:  forall A, B, C, D. G(rot_spd = A & fwd_spd = B & rot_spd' = C & fwd_spd' = D
                                         => X(rot_spd = C & fwd_spd = D))
"""


def _confirmations(capsys, monkeypatch, tmp_path, unused: int) -> int:
    """The state formulas the reference semantics evaluates to confirm a
    counterexample of the bottle theory with assumption (8), of four
    quantified variables, and ``unused`` environment variables nothing uses."""
    from tr_proofs.logic.semantics import TraceSemantics

    text = BOTTLE.read_text(encoding="utf-8") + FOUR
    text += "env " + ", ".join(f"unused{k} : num" for k in range(unused)) + "\n"
    theory = write(tmp_path, f"unused{unused}.tr", text)
    calls = []
    real = TraceSemantics.state_holds
    monkeypatch.setattr(TraceSemantics, "state_holds", lambda self, *a, **k: calls.append(1) or real(self, *a, **k))
    ran = in_process(capsys, "verify", theory, "--ltl", "G(fwd_spd = 0)", "--bound", "3", "--no-physics")
    assert ran.code == 1 and "refuted" in ran.out, ran
    return len(calls)


def test_confirming_a_counterexample_does_not_enumerate_unused_or_indistinguishable_values(capsys, monkeypatch, tmp_path):
    # the candidates of A..D were every number of the trace (the unused
    # variables' values too), and assumption (8) was evaluated on each of
    # their combinations: 200 unused variables took 47 s, five quantified
    # variables more than a minute
    few = _confirmations(capsys, monkeypatch, tmp_path, 5)
    many = _confirmations(capsys, monkeypatch, tmp_path, 20)
    assert many < 2 * few, (few, many)
    assert few < 20_000, few


# ----------------------------------------------- chains of definitions


def _doubling_chain(tmp_path, links: int):
    from tr_proofs.lang.formula import MAX_EXPANDED_SUBFORMULAS

    lines = [f'theory "{BOTTLE}"', "define d0 = rot_spd = 0"]
    lines += [f"define d{k} = d{k - 1} & d{k - 1}" for k in range(1, links)]
    lines += [f"theorem t: G(d{links - 1} => rot_spd = 0)", "proof", "  sorry", "qed"]
    # d_k has 2^(k+1) - 1 subformulas expanded: the first past the limit
    first = next(k for k in range(links) if 2 ** (k + 1) - 1 > MAX_EXPANDED_SUBFORMULAS)
    return write(tmp_path, "chain.trp", "\n".join(lines) + "\n"), first + 2  # its line


def test_a_chain_of_doubling_definitions_is_refused_where_it_passes_the_limit(tmp_path):
    # define d2 = d1 & d1 ... doubled at each link: 40 links never finished
    script, line = _doubling_chain(tmp_path, 40)
    for command in ("check", "explain"):
        ran = tr_prove(command, script, timeout=120, preexec_fn=_limit_memory)
        assert_input_error(ran, f"chain.trp:{line}:", "subformulas, more than")
        assert ran.err.count("subformulas, more than") == 1, ran.err


def test_the_size_of_an_expansion_is_counted_without_expanding_it():
    from tr_proofs.lang.formula import expanded_size
    from tr_proofs.syntax.parser import parse_formula

    defs = {"d0": parse_formula("rot_spd = 0"), "e0": parse_formula("fwd_spd = 0")}
    for k in range(1, 2000):
        defs[f"d{k}"] = parse_formula(f"d{k - 1} & d{k - 1}")
        defs[f"e{k}"] = parse_formula(f"e{k - 1} | d{k - 1}")
    assert expanded_size(parse_formula("G d1999"), defs) == 1 + 2 ** 2000 - 1
    assert expanded_size(parse_formula("e2"), defs) == 1 + 3 + 3  # e2 = e1 | d1, each of three


def test_the_user_guide_states_the_resource_limits():
    from conftest import REPO
    from tr_proofs.encode.percepts import MAX_PERCEPT_INSTANCES
    from tr_proofs.encode.sorts import MAX_ENUM_VALUES
    from tr_proofs.lang.formula import MAX_EXPANDED_SUBFORMULAS
    from tr_proofs.runtime.solve import MAX_SHIFT

    guide = (REPO / "docs" / "user-guide.md").read_text(encoding="utf-8")
    assert f"N at most {MAX_SHIFT:,} bits" in guide
    assert f"| {MAX_EXPANDED_SUBFORMULAS:,} subformulas" in guide
    assert f"| {MAX_PERCEPT_INSTANCES:,} instances" in guide
    assert f"| {MAX_ENUM_VALUES:,} values" in guide


# ------------------------------------------------- large enumerations

ENUM = """def big ::= VALUES
percept p(big)
durative go(big), stop()
tel t()
t() {
  p(X) ~> go(X)
  true ~> stop()
}
task t()
"""


def test_a_percept_over_a_huge_enumeration_is_refused_before_it_is_encoded(capsys, tmp_path):
    # one Boolean per percept instance and state: 100,000 values took more than
    # 2 GB; past the stated limit the encoder refuses, at the percept
    from tr_proofs.encode.percepts import MAX_PERCEPT_INSTANCES

    values = " | ".join(f"v{k}" for k in range(MAX_PERCEPT_INSTANCES + 1))
    theory = write(tmp_path, "big.tr", ENUM.replace("VALUES", values))
    ran = in_process(capsys, "verify", theory, "--ltl", "G true", "--bound", "1")
    assert_input_error(ran, "big.tr:2:9:", f"p/1 with {MAX_PERCEPT_INSTANCES + 1:,} instances")
    # lint and simulate do not encode: they accept it
    assert in_process(capsys, "lint", theory).code == 0


def test_an_enumeration_too_large_for_a_z3_sort_is_refused_before_it_is_declared(capsys, tmp_path):
    # the percept's refusal came after Z3 had declared the sort of 100,000
    # values: verify peaked at 0.46 GB; now refused at the definition, before
    from tr_proofs.encode.sorts import MAX_ENUM_VALUES

    values = " | ".join(f"v{k}" for k in range(MAX_ENUM_VALUES + 1))
    theory = write(tmp_path, "huge.tr", ENUM.replace("VALUES", values).replace("percept p(big)", "env e : big\npercept p(big)"))
    ran = in_process(capsys, "verify", theory, "--ltl", "G true", "--bound", "1")
    assert_input_error(ran, "huge.tr:1:1:", f"the enumeration big with {MAX_ENUM_VALUES + 1:,} values (more than {MAX_ENUM_VALUES:,})")
    assert in_process(capsys, "lint", theory).code == 0


def test_a_percept_whose_instances_multiply_past_the_limit_is_refused(capsys, tmp_path):
    values = " | ".join(f"v{k}" for k in range(101))
    theory = write(tmp_path, "pair.tr", ENUM.replace("VALUES", values).replace("percept p(big)", "percept p(big, big)")
                   .replace("p(X) ~>", "p(X, _) ~>"))
    ran = in_process(capsys, "verify", theory, "--ltl", "G true", "--bound", "1")
    assert_input_error(ran, "pair.tr:2:9:", "p/2 with 10,201 instances")


# --------------------------------------------------------- long runs


def _simulation_peak(tmp_path, steps: int, *args) -> int:
    """The most memory ``simulate`` of ``steps`` steps allocates, its output
    going to a file (captured, it would be held)."""
    import contextlib
    import tracemalloc

    from tr_proofs.cli import main

    batches = ["[]", "[see(bottle, far, left)]", "[see(bottle, close, centre)]"]
    run = write(tmp_path, f"run{steps}.percepts", "".join(batches[k % 3] + "\n" for k in range(steps)))
    printed = tmp_path / f"out{steps}"
    with open(printed, "w", encoding="utf-8") as fh, contextlib.redirect_stdout(fh):
        tracemalloc.start()
        try:
            code = main(["simulate", str(BOTTLE), "--percepts", str(run), *args])
            peak = tracemalloc.get_traced_memory()[1]
        finally:
            tracemalloc.stop()
    assert code == 0
    text = printed.read_text(encoding="utf-8")
    if args:
        assert len(json.loads(text)["steps"]) == steps
    else:
        assert text.count("get_close_to(bottle)#") >= steps  # every step is printed
    return peak


@pytest.mark.parametrize("args", [[], ["--json"]], ids=["text", "json"])
def test_a_long_simulation_is_printed_as_it_runs_not_held(tmp_path, args):
    # 100,000 steps held every step (its belief store and evaluation) and then
    # the whole output: memory grew with the run
    # (the peak of a short run is the theory's loading, about 1.2 MB, and stays
    # within 1% of it up to 400 steps; a run that holds its steps, about 1.8 kB
    # each, passes it after about 250 steps and is 1.4 to 1.6 times it at 400)
    _simulation_peak(tmp_path, 20, *args)  # the parsers, built once
    short = _simulation_peak(tmp_path, 50, *args)
    long = _simulation_peak(tmp_path, 400, *args)
    assert long < 1.25 * short, (short, long)
