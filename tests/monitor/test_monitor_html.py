"""`tr-prove monitor --html DIR`: the page of a monitored run shows the steps
around each violation and each pending eventuality's start, the rest as
elided ranges, and what it keeps while streaming stays bounded."""

from __future__ import annotations

import json
import re
from pathlib import Path

from conftest import REPO
from tr_proofs.cli import main
from tr_proofs.monitor.simulated import jsonl_text, robot_run
from tr_proofs.monitor.timeline import Timeline

BOTTLE = REPO / "theories" / "bottle_robot.tr"


def page_of(capsys, tmp_path: Path, records, *extra):
    log = tmp_path / "run.jsonl"
    log.write_text(jsonl_text(records), encoding="utf-8")
    out_dir = tmp_path / "page"
    code = main(["monitor", str(BOTTLE), "--log", str(log), "--html", str(out_dir), "--json", *extra])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, json.loads(out), (out_dir / "index.html").read_text(encoding="utf-8")


def step_rows(text: str) -> dict:
    """step number -> the class attribute of its timeline row."""
    return {int(n): cls for cls, n in re.findall(r'<tr class="(step[^"]*)" id="step-\d+" data-step="(\d+)"', text)}


def elided(text: str) -> list:
    return [(int(a), int(b)) for a, b in re.findall(r'<tr class="elided" data-first="(\d+)" data-last="(\d+)"', text)]


def test_a_slip_shows_ten_steps_either_side_and_elides_the_rest(capsys, tmp_path):
    code, doc, text = page_of(capsys, tmp_path, robot_run(300, slip_at=75))
    assert code == 1
    rows = step_rows(text)
    assert sorted(rows) == list(range(65, 86))
    assert [k for k, cls in rows.items() if "violation" in cls.split()] == [75]
    assert elided(text) == [(1, 64), (86, 300)]
    assert re.search(r'data-step="75" data-labels="\(1\)">.*?\(1\) violated', text)
    # the table per assumption says what --json says
    assert re.search(r'<tr class="assumption status-refuted" data-label="\(1\)" data-status="violated">', text)
    first = doc["assumptions"][[a["label"] for a in doc["assumptions"]].index("(1)")]["first_violation"]
    assert first["step"] == 75 and '<a href="#step-75">step 75</a>, t = 7.4 s' in text
    # rot_spd plotted over the shown steps, the violated step marked, the elisions drawn
    plot = re.search(r'<svg class="env-plot" data-var="rot_spd".*?</svg>', text).group(0)
    assert plot.count('class="violation-mark"') == 1 and "step 75: (1) violated" in plot
    assert plot.count('class="elided"') == 0  # one window: nothing left out between its steps
    assert "http" not in text.replace('xmlns="http://www.w3.org/2000/svg"', "")  # nothing to fetch


def test_two_windows_with_a_gap_between_them_are_drawn_apart(capsys, tmp_path):
    records = list(robot_run(200, slip_at=15))
    # a second slip later, at a step where the robot turns right at 0.5 (and the next step reads it)
    second = next(k for k in range(130, 190) if records[k - 1]["actions"] == ["turn(right, 0.5)"]
                  and records[k - 1]["env_after"]["rot_spd"] == 0.5)
    records[second - 1]["env_after"]["rot_spd"] = 0.4
    records[second]["env"]["rot_spd"] = 0.4
    code, doc, text = page_of(capsys, tmp_path, records)
    rows = step_rows(text)
    assert [k for k, cls in rows.items() if "violation" in cls.split()] == [15, second]
    assert [k for k in sorted(rows) if k <= second + 10] == list(range(5, 26)) + list(range(second - 10, second + 11))
    assert elided(text)[:2] == [(1, 4), (26, second - 11)]  # (the log ends mid-turn: (4)'s start is shown too)
    plot = re.search(r'<svg class="env-plot" data-var="rot_spd".*?</svg>', text).group(0)
    between = [g for g in elided(text) if g[0] > 1 and g[1] < 200]  # not before the first shown step nor after the last
    assert len(between) >= 1 and plot.count('class="elided"') == len(between)
    assert plot.count('class="violation-mark"') == 2


def test_a_run_that_ends_mid_turn_marks_4_pending_from_its_start_to_the_end(capsys, tmp_path):
    code, doc, text = page_of(capsys, tmp_path, robot_run(60, spin_at_end=125))
    assert code == 0
    rows = step_rows(text)
    assert sorted(rows) == list(range(51, 72)) + list(range(176, 186))  # around the start, and the end of the band
    assert "pending-start" in rows[61].split() and all("pending" in rows[k].split() for k in rows if k >= 61)
    assert not any("pending" in rows[k].split() for k in rows if k < 61)
    assert elided(text) == [(1, 50), (72, 175)]
    assert "(4) pending throughout" in text and "(4) pending from step 61 to the end" in text
    assert "for 12.4 s" in text


def test_a_run_that_obeys_the_assumptions_shows_no_step(capsys, tmp_path):
    code, doc, text = page_of(capsys, tmp_path, robot_run(120))
    assert code == 0 and step_rows(text) == {} and elided(text) == [(1, 120)]
    assert "0 of 120 steps shown" in text


def test_an_output_directory_that_is_a_file_is_refused_before_the_log_is_read(capsys, tmp_path):
    taken = tmp_path / "page"
    taken.write_text("mine", encoding="utf-8")
    code = main(["monitor", str(BOTTLE), "--log", str(tmp_path / "no-such.jsonl"), "--html", str(taken)])
    out, err = capsys.readouterr()
    assert code == 2 and "--html" in err and "not a directory" in err and "no-such" not in err
    assert taken.read_text(encoding="utf-8") == "mine"


def test_what_the_timeline_keeps_stays_bounded_however_long_the_log():
    t = Timeline(around=10, max_marks=100)
    for n in range(1, 200_001):
        t.step(n, n / 10, n)
        if n % 7 == 0:
            t.mark("(1)", n)  # a violation every 7 steps
        t.open("(4)", {n - n % 50})  # an eventuality open for 50 steps, then a new one
    assert len(t.kept) <= 100 * 21 and t.unshown_marks == 200_000 // 7 - 100
    assert len(t.tentative) == 1
    assert len(t.ring) == 11


def test_an_eventuality_fulfilled_before_the_end_keeps_no_window():
    class Report:
        label, pending = "(4)", []

    t = Timeline(around=2)
    for n in range(1, 30):
        t.step(n, float(n), n)
        t.open("(4)", {5} if 5 <= n < 12 else set())
    t.finish([Report()])
    assert t.kept == {} and t.pending == []
