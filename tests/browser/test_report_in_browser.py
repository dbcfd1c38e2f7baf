"""The report and derivation pages in a real browser: Playwright driving
Debian's Chromium (/usr/bin/chromium, or TR_PROOFS_CHROMIUM), never a browser
Playwright downloads.  Skipped, saying why, when either is missing, except
under TR_PROOFS_REQUIRE_BROWSER=1 (set by .ci/run where chromium is), where a
missing one fails."""

from __future__ import annotations

import os
import re
import shutil

import pytest

from report_runs import have_dot, paper_derivation, paper_report


def chromium_path():
    for candidate in (os.environ.get("TR_PROOFS_CHROMIUM"), shutil.which("chromium"), shutil.which("chromium-browser"),
                      "/usr/bin/chromium"):
        if candidate and os.path.isfile(candidate) and os.access(candidate, os.X_OK):
            return candidate
    return None


def _missing(why: str):
    if os.environ.get("TR_PROOFS_REQUIRE_BROWSER") == "1":
        pytest.fail(f"TR_PROOFS_REQUIRE_BROWSER=1 but {why}")
    pytest.skip(why)


@pytest.fixture(scope="module")
def browser():
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        _missing("playwright is not installed (pip install playwright; its browsers are not needed)")
    executable = chromium_path()
    if executable is None:
        _missing("Chromium is not installed (apt-get install chromium), nor named by TR_PROOFS_CHROMIUM")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=executable, args=["--no-sandbox", "--disable-gpu"])
        yield b
        b.close()


class Opened:
    """A page opened from a file, with the console errors and page errors it raised."""

    def __init__(self, browser, path):
        self.errors: list[str] = []
        self.requests: list[str] = []
        self.page = browser.new_page()
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.goto(path.as_uri(), wait_until="load")


@pytest.fixture(scope="module")
def report(browser):
    opened = Opened(browser, paper_report().directory / "index.html")
    yield opened
    opened.page.close()


@pytest.fixture(scope="module")
def explained(browser):
    derivation = paper_derivation()
    opened = Opened(browser, derivation.page)
    yield opened, derivation.text
    opened.page.close()


def test_the_report_opens_without_console_errors_and_fetches_nothing(report):
    assert report.errors == []
    assert all(url.startswith("file:") for url in report.requests), report.requests
    assert report.page.title() == "Obligations of get_close_to(bottle) in " + paper_report().doc["theory"]


def test_the_table_has_a_row_per_obligation_with_the_statuses_of_json(report):
    shown = report.page.eval_on_selector_all(
        "table.obligations tbody tr", "rows => rows.map(r => [r.dataset.id, r.querySelector('td.status').innerText])")
    doc = paper_report().doc
    assert [i for i, _ in shown] == [o["id"] for o in doc["obligations"]]
    assert [s.split(" ")[0] for _, s in shown] == [o["status"] for o in doc["obligations"]]


@pytest.mark.skipif(not have_dot(), reason="Graphviz's dot is not installed (apt-get install graphviz)")
def test_the_picture_has_one_node_per_rule(report):
    rules = {o["id"].split(":", 1)[1] for o in paper_report().doc["obligations"] if o["kind"] == "ground_action"}
    nodes = report.page.locator("div.picture svg g.node")
    assert nodes.count() == len(rules) == 10
    box = report.page.locator("div.picture svg").bounding_box()
    assert box["width"] > 200 and box["height"] > 100  # drawn, not an empty element
    titles = set(report.page.eval_on_selector_all("div.picture svg g.node > title", "ts => ts.map(t => t.textContent)"))
    assert len(titles) == 10


def test_a_counterexamples_loop_step_is_marked(report):
    doc = paper_report().doc
    refuted = [o for o in doc["obligations"] if o["counterexample"]]
    sections = report.page.locator("section.counterexample")
    assert sections.count() == len(refuted)
    for k, o in enumerate(refuted):
        section = sections.nth(k)
        assert section.get_attribute("data-id") == o["id"]
        loop = section.locator("tr.loop-start")
        assert loop.count() == 1
        assert loop.get_attribute("data-step") == str(o["counterexample"]["loop_start"])
        assert "↺" in loop.locator("td").first.inner_text()
        # the left border that marks it is drawn
        border = loop.locator("td").first.evaluate("td => getComputedStyle(td).borderLeftWidth")
        assert border == "4px"


def test_the_link_from_the_table_reaches_the_timeline(report):
    link = report.page.locator("table.obligations a", has_text="counterexample").first
    target = link.get_attribute("href")
    assert re.fullmatch(r"#cex-\d+", target)
    assert report.page.locator(f"section{target} table.timeline").count() == 1


def _justifications(text: str, theorem: str) -> list[str]:
    block = text[text.index(f"Theorem {theorem}."):]
    block = block[:block.index("∎")]
    return re.findall(r"^\s+\d+\. .*?\[(.*)\]\s*$", block, re.M)


def test_the_explain_page_shows_the_derivation_steps_in_order(explained):
    opened, text = explained
    assert opened.errors == []
    for theorem in ("turn_sees_bottle", "rule4_regresses"):
        section = opened.page.locator(f'section.derivation[data-name="{theorem}"]')
        numbers = section.locator("li.step").evaluate_all("ls => ls.map(l => Number(l.dataset.number))")
        assert numbers == list(range(1, len(numbers) + 1)) and len(numbers) > 5
        shown = section.locator("li.step .why").evaluate_all("ws => ws.map(w => w.textContent.slice(1, -1))")
        assert shown == _justifications(text, theorem)
    # the formulas are MathML that the browser lays out
    first = opened.page.locator("section.derivation li.step math").first
    box = first.bounding_box()
    assert box is not None and box["width"] > 20


def test_the_monitor_page_of_the_slip_log_highlights_the_violated_step(browser, tmp_path):
    from conftest import REPO
    from tr_proofs.cli import main

    code = main(["monitor", str(REPO / "theories" / "bottle_robot.tr"), "--log",
                 str(REPO / "docs" / "monitor" / "bottle_robot_slip.jsonl"), "--html", str(tmp_path), "--json"])
    assert code == 1
    opened = Opened(browser, tmp_path / "index.html")
    try:
        assert opened.errors == []
        assert all(url.startswith("file:") for url in opened.requests), opened.requests
        bad = opened.page.locator("table.timeline tr.violation")
        assert bad.count() == 1 and bad.get_attribute("data-step") == "2"
        assert "(1) violated" in bad.locator("td").last.inner_text()
        # highlighted: its cells are drawn in the violation colour, unlike the next step's
        colour = bad.locator("td").first.evaluate("td => getComputedStyle(td).backgroundColor")
        plain = opened.page.locator('table.timeline tr[data-step="3"] td').first.evaluate(
            "td => getComputedStyle(td).backgroundColor")
        assert colour == "rgb(253, 226, 225)" and plain != colour
        row = opened.page.locator('table.assumptions tr[data-label="(1)"]')
        assert row.get_attribute("data-status") == "violated"
        assert opened.page.locator('svg.env-plot[data-var="rot_spd"] line.violation-mark').count() == 1
    finally:
        opened.page.close()
