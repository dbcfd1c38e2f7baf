"""`tr-prove obligations` end to end: the paper's theory (the done-when list of
issue 5), the JSON contract, saved counterexamples replayed by `tr-prove
simulate`, --jobs, exit statuses, and the corpus's bottle collector."""

from __future__ import annotations

import json
import re
import contextlib
import io
from pathlib import Path

import pytest

from catalogue import (ALL_PROVED, FAR, INCONSISTENT_LABELS, INCONSISTENT_LINES, NEAR, NO_DEFAULT, PAPER,
                                   PAPER_RULE4_LABELS, PAPER_VERDICTS, TASK, paper_text, with_assumptions,
                                   without_assumption, write)
from tr_proofs.cli import main

KINDS = {"regression", "progress", "goal", "completeness", "ground_action", "live_rule", "vacuity"}
FIELDS = {"id", "kind", "call", "rule", "status", "vacuous", "assumptions_used", "seconds", "counterexample"}


def tr_prove(capsys, *args) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def obligations_json(capsys, *args) -> tuple[int, dict]:
    code, out, _ = tr_prove(capsys, "obligations", *args, "--json")
    return code, json.loads(out)  # stdout is one JSON document and nothing else


def by_id(doc: dict) -> dict[str, dict]:
    return {o["id"]: o for o in doc["obligations"]}


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    """The paper's theory once, in-process, saving its counterexamples."""
    saved = tmp_path_factory.mktemp("counterexamples")
    # capsys is function-scoped: capture by hand
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(["obligations", str(PAPER), "--json", "--jobs", "1", "--save-counterexamples", str(saved)])
    return code, json.loads(out.getvalue()), err.getvalue(), saved


# ------------------------------------------------------------ the paper's theory


def test_the_paper_theory_exits_1_the_honest_answer(paper_run):
    code, doc, _, _ = paper_run
    assert code == 1
    assert {o["id"]: o["status"] for o in doc["obligations"]} == PAPER_VERDICTS
    assert doc["summary"] == {"proved": 23, "refuted": 9, "unknown": 0}
    assert doc["task"] == TASK and doc["z3_version"]


def test_the_json_fields_tools_rely_on(paper_run):
    _, doc, _, _ = paper_run
    for o in doc["obligations"]:
        assert FIELDS <= set(o), o["id"]
        assert o["kind"] in KINDS and o["status"] in {"proved", "refuted", "unknown"}
        assert isinstance(o["vacuous"], bool) and isinstance(o["seconds"], (int, float)) and o["seconds"] >= 0
        assert all(re.fullmatch(r"\([A-Za-z0-9_]+\)", label) for label in o["assumptions_used"]), o["id"]
        cex = o["counterexample"]
        if o["status"] == "refuted" and o["kind"] not in ("live_rule", "ground_action"):
            assert set(cex) >= {"steps", "loop_start"}
            assert 1 <= cex["loop_start"] <= len(cex["steps"])
            for step in cex["steps"]:
                assert {"percepts", "firings", "actions", "control"} <= set(step)
        else:
            assert cex is None, o["id"]
    first = doc["obligations"][0]
    assert (first["kind"], first["call"], first["rule"]) == ("vacuity", None, None)


def test_regression_of_rule_4_is_proved_automatically_with_the_papers_labels(paper_run):
    _, doc, _, _ = paper_run
    o = by_id(doc)[f"regression:{TASK}#4"]
    assert o["status"] == "proved" and not o["vacuous"]
    assert set(o["assumptions_used"]) >= PAPER_RULE4_LABELS
    assert o["method"] == "physics progress by (4)"


def test_completeness_and_ground_actions_and_consistency(paper_run):
    _, doc, _, _ = paper_run
    obs = by_id(doc)
    for call in (TASK, NEAR, FAR):
        assert obs[f"completeness:{call}"]["status"] == "proved"
    ground = [o for o in doc["obligations"] if o["kind"] == "ground_action"]
    assert len(ground) == 4 + 3 + 3 and all(o["status"] == "proved" for o in ground)
    assert obs["vacuity"]["status"] == "proved" and obs["vacuity"]["method"].startswith("witness")


