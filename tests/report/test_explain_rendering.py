"""explain's renderings (issue 13, point 7): Markdown sub-steps nest when
rendered (parsed with markdown-it-py, as a Markdown viewer would), LaTeX has
no stray prime or visible underscore and compiles, the halves of a G over the
environment sequence are labelled, case hypotheses are named, and induction
is written in the paper's notation."""

from __future__ import annotations

import os
import re
import shutil
import subprocess

import pytest

from tr_proofs.cli import main

from conftest import PROOFS

PAPER = PROOFS / "turn_regression.trp"
BATTERY = PROOFS / "battery_invariant.trp"


def explain(args, capsys) -> str:
    code = main(["explain"] + [str(a) for a in args])
    out = capsys.readouterr().out
    assert code == 0
    return out


def test_markdown_sub_steps_nest_when_rendered(capsys):
    markdown_it = pytest.importorskip("markdown_it", reason="markdown-it-py is in the test extra")
    md = explain([PAPER, "--format", "md"], capsys)
    tokens = markdown_it.MarkdownIt().parse(md)
    # the depth of list nesting at which each step's text appears
    depth, found = 0, {}
    for tok in tokens:
        if tok.type in ("ordered_list_open", "bullet_list_open"):
            depth += 1
        elif tok.type in ("ordered_list_close", "bullet_list_close"):
            depth -= 1
        elif tok.type == "inline":
            found.setdefault(tok.content.split(" — ")[0], depth)
    assert found["τ_i ⊨ G ¬sees_bottle"] == 1
    assert found["Consider an arbitrary index j (j ≥ i)."] == 2  # the block's steps, inside its item
    assert found["Hence β_j ⊨ ¬sees_bottle"] == 2
    assert found["ε′_i ⊨ spinning W bot_in_front"] == 1  # and back out after it


def test_the_halves_of_a_g_over_the_environment_are_labelled(capsys):
    text = explain([PAPER], capsys)
    first, second = text.index("First half, at ε′_j:"), text.index("Second half, at ε_{j+1}:")
    assert first < text.index("Hence ε′_j ⊨ spinning") < second < text.index("Hence ε_{j+1} ⊨ spinning")


def test_case_hypotheses_are_named(capsys):
    text = explain([PAPER], capsys)
    assert "from the hypothesis of case 1 (seen)" in text and "the hypothesis of case 2 (unseen)" in text
    assert "the case hypothesis" not in text


def test_induction_is_written_in_the_papers_notation(capsys):
    text = explain([BATTERY], capsys)
    assert "By induction, it suffices that τ_0 ⊨ within and τ_0 ⊨ G(within ⇒ X within)." in text
    assert "=>" not in text


def test_latex_has_no_stray_prime_and_compiles(tmp_path, capsys):
    tex = tmp_path / "proof.tex"
    assert main(["explain", str(PAPER), "--format", "latex", "-o", str(tex)]) == 0
    text = tex.read_text()
    assert "$\\varepsilon$'" not in text and not re.search(r"\\_[a-z]\b", text)  # no ε$'\_i
    assert "instantiated at $\\varepsilon'_{i}$" in text
    assert "\\text{Second half, at $\\varepsilon_{j+1}$:}" in text
    if shutil.which("pdflatex") is None:
        if os.environ.get("TR_PROOFS_REQUIRE_LATEX"):
            pytest.fail("pdflatex is required here (TR_PROOFS_REQUIRE_LATEX is set) but is not installed")
        pytest.skip("pdflatex is not installed (.ci/run installs texlive-latex-base)")
    run = subprocess.run(["pdflatex", "-interaction=nonstopmode", "-halt-on-error", tex.name],
                         cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout[-2000:]
