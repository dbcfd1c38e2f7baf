"""tr-prove explain: the checked proof as the paper's derivation."""

from __future__ import annotations

import io
import os
import re
import shutil
import subprocess

import pytest

from tr_proofs.cli import Output, main

from conftest import PROOFS, THEORIES

PAPER_PROOF = PROOFS / "turn_regression.trp"


def explain(args, capsys):
    code = main(["explain", *[str(a) for a in args]])
    out = capsys.readouterr()
    return code, out.out, out.err


def test_the_text_reads_as_the_papers_proof_in_its_order(capsys):
    code, out, err = explain([PAPER_PROOF], capsys)
    assert code == 0, err
    first = out.split("Theorem rule4_regresses")[0]
    expected_in_order = [
        "Consider an arbitrary index i",
        "Assume β_i ⊨ active(get_close_to(bottle), 4)",
        "β_i ⊨ do turn(right, 0.5) ∧ ¬∃S",
        "by the Action formula",
        "ε′_i ⊨ spinning",
        "by (1) and (2)",
        "Case 1 (seen)",
        "by the frame and (5)",
        "Case 2 (unseen)",
        "by (6)",
        "by (7)",
        "by (4)",
        "Contradiction",
    ]
    positions = [first.find(s) for s in expected_in_order]
    assert all(p >= 0 for p in positions), [s for s, p in zip(expected_in_order, positions) if p < 0]
    assert positions == sorted(positions)
    for label in ("(1)", "(2)", "(4)", "(5)", "(7)", "the Action formula"):
        assert label in first
    assert "∎" in first


def test_a_cited_label_that_was_not_needed_is_noted(tmp_path, capsys):
    text = PAPER_PROOF.read_text().replace("have spins: spinning at e'(i) by (1), (2)", "have spins: spinning at e'(i) by (1), (2), (6)")
    text = re.sub(r'^theory "[^"]*"', f'theory "{THEORIES / "bottle_robot.tr"}"', text, count=1, flags=re.M)
    path = tmp_path / "extra.trp"
    path.write_text(text)
    code, out, err = explain([path], capsys)
    assert code == 0
    assert "cited but not needed: (6)" in out


def test_markdown(capsys):
    code, out, err = explain([PAPER_PROOF, "--format", "md"], capsys)
    assert code == 0
    assert out.startswith("# Derivations of")
    assert "## Theorem `turn_sees_bottle`" in out
    assert re.search(r"^\d+\. β_i ⊨ do turn\(right, 0\.5\)", out, re.M)
    assert "*by (1) and (2)*" in out or "— *from 3 by (1) and (2)*" in out


def _need_latex():
    if shutil.which("pdflatex") is None:
        if os.environ.get("TR_PROOFS_REQUIRE_LATEX"):
            pytest.fail("pdflatex is required here (TR_PROOFS_REQUIRE_LATEX is set) but is not installed")
        pytest.skip("pdflatex is not installed (.ci/run installs texlive-latex-base)")


def test_latex_is_a_standalone_document_that_compiles(tmp_path, capsys):
    _need_latex()
    tex = tmp_path / "proof.tex"
    code, out, err = explain([PAPER_PROOF, "--format", "latex", "-o", tex], capsys)
    assert code == 0
    text = tex.read_text()
    assert text.startswith("\\documentclass") and text.rstrip().endswith("\\end{document}")
    assert "\\varepsilon'_{i} \\models \\mathit{spinning}" in text
    run = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", tex.name],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:]
    assert (tmp_path / "proof.pdf").stat().st_size > 1000


def test_explain_of_a_failing_proof_marks_the_failed_line_and_exits_1(tmp_path, capsys):
    text = PAPER_PROOF.read_text().replace("by (5), (frame)", "by (frame)")
    text = re.sub(r'^theory "[^"]*"', f'theory "{THEORIES / "bottle_robot.tr"}"', text, count=1, flags=re.M)
    path = tmp_path / "broken.trp"
    path.write_text(text)
    code, out, err = explain([path], capsys)
    assert code == 1
    assert "FAILED" in out and "broken.trp:" in err


def test_step_mode_shows_one_line_per_enter(monkeypatch):
    from tr_proofs.commands import explain as cmd

    stdout, stderr = io.StringIO(), io.StringIO()
    out = Output(False, stdout, stderr)
    monkeypatch.setattr("sys.stdin", io.StringIO("\n\nq\n"))
    cmd._walk("one\ntwo\nthree\nfour\nfive\n", out)
    assert stdout.getvalue() == "one\ntwo\nthree\nfour\nfive\n"
    assert "Enter" in stderr.getvalue()


def test_the_derivation_in_the_docs_is_what_explain_prints(monkeypatch, capsys):
    # docs/turn-regression-derivation.md is generated; regenerate it with
    #   tr-prove explain proofs/turn_regression.trp --format md -o docs/turn-regression-derivation.md
    repo = PROOFS.parent
    monkeypatch.chdir(repo)
    code, out, err = explain(["proofs/turn_regression.trp", "--format", "md"], capsys)
    assert code == 0, err
    committed = (repo / "docs" / "turn-regression-derivation.md").read_text(encoding="utf-8")
    assert out == committed