def test_dead_rules_are_warnings_on_stderr(paper_run):
    _, _, err, _ = paper_run
    assert err.splitlines() == [
        f"warning: rule 1 of {NEAR} can never fire",
        f"warning: rule 1 of {FAR} can never fire",
    ]


def _firings(steps) -> list[list[tuple[str, int]]]:
    return [[(f["call"], f["rule"]) for f in s["firings"]] for s in steps]


def test_rules_2_and_3_are_refuted_by_lassos_that_replay_in_simulate(paper_run, capsys):
    _, doc, _, saved = paper_run
    obs = by_id(doc)
    files = sorted(p.name for p in saved.iterdir())
    refuted = [o for o in doc["obligations"] if o["counterexample"] is not None]
    assert len(files) == len(refuted) == 7  # one .percepts file per refuted obligation with a lasso
    for o in refuted:
        path = Path(o["saved_counterexample"])
        assert path.parent == saved and path.suffix == ".percepts"
        text = path.read_text(encoding="utf-8")
        assert f"% loop from batch {o['counterexample']['loop_start']}" in text
        code, out, _ = tr_prove(capsys, "simulate", PAPER, "--percepts", path, "--json")
        sim = json.loads(out)
        assert code == 0 and sim["loop_start"] == o["counterexample"]["loop_start"]
        # the same percepts and the same firings as the counterexample reports
        assert [s["percepts"] for s in sim["steps"]] == [s["percepts"] for s in o["counterexample"]["steps"]]
        assert _firings(sim["steps"]) == _firings(o["counterexample"]["steps"]), o["id"]
    for j in (2, 3):
        o = obs[f"regression:{TASK}#{j}"]
        assert o["status"] == "refuted"
        cex = o["counterexample"]
        loop = cex["steps"][cex["loop_start"] - 1:]
        # rule j stays active on every step of the loop, forever: it never regresses
        assert all(s["firings"][0] == {**s["firings"][0], "call": TASK, "rule": j} for s in loop)


def test_the_goal_is_refuted_by_a_chase(paper_run):
    _, doc, _, _ = paper_run
    o = by_id(doc)[f"goal:{TASK}"]
    assert o["status"] == "refuted"
    cex = o["counterexample"]
    loop = cex["steps"][cex["loop_start"] - 1:]
    # Why this is the paper's "doggedly chase" (Section 2): on every step of the
    # loop, forever, the robot sees the bottle (rule 2 or 3 of get_close_to
    # fires) and runs approach_until towards it with a move action, yet never
    # sees it close (rule 1 never fires): whatever the robot does, the bottle
    # stays out of reach, i.e. it is moved away as the robot approaches.  (The
    # theory says nothing about what move does to fwd_spd, so the world's side of
    # the chase is unconstrained.)
    for step in loop:
        assert step["firings"][0]["call"] == TASK and step["firings"][0]["rule"] in (2, 3)
        assert step["firings"][1]["call"] in (NEAR, FAR)
        assert any(a.startswith("move(") for a in step["actions"])
        assert any("see(bottle," in p for p in step["percepts"])
    assert all(s["firings"][0]["rule"] != 1 for s in cex["steps"])


def test_the_table_groups_by_call_and_rule(capsys):
    code, out, err = tr_prove(capsys, "obligations", PAPER, "--jobs", "1")
    assert code == 1
    lines = out.splitlines()
    assert lines[0].startswith(f"{PAPER}: obligations of task {TASK} (bound 20, z3 ")
    headers = [line for line in lines if line and not line.startswith(" ")][1:-1]
    assert headers == ["(the whole theory)", TASK, NEAR, FAR]
    row = next(line for line in lines if line.strip().startswith("regression rule 4"))
    assert "proved" in row and "physics progress by (4); uses (4)" in row
    row = next(line for line in lines if line.strip().startswith("live_rule rule 1") and "dead rule" in line)
    assert "refuted (dead rule)" in row
    row = next(line for line in lines if line.strip().startswith("goal"))
    assert "refuted" in row and "percepts ↺[see(bottle," in row
    assert re.fullmatch(r"32 obligations: 23 proved, 9 refuted, 0 unknown \(2 dead rules, a warning\) in [0-9.]+ s", lines[-1])
    assert "can never fire" in err


