"""A local step whose context is unsatisfiable without its goal proves
anything: the checker accepts it (the kernel is right to) and warns, naming
what contradicts (DESIGN.md, "assume false slipping through")."""

from __future__ import annotations

import json

from tr_proofs.cli import main

from conftest import THEORIES

CONTRADICTORY = f"""import "{THEORIES / 'bottle_robot.tr'}"
assume (twice) action: forall S. do turn(right, S) |- rot_spd = S + 1
"""

SCRIPT = """theory "{theory}"

theorem spins: G(active(get_close_to(bottle), 4) => F bot_in_front)
proof
  fix i
  assume a: active(get_close_to(bottle), 4) at i
  have fast: rot_spd = 9 at e'(i) by (Action), (1), (twice)
  show F bot_in_front at i by (4)
qed
"""


def check(tmp_path, capsys, script, *extra):
    theory = tmp_path / "t.tr"
    theory.write_text(CONTRADICTORY, encoding="utf-8")
    path = tmp_path / "s.trp"
    path.write_text(script.format(theory=theory), encoding="utf-8")
    code = main(["check", str(path), *extra])
    return code, capsys.readouterr()


def test_contradicting_assumptions_in_a_step_are_a_warning_that_names_them(tmp_path, capsys):
    code, out = check(tmp_path, capsys, SCRIPT, "--json")
    doc = json.loads(out.out)
    steps = doc["theorems"][0]["steps"]
    fast = next(s for s in steps if s["line"] == 7)
    assert fast["status"] == "ok"
    # (1) and (twice) disagree on rot_spd wherever rule 4 is active (hypothesis a)
    assert "(twice)" in fast["warning"] and "hypothesis a" in fast["warning"]
    assert [w["line"] for w in doc["warnings"]] == [7]
    assert all(s["warning"] is None for s in steps if s["line"] != 7)


def test_the_warning_is_printed_with_the_step(tmp_path, capsys):
    _, out = check(tmp_path, capsys, SCRIPT)
    assert "s.trp:7:3: warning: the step's context alone is unsatisfiable (" in out.err


def test_an_impossible_case_names_its_hypotheses(tmp_path, capsys):
    # `other` fails (and is admitted so the check goes on); `odd` then rests on
    # two hypotheses that cannot both hold
    script = (f'theory "{THEORIES / "bottle_robot.tr"}"\n\n'
              "theorem spins: G(active(get_close_to(bottle), 4) => fwd_spd' = 3)\nproof\n  fix i\n"
              "  assume a: active(get_close_to(bottle), 4) at i\n"
              "  have slow: rot_spd = 0.5 at e'(i) by (Action), (1)\n"
              "  have other: rot_spd = 0.25 at e'(i) by (Action), (1)\n"
              "  have odd: fwd_spd = 3 at e'(i) from slow, other by (2)\n"
              "  show fwd_spd' = 3 at i from odd\nqed\n")
    path = tmp_path / "odd.trp"
    path.write_text(script, encoding="utf-8")
    assert main(["check", str(path), "--json"]) == 1
    steps = json.loads(capsys.readouterr().out)["theorems"][0]["steps"]
    by_line = {s["line"]: s for s in steps}
    assert by_line[8]["status"] == "failed" and by_line[9]["status"] == "ok"
    assert "hypothesis slow, other" in by_line[9]["warning"] and "a case that cannot happen" in by_line[9]["warning"]


def test_the_papers_proof_has_no_warning(capsys):
    from conftest import PROOFS

    assert main(["check", str(PROOFS / "turn_regression.trp"), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["warnings"] == []


def test_explain_shows_the_warning_on_its_line(tmp_path, capsys):
    check(tmp_path, capsys, SCRIPT)
    main(["explain", str(tmp_path / "s.trp")])
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if "rot_spd = 9" in x)
    following = out.splitlines()[out.splitlines().index(line) + 1]
    assert "warning: the step's context alone is unsatisfiable" in line + following
