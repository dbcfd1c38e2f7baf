"""The HTML pages: `tr-prove obligations --html DIR` (summary, the picture, a
row per obligation, every counterexample as a timeline with its loop and its
violating step, plots of the numeric environment) and `tr-prove explain
--format html` (the derivation in MathML).  Both are self-contained."""

from __future__ import annotations

import html
import re

import pytest

from catalogue import PAPER, TASK
from report_runs import have_dot, paper_derivation, paper_report
from tr_proofs.cli import main
from tr_proofs.report.html import env_plots, mathml_formula, report_page, violating_step

EXTERNAL = re.compile(r"""(?:src|href)\s*=\s*["']?(?:https?:|//)|<link\b|<script\b[^>]*\bsrc=|@import|url\(""", re.I)


def rows(page: str) -> list[tuple[str, str]]:
    return [(html.unescape(i), s) for i, s in re.findall(r'<tr class="obligation[^"]*" data-id="([^"]*)" data-status="([^"]*)">', page)]


def section(page: str, ob_id: str) -> str:
    start = page.index(f'<section class="counterexample" id="cex-')
    for m in re.finditer(r'<section class="counterexample" id="cex-\d+" data-id="([^"]*)">', page[start - 1:]):
        if html.unescape(m.group(1)) == ob_id:
            begin = start - 1 + m.start()
            return page[begin:page.index("</section>", begin)]
    raise AssertionError(f"no counterexample section for {ob_id}")


def test_the_report_is_written_and_needs_no_network():
    run = paper_report()
    assert run.code == 1  # the honest answer: rules 2 and 3 and the goal are refuted
    page = run.page
    assert page.startswith("<!DOCTYPE html>") and page.rstrip().endswith("</html>")
    assert not EXTERNAL.search(page), EXTERNAL.search(page).group(0)
    assert f"wrote {run.directory / 'index.html'}" in run.stderr


def test_a_row_per_obligation_with_the_status_of_json():
    run = paper_report()
    assert rows(run.page) == [(o["id"], o["status"]) for o in run.doc["obligations"]]
    s = run.doc["summary"]
    assert f'{s["proved"]} proved</span>' in run.page and f'{s["refuted"]} refuted</span>' in run.page


def test_at_a_glance_rule_4_proved_rules_2_and_3_and_the_goal_refuted():
    page = paper_report().page
    glance = page[page.index('<ul class="glance">'):page.index("</ul>")]
    task_line = next(line for line in glance.splitlines() if f"<code>{TASK}</code>" in line)
    assert "rule 4 proved" in task_line and "rule 2 refuted" in task_line and "rule 3 refuted" in task_line
    assert "goal refuted" in task_line
    # each refutation links to its timeline
    assert len(re.findall(r'refuted</span> \(<a href="#cex-\d+">timeline</a>\)', task_line)) == 3


def test_the_assumptions_used_are_in_the_table():
    page = paper_report().page
    row = next(r for r in page.split("<tr ") if f'data-id="regression:{TASK}#4"' in r)
    for label in ("(1)", "(2)", "(4)", "(5)", "(7)", "(frame)"):
        assert label in row
    assert "physics progress by (4)" in row


def test_the_table_says_which_rules_a_proved_regression_reaches():
    page = paper_report().page
    row = next(r for r in page.split("<tr ") if f'data-id="regression:{TASK}#4"' in r)
    assert "reaches rules 1, 2, 3 (the guards that can hold where bot_in_front, by (4), holds)" in row
    refuted = next(r for r in page.split("<tr ") if f'data-id="regression:{TASK}#2"' in r)
    assert "reaches" not in refuted


@pytest.mark.skipif(not have_dot(), reason="Graphviz's dot is not installed (apt-get install graphviz)")
def test_the_picture_is_inline():
    page = paper_report().page
    picture = page[page.index('<div class="picture">'):]
    assert picture.index("<svg") < picture.index("</div>")
    assert page.count('<g id="node') == 10 and "<?xml" not in page


def test_every_counterexample_is_a_timeline_with_its_loop_and_violation_marked():
    run = paper_report()
    refuted = [o for o in run.doc["obligations"] if o["counterexample"]]
    assert {o["id"] for o in refuted} >= {f"regression:{TASK}#2", f"regression:{TASK}#3", f"goal:{TASK}"}
    for o in refuted:
        text = section(run.page, o["id"])
        steps = o["counterexample"]["steps"]
        assert text.count('<tr class="step') == len(steps)
        loop = o["counterexample"]["loop_start"]
        assert re.search(rf'<tr class="step loop-start[^"]*" data-step="{loop}">', text)
        assert len(re.findall(r"loop-start", text)) == 1
    rule2 = section(run.page, f"regression:{TASK}#2")
    assert f"{TASK} rule 2" in rule2 and "see(bottle, near," in rule2 and "start(move(3.0))" in rule2
    assert re.search(r'class="step loop-start violation" data-step="1"', rule2)
    assert "The property fails at step 1" in rule2