def test_jobs_1_and_jobs_2_give_the_same_json(capsys, paper_run):
    _, one, _, _ = paper_run
    code, two = obligations_json(capsys, PAPER, "--jobs", "2")
    assert code == 1

    def strip(doc):
        doc = {k: v for k, v in doc.items() if k != "seconds"}
        doc["obligations"] = [{k: v for k, v in o.items() if k not in ("seconds", "saved_counterexample")} for o in doc["obligations"]]
        return doc

    assert strip(two) == strip(one)


# ------------------------------------------------------- theories built for a case


def test_without_4_the_regression_of_rule_4_is_refuted(capsys, tmp_path):
    path = write(tmp_path, "no4.tr", without_assumption(paper_text(), "4"))
    code, doc = obligations_json(capsys, path, "--jobs", "1")
    assert code == 1
    o = by_id(doc)[f"regression:{TASK}#4"]
    assert o["status"] == "refuted"
    cex = o["counterexample"]
    # the robot turns on the spot forever and never sees a bottle
    for step in cex["steps"][cex["loop_start"] - 1:]:
        assert step["firings"] == [{**step["firings"][0], "call": TASK, "rule": 4}] and step["percepts"] == []
        assert step["actions"] == ["turn(right, 0.5)"]


def test_a_procedure_without_a_default_rule_shows_the_belief_store(capsys, tmp_path):
    code, doc = obligations_json(capsys, write(tmp_path, "look.tr", NO_DEFAULT), "--jobs", "1")
    assert code == 1
    o = by_id(doc)["completeness:look()"]
    assert o["status"] == "refuted"
    assert o["notes"][0] == "at step 1 no guard of look() is inferable from the belief store []"
    (step,) = o["counterexample"]["steps"]
    assert step["percepts"] == [] and step["complete"] is False and step["stuck_call"] == "look()"
    code, out, _ = tr_prove(capsys, "obligations", write(tmp_path, "look.tr", NO_DEFAULT), "--jobs", "1")
    row = next(line for line in out.splitlines() if line.strip().startswith("completeness"))
    assert "refuted" in row and "belief store []" in row


def test_inconsistent_assumptions_prove_nothing(capsys, tmp_path):
    path = write(tmp_path, "inconsistent.tr", with_assumptions(paper_text(), *INCONSISTENT_LINES))
    code, doc = obligations_json(capsys, path, "--jobs", "1")
    assert code == 1
    vac = by_id(doc)["vacuity"]
    assert vac["status"] == "refuted" and vac["assumptions_used"] == INCONSISTENT_LABELS
    others = [o for o in doc["obligations"] if o["kind"] != "vacuity"]
    assert others and not [o["id"] for o in others if o["status"] != "unknown"]
    assert all(not o["vacuous"] and o["counterexample"] is None for o in others)
    assert all("(9), (10) are inconsistent" in o["notes"][0] for o in others)
    # and no dead-rule warnings drawn from them
    code, _, err = tr_prove(capsys, "obligations", path, "--jobs", "2")
    assert code == 1 and "can never fire" not in err


def test_a_theory_where_everything_is_proved_exits_0(capsys, tmp_path):
    path = write(tmp_path, "face.tr", ALL_PROVED)
    code, doc = obligations_json(capsys, path, "--jobs", "1")
    statuses = {o["id"]: o["status"] for o in doc["obligations"]}
    assert [k for k, v in statuses.items() if v != "proved"] == ["live_rule:face()#2"]
    assert statuses["live_rule:face()#2"] == "refuted"  # dead: a warning, not a failure
    vacuous = by_id(doc)["regression:face()#2"]
    assert vacuous["status"] == "proved" and vacuous["vacuous"] is True
    goal = by_id(doc)["goal:face()"]
    assert goal["method"] == "physics progress by (2), then eventually (from progress)"
    assert code == 0
    code, out, err = tr_prove(capsys, "obligations", path, "--jobs", "1")
    assert code == 0
    assert "14 obligations: 13 proved, 1 refuted, 0 unknown (1 dead rule, a warning)" in out
    assert err == "warning: rule 2 of face() can never fire\n"


