"""The regression picture (`tr-prove obligations --graph`): a cluster per call
instance, a node per rule coloured by its regression verdict, the edges the
regression claim is about, calls dashed; Graphviz renders it, and without
Graphviz the .dot file is written with a note saying how to render it."""

from __future__ import annotations

import argparse
import io
import json
import re

import pytest

from catalogue import FAR, NEAR, PAPER, TASK
from report_runs import have_dot, paper_report
from tr_proofs.cli import Output, main
from tr_proofs.logic.theory import load_theory
from tr_proofs.obligations.generate import survey
from tr_proofs.report import graph, pictures
from tr_proofs.syntax.parser import parse_term

RULES = {TASK: 4, NEAR: 3, FAR: 3}


@pytest.fixture(scope="module")
def found():
    return survey(load_theory(str(PAPER)), parse_term(TASK, "--task"))  # the call instances and their rules


@pytest.fixture(scope="module")
def picture(found):
    return graph.build_picture(found, parse_term(TASK, "--task"), paper_report().doc["obligations"])


def node(picture, call: str, rule: int) -> graph.RuleNode:
    return next(n for n in picture.nodes() if n.call == call and n.index == rule)


def test_a_cluster_per_call_instance_and_a_node_per_rule(picture):
    assert [c.call for c in picture.clusters] == [TASK, NEAR, FAR]
    assert {c.call: len(c.rules) for c in picture.clusters} == RULES
    dot = graph.to_dot(picture)
    assert dot.count("subgraph cluster_") == 3
    assert len(re.findall(r'^\s+c\d+r\d+ \[label=', dot, re.M)) == sum(RULES.values())


def test_the_colours_tell_the_papers_story(picture):
    # rule 4 regresses by the Section 4.3 argument; rules 2 and 3 do not;
    # rule 1 of each approach_until is dead
    assert node(picture, TASK, 4).verdict == "proved"
    assert node(picture, TASK, 2).verdict == node(picture, TASK, 3).verdict == "refuted"
    assert node(picture, TASK, 1).verdict == "goal rule"
    assert node(picture, NEAR, 1).verdict == node(picture, FAR, 1).verdict == "dead"
    dot = graph.to_dot(picture)
    c0r4 = next(line for line in dot.splitlines() if line.strip().startswith("c0r4 ["))
    assert graph.COLOURS["proved"] in c0r4 and "4: true" in c0r4 and "turn(right, 0.5)" in c0r4
    assert picture.clusters[0].goal_status == "refuted"
    assert "(goal refuted)" in dot


def test_labels_are_the_instantiated_guard_and_action(picture):
    rule3 = node(picture, NEAR, 3)
    assert (rule3.guard, rule3.action) == ("see(bottle, _, Dir)", "move(3.0), turn(Dir, 1.0)")


def test_the_proved_regression_reaches_the_earlier_rules_and_refuted_ones_stay(picture):
    dot = graph.to_dot(picture)
    reaches = set(re.findall(r"(c\d+r\d+) -> (c\d+r\d+) \[style=solid", dot))
    assert reaches == {("c0r4", "c0r1"), ("c0r4", "c0r2"), ("c0r4", "c0r3")}
    stays = set(re.findall(r'(c\d+r\d+) -> \1 \[color="#c0392b", label="stays active"', dot))
    assert stays == {"c0r2", "c0r3", "c1r2", "c1r3", "c2r2", "c2r3"}


def test_calls_are_dashed_edges_into_the_callees_cluster(picture):
    dot = graph.to_dot(picture)
    calls = re.findall(r"(c\d+r\d+) -> (c\d+r\d+) \[style=dashed[^\]]*lhead=(cluster_\d+)", dot)
    assert sorted(calls) == [("c0r2", "c1r1", "cluster_1"), ("c0r3", "c2r1", "cluster_2")]


