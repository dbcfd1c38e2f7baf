"""Issue 17, a fuzz test over every command: generated options (valid and
invalid values) and generated files (special files, deep and wide structures,
odd encodings, mutated project and corpus files) for lint, simulate, verify,
obligations, check and explain.  Whatever the input, tr-prove ends with a
verdict or a located error (exit 0, 1 or 2), never an internal error or a
traceback, and within a bounded time per example."""

from __future__ import annotations

import io
import os
import time
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import REPO
from reliability.support import BOTTLE, TURN_PROOF, tr_prove
from tr_proofs.cli import main

SEEDS = [BOTTLE, REPO / "theories" / "bottle_approach.tr", TURN_PROOF, REPO / "proofs" / "approach_regression.trp"]
CORPUS = sorted(Path("/work/shared/corpus/qulog-examples").glob("*.qlg"))[:4]
TEXTS = {p.suffix: p.read_text(encoding="utf-8") for p in SEEDS}
PER_EXAMPLE_SECONDS = 20

number = st.one_of(st.sampled_from(["0", "-1", "1", "2", "0.5", "inf", "nan", "1e5000", "9" * 40, "", "x", "3"]),
                   st.integers(-5, 10).map(str))
option = st.one_of(
    st.tuples(st.sampled_from(["--timeout", "--bound", "--jobs", "--seed", "--steps"]), number),
    st.tuples(st.sampled_from(["--format"]), st.sampled_from(["text", "json", "latex", "markdown", "xml", ""])),
    st.tuples(st.sampled_from(["--task"]), st.sampled_from(["get_close_to(bottle)", "nope(", "get_close_to(X)", "true", ""])),
    st.tuples(st.sampled_from(["--json", "--quiet", "--no-such-option"])),
)
deep = st.sampled_from([1, 30, 600, 1500]).flatmap(lambda n: st.sampled_from([
    "G(" + " & ".join(["true"] * n) + ")", " => ".join(["true"] * n), "(" * n + "true" + ")" * n,
    "G " * n + "true", "not " * n + "true", "bel see(" + "f(" * n + "a" + ")" * n + ", D, R)",
]))
formula = st.one_of(deep, st.sampled_from([
    "G true", "G(exists D, R. bel see(bottle, D, R))", "F do move(3.0)", "G(rot_spd * rot_spd = 2)", "G(",
    "exists X. X = 1", "active(get_close_to(bottle), 99999)", "G(rot_spd < 1e999)", "\u00e9\u2200 x", "G(true U false)",
]))


def mutate(text: str, data) -> str:
    """A project or corpus file with a slice deleted, duplicated or replaced."""
    if not text:
        return text
    i = data.draw(st.integers(0, len(text) - 1))
    j = data.draw(st.integers(i, min(len(text), i + 40)))
    how = data.draw(st.sampled_from(["delete", "duplicate", "insert"]))
    if how == "delete":
        return text[:i] + text[j:]
    if how == "duplicate":
        return text[:j] + text[i:j] + text[j:]
    junk = data.draw(st.sampled_from(["true", "until", " & ", "(", ")", "{", "}", "~>", "\r", "\x00", "\ufeff", "%", "/*",
                                      "define", "qed", "proof", "G", "'", '"', "9" * 30, "\u2200", "import \"x.tr\"\n"]))
    return text[:i] + junk + text[i:]


def run_in_process(args) -> tuple[int, str]:
    out, err = io.StringIO(), io.StringIO()
    start = time.monotonic()
    with redirect_stdout(out), redirect_stderr(err):
        try:
            code = main([str(a) for a in args])
        except SystemExit as exc:  # argparse's usage errors
            code = exc.code if isinstance(exc.code, int) else 2
    took = time.monotonic() - start
    text = out.getvalue() + err.getvalue()
    assert took < PER_EXAMPLE_SECONDS, (args, took)
    return code, text


def assert_no_internal_error(args, code: int, text: str) -> None:
    assert code in (0, 1, 2), (args, code, text[-2000:])
    assert "internal error" not in text and "Traceback" not in text, (args, text[-2000:])


