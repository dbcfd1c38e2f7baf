"""The proof checker must check what the script says, with an encoding of
everything the script says (issue 9: A, and the checker's extra findings).

Each test is a false claim or a bad script that the checker accepted: a
definition read after the first Z3 step left out of the encoding, a definition
expanded with capture, a kernel theorem that is not the stated one, two
theorems of one name, a cycle of definitions.
"""

from __future__ import annotations

import json
from pathlib import Path

from tr_proofs.cli import main

from conftest import THEORIES

BOTTLE = THEORIES / "bottle_robot.tr"

# rule 1 fires on a reading above 3; nothing in the program compares a reading with 7
READING = """\
percept reading(num)
durative go(num)

tel watch()
watch() {
    reading(D) & D > 3 ~> go(1)
    true ~> go(0)
}

env warm : bool
task watch()
"""


def run(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    return code, out.out, out.err


def check_json(capsys, script: Path) -> tuple[int, dict]:
    code, out, _ = run(capsys, "check", script, "--json")
    return code, json.loads(out)


def statuses(doc: dict) -> dict[str, str]:
    return {t["name"]: t["status"] for t in doc["theorems"]}


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")
    return path


def verify_status(capsys, theory: Path, formula: str) -> str:
    code, out, _ = run(capsys, "verify", theory, "--ltl", formula, "--json")
    return json.loads(out)["status"]


# ------------------------------------------------- A: a define after the first Z3 step


def test_a_definition_read_after_the_first_z3_step_is_encoded(tmp_path, capsys):
    theory = write(tmp_path, "reading.tr", READING)
    script = write(tmp_path, "late.trp", f"""\
theory "{theory}"

theorem warmup: G(do watch())
proof
  fix i
  show do watch() at i by (Action)
qed

define big = bel (reading(D) & D > 7)

theorem never_big: G(not big)
proof
  fix i
  show not big at i by (Action)
qed
""")
    code, doc = check_json(capsys, script)
    assert statuses(doc)["warmup"] == "proved"
    # a reading of 8 is above 7: the claim is false, and verify says so
    assert statuses(doc)["never_big"] != "proved", "G(not big) was proved on an encoding without the constant 7"
    assert code == 1
    assert verify_status(capsys, theory, "G(not bel (reading(D) & D > 7))") == "refuted"


def test_the_definition_first_used_in_a_later_theorem_reaches_the_encoding(tmp_path, capsys):
    # the same, with the define between two steps' theorems and used only in a `have`
    theory = write(tmp_path, "reading.tr", READING)
    script = write(tmp_path, "late_have.trp", f"""\
theory "{theory}"

theorem warmup: G(do watch())
proof
  fix i
  show do watch() at i by (Action)
qed

define big = bel (reading(D) & D > 7)

theorem big_means_go: G(big => do go(0))
proof
  fix i
  assume b: big at i
  have nothing: do go(0) at i by (Action)
  show do go(0) at i from nothing
qed
""")
    code, doc = check_json(capsys, script)
    # a reading of 8 makes rule 1 fire, go(1): the claim is false
    assert statuses(doc)["big_means_go"] != "proved"
    assert code == 1
    assert verify_status(capsys, theory, "G(bel (reading(D) & D > 7) => do go(0))") == "refuted"


def test_a_formula_the_encoding_was_not_built_from_rebuilds_it(tmp_path, capsys, monkeypatch):
    # the same script, with the survey of the script's formulas made to miss
    # everything: the formulas the steps resolve still reach the encoding
    from tr_proofs.proof import checker as C

    monkeypatch.setattr(C.Checker, "_all_formulas", lambda self: [])
    theory = write(tmp_path, "reading.tr", READING)
    script = write(tmp_path, "late.trp", f"""\
theory "{theory}"

theorem warmup: G(do watch())
proof
  fix i
  show do watch() at i by (Action)
qed

define big = bel (reading(D) & D > 7)

theorem never_big: G(not big)
proof
  fix i
  show not big at i by (Action)
qed
""")
    result = C.check_script(str(script))
    assert [t.status for t in result.theorems] == ["proved", "failed"]


# ------------------------------------------------- definitions expand without capture


def test_a_definition_under_a_quantifier_of_the_same_name_is_not_captured(tmp_path, capsys):
    # any_far: some bottle is seen far away, in some direction (R is the bel's own)
    script = write(tmp_path, "capture.trp", f"""\
theory "{BOTTLE}"

define any_far = bel see(bottle, far, R)

theorem far_is_left: G((exists R: dir. (R = left & any_far)) => bel see(bottle, far, left))
proof
  fix i
  show (exists R: dir. (R = left & any_far)) => bel see(bottle, far, left) at i by (Action)
qed
""")
    code, doc = check_json(capsys, script)
    # captured, R = left & bel see(bottle, far, R) would give the consequent: a false claim proved
    assert statuses(doc)["far_is_left"] != "proved"
    assert code == 1
    # what the statement means, written out: a far bottle on the right refutes it
    assert verify_status(capsys, BOTTLE, "G((exists R: dir. (R = left & bel see(bottle, far, Q))) => bel see(bottle, far, left))") == "refuted"


def test_a_definition_used_outside_a_quantifier_still_means_the_same(tmp_path, capsys):
    script = write(tmp_path, "no_capture.trp", f"""\
theory "{BOTTLE}"

define any_far = bel see(bottle, far, R)

theorem far_is_far: G((exists R: dir. (R = left & any_far)) => any_far)
proof
  fix i
  show (exists R: dir. (R = left & any_far)) => any_far at i by (Action)
qed
""")
    code, doc = check_json(capsys, script)
    assert statuses(doc)["far_is_far"] == "proved" and code == 0


# ------------------------------------------------- the kernel's theorem is the statement


def test_a_theorem_is_proved_only_when_the_kernel_states_exactly_it(tmp_path, capsys):
    # auto proves G(R => F not R) by physics progress: here R = not sees_bottle, and
    # the kernel's theorem is G(not sees_bottle => F sees_bottle), equivalent to the
    # statement but not it
    script = write(tmp_path, "statement.trp", f"""\
theory "{BOTTLE}"

define sees_bottle = exists D, R. bel see(bottle, D, R)

theorem blind_sees: G(not sees_bottle => F not not sees_bottle)
proof
  auto
qed
""")
    code, doc = check_json(capsys, script)
    assert statuses(doc)["blind_sees"] == "failed"
    assert code == 1
    first = doc["errors"][0]
    assert first["line"] == 7 and "which is not the goal as stated" in first["message"], doc["errors"]


# ------------------------------------------------- bad scripts: located errors, exit 2


def test_two_theorems_of_one_name_are_bad_input_at_the_second(tmp_path, capsys):
    script = write(tmp_path, "twice.trp", f"""\
theory "{BOTTLE}"

theorem t: G(do get_close_to(bottle))
proof
  fix i
  show do get_close_to(bottle) at i by (Action)
qed

theorem t: G(not do get_close_to(bottle))
proof
  sorry
qed
""")
    code, out, err = run(capsys, "check", script)
    assert code == 2
    assert f"{script}:9:9: error: a theorem named t is already stated at line 3" in err, err
    code, out, err = run(capsys, "check", script, "--json")
    assert code == 2 and json.loads(out)["error"] == "input"


def test_a_cycle_of_definitions_is_reported_once_at_its_first_definition(tmp_path, capsys):
    script = write(tmp_path, "cycle.trp", f"""\
theory "{BOTTLE}"

define a = b
define b = a

theorem t: G(a => a)
proof
  sorry
qed
""")
    code, out, err = run(capsys, "check", script, "--json")
    assert code == 2
    diagnostics = json.loads(out)["diagnostics"]
    assert len(diagnostics) == 1, diagnostics
    assert diagnostics[0]["line"] == 3 and "cycle" in diagnostics[0]["message"], diagnostics
    assert "a -> b -> a" in diagnostics[0]["message"]


def test_a_definition_that_uses_itself_is_a_cycle(tmp_path, capsys):
    script = write(tmp_path, "self.trp", f"""\
theory "{BOTTLE}"

define a = bot_in_front & a

theorem t: G(a => a)
proof
  sorry
qed
""")
    code, out, err = run(capsys, "check", script)
    assert code == 2
    assert f"{script}:3:8: error: the definitions form a cycle: a -> a" in err, err


def test_the_checker_does_not_trust_a_tactic_to_return_the_goal(tmp_path, monkeypatch):
    # a tactic (here auto, with its own check removed) that hands back a theorem of
    # an equivalent formula: the theorem as stated is still not proved
    from tr_proofs.proof import checker as C

    monkeypatch.setattr(C.Checker, "auto", lambda self, target, record: self._auto_closed(target, record))
    script = write(tmp_path, "trusting.trp", f"""\
theory "{BOTTLE}"

define sees_bottle = exists D, R. bel see(bottle, D, R)

theorem blind_sees: G(not sees_bottle => F not not sees_bottle)
proof
  auto
qed
""")
    result = C.check_script(str(script))
    assert result.theorems[0].status == "failed" and not result.ok()
    assert result.errors[0].span.line == 5
    assert "not the statement G(not sees_bottle => F not not sees_bottle)" in result.errors[0].message


def test_a_theorem_that_uses_a_definition_further_down_says_so(tmp_path, capsys):
    script = write(tmp_path, "forward.trp", f"""\
theory "{BOTTLE}"

theorem t: G(not spinning)
proof
  sorry
qed

define spinning = rot_spd = 0.5 & fwd_spd = 0
""")
    code, doc = check_json(capsys, script)
    assert code == 2 and doc["error"] == "input"  # bad input, before any proof is tried (issue 17)
    assert doc["diagnostics"][0]["line"] == 3 and "spinning is defined further down (line 8)" in doc["diagnostics"][0]["message"]
