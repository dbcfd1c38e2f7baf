"""`tr-prove lint` end to end: good files exit 0 with a summary, each kind of
bad input exits 2 with `FILE:LINE:COL: error:` at the right line, naming the
offending thing, and never a traceback."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from conftest import REPO, corpus_files
from tr_proofs.cli import main

BOTTLE = REPO / "theories" / "bottle_robot.tr"
EXAMPLE_1 = REPO / "tests" / "data" / "example1_verbatim.qlg"


def lint(capsys, *args: str):
    code = main(["lint", *map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def write(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_text(text, encoding="utf-8")
    return path


def bottle_with(replace: dict[str, str] | None = None, append: str = "") -> str:
    text = BOTTLE.read_text(encoding="utf-8")
    for old, new in (replace or {}).items():
        assert old in text, old
        text = text.replace(old, new)
    return text + append


def line_of(text: str, fragment: str) -> int:
    for number, line in enumerate(text.splitlines(), 1):
        if fragment in line:
            return number
    raise ValueError(fragment)


def assert_reported(err: str, path: Path, line: int, *fragments: str) -> str:
    """An `error:` at ``path:line:COL`` naming ``fragments``, with its source
    line and a caret under it; the message line is returned."""
    lines = err.splitlines()
    for i, text in enumerate(lines):
        head = f"{path}:{line}:"
        if text.startswith(head) and ": error: " in text and all(f in text for f in fragments):
            col = int(text[len(head):].split(":", 1)[0])
            assert lines[i + 2].strip().startswith("^"), "no caret under the source line"
            assert lines[i + 2].index("^") - 4 == col - 1, "the caret is not under the column"
            return text
    raise AssertionError(f"no error at {path}:{line} with {fragments} in:\n{err}")


# ------------------------------------------------------------ good files


def test_the_bottle_robot_theory_lints_clean_with_a_summary(capsys):
    code, out, err = lint(capsys, BOTTLE)
    assert code == 0, err
    for expected in ["def thing ::= bottle | drop | ...", "see(thing, dist, dir)", "turn(dir, num)  durative",
                     "get_close_to(thing)", "4 rules", "3 rules", "rot_spd : num", "actuated",
                     "actuated: rot_spd, fwd_spd (declared)", "(5) bot_in_front |- exists D: dist, R: dir.",
                     "physics  (4)", "task: get_close_to(bottle)", "0 errors, 0 warnings"]:
        assert expected in out, expected
    assert err == ""


def test_the_papers_example_as_printed_lints_clean(capsys):
    if not EXAMPLE_1.exists():
        pytest.skip("tests/data/example1_verbatim.qlg is not there")
    code, out, err = lint(capsys, EXAMPLE_1)
    assert code == 0, err
    assert "approach_until(dist, thing, num, num)  3 rules" in out


@pytest.mark.parametrize("path", corpus_files(), ids=lambda p: p.name)
def test_every_corpus_file_lints_without_errors(capsys, path):
    code, out, err = lint(capsys, path)
    assert code == 0, err
    assert " error: " not in err


def test_the_corpus_is_there():
    if not corpus_files():
        pytest.skip("the corpus is not on this machine")
    assert len(corpus_files()) >= 26


def test_names_from_a_file_the_program_consults_are_warnings(capsys):
    corpus = {p.name: p for p in corpus_files()}
    if "ev3__trev3.qlg" not in corpus:
        pytest.skip("the corpus is not on this machine")
    code, out, err = lint(capsys, corpus["ev3__trev3.qlg"])
    assert code == 0
    assert "warning: undefined action ev3_init/0" in err
    assert "it may be defined in ev3" in err


def test_actuated_variables_inferred_are_said_so(capsys, tmp_path):
    text = bottle_with({"actuated rot_spd, fwd_spd\n": ""})
    code, out, err = lint(capsys, write(tmp_path, "t.tr", text))
    assert code == 0, err
    assert "actuated: rot_spd, fwd_spd (inferred from the action assumptions)" in out


# ------------------------------------------------------------ bad files


BAD = {
    "unknown percept": (
        {"see(Th, near, _) ~> approach_until": "sees(Th, near, _) ~> approach_until"},
        "sees(Th, near, _)", ("undefined percept or relation sees/3",)),
    "wrong arity": (
        {"see(Th, far, _) ~> approach_until(near, Th, 4.5, 0.5)": "see(Th, far) ~> approach_until(near, Th, 4.5, 0.5)"},
        "see(Th, far)", ("percept see takes 3 arguments, not 2",)),
    "value outside an enumeration": (
        {"true ~> turn(right, 0.5)": "true ~> turn(backwards, 0.5)"},
        "turn(backwards", ("backwards is not a value of type dir",)),
    "ungrounded action variable": (
        {"see(Th, _, centre) ~> move(Fs)": "see(Th, _, centre) ~> move(Speed)"},
        "move(Speed)", ("variable Speed", "rule 2 of approach_until")),
    "undeclared env variable": (
        {"assume (2) action:  not (exists S. do move(S)) |- fwd_spd = 0":
         "assume (2) action:  not (exists S. do move(S)) |- forward_speed = 0"},
        "forward_speed", ("undeclared environment variable or value forward_speed",)),
    "duplicate label": (
        {"assume (6) sensor:": "assume (5) sensor:"},
        "assume (5) sensor:  not", ("duplicate label (5)",)),
    "undefined procedure": (
        {"see(Th, close, _) ~> ()": "see(Th, close, _) ~> stay_close(Th)"},
        "stay_close(Th)", ("undefined action or procedure stay_close/1",)),
    "undefined task": (
        {"task get_close_to(bottle)": "task get_near_to(bottle)"},
        "task get_near_to", ("the task get_near_to is not a defined TeleoR procedure",)),
}


@pytest.mark.parametrize("case", list(BAD), ids=list(BAD))
def test_bad_files_exit_2_naming_the_offending_thing(capsys, tmp_path, case):
    replace, where, fragments = BAD[case]
    text = bottle_with(replace)
    path = write(tmp_path, "bad.tr", text)
    code, out, err = lint(capsys, path)
    assert code == 2
    assert_reported(err, path, line_of(text, where), *fragments)
    assert "error" in out.splitlines()[-1]  # the count line


def test_several_errors_in_one_file_are_all_reported(capsys, tmp_path):
    replacements = {}
    for replace, _, _ in BAD.values():
        replacements.update(replace)
    text = bottle_with(replacements)
    path = write(tmp_path, "bad.tr", text)
    code, out, err = lint(capsys, path)
    assert code == 2
    for case, (_, where, fragments) in BAD.items():
        assert_reported(err, path, line_of(text, where), *fragments)
    reported = [l for l in err.splitlines() if ": error: " in l]
    assert len(reported) >= len(BAD)
    positions = [tuple(int(x) for x in l[len(str(path)) + 1:].split(":")[:2]) for l in reported]
    assert positions == sorted(positions)


def test_a_program_with_errors_still_gets_its_summary(capsys, tmp_path):
    path = write(tmp_path, "p.qlg", "percept p(num)\ntel go()\ngo() { q(1) ~> () }\n")
    code, out, err = lint(capsys, path)
    assert code == 2
    assert "go()  1 rule" in out
    assert_reported(err, path, 3, "undefined percept or relation q/1")


# ------------------------------------------------------------ files that cannot be read


@pytest.mark.parametrize("content, fragment", [
    (b"", "the file is empty"),
    (b"def dir ::= left | right\npercept see(\xff)\n", "invalid UTF-8"),
    (b"tel go()\ngo() { true ~> () \n", "unclosed '{'"),
])
def test_unreadable_files_are_diagnostics(capsys, tmp_path, content, fragment):
    path = write(tmp_path, "bad.qlg", content)
    code, out, err = lint(capsys, path)
    assert code == 2
    assert f"{path}:" in err and fragment in err


def test_a_missing_file_and_a_directory(capsys, tmp_path):
    code, out, err = lint(capsys, tmp_path / "nowhere.tr")
    assert code == 2 and "no such file" in err
    code, out, err = lint(capsys, tmp_path)
    assert code == 2 and "is a directory" in err


# ------------------------------------------------------------ --json


def test_json_is_one_document_with_summary_and_diagnostics(capsys, tmp_path):
    code, out, err = lint(capsys, "--json", BOTTLE)
    assert code == 0
    doc = json.loads(out)
    assert doc["ok"] is True and doc["errors"] == 0 and doc["kind"] == "theory"
    s = doc["summary"]
    assert [p["name"] for p in s["procedures"]] == ["get_close_to", "approach_until"]
    assert [p["rules"] for p in s["procedures"]] == [4, 3]
    assert [a["durative"] for a in s["actions"]] == [True, True]
    assert s["actuated"] == {"names": ["rot_spd", "fwd_spd"], "source": "declared"}
    assert s["assumptions_by_kind"] == {"action": ["(1)", "(2)"], "physics": ["(4)"],
                                        "sensor": ["(5)", "(6)"], "system": ["(7)"]}
    assert s["task"] == "get_close_to(bottle)"
    assert {e["name"]: e["type"] for e in s["env"]} == {"rot_spd": "num", "fwd_spd": "num", "bot_in_front": "bool"}


def test_json_with_errors(capsys, tmp_path):
    text = bottle_with({"true ~> turn(right, 0.5)": "true ~> turn(backwards, 0.5)"})
    path = write(tmp_path, "bad.tr", text)
    code, out, err = lint(capsys, "--json", path)
    assert code == 2
    doc = json.loads(out)
    assert doc["ok"] is False and doc["errors"] == 1
    (d,) = doc["diagnostics"]
    assert d["severity"] == "error" and d["line"] == line_of(text, "backwards") and d["file"] == str(path)
    assert "backwards is not a value of type dir" in d["message"]


def test_json_for_a_file_that_does_not_parse(capsys, tmp_path):
    path = write(tmp_path, "bad.qlg", "tel go(\n")
    code, out, err = lint(capsys, "--json", path)
    assert code == 2
    doc = json.loads(out)
    assert doc["summary"] is None and doc["errors"] == 1