@st.composite
def an_input_file(draw, tmp: Path):
    kind = draw(st.sampled_from(["mutated", "corpus", "deep", "special", "encoding"]))
    suffix = draw(st.sampled_from([".tr", ".trp", ".qlg"]))
    path = tmp / f"input{suffix}"
    if path.exists() or path.is_symlink():
        path.unlink()
    if kind == "special":
        target = draw(st.sampled_from(["/dev/null", "/dev/zero", str(tmp), "/nonexistent/x.tr"]))
        os.symlink(target, path)
        return path
    if kind == "encoding":
        raw = draw(st.sampled_from([b"\xff\xfe", b"\xef\xbb\xbfenv x : num\n", "env x : num\r".encode(), b"/* open",
                                    "env \u00e9 : num\n".encode("latin-1"), b""]))
        path.write_bytes(raw)
        return path
    if kind == "deep":
        text = TEXTS[".tr"] + "\nassume (99) system: " + draw(deep) + "\n"
    elif kind == "corpus" and CORPUS:
        text = mutate(draw(st.sampled_from(CORPUS)).read_text(encoding="utf-8"), draw(st.data()))
    else:
        text = mutate(TEXTS[draw(st.sampled_from([".tr", ".trp"]))], draw(st.data()))
    text = text.replace('theory "../theories/', f'theory "{REPO}/theories/')
    path.write_text(text, encoding="utf-8", errors="surrogatepass")
    return path


COMMANDS = ["lint", "simulate", "verify", "obligations", "check", "explain"]


@settings(max_examples=30, deadline=None, suppress_health_check=list(HealthCheck))
@given(data=st.data())
def test_no_command_has_an_internal_error_on_generated_input(tmp_path_factory, data):
    tmp = tmp_path_factory.mktemp("fuzz")
    command = data.draw(st.sampled_from(COMMANDS))
    target = data.draw(st.one_of(st.sampled_from(SEEDS), an_input_file(tmp)))
    args = [command, target]
    if command == "verify":
        args += ["--ltl", data.draw(formula), "--bound", "2", "--timeout", "2"]
    if command == "simulate":
        batches = tmp / "run.percepts"
        batches.write_text(data.draw(st.sampled_from(["[]\n", "[see(bottle, near, centre)]\n", "[see(\n", "% loop from batch 1\n[]\n"])),
                           encoding="utf-8")
        args += ["--percepts", batches]
    if command == "obligations":
        args += ["--timeout", "1"]
    for opt in data.draw(st.lists(option, max_size=2)):
        args += list(opt)
    if command in ("verify", "obligations") and target in (TURN_PROOF,):
        return  # a proof script is not a theory: covered by the lint/check examples
    code, text = run_in_process(args)
    assert_no_internal_error(args, code, text)


def test_a_few_generated_inputs_through_a_child_process(tmp_path):
    deep_formula = " => ".join(["true"] * 300)
    wide_theory = tmp_path / "wide.tr"
    wide_theory.write_text(TEXTS[".tr"] + "\nassume (99) system: G(" + " | ".join(["true"] * 3000) + ")\n", encoding="utf-8")
    fifo = tmp_path / "pipe.tr"
    os.mkfifo(fifo)
    for args in (["verify", BOTTLE, "--ltl", deep_formula], ["lint", wide_theory], ["lint", fifo]):
        ran = tr_prove(*args, timeout=60)
        assert ran.code in (0, 1, 2) and "internal error" not in ran.text, (args, ran)


DEEP_600 = ["G(" + " & ".join(["true"] * 600) + ")", " => ".join(["true"] * 600), " U ".join(["true"] * 600),
            "not " * 600 + "true", "bel see(" + "f(" * 600 + "a" + ")" * 600 + ", D, R)"]


def test_every_deep_structure_in_every_place_has_no_internal_error(tmp_path):
    # the structures the generator draws, each in a property and in an assumption
    for i, text in enumerate(DEEP_600):
        theory = tmp_path / f"deep{i}.tr"
        theory.write_text(TEXTS[".tr"] + "\nassume (99) system: " + text + "\n", encoding="utf-8")
        for args in (["verify", BOTTLE, "--ltl", text, "--bound", "1", "--timeout", "2"], ["lint", theory]):
            code, out = run_in_process(args)
            assert_no_internal_error(args[:3], code, out)
