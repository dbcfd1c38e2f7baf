"""Benchmark: how long the obligations report of the corpus's tower builder
(419 obligations) takes to open in Chromium.

Makes the report (``tr-prove obligations towers__towerBuilder.qlg --task
'makeTower([2, 5, 9, 6])' --bound 2 --html DIR``; slow, minutes), or reuses
one with ``--report DIR``, then opens it in Debian's Chromium through
Playwright and prints the time to the load event and to the first paint after
it, beside a floor measured in the same browser in the same run: a one-line
page opened the same way.  The issue asks for under 2 s.

    python bench/bench_report.py [--report DIR] [--repeat N]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
CORPUS = Path(os.environ.get("TR_PROOFS_CORPUS", REPO.parent / "shared" / "corpus" / "qulog-examples"))
if not CORPUS.is_dir():
    CORPUS = Path("/work/shared/corpus/qulog-examples")
TOWER = CORPUS / "towers__towerBuilder.qlg"
TASK = "makeTower([2, 5, 9, 6])"


def make_report(directory: Path) -> float:
    start = time.perf_counter()
    env = dict(os.environ, PYTHONPATH=str(REPO))
    done = subprocess.run([sys.executable, "-m", "tr_proofs.cli", "obligations", str(TOWER), "--task", TASK, "--bound", "2",
                           "--html", str(directory)], env=env, capture_output=True, text=True)
    if done.returncode not in (0, 1):
        raise SystemExit(f"tr-prove obligations failed ({done.returncode}): {done.stderr[-2000:]}")
    return time.perf_counter() - start


OPEN_AND_PAINT = """async () => {
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  return performance.now();
}"""


def open_times(browser, url: str, repeat: int) -> list[float]:
    """Seconds from the start of navigation to the first frame painted after
    the load event, ``repeat`` times, each in a fresh page."""
    out = []
    for _ in range(repeat):
        page = browser.new_page()
        page.goto(url, wait_until="load")
        painted_ms = page.evaluate(OPEN_AND_PAINT)
        out.append(painted_ms / 1000.0)
        page.close()
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--report", metavar="DIR", help="a directory with the tower builder's index.html (else made now)")
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    from playwright.sync_api import sync_playwright

    chromium = os.environ.get("TR_PROOFS_CHROMIUM") or shutil.which("chromium") or "/usr/bin/chromium"
    with tempfile.TemporaryDirectory() as tmp:
        if args.report:
            directory = Path(args.report)
        else:
            directory = Path(tmp) / "tower"
            print(f"making the report of {TOWER.name} (--bound 2) ...", flush=True)
            print(f"  made in {make_report(directory):.1f} s")
        page_file = directory / "index.html"
        text = page_file.read_text(encoding="utf-8")
        rows = text.count('<tr class="obligation')
        timelines = text.count('<section class="counterexample"')
        floor_file = Path(tmp) / "floor.html"
        floor_file.write_text("<!DOCTYPE html><html><head><meta charset='utf-8'><title>x</title></head><body><p>x</p></body></html>")
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--disable-gpu"])
            open_times(browser, floor_file.as_uri(), 1)  # warm the browser up
            floor = open_times(browser, floor_file.as_uri(), args.repeat)
            report = open_times(browser, page_file.as_uri(), args.repeat)
            browser.close()
    med_r, med_f = statistics.median(report), statistics.median(floor)
    print(f"report: {page_file} ({len(text) / 1e6:.2f} MB, {rows} obligation rows, "
          f"{timelines} counterexample timelines)")
    print(f"{'page':28s} {'median s':>9s} {'best s':>8s}")
    print(f"{'one-line page (floor)':28s} {med_f:9.3f} {min(floor):8.3f}")
    print(f"{'the report page':28s} {med_r:9.3f} {min(report):8.3f}")
    print(f"ratio report/floor (medians): {med_r / med_f:.1f}; under 2 s: {'yes' if med_r < 2.0 else 'NO'}")


if __name__ == "__main__":
    main()