def test_one_unknown_is_enough_for_exit_1(capsys, tmp_path):
    # the same theory without (2): nothing says turning gets the robot centred
    path = write(tmp_path, "face.tr", without_assumption(ALL_PROVED, "2"))
    code, doc = obligations_json(capsys, path, "--jobs", "1", "--bound", "3")
    assert code == 1
    assert by_id(doc)["regression:face()#3"]["status"] == "refuted"


# --------------------------------------------------------------------- the corpus


@pytest.mark.slow
def test_the_bottle_collector_gets_a_verdict_or_a_named_unknown(capsys, corpus_dir, tmp_path):
    # no environment assumptions: its see_at distances are compared only with
    # constants (exact), its commit_while and timed sequence over-approximated;
    # a counterexample counts only when the runtime, with its history, replays it
    program = corpus_dir / "bottle_collector__bottleCollector.qlg"
    saved = tmp_path / "cex"
    code, doc = obligations_json(capsys, program, "--task", "collect_bottle()", "--jobs", "1", "--bound", "3",
                                 "--save-counterexamples", saved)
    assert code == 1
    assert doc["task"] == "collect_bottle()" and len(doc["obligations"]) > 50
    by_status = {s: [o for o in doc["obligations"] if o["status"] == s] for s in ("proved", "refuted", "unknown")}
    assert len(by_status["proved"]) > 40 and len(by_status["refuted"]) > 10
    for o in by_status["unknown"]:
        # what is left unknown needs the timed sequence's clock, and says so
        assert any("timed action sequence at line 91" in n for n in o["notes"]) or o["rule"] == 6, o
    completeness = [o for o in doc["obligations"] if o["kind"] == "completeness"]
    assert completeness and all(o["status"] == "proved" for o in completeness)
    # a refuted regression: the robot approaches a bottle that stays where it is, for ever
    o = next(o for o in by_status["refuted"] if o["id"] == "regression:approach(bottle, 2.5, 0.3)#2")
    steps = o["counterexample"]["steps"]
    assert steps[-1]["firings"][-1] == {**steps[-1]["firings"][-1], "call": "approach(bottle, 2.5, 0.3)", "rule": 2}
    percepts = o["saved_counterexample"]
    code = main(["simulate", str(program), "--task", "collect_bottle()", "--percepts", percepts, "--json"])
    replay = json.loads(capsys.readouterr().out)
    assert code == 0
    assert [[(f["call"], f["rule"]) for f in s["firings"]] for s in replay["steps"]] == \
        [[(f["call"], f["rule"]) for f in s["firings"]] for s in steps]


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("args, message", [
    (["--bound", "0"], "--bound must be at least 1"),
    (["--jobs", "0"], "--jobs must be at least 1"),
    (["--task", "get_close_to(3)"], "3 is not a value of type thing"),
    (["--task", "fly()"], "the task fly is not a defined TeleoR procedure"),
])
def test_bad_arguments_exit_2_with_a_message(capsys, args, message):
    code, out, err = tr_prove(capsys, "obligations", PAPER, *args)
    assert code == 2 and message in err


def test_a_missing_theory_exits_2(capsys, tmp_path):
    code, _, err = tr_prove(capsys, "obligations", tmp_path / "absent.tr")
    assert code == 2 and "absent.tr" in err


def test_save_counterexamples_into_a_file_is_bad_input(capsys, tmp_path):
    target = write(tmp_path, "not_a_dir", "")
    code, _, err = tr_prove(capsys, "obligations", write(tmp_path, "look.tr", NO_DEFAULT), "--save-counterexamples", target)
    assert code == 2 and "not a directory" in err


