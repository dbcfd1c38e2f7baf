"""Issue 17, options and numbers past every sensible size: --timeout that is
infinite, not a number, negative or past what Z3 can count (2^32 ms) is a
usage error naming the option, never an OverflowError or a timeout that
wraps round; a loop marker, a proof position, a range bound or a rule number
of 5000 digits is an error at its place, never Python's int-string limit."""

from __future__ import annotations

import json

import pytest

from reliability.support import BOTTLE, assert_input_error, in_process

HUGE = "9" * 5000


@pytest.mark.parametrize("value", ["inf", "nan", "1e5000", "-1", "0", "4294967.296", "1e10"])
def test_a_timeout_that_z3_cannot_count_is_a_usage_error(capsys, value):
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", "G true", f"--timeout={value}", "--json")
    assert ran.code == 2, ran
    assert "--timeout" in ran.err and "internal error" not in ran.text
    assert json.loads(ran.out)["error"] in ("usage", "input")


def test_the_longest_timeout_is_accepted_and_not_wrapped_round(capsys):
    from tr_proofs.commands.verify import MAX_TIMEOUT_SECONDS

    assert MAX_TIMEOUT_SECONDS * 1000 < 2 ** 32
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", "G(bel see(bottle, close, centre) => not (exists S. do move(S)))",
                     "--timeout", str(MAX_TIMEOUT_SECONDS))
    assert ran.code == 0, ran


def test_a_5000_digit_loop_marker_is_an_error(capsys, tmp_path):
    run = tmp_path / "run.percepts"
    run.write_text(f"% loop from batch {HUGE}\n[]\n", encoding="utf-8")
    assert_input_error(in_process(capsys, "simulate", BOTTLE, "--percepts", run), "run.percepts:1:1:", "loop marker")


@pytest.mark.parametrize("position", [HUGE, f"i + {HUGE}", f"e(i + {HUGE})"], ids=["state", "offset", "env"])
def test_a_5000_digit_proof_position_is_an_error(capsys, tmp_path, position):
    (tmp_path / "bottle_robot.tr").write_text(BOTTLE.read_text(encoding="utf-8"), encoding="utf-8")
    script = tmp_path / "huge.trp"
    script.write_text(f'theory "bottle_robot.tr"\ntheorem t: G true\nproof\n  have x: true at {position}\nqed\n', encoding="utf-8")
    assert_input_error(in_process(capsys, "check", script), "huge.trp:4:", "digits")


def test_a_5000_digit_range_bound_and_rule_number_are_errors(capsys, tmp_path):
    program = tmp_path / "range.qlg"
    program.write_text(f"def r ::= 1 .. {HUGE}\n", encoding="utf-8")
    assert_input_error(in_process(capsys, "lint", program), "range.qlg:1:", "digits")
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", f"G active(get_close_to(bottle), {HUGE})")
    assert_input_error(ran, "--ltl:1:", "digits")
    ran = in_process(capsys, "verify", BOTTLE, "--ltl", f"G(rot_spd < 1e{HUGE})")
    assert_input_error(ran, "--ltl:1:", "out of range")


def test_the_user_guide_states_the_limits_the_code_enforces():
    from conftest import REPO
    from tr_proofs.commands.verify import MAX_TIMEOUT_SECONDS
    from tr_proofs.proof.script import MAX_POSITION_DIGITS
    from tr_proofs.runtime.percepts import MAX_LOOP_DIGITS
    from tr_proofs.syntax.parser import MAX_SOURCE_BYTES

    guide = (REPO / "docs" / "user-guide.md").read_text(encoding="utf-8")
    assert f"at most {MAX_SOURCE_BYTES // 2 ** 20} MiB" in guide
    assert f"to {MAX_TIMEOUT_SECONDS} (2^32" in guide
    assert f"| {MAX_POSITION_DIGITS} digits |" in guide and MAX_LOOP_DIGITS == MAX_POSITION_DIGITS
    assert "| 130 | interrupted by SIGINT" in guide and "| 143 | stopped by SIGTERM" in guide
