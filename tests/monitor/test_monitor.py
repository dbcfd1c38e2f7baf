"""`tr-prove monitor` on made-up logs of the paper's robot: a run that obeys
the assumptions passes; each fault names its assumption at its step; a run
that ends mid-turn leaves (4) pending; bad logs are located errors."""

from __future__ import annotations

import json
from pathlib import Path

from conftest import REPO
from tr_proofs.cli import main
from tr_proofs.monitor.simulated import csv_text, jsonl_text, robot_run

BOTTLE = REPO / "theories" / "bottle_robot.tr"


def monitor(capsys, *args):
    code = main(["monitor", *map(str, args)])
    out, err = capsys.readouterr()
    assert "Traceback" not in out + err
    return code, out, err


def report(capsys, log: Path, theory: Path = BOTTLE):
    code, out, err = monitor(capsys, theory, "--log", log, "--json")
    doc = json.loads(out)
    return code, doc, {a["label"]: a for a in doc["assumptions"]}


def write(tmp_path: Path, records, name="run.jsonl") -> Path:
    path = tmp_path / name
    path.write_text(jsonl_text(records), encoding="utf-8")
    return path


def violated(table) -> list:
    return sorted(label for label, a in table.items() if a["violations"])


def test_a_run_that_obeys_the_assumptions_holds(capsys, tmp_path):
    code, doc, table = report(capsys, write(tmp_path, robot_run(120)))
    assert code == 0 and doc["status"] == "holds"
    assert set(table) == {"(1)", "(2)", "(4)", "(5)", "(6)", "(7)", "(frame)"}
    assert all(a["status"] == "holds" for a in table.values())
    assert table["(1)"]["steps_checked"] == 120 and table["(7)"]["steps_checked"] == 119
    assert doc["conformance"] == {"steps_checked": 120, "differences": 0, "program_stuck": 0, "first_difference": None}


def test_a_slip_while_turning_names_1_at_its_step(capsys, tmp_path):
    code, doc, table = report(capsys, write(tmp_path, robot_run(120, slip_at=75)))
    assert code == 1 and violated(table) == ["(1)"]
    first = table["(1)"]["first_violation"]
    assert (first["step"], first["time"], first["line"]) == (75, 7.4, 75)
    assert first["env_after"]["rot_spd"] == "0.4" and first["actions"] == ["turn(right, 0.5)"]
    assert table["(1)"]["violations"] == 1


def test_the_paper_s_tolerance_admits_a_small_slip_and_not_a_large_one(capsys, tmp_path):
    text = BOTTLE.read_text(encoding="utf-8").replace("|- rot_spd = S\n", "|- rot_spd = S ± S * 0.1\n")
    assert "±" in text
    theory = tmp_path / "tolerant.tr"
    theory.write_text(text, encoding="utf-8")
    code, _, table = report(capsys, write(tmp_path, robot_run(120, slip_at=75, slip_speed=0.46), "small.jsonl"), theory)
    assert table["(1)"]["violations"] == 0
    code, _, table = report(capsys, write(tmp_path, robot_run(120, slip_at=75, slip_speed=0.4), "large.jsonl"), theory)
    assert code == 1 and table["(1)"]["first_violation"]["step"] == 75
    # without the tolerance the small slip is a violation
    code, _, table = report(capsys, write(tmp_path, robot_run(120, slip_at=75, slip_speed=0.46), "small2.jsonl"))
    assert table["(1)"]["first_violation"]["step"] == 75


def test_a_bottle_in_front_but_not_seen_names_5(capsys, tmp_path):
    code, _, table = report(capsys, write(tmp_path, robot_run(120, unseen_at=20)))
    assert code == 1 and violated(table) == ["(5)"]
    assert table["(5)"]["first_violation"]["step"] == 20
    assert table["(5)"]["first_violation"]["percepts"] == []


