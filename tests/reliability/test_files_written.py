"""Issue 17, files tr-prove writes: an output that is an input is refused; a
FIFO (or device) is written through; a symlink, a hard link and a file's mode
survive the atomic replacement, and new files respect the umask; output
directories are checked before any work; counterexample and SMT-LIB2 file
names never collide; a saved rational counterexample replays; LaTeX escapes
quoted atoms."""

from __future__ import annotations

import multiprocessing
import os
import shutil
import stat
import threading
import time

import pytest

from reliability.support import BOTTLE, REPO, assert_input_error, in_process, tr_prove


@pytest.fixture
def proof_copy(tmp_path):
    """The paper's rule-4 proof and its theory, copied where they may be written over."""
    (tmp_path / "proofs").mkdir()
    (tmp_path / "theories").mkdir()
    shutil.copy(REPO / "proofs" / "turn_regression.trp", tmp_path / "proofs")
    shutil.copy(BOTTLE, tmp_path / "theories")
    return tmp_path / "proofs" / "turn_regression.trp"


def test_explain_onto_its_own_script_is_refused_and_the_script_kept(capsys, proof_copy):
    before = proof_copy.read_bytes()
    start = time.monotonic()
    ran = in_process(capsys, "explain", proof_copy, "-o", proof_copy)
    assert_input_error(ran, "is an input")
    assert proof_copy.read_bytes() == before
    assert time.monotonic() - start < 5  # refused before the proof is checked
    link = proof_copy.parent / "alias.trp"
    link.symlink_to(proof_copy.name)
    assert_input_error(in_process(capsys, "explain", proof_copy, "-o", link), "is an input")
    assert_input_error(in_process(capsys, "explain", proof_copy, "-o", proof_copy.parent.parent / "theories" / "bottle_robot.tr"),
                       "is an input")
    assert proof_copy.read_bytes() == before


def test_explain_writes_through_a_fifo_and_into_a_symlinks_target(proof_copy):
    fifo = proof_copy.parent / "pipe.tex"
    os.mkfifo(fifo)
    got: list[bytes] = []
    reader = threading.Thread(target=lambda: got.append(open(fifo, "rb").read()), daemon=True)
    reader.start()
    ran = tr_prove("explain", proof_copy, "--format", "latex", "-o", fifo, timeout=300)
    reader.join(30)
    assert ran.code == 0, ran
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)  # still a FIFO, not a regular file
    assert got and b"\\documentclass" in got[0]


def test_replacing_keeps_symlinks_hard_links_and_modes(tmp_path):
    from tr_proofs.files import write_atomic

    real = tmp_path / "real.txt"
    real.write_text("old\n")
    real.chmod(0o640)
    link = tmp_path / "link.txt"
    link.symlink_to("real.txt")
    write_atomic(str(link), "new\n")
    assert link.is_symlink() and real.read_text() == "new\n"
    assert stat.S_IMODE(real.stat().st_mode) == 0o640

    twin = tmp_path / "twin.txt"
    os.link(real, twin)
    write_atomic(str(real), "newer\n")
    assert twin.read_text() == "newer\n" and os.stat(real).st_ino == os.stat(twin).st_ino


def test_a_new_output_respects_the_umask(tmp_path):
    from tr_proofs.files import write_atomic

    old = os.umask(0o022)
    try:
        write_atomic(str(tmp_path / "fresh.txt"), "x\n")
        os.umask(0o027)
        write_atomic(str(tmp_path / "private.txt"), "x\n")
    finally:
        os.umask(old)
    assert stat.S_IMODE((tmp_path / "fresh.txt").stat().st_mode) == 0o644
    assert stat.S_IMODE((tmp_path / "private.txt").stat().st_mode) == 0o640


def _bad_dirs(tmp_path):
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    return {"an existing file": a_file, "under a file": a_file / "sub", "unwritable": "/proc/tr-proofs-none/dir"}