def test_the_numeric_environment_is_plotted_over_the_lasso():
    rule3 = section(paper_report().page, f"regression:{TASK}#3")
    assert re.findall(r'<svg class="env-plot" data-var="([^"]+)"', rule3) == ["rot_spd", "fwd_spd"]  # not bot_in_front


def test_a_plot_has_a_point_per_environment_position():
    cex = {"steps": [{"env": {"x": "0", "b": "true"}, "env_after": {"x": "1/2", "b": "false"}},
                     {"env": {"x": "0.5", "b": "true"}, "env_after": {"x": "2", "b": "true"}}], "loop_start": 2}
    (plot,) = env_plots(cex)
    assert plot.count("<circle") == 4  # ε1 ε′1 ε2 ε′2
    assert "ε′2: 2" in plot and "ε′1: 0.5" in plot and "back to step 2" in plot


def _firing(call, rule):
    return {"firings": [{"call": call, "rule": rule}]}


@pytest.mark.parametrize("steps, loop, expected", [
    ([_firing("p", 1), _firing("p", 2), _firing("p", 2)], 2, 2),  # active from step 2 for ever
    ([_firing("p", 2), _firing("p", 1), _firing("p", 2)], 3, 3),  # active at 1, left, active for ever from 3
    ([_firing("p", 2), _firing("p", 2)], 2, 1),  # active from the start
    ([_firing("p", 2), _firing("p", 1)], 1, None),  # the loop leaves the rule: no regression violation
])
def test_the_violating_step_of_a_regression(steps, loop, expected):
    assert violating_step({"kind": "regression", "call": "p", "rule": 2}, {"steps": steps, "loop_start": loop}) == expected


def test_the_violating_step_of_a_goal_completeness_and_a_stop():
    steps = [_firing("p", 2), dict(_firing("p", 3), stuck_call="q", complete=False)]
    assert violating_step({"kind": "goal", "call": "p"}, {"steps": steps, "loop_start": 1}) == 1
    assert violating_step({"kind": "completeness", "call": "q"}, {"steps": steps, "loop_start": 1}) == 2
    assert violating_step({"kind": "regression", "call": "p", "rule": 2},
                          {"steps": steps, "loop_start": 1, "stops": {"step": 2}}) == 2


def test_text_is_escaped():
    doc = dict(paper_report().doc)
    doc["obligations"] = [dict(doc["obligations"][0], notes=["<script>alert(1)</script>"])]
    page = report_page(doc, None, "digraph g { a -> b }", "no dot here")
    assert "<script>" not in page and "&lt;script&gt;" in page
    assert "digraph g { a -&gt; b }" in page and "no dot here" in page


def test_a_proof_script_and_a_saved_counterexample_are_named():
    doc = dict(paper_report().doc)
    first, second = doc["obligations"][:2]
    doc["obligations"] = [dict(first, proof_script="proofs/turn_regression.trp"),
                          dict(second, saved_counterexample="cex/regression-rule2.percepts")]
    page = report_page(doc, None, "", "")
    assert "by the proof script proofs/turn_regression.trp" in page and "saved as cex/regression-rule2.percepts" in page


def test_html_into_a_file_is_refused_before_any_work(capsys, tmp_path):
    target = tmp_path / "report.html"
    target.write_text("mine", encoding="utf-8")
    code = main(["obligations", str(PAPER), "--html", str(target)])
    out, err = capsys.readouterr()
    assert code == 2 and f"--html {target}: not a directory" in err and out == ""
    assert target.read_text(encoding="utf-8") == "mine"


# ------------------------------------------------------------ explain --format html


def test_mathml_for_the_papers_notation():
    m = mathml_formula("ε′_{j+1} ⊨ spinning W bot_in_front")
    assert m.startswith("<math><mrow><msub><mi>ε′</mi><mrow><mi>j</mi><mo>+</mo><mn>1</mn></mrow></msub><mo>⊨</mo>")
    assert '<mo mathvariant="bold">W</mo>' in m and "<mi>bot_in_front</mi>" in m


def test_explain_html_shows_the_derivation_steps_in_order():
    derivation = paper_derivation()
    page = derivation.page.read_text(encoding="utf-8")
    assert not EXTERNAL.search(page)
    text = derivation.text
    for name in ("turn_sees_bottle", "rule4_regresses"):
        part = page[page.index(f'data-name="{name}"'):]
        part = part[:part.index("</section>")]
        numbers = [int(n) for n in re.findall(r'<li class="step[^"]*" data-number="(\d+)"', part)]
        assert numbers == list(range(1, len(numbers) + 1)) and numbers
        block = text[text.index(f"Theorem {name}."):]
        block = block[:block.index("∎")]
        assert len(re.findall(r"^\s+\d+\. ", block, re.M)) == len(numbers)
    assert "<math>" in page and "Case 2 (unseen)" in page and "by (6)" in page
    assert "Assumptions used: the Action formula, (1), (2), the frame, (5), (6), (7) and (4)." in page