def test_rule_4_reaches_the_rules_whose_guard_can_hold_once_a_bottle_is_in_front(picture):
    # By hand: rule 4 (true ~> turn(right, 0.5)) regresses through (4),
    # G(((rot_spd = 0.5 & fwd_spd = 0) W bot_in_front) => F bot_in_front), so
    # what its proof reaches is B = bot_in_front.  Where a bottle is in front,
    # (5) says some see(bottle, D, R) is believed, and nothing bounds D: the
    # guards see(bottle, close, _), see(bottle, near, _) and see(bottle, far, _)
    # of rules 1, 2 and 3 can each hold there.  So rules 1 to 3, and this time
    # because the proof's B allows each of them, not because they come earlier.
    reg = next(o for o in paper_report().doc["obligations"] if o["id"] == f"regression:{TASK}#4")
    assert reg["reaches"] == {"through": "(4)", "becomes_true": "bot_in_front", "rules": [1, 2, 3], "unknown": []}
    rule4 = node(picture, TASK, 4)
    assert (rule4.reaches, rule4.reach_unknown, rule4.claimed) == ([1, 2, 3], [], False)
    dot = graph.to_dot(picture)
    assert set(re.findall(r'c0r4 -> (c\d+r\d+) \[style=solid, class="reaches"', dot)) == {"c0r1", "c0r2", "c0r3"}
    # the refuted regressions reach nothing
    assert all(o["reaches"] is None for o in paper_report().doc["obligations"] if o["status"] != "proved")


# rule 3 walks home: (arrive) says walking at speed 1 until home gets the
# robot home, where (seen) makes at(home) believed and (found) makes no
# lost(_) believed.  So the proof of its regression reaches rule 1 and never
# rule 2, which is live (lost(home) can be believed away from home).
WALK = """\
def place ::= home | shop
percept at(place), lost(place)
durative go(num)

tel walk(place)
walk(P) {
    at(P) ~> ()
    lost(P) ~> ()
    true ~> go(1.0)
}

env at_home : bool, speed : num
actuated speed
assume (go) action: forall S. do go(S) |- speed = S
assume (arrive) physics: G((speed = 1.0 W at_home) => F at_home)
assume (seen) sensor: at_home |- bel at(home)
assume (found) sensor: at_home |- not (exists P. bel lost(P))
assume (keep) system: forall K. G(speed' = K => X(speed = K))
task walk(home)
"""


def test_a_proved_rule_reaches_only_the_earlier_rule_its_proof_makes_true(tmp_path, capsys):
    theory = tmp_path / "walk.tr"
    theory.write_text(WALK, encoding="utf-8")
    picture_file = tmp_path / "walk.dot"
    code = main(["obligations", str(theory), "--json", "--jobs", "1", "--graph", str(picture_file)])
    out, _ = capsys.readouterr()
    by_id = {o["id"]: o for o in json.loads(out)["obligations"]}
    assert code == 1  # rule 2 stays active while lost: refuted
    assert by_id["regression:walk(home)#3"]["status"] == "proved"
    assert by_id["live_rule:walk(home)#2"]["status"] == "proved"  # rule 2 is not dead: it is left out by the proof
    assert by_id["regression:walk(home)#3"]["reaches"] == {"through": "(arrive)", "becomes_true": "at_home",
                                                          "rules": [1], "unknown": []}
    dot = picture_file.read_text(encoding="utf-8")
    assert re.findall(r"c0r3 -> (c\d+r\d+) \[style=(?!invis)", dot) == ["c0r1"]  # invis: the rule order


def _with_reaches(reaches):
    return [dict(o, reaches=reaches) if o["id"] == f"regression:{TASK}#4" else o for o in paper_report().doc["obligations"]]


def test_an_undecided_reach_keeps_its_edge_drawn_differently(found):
    changed = _with_reaches({"through": "(4)", "becomes_true": "bot_in_front", "rules": [1], "unknown": [2, 3]})
    dot = graph.to_dot(graph.build_picture(found, parse_term(TASK, "--task"), changed))
    assert re.findall(r'c0r4 -> (c\d+r\d+) \[style=solid', dot) == ["c0r1"]
    assert re.findall(r'c0r4 -> (c\d+r\d+) \[style=dotted, color="#b7791f", label="\?", class="reaches-unknown"', dot) \
        == ["c0r2", "c0r3"]


def test_a_regression_proved_without_a_recorded_reach_draws_only_the_claim(found):
    # a proof script proves the claim and says nothing of which rule comes next
    dot = graph.to_dot(graph.build_picture(found, parse_term(TASK, "--task"), _with_reaches(None)))
    assert set(re.findall(r'c0r4 -> (c\d+r\d+) \[style=dotted, class="claims"', dot)) == {"c0r1", "c0r2", "c0r3"}
    assert "c0r4 -> c0r1 [style=solid" not in dot