def test_a_run_that_ends_mid_turn_leaves_4_pending(capsys, tmp_path):
    code, out, _ = monitor(capsys, BOTTLE, "--log", write(tmp_path, robot_run(60, spin_at_end=125)))
    assert code == 0
    assert "pending at the end of the log: open since step 61 (time 6 s), for 12.4 s" in out
    code, doc, table = report(capsys, tmp_path / "run.jsonl")
    assert table["(4)"]["status"] == "pending" and table["(4)"]["violations"] == 0
    [pending] = table["(4)"]["pending"]
    assert (pending["since_step"], pending["seconds"]) == (61, 12.4)
    assert "bot_in_front" in pending["awaiting"]


def test_the_robot_reaching_the_bottle_leaves_nothing_pending(capsys, tmp_path):
    # the same spin, but the cycle goes on until the bottle comes
    _, _, table = report(capsys, write(tmp_path, robot_run(120)))
    assert table["(4)"]["pending"] == []


def test_csv_reads_as_the_same_run(capsys, tmp_path):
    path = tmp_path / "run.csv"
    path.write_text(csv_text(robot_run(120, slip_at=75)), encoding="utf-8")
    code, doc, table = report(capsys, path)
    assert code == 1 and violated(table) == ["(1)"] and table["(1)"]["first_violation"]["line"] == 76  # after the header


def test_the_first_action_that_differs_names_both_rules(capsys, tmp_path):
    records = list(robot_run(120))
    assert records[39]["percepts"] == ["see(bottle, far, centre)"]
    records[39]["actions"] = ["turn(right, 0.5)"]
    code, out, _ = monitor(capsys, BOTTLE, "--log", write(tmp_path, records))
    assert code == 1
    assert "(actions) at step 40" in out
    _, doc, _ = report(capsys, tmp_path / "run.jsonl")
    first = doc["conformance"]["first_difference"]
    assert first["step"] == 40 and doc["conformance"]["differences"] == 1
    assert first["program_rule"] == "get_close_to(bottle)#3 > approach_until(near, bottle, 4.5, 0.5)#2"
    assert first["logged_rule"] == "get_close_to(bottle)#4"  # its guard, true, holds; rule 3 comes first


def test_a_log_without_actions_checks_the_assumptions_only(capsys, tmp_path):
    code, doc, _ = report(capsys, write(tmp_path, robot_run(60, with_actions=False)))
    assert code == 0 and doc["conformance"]["steps_checked"] == 0


def bad(capsys, tmp_path, lines, name="bad.jsonl"):
    path = tmp_path / name
    path.write_text("".join(line + "\n" for line in lines), encoding="utf-8")
    code, out, err = monitor(capsys, BOTTLE, "--log", path)
    assert code == 2 and out == ""
    return err


GOOD = jsonl_text(robot_run(2)).splitlines()


def test_a_line_that_is_not_json_is_located(capsys, tmp_path):
    err = bad(capsys, tmp_path, [GOOD[0], '{"time": 0.1, "percepts": [}'])
    assert err.startswith(f"{tmp_path / 'bad.jsonl'}:2:28: error: not a JSON record")
    assert '{"time": 0.1, "percepts": [}' in err and "^" in err


def test_an_unknown_environment_variable_is_located(capsys, tmp_path):
    err = bad(capsys, tmp_path, [GOOD[0].replace('"fwd_spd"', '"fwd_speed"', 1)])
    assert ":1:" in err and "`fwd_speed` in `env` is not an environment variable of the theory" in err


def test_a_reading_of_the_wrong_type_is_located(capsys, tmp_path):
    err = bad(capsys, tmp_path, [GOOD[0].replace('"bot_in_front": false', '"bot_in_front": 0', 1)])
    assert "bot_in_front = 0 is not a value of its type bool" in err


def test_a_percept_that_is_not_declared_is_located(capsys, tmp_path):
    err = bad(capsys, tmp_path, [GOOD[0].replace('"percepts": []', '"percepts": ["seen(bottle)"]', 1)])
    assert ":1:" in err and "seen is not a declared percept" in err


def test_time_going_backwards_is_located(capsys, tmp_path):
    err = bad(capsys, tmp_path, [GOOD[1], GOOD[0]])
    assert ":2:" in err and "time goes backwards" in err


