"""The replaying checker on the paper's proof and on a catalogue of broken scripts.

Each broken script is the paper's proof (proofs/turn_regression.trp) with one
thing wrong; the check must fail at the line of the mistake with a message
that says what is wrong.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from tr_proofs.cli import main
from tr_proofs.proof.checker import check_script

from conftest import PROOFS, THEORIES

PAPER_PROOF = PROOFS / "turn_regression.trp"
APPROACH_PROOF = PROOFS / "approach_regression.trp"


def run_cli(args, capsys):
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    return code, out.out, out.err


def line_of(text: str, fragment: str, occurrence: int = 1) -> int:
    count = 0
    for n, line in enumerate(text.splitlines(), start=1):
        if fragment in line:
            count += 1
            if count == occurrence:
                return n
    raise AssertionError(f"{fragment!r} not in the script")


def write_script(tmp_path: Path, text: str, theory: Path = THEORIES / "bottle_robot.tr", name: str = "broken.trp") -> Path:
    text = re.sub(r'^theory "[^"]*"', f'theory "{theory}"', text, count=1, flags=re.M)
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def assert_fails_at(path: Path, line: int, message: str) -> None:
    result = check_script(str(path))
    assert not result.ok(), "the broken script was accepted"
    lines = [d.span.line for d in result.errors if d.span is not None]
    assert lines, "no error with a position"
    assert lines[0] == line, f"first error at line {lines[0]}, expected {line}: {[d.message for d in result.errors]}"
    assert message in result.errors[0].message, result.errors[0].message


# ------------------------------------------------------------ the paper's proof


def test_the_paper_proof_checks_with_the_papers_labels():
    result = check_script(str(PAPER_PROOF))
    assert result.ok(), [d.render() for d in result.errors]
    first = result.theorems[0]
    assert first.name == "turn_sees_bottle" and first.status == "proved"
    used = set(first.theorem.labels)
    assert {"(1)", "(2)", "(4)", "(5)", "(7)", "(Action)", "(frame)"} <= used
    # the paper's Section 4.3 in its order: Action, then (1) and (2), the cases,
    # (5) in the first, (6), the Action formula, (1), (2), (7) and (4) in the second
    order = [lab for s in first.steps for lab in s.labels_used]
    def first_index(label):
        return order.index(label)
    assert first_index("(Action)") < first_index("(1)") < first_index("(5)") < first_index("(6)") < first_index("(7)") < first_index("(4)")


def test_the_regression_obligation_follows_from_the_lemma():
    result = check_script(str(PAPER_PROOF))
    second = result.theorems[1]
    assert second.name == "rule4_regresses" and second.status == "proved"
    assert not second.theorem.admitted and second.theorem.closed


def test_the_proofs_past_the_paper_check():
    result = check_script(str(APPROACH_PROOF))
    assert result.ok(), [d.render() for d in result.errors]
    assert [t.status for t in result.theorems] == ["proved", "proved"]
    assert "(closer)" in result.theorems[0].theorem.labels and "(nearer)" in result.theorems[1].theorem.labels


@pytest.mark.parametrize("label", ["(1)", "(2)", "(4)", "(5)", "(7)"])
def test_deleting_an_assumption_fails_the_check_at_a_named_step(tmp_path, label, capsys):
    theory_text = (THEORIES / "bottle_robot.tr").read_text()
    kept = "\n".join(line for line in theory_text.splitlines() if not line.startswith(f"assume {label}"))
    assert kept != theory_text
    (tmp_path / "theories").mkdir()
    (tmp_path / "proofs").mkdir()
    (tmp_path / "theories" / "bottle_robot.tr").write_text(kept)
    script = tmp_path / "proofs" / "turn_regression.trp"
    script.write_text(PAPER_PROOF.read_text())
    code, out, err = run_cli([script], capsys)
    assert code == 1
    m = re.search(r"turn_regression\.trp:(\d+):\d+: error: (.*)", err)
    assert m, err
    step_line = PAPER_PROOF.read_text().splitlines()[int(m.group(1)) - 1]
    assert label in step_line, f"the failing step (line {m.group(1)}: {step_line.strip()}) does not cite {label}"
    assert f"no assumption {label}" in m.group(2)


# --------------------------------------------------------------- broken scripts


def test_a_missing_case_is_named_at_its_cases_step(tmp_path):
    text = PAPER_PROOF.read_text()
    start = text.index("  case unseen:")
    end = text.index("\nqed", start)
    broken = text[:start] + text[end + 1:]
    path = write_script(tmp_path, broken)
    assert_fails_at(path, line_of(broken, "cases bot_in_front"), "case 2 has no `case NAME:`")
    assert len(check_script(str(path)).errors) == 1  # not also "the goal still open" at qed


def test_a_wrong_label_is_a_step_that_does_not_follow(tmp_path):
    text = PAPER_PROOF.read_text().replace("have sees: sees_bottle at j by (5), (frame)", "have sees: sees_bottle at j by (6), (frame)")
    path = write_script(tmp_path, text)
    assert_fails_at(path, line_of(text, "have sees:"), "does not follow from (6), (frame)")


def test_a_label_the_theory_lacks_fails_the_step(tmp_path, capsys):
    text = PAPER_PROOF.read_text().replace("by (5), (frame)", "by (9), (frame)")
    path = write_script(tmp_path, text)
    assert_fails_at(path, line_of(text, "by (9)"), "no assumption (9)")
    code, _, _ = run_cli([path], capsys)
    assert code == 1  # a failing step, not bad input


def test_a_wrong_index_does_not_follow(tmp_path):
    text = PAPER_PROOF.read_text().replace("have sees: sees_bottle at j by", "have sees: sees_bottle at i by")
    path = write_script(tmp_path, text)
    assert_fails_at(path, line_of(text, "have sees:"), "does not follow")


def test_an_unknown_index_is_named(tmp_path):
    text = PAPER_PROOF.read_text().replace("have spins: spinning at e'(i)", "have spins: spinning at e'(k)")
    path = write_script(tmp_path, text)
    assert_fails_at(path, line_of(text, "have spins:"), "unknown index k")


def test_a_claim_that_does_not_follow_shows_a_countermodel(tmp_path):
    text = PAPER_PROOF.read_text().replace("have spins: spinning at e'(i) by (1), (2)", "have spins: spinning at e'(i) by (1)")
    path = write_script(tmp_path, text)
    assert_fails_at(path, line_of(text, "have spins:"), "spinning at e'(i) does not follow from (1)")
    result = check_script(str(path))
    message = result.errors[0].message
    assert "goal:" in message and "turning:" in message  # the goal and the hypotheses
    assert "countermodel" in message and "fwd_spd" in message  # a state in TeleoR terms


def test_a_wrong_assumption_for_the_goal_is_rejected(tmp_path):
    text = PAPER_PROOF.read_text().replace("assume turning: active(get_close_to(bottle), 4) at i",
                                           "assume turning: active(get_close_to(bottle), 3) at i", 1)
    path = write_script(tmp_path, text)
    assert_fails_at(path, line_of(text, "assume turning"), "the goal's hypothesis is")


def test_a_show_of_something_else_than_the_goal(tmp_path):
    text = PAPER_PROOF.read_text().replace("show F sees_bottle at i from sees", "show F bot_in_front at i from sees")
    path = write_script(tmp_path, text)
    assert_fails_at(path, line_of(text, "show F bot_in_front"), "the goal is")


def test_sorry_is_counted_and_fails_unless_allowed(tmp_path, capsys):
    text = PAPER_PROOF.read_text().replace("show not sees_bottle at j by (6)", "sorry")
    path = write_script(tmp_path, text)
    result = check_script(str(path))
    assert result.sorries == 1
    assert not result.ok() and result.ok(allow_sorry=True)
    assert result.theorems[0].status == "sorry"
    code, out, err = run_cli([path], capsys)
    assert code == 1 and "1 sorry" in out and "sorry" in err
    code, _, _ = run_cli(["check", path, "--allow-sorry"], capsys)
    assert code == 0


def test_a_step_after_the_proof_is_complete(tmp_path):
    text = PAPER_PROOF.read_text().replace("    show F sees_bottle at i from sees\n",
                                           "    show F sees_bottle at i from sees\n    show F sees_bottle at i from sees\n", 1)
    path = write_script(tmp_path, text)
    # the extra show is taken for the next case's `case` line, which is missing
    assert_fails_at(path, line_of(text, "show F sees_bottle at i from sees", 2), "expected `case NAME:`")


def test_a_theorem_using_a_failed_theorem_is_not_proved(tmp_path):
    text = PAPER_PROOF.read_text().replace("show not sees_bottle at j by (6)", "show not sees_bottle at j by (5)")
    path = write_script(tmp_path, text)
    result = check_script(str(path))
    assert [t.status for t in result.theorems] == ["failed", "sorry"]
    assert not result.ok(allow_sorry=True)


def test_a_script_that_does_not_parse_is_bad_input(tmp_path, capsys):
    text = PAPER_PROOF.read_text().replace("  fix i\n", "  fix\n", 1)
    path = write_script(tmp_path, text)
    code, out, err = run_cli([path], capsys)
    assert code == 2
    assert re.search(r"broken\.trp:\d+:\d+: error:", err) and "Traceback" not in err


def test_a_missing_theory_is_bad_input(tmp_path, capsys):
    path = tmp_path / "lost.trp"
    path.write_text('theory "nowhere.tr"\ntheorem t: G true\nproof\n  auto\nqed\n')
    code, out, err = run_cli([path], capsys)
    assert code == 2 and "no such file" in err


# ------------------------------------------------------------------------ JSON


def test_check_json_has_the_fields_tools_rely_on(capsys):
    code, out, err = run_cli(["check", PAPER_PROOF, "--json"], capsys)
    assert code == 0
    doc = json.loads(out)
    assert [t["name"] for t in doc["theorems"]] == ["turn_sees_bottle", "rule4_regresses"]
    for t in doc["theorems"]:
        assert t["status"] == "proved"
        for s in t["steps"]:
            assert {"line", "status", "assumptions_used"} <= set(s)
    spins = [s for s in doc["theorems"][0]["steps"] if s["line"] == line_of(PAPER_PROOF.read_text(), "have spins:")]
    assert spins and spins[0]["assumptions_used"] == ["(1)", "(2)"]


def test_the_main_command_prints_a_status_per_step(capsys):
    code, out, err = run_cli([PAPER_PROOF], capsys)
    assert code == 0
    steps = [line for line in out.splitlines() if re.match(r"\s+\d+\s+ok\s", line)]
    assert len(steps) >= 20
    assert "2/2 theorems proved" in out


def test_theorems_record_their_rule_premises_labels_and_script_span():
    result = check_script(str(PAPER_PROOF))
    th = result.theorems[0].theorem
    assert th.span is not None and th.span.line == result.theorems[0].line
    assert th.rule == "⇒ introduction" or th.premises  # built from premises by kernel rules
    seen, stack = set(), [th]
    rules, spans = set(), set()
    while stack:
        t = stack.pop()
        if id(t) in seen:
            continue
        seen.add(id(t))
        rules.add(t.rule.split(" ")[0])
        if t.span is not None:
            spans.add(t.span.line)
        stack.extend(t.premises)
    assert {"G", "excluded", "local", "cut", "contradiction"} <= rules
    assert len(spans) > 10  # the steps' lemmas carry their lines


def test_auto_tries_the_obligation_strategies_and_reports_the_labels(tmp_path):
    text = f'''theory "{THEORIES / "bottle_robot.tr"}"
theorem by_auto: G(active(get_close_to(bottle), 4) => F not active(get_close_to(bottle), 4))
proof
  auto
qed
theorem inside: G(active(get_close_to(bottle), 4) => do turn(right, 0.5))
proof
  fix i
  assume turning: active(get_close_to(bottle), 4) at i
  show do turn(right, 0.5) at i by auto
qed
theorem too_much: G(active(get_close_to(bottle), 2) => F not active(get_close_to(bottle), 2))
proof
  auto
qed
'''
    path = tmp_path / "auto.trp"
    path.write_text(text)
    result = check_script(str(path))
    first, second, third = result.theorems
    assert first.status == "proved"
    auto_step = first.steps[0]
    assert auto_step.rule.startswith("auto: physics progress") and {"(1)", "(2)", "(4)", "(5)", "(7)"} <= set(auto_step.labels_used)
    assert second.status == "proved" and second.steps[-1].labels_used == ["(Action)"]
    assert third.status == "failed" and "auto found no proof" in third.steps[0].message


def test_a_script_without_theorems_does_not_pass(tmp_path, capsys):
    path = tmp_path / "empty.trp"
    path.write_text(f'theory "{THEORIES / "bottle_robot.tr"}"\ndefine s = exists D, R. bel see(bottle, D, R)\n')
    code, out, err = run_cli([path], capsys)
    assert code == 1 and "states no theorem" in err


def test_a_one_state_step_may_cite_a_system_assumption_about_one_state(tmp_path, capsys):
    theory = tmp_path / "safe.tr"
    theory.write_text("def thing ::= a | b\npercept see(thing), safe()\ndurative stop()\n\ntel t()\nt() {\n  true ~> stop()\n}\n"
                      "task t()\nassume (s) system: G(bel see(b) => bel safe())\n", encoding="utf-8")
    script = tmp_path / "safe.trp"
    script.write_text(f'theory "{theory}"\n\ntheorem guarded: G(bel see(b) => bel safe())\nproof\n  fix i\n'
                      "  show (bel see(b) => bel safe()) at i by (s)\nqed\n", encoding="utf-8")
    assert main(["check", str(script), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    step = next(s for s in doc["theorems"][0]["steps"] if s["line"] == 6)
    assert step["status"] == "ok" and step["assumptions_used"] == ["(s)"]