@pytest.mark.parametrize("which", ["an existing file", "under a file", "unwritable"])
def test_smt2_into_a_place_it_cannot_write_fails_before_any_work(capsys, tmp_path, which):
    target = _bad_dirs(tmp_path)[which]
    start = time.monotonic()
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", "F G (exists D, R. bel see(bottle, D, R))", "--smt2", target)
    assert_input_error(ran, "--smt2")
    assert ran.out == "" and time.monotonic() - start < 5


@pytest.mark.parametrize("which", ["an existing file", "under a file", "unwritable"])
def test_save_counterexamples_where_it_cannot_write_fails_before_any_work(capsys, tmp_path, which):
    target = _bad_dirs(tmp_path)[which]
    ran = in_process(capsys, "obligations", BOTTLE, "--jobs", "1", "--save-counterexamples", target, "--json")
    assert_input_error(ran, "--save-counterexamples")
    assert '"obligations"' not in ran.out  # no work was done


def test_counterexample_file_names_are_unique_and_bounded():
    from tr_proofs.commands.obligations import _file_name

    assert _file_name("regression:q(a, 'b c')#2") != _file_name("regression:q('a b', c)#2")
    long_a = "regression:p(" + "x" * 400 + "a)#2"
    long_b = "regression:p(" + "x" * 400 + "b)#2"
    assert _file_name(long_a) != _file_name(long_b)
    assert len((_file_name(long_a) + ".percepts").encode()) <= 255


def _make_files(directory: str, n: int) -> None:
    from tr_proofs.files import create_new

    for _ in range(n):
        create_new(directory, "lasso_k_1", ".smt2", "(check-sat)\n")


def test_parallel_workers_never_overwrite_each_others_smt2_files(tmp_path):
    ctx = multiprocessing.get_context("spawn")
    procs = [ctx.Process(target=_make_files, args=(str(tmp_path), 25)) for _ in range(2)]
    for p in procs:
        p.start()
    for p in procs:
        p.join(120)
    assert all(p.exitcode == 0 for p in procs)
    assert len(list(tmp_path.glob("*.smt2"))) == 50


RATIONAL = """\
percept reading(num), done()
durative go(num)
tel t()
t() {
  done() ~> ()
  reading(X) & X * 7 = 3 ~> go(X)
  true ~> ()
}
task t()
"""


def test_a_saved_rational_counterexample_replays(capsys, tmp_path):
    theory = tmp_path / "rational.tr"
    theory.write_text(RATIONAL, encoding="utf-8")
    saved = tmp_path / "cex"
    ran = in_process(capsys, "obligations", theory, "--jobs", "1", "--bound", "3", "--save-counterexamples", saved)
    assert ran.code == 1
    files = [f for f in saved.glob("*.percepts") if "3/7" in f.read_text()]
    assert files, [f.read_text() for f in saved.iterdir()]
    for f in files:
        ran = in_process(capsys, "simulate", theory, "--percepts", f, "--json")
        assert ran.code == 0, ran
        assert "go(3/7)" in ran.out


def test_latex_escapes_quoted_atoms():
    from tr_proofs.report.explain import latex_formula
    from tr_proofs.syntax.parser import parse_formula

    atom = "'50% & $1 #x {y} ^ ~ \\\\z'"
    tex = latex_formula(parse_formula(f"G(do say({atom}))"))
    plain = tex.replace("\\\\", "")
    for special in "%$&#^~":
        plain_positions = [i for i, c in enumerate(tex) if c == special]
        for i in plain_positions:
            assert tex[i - 1] == "\\", (special, tex)
    assert plain.count("{") == plain.count("}")
    assert "textbackslash" in tex


def test_a_full_device_is_written_through_and_its_failure_is_an_output_error():
    from tr_proofs.files import OutputError, write_atomic

    with pytest.raises(OutputError) as caught:
        write_atomic("/dev/full", "a derivation\n")
    assert "No space left on device" in caught.value.diagnostics[0].message
    assert stat.S_ISCHR(os.stat("/dev/full").st_mode)  # still the device