def test_a_csv_without_a_primed_column_is_located(capsys, tmp_path):
    text = csv_text(robot_run(2)).splitlines()
    text[0] = text[0].replace(",rot_spd'", ",rot_spd_after")
    err = bad(capsys, tmp_path, text, "bad.csv")
    assert ":1:1: error: the header has no `rot_spd'` column" in err


def test_a_speed_that_changes_between_steps_names_7_at_the_step_before(capsys, tmp_path):
    records = list(robot_run(120))
    records[80]["env"]["rot_spd"] = 0.3  # ε of step 81 is not ε′ of step 80
    code, _, table = report(capsys, write(tmp_path, records))
    assert code == 1 and "(7)" in violated(table)
    first = table["(7)"]["first_violation"]
    assert first["step"] == 80 and first["next_step"]["step"] == 81 and first["next_step"]["env"]["rot_spd"] == "0.3"


def test_a_bottle_that_moves_within_a_step_breaks_the_frame(capsys, tmp_path):
    records = list(robot_run(120))
    records[9]["env_after"]["bot_in_front"] = True
    code, _, table = report(capsys, write(tmp_path, records))
    assert code == 1 and table["(frame)"]["first_violation"]["step"] == 10


def test_an_empty_log_is_bad_input(capsys, tmp_path):
    err = bad(capsys, tmp_path, [])
    assert "holds no step" in err


def test_a_mapping_for_a_json_lines_log_is_a_usage_error(capsys, tmp_path):
    path = write(tmp_path, robot_run(2))
    code, out, err = monitor(capsys, BOTTLE, "--log", path, "--mapping", tmp_path / "m.toml")
    assert code == 2 and "--mapping is for ROS bags" in err


HISTORY = """\
percept seen(int), stop()
durative go(int)
tel seek()
seek() {
    stop ~> ()
    seen(N) commit_while true ~> go(N)
    true ~> ()
}
env moving : bool
actuated moving
assume (a) action: (exists N: int. do go(N)) |- moving
task seek()
"""


def test_a_rule_kept_by_commit_while_is_replayed_step_after_step(capsys, tmp_path):
    theory = tmp_path / "seek.tr"
    theory.write_text(HISTORY, encoding="utf-8")

    def step(t, percepts, actions):
        return {"time": t, "percepts": percepts, "actions": actions, "env": {"moving": t > 0}, "env_after": {"moving": True}}

    # go(1) stays committed though stop, an earlier guard, comes at step 2
    log = write(tmp_path, [step(0, ["seen(1)"], ["go(1)"]), step(1, ["seen(2)", "stop"], ["go(1)"]),
                           step(2, ["seen(2)", "stop"], ["go(1)"])])
    code, doc, _ = report(capsys, log, theory)
    assert code == 0 and doc["conformance"]["differences"] == 0
    log = write(tmp_path, [step(0, ["seen(2)", "stop"], ["go(2)"])], "fresh.jsonl")
    code, doc, _ = report(capsys, log, theory)
    assert code == 1 and doc["conformance"]["first_difference"]["program_rule"] == "seek()#1"


def test_a_time_that_is_not_a_finite_number_is_located(capsys, tmp_path):
    err = bad(capsys, tmp_path, [GOOD[0].replace('"time": 0.0', '"time": NaN', 1)])
    assert ":1:" in err and "`time` is not a finite number" in err


def test_a_quantifier_over_an_eventuality_is_refused_at_its_assumption(capsys, tmp_path):
    text = BOTTLE.read_text(encoding="utf-8").replace(
        "task get_close_to(bottle)", "assume (8) physics: forall K. G(rot_spd = K => F rot_spd = K)\ntask get_close_to(bottle)")
    theory = tmp_path / "quantified.tr"
    theory.write_text(text, encoding="utf-8")
    code, out, err = monitor(capsys, theory, "--log", write(tmp_path, robot_run(3)))
    line = text.splitlines().index("assume (8) physics: forall K. G(rot_spd = K => F rot_spd = K)") + 1
    assert code == 2 and err.startswith(f"{theory}:{line}:1: error: not supported yet: monitoring (8): forall over a temporal formula")
