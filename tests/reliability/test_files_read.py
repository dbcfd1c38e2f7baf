"""Issue 17, files tr-prove reads: only regular files, at most a size limit,
never the contents of a file that is not a source file in a message; CR-only
line ends are line ends; a BOM, an unclosed ``/*`` and a theory with the wrong
suffix get messages that say what is wrong.

The special files are read in a child process with a bounded wait, so a
regression (a FIFO that blocks, /dev/zero read for ever) fails the test
instead of hanging or exhausting the machine."""

from __future__ import annotations

import os
import resource
import time

import pytest

from reliability.support import BOTTLE, assert_input_error, in_process, tr_prove

THEORY = BOTTLE.read_text(encoding="utf-8")


@pytest.fixture
def fifo(tmp_path):
    def make(name: str):
        path = tmp_path / name
        os.mkfifo(path)
        return path
    return make


def _quick(*args, cwd=None):
    start = time.monotonic()
    ran = tr_prove(*args, timeout=30, cwd=cwd)
    assert time.monotonic() - start < 20
    return ran


def test_a_fifo_as_the_theory_is_refused_without_blocking(fifo):
    path = fifo("theory.tr")
    assert_input_error(_quick("lint", path), "FIFO", "regular file")
    assert_input_error(_quick("verify", path, "--ltl", "G true"), "FIFO")


def test_a_fifo_as_an_import_is_refused_at_the_import(tmp_path, fifo):
    fifo("robot.tr")
    (tmp_path / "main.tr").write_text('import "robot.tr"\nenv x : num\n', encoding="utf-8")
    ran = _quick("lint", tmp_path / "main.tr")
    assert_input_error(ran, "FIFO", "main.tr:1:")


def test_a_fifo_as_the_percept_file_is_refused(fifo):
    assert_input_error(_quick("simulate", BOTTLE, "--percepts", fifo("run.percepts")), "FIFO")


def test_a_fifo_as_the_proof_script_or_its_theory_is_refused(tmp_path, fifo):
    assert_input_error(_quick("check", fifo("proof.trp")), "FIFO")
    fifo("theory.tr")
    (tmp_path / "uses.trp").write_text('theory "theory.tr"\n', encoding="utf-8")
    assert_input_error(_quick("check", tmp_path / "uses.trp"), "FIFO", "uses.trp:1:")
    assert_input_error(_quick("explain", tmp_path / "uses.trp"), "FIFO")


def _limit_memory():
    # a regression that reads /dev/zero must fail here, not take the machine's memory
    resource.setrlimit(resource.RLIMIT_AS, (2 << 30, 2 << 30))


def test_dev_zero_behind_a_theory_name_is_not_read(tmp_path):
    link = tmp_path / "zero.tr"
    link.symlink_to("/dev/zero")
    ran = tr_prove("lint", link, timeout=60, preexec_fn=_limit_memory)
    assert_input_error(ran, "device", "regular file")


def test_a_file_past_the_size_limit_is_refused_unread(tmp_path):
    big = tmp_path / "big.tr"
    with open(big, "wb") as fh:
        fh.truncate(16 * 1024 * 1024 + 1)  # sparse: costs no disk
    ran = tr_prove("lint", big, timeout=60, preexec_fn=_limit_memory)
    assert_input_error(ran, "larger than 16 MiB")


@pytest.mark.parametrize("name", ["secrets", "secrets.txt", "environ"])
def test_an_import_of_a_file_that_is_not_source_does_not_show_its_contents(capsys, tmp_path, name):
    (tmp_path / name).write_text("root:TOPSECRET-HASH:0:0\n", encoding="utf-8")
    (tmp_path / "main.tr").write_text(f'import "{name}"\nenv x : num\n', encoding="utf-8")
    ran = in_process(capsys, "lint", tmp_path / "main.tr", "--json")
    assert ran.code == 2
    assert "TOPSECRET" not in ran.text
    assert "not a source file name" in ran.err and "main.tr:1:" in ran.err


def test_cr_only_line_ends_are_line_ends(capsys, tmp_path):
    # Before: the whole file was one `%` comment, and lint said "0 errors".
    path = tmp_path / "classic_mac.tr"
    path.write_bytes(b"% written on a classic Mac\rdef d ::= a | b\rpercept p(nosuchtype)\r")
    ran = in_process(capsys, "lint", path)
    assert_input_error(ran, "classic_mac.tr:3:")


def test_cr_only_theory_reads_as_its_lf_twin(capsys, tmp_path):
    lf = tmp_path / "lf.tr"
    cr = tmp_path / "cr.tr"
    lf.write_text(THEORY, encoding="utf-8")
    cr.write_bytes(THEORY.replace("\n", "\r").encode("utf-8"))
    a = in_process(capsys, "lint", lf, "--json")
    b = in_process(capsys, "lint", cr, "--json")
    assert a.code == b.code == 0
    assert a.out.replace("lf.tr", "X") == b.out.replace("cr.tr", "X")


def test_a_byte_order_mark_is_named(capsys, tmp_path):
    path = tmp_path / "bom.tr"
    path.write_bytes(b"\xef\xbb\xbf" + THEORY.encode("utf-8"))
    assert_input_error(in_process(capsys, "lint", path), "byte order mark", "bom.tr:1:1")


def test_an_unterminated_block_comment_is_named(capsys, tmp_path):
    path = tmp_path / "open.tr"
    path.write_text(THEORY + "\n/* a comment that goes on\nand on\n", encoding="utf-8")
    ran = in_process(capsys, "lint", path)
    assert_input_error(ran, "unterminated block comment", "*/")
    line = THEORY.count("\n") + 2
    assert f"open.tr:{line}:1:" in ran.err


def test_a_theory_named_txt_is_told_its_suffix(capsys, tmp_path):
    path = tmp_path / "theory.txt"
    path.write_text(THEORY, encoding="utf-8")
    ran = in_process(capsys, "lint", path)
    assert_input_error(ran, ".tr", "theory.txt")
    assert "unexpected" not in ran.err
