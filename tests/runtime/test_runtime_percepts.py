"""Percept files: one batch per line, comments, the lasso loop marker, errors
at FILE:LINE:COL, and writing them back."""

from __future__ import annotations

import pytest
from rt_support import DATA, bottle_program, facts, shown

from tr_proofs.diagnostics import InputError
from tr_proofs.runtime.percepts import format_percepts, parse_percepts, read_percepts, write_percepts

BOTTLE = bottle_program()


def test_the_walk_through_file():
    trace = read_percepts(str(DATA / "example1_walkthrough.percepts"), BOTTLE)
    assert [shown(b) for b in trace.batches] == [
        ["see(bottle, near, centre)"], ["see(bottle, far, right)"], ["see(bottle, close, centre)"],
    ]
    assert trace.loop_start is None and trace.lines == (4, 5, 6)


def test_comments_blank_lines_empty_batches_and_the_loop_marker():
    text = "% header\n\n[see(bottle, far, left)]  % trailing comment\n% loop from batch 2\n[]\n[see(cup, near, centre), see(bottle, close, right)]\n"
    trace = parse_percepts(text, "t.percepts", BOTTLE)
    assert [shown(b) for b in trace.batches] == [
        ["see(bottle, far, left)"], [], ["see(cup, near, centre)", "see(bottle, close, right)"],
    ]
    assert trace.loop_start == 2 and trace.is_lasso


@pytest.mark.parametrize(
    "text, where, message",
    [
        ("[see(bottle, far, left)]\n[see(bottle, nowhere, left)]\n", "t.percepts:2:14", "nowhere is not a value of type dist"),
        ("[see(bottle, far left)]\n", "t.percepts:1:18", "unexpected name 'left'"),
        ("see(bottle, far, left)\n", "t.percepts:1:1", "a percept batch is a list of percept facts"),
        ("[see(bottle, X, left)]\n", "t.percepts:1:2", "is not ground"),
        ("[move(3)]\n", "t.percepts:1:2", "move is not a declared percept"),
        ("[]\n% loop from batch 2\n", "t.percepts:2:1", "the loop starts at batch 2, but the file has 1 batch"),
        ("[]\n% loop from batch one\n", "t.percepts:2:1", "malformed loop marker"),
        ("% loop from batch 1\n[]\n% loop from batch 1\n", "t.percepts:3:1", "a second loop marker"),
    ],
)
def test_errors_point_at_file_line_and_column(text, where, message):
    with pytest.raises(InputError) as err:
        parse_percepts(text, "t.percepts", BOTTLE)
    rendered = str(err.value)
    assert rendered.startswith(f"{where}: error:") and message in rendered


def test_a_missing_file_is_an_input_error(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        read_percepts(str(tmp_path / "none.percepts"))


def test_writing_and_reading_back_gives_the_same_batches_and_loop(tmp_path):
    batches = [facts("see(bottle, far, left)"), [], facts("see(cup, near, centre)", "see(bottle, close, right)")]
    text = format_percepts(batches, loop_start=3, header="counterexample to goal(get_close_to(bottle))\nfound at bound 3")
    assert text.splitlines() == [
        "% counterexample to goal(get_close_to(bottle))",
        "% found at bound 3",
        "[see(bottle, far, left)]",
        "[]",
        "% loop from batch 3",
        "[see(cup, near, centre), see(bottle, close, right)]",
    ]
    path = tmp_path / "cex.percepts"
    write_percepts(str(path), batches, loop_start=3)
    trace = read_percepts(str(path), BOTTLE)
    assert [shown(b) for b in trace.batches] == [shown(b) for b in batches] and trace.loop_start == 3
    with pytest.raises(ValueError):
        format_percepts(batches, loop_start=4)
