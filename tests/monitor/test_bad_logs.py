"""Logs damaged at random are bad input (a located InputError) or read, never
an internal error."""

from __future__ import annotations

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import REPO
from tr_proofs.diagnostics import InputError
from tr_proofs.logic.theory import load_theory
from tr_proofs.monitor.check import Monitor
from tr_proofs.monitor.decode import Decoder
from tr_proofs.monitor.formats import open_log
from tr_proofs.monitor.simulated import SHORT_CYCLE, csv_text, jsonl_text, robot_run

THEORY = load_theory(str(REPO / "theories" / "bottle_robot.tr"))
TEXTS = {"jsonl": jsonl_text(robot_run(4, cycle=SHORT_CYCLE)),
         "csv": csv_text(robot_run(4, cycle=SHORT_CYCLE))}
PIECES = st.sampled_from(['"', ",", "[", "]", "{", "}", "true", "1", "-", "0.5", "'", "\n", "", "see(", "x", ":", " "])


@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck))
@given(fmt=st.sampled_from(sorted(TEXTS)), data=st.data())
def test_a_damaged_log_is_read_or_a_located_error(tmp_path_factory, fmt, data):
    text = TEXTS[fmt]
    for _ in range(data.draw(st.integers(1, 3))):
        at = data.draw(st.integers(0, len(text)))
        cut = data.draw(st.integers(0, 4))
        text = text[:at] + data.draw(PIECES) + text[at + cut:]
    path = tmp_path_factory.mktemp("bad") / f"run.{fmt}"
    path.write_text(text, encoding="utf-8")
    try:
        Monitor(THEORY, THEORY.task, Decoder(THEORY, str(path))).run(open_log(str(path), list(THEORY.env)))
    except InputError as exc:
        for d in exc.diagnostics:
            assert d.span is not None and d.span.path == str(path) and d.span.line >= 1, d.render()
            assert d.render().startswith(f"{path}:{d.span.line}:{d.span.column}: error: ")