def test_an_unknown_regression_has_dotted_edges(found):
    doc = paper_report().doc
    changed = [dict(o, status="unknown", counterexample=None) if o["id"] == f"regression:{TASK}#3" else o
               for o in doc["obligations"]]
    dot = graph.to_dot(graph.build_picture(found, parse_term(TASK, "--task"), changed))
    assert set(re.findall(r"c0r3 -> (c\d+r\d+) \[style=dotted", dot)) == {"c0r1", "c0r2"}
    assert 'c0r3 -> c0r3' not in dot


@pytest.mark.skipif(not have_dot(), reason="Graphviz's dot is not installed (apt-get install graphviz)")
def test_the_svg_has_one_node_per_rule():
    run = paper_report()
    svg = run.picture.read_text(encoding="utf-8")
    assert svg.lstrip().startswith("<?xml") and "<svg" in svg
    assert svg.count('<g id="node') == sum(RULES.values())
    assert svg.count('class="cluster"') == 3
    assert f"wrote {run.picture}" in run.stderr  # a note on stderr: stdout is the JSON


def _args(**kw) -> argparse.Namespace:
    return argparse.Namespace(theory=str(PAPER), graph=kw.get("graph"), html=kw.get("html"))


def test_without_dot_the_dot_file_is_written_and_the_command_says_how(found, tmp_path, monkeypatch):
    monkeypatch.setattr(graph, "dot_program", lambda: None)
    target = tmp_path / "picture.svg"
    args = _args(graph=str(target))
    pictures.check_picture_outputs(args)
    err = io.StringIO()
    pictures.write_pictures(args, found, parse_term(TASK, "--task"), paper_report().doc, Output(False, io.StringIO(), err))
    assert not target.exists()
    dot_file = tmp_path / "picture.dot"
    assert dot_file.read_text(encoding="utf-8").startswith("digraph regression {")
    assert "Graphviz's dot is not installed" in err.getvalue()
    assert f"dot -Tsvg {dot_file} -o {target}" in err.getvalue()


def test_a_dot_file_is_written_as_asked(found, tmp_path):
    target = tmp_path / "picture.dot"
    out = io.StringIO()
    pictures.write_pictures(_args(graph=str(target)), found, parse_term(TASK, "--task"), paper_report().doc,
                            Output(False, out, io.StringIO()))
    text = target.read_text(encoding="utf-8")
    assert text.count("subgraph cluster_") == 3
    assert f"wrote {target} (render it with: dot -Tsvg {target}" in out.getvalue()


@pytest.mark.parametrize("graph_arg, message", [
    ("picture.png", "--graph picture.png: the file name must end in .svg or .dot"),
    ("no/such/dir/picture.svg", "does not exist"),
])
def test_a_bad_graph_file_is_refused_before_any_work(capsys, tmp_path, monkeypatch, graph_arg, message):
    monkeypatch.chdir(tmp_path)
    code = main(["obligations", str(PAPER), "--graph", graph_arg])
    out, err = capsys.readouterr()
    assert code == 2 and message in err and "Traceback" not in err
    assert out == ""  # refused before the obligations ran


def test_the_theory_itself_is_not_an_output(capsys, tmp_path):
    dot_copy = tmp_path / "t.dot"
    dot_copy.write_text(PAPER.read_text(encoding="utf-8"), encoding="utf-8")
    code = main(["obligations", str(dot_copy), "--graph", str(dot_copy)])
    _, err = capsys.readouterr()
    assert code == 2 and "is an input of this run" in err
    assert dot_copy.read_text(encoding="utf-8") == PAPER.read_text(encoding="utf-8")


def test_a_dot_that_fails_keeps_the_report_and_the_dot_text(found, tmp_path, monkeypatch):
    monkeypatch.setattr(graph, "dot_program", lambda: "/bin/false")  # runs, exits 1, prints nothing
    target = tmp_path / "picture.svg"
    args = _args(graph=str(target), html=str(tmp_path / "report"))
    pictures.check_picture_outputs(args)
    err = io.StringIO()
    pictures.write_pictures(args, found, parse_term(TASK, "--task"), paper_report().doc, Output(False, io.StringIO(), err))
    assert not target.exists() and (tmp_path / "picture.dot").is_file()
    assert "warning: dot failed (exit status 1), so" in err.getvalue()
    page = (tmp_path / "report" / "index.html").read_text(encoding="utf-8")
    assert "dot failed" in page and "digraph regression {" in page and "<svg" not in page.split('id="picture"')[1].split("<h2")[0]