# ------------------------------------------------------------ options and display


def test_progress_obligations_on_request(capsys):
    code, doc = obligations_json(capsys, PAPER, "--progress", "--bound", "2", "--jobs", "1")
    assert code == 1
    progress = {o["id"]: o for o in doc["obligations"] if o["kind"] == "progress"}
    assert sorted(progress) == sorted(f"progress:{c}#{j}" for c, js in ((TASK, (2, 3, 4)), (NEAR, (2, 3)), (FAR, (2, 3))) for j in js)
    # rules 2 and 3 do not progress either (the world may set them back for
    # ever); rule 4 progresses, by the paper's argument and a stronger antecedent
    assert progress[f"progress:{TASK}#2"]["status"] == "refuted"
    assert progress[f"progress:{TASK}#4"]["status"] == "proved"
    assert "stronger antecedent" in progress[f"progress:{TASK}#4"]["method"]


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_progress_line_on_a_terminal_once_a_run_takes_a_second():
    from tr_proofs.cli import Output
    from tr_proofs.commands.obligations import _Progress
    from tr_proofs.obligations.run import Result

    err = _Terminal()
    progress = _Progress(Output(False, io.StringIO(), err))
    result = Result("regression:t()#2", "regression", "t()", 2, "proved", "m", 0.1)
    progress.update(1, 3, result)
    assert err.getvalue() == ""  # not within the first second
    progress.start -= 2.0
    progress.update(2, 3, result)
    assert "2/3 obligations (regression:t()#2)" in err.getvalue()
    progress.finish()
    assert err.getvalue().endswith("\r")  # the line is cleared again
    quiet = io.StringIO()  # not a terminal: nothing
    p = _Progress(Output(False, io.StringIO(), quiet))
    p.start -= 2.0
    p.update(1, 1, result)
    p.finish()
    assert quiet.getvalue() == ""


def test_with_approach_assumptions_every_regression_is_proved_and_the_chase_remains(capsys):
    # theories/bottle_approach.tr adds to the paper's theory that driving at a
    # bottle seen near (far) gets it closer: then every regression is proved
    # automatically, and the goal is still refuted, by the paper's own scenario
    # ("whenever the robot is about to get close to a bottle, the bottle is either
    # moved out of sight or further away"): the loop has a step where the bottle
    # is seen and a step where it is out of sight, and rule 1 never fires.
    code, doc = obligations_json(capsys, PAPER.parent / "bottle_approach.tr", "--jobs", "1")
    assert code == 1
    obs = by_id(doc)
    regressions = [o for o in doc["obligations"] if o["kind"] == "regression"]
    assert len(regressions) == 7 and all(o["status"] == "proved" for o in regressions)
    goal = obs[f"goal:{TASK}"]
    assert goal["status"] == "refuted"
    loop = goal["counterexample"]["steps"][goal["counterexample"]["loop_start"] - 1:]
    assert any(s["percepts"] == [] for s in loop) and any(s["percepts"] for s in loop)
    assert all(s["firings"][0]["rule"] != 1 for s in goal["counterexample"]["steps"])


def test_the_errors_cross_process_boundaries():
    """The obligations pool sends errors back from its workers: each must pickle."""
    import pickle

    from tr_proofs.diagnostics import Diagnostic, InputError, RuntimeEvalError, UnsupportedError
    from tr_proofs.runtime.simulate import SimulationError

    cause = RuntimeEvalError("no rule", None, "detail")
    cause.evaluating = "t()"
    for exc in (cause, SimulationError(3, cause, ()), UnsupportedError("min_time", None, "needs a clock"),
                InputError(Diagnostic("error", "bad", None))):
        back = pickle.loads(pickle.dumps(exc))
        assert type(back) is type(exc) and str(back) == str(exc)
    assert pickle.loads(pickle.dumps(cause)).evaluating == "t()"
