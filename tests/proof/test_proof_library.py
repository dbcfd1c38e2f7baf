"""obligations --proofs: checked scripts prove obligations, naming the script."""

from __future__ import annotations

import json

from tr_proofs.cli import main

from conftest import PROOFS, THEORIES


def obligations(args, capsys):
    code = main(["obligations", *[str(a) for a in args], "--jobs", "1", "--json"])
    out = capsys.readouterr()
    return code, json.loads(out.out)


def test_the_scripts_prove_the_regressions_of_rules_2_and_3(capsys):
    code, doc = obligations([THEORIES / "bottle_approach.tr", "--proofs", PROOFS], capsys)
    by_id = {o["id"]: o for o in doc["obligations"]}
    for rule in (2, 3):
        o = by_id[f"regression:get_close_to(bottle)#{rule}"]
        assert o["status"] == "proved"
        assert o["proof_script"].endswith("approach_regression.trp")
        assert "(Action)" in o["assumptions_used"]


def test_a_script_about_another_theory_proves_nothing_here(tmp_path, capsys):
    # the paper's theory: its rules 2 and 3 stay refuted, whatever proofs/ holds
    code, doc = obligations([THEORIES / "bottle_robot.tr", "--proofs", PROOFS], capsys)
    by_id = {o["id"]: o for o in doc["obligations"]}
    assert by_id["regression:get_close_to(bottle)#2"]["status"] == "refuted"
    assert by_id["regression:get_close_to(bottle)#4"]["status"] == "proved"
    assert code == 1


def test_a_script_with_a_sorry_proves_nothing(tmp_path, capsys):
    text = (PROOFS / "approach_regression.trp").read_text()
    text = text.replace('theory "../theories/bottle_approach.tr"', f'theory "{THEORIES / "bottle_approach.tr"}"')
    text = text.replace("    contradiction from moved, still_near", "    sorry", 1)
    (tmp_path / "admitted.trp").write_text(text)
    code, doc = obligations([THEORIES / "bottle_approach.tr", "--proofs", tmp_path], capsys)
    by_id = {o["id"]: o for o in doc["obligations"]}
    assert by_id["regression:get_close_to(bottle)#2"]["proof_script"] is None  # proved automatically, not by the script
    assert by_id["regression:get_close_to(bottle)#3"]["proof_script"].endswith("admitted.trp")


def test_the_table_names_the_script_once(capsys):
    main(["obligations", str(THEORIES / "bottle_approach.tr"), "--proofs", str(PROOFS), "--jobs", "1"])
    lines = [line for line in capsys.readouterr().out.splitlines() if "approach_regression.trp" in line]
    assert lines and all(line.count("approach_regression.trp") == 1 for line in lines)
