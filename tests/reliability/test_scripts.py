"""Issue 17, proof scripts as input: a definition, a theorem statement or the
formula of a step that does not resolve against the theory (an undefined percept, a variable of no
type) is bad input, exit 2, reported once at its place; before, the theorems
using it failed and the run exited 1, as if a proof had gone wrong."""

from __future__ import annotations

import json

import pytest

from reliability.support import BOTTLE, assert_input_error, in_process

BAD = {
    "an undefined percept": ("define d = bel nosuch(X)\ntheorem t: G d\n", "s.trp:2:16:", "undefined percept or relation nosuch/1"),
    "a variable of no type": ("define d = bel see(bottle, D, R)\ntheorem t: G(true | exists D, R. d)\n", "s.trp:3:28:",
                              "cannot infer the type of D"),
    "a step's formula": ("theorem t: G true\nproof\n  have h: bel nosuch(X) at 0\n  proof\n    sorry\n  qed\n  sorry\nqed\n"
                         "theorem u: G true\n", "s.trp:4:15:", "undefined percept or relation nosuch/1"),
    "an undefined name": ("define d = rot_spd > 0 & nowhere\ndefine d2 = d | d\ntheorem t: G d2\n", "s.trp:2:", "nowhere"),
}


def script(tmp_path, body: str):
    path = tmp_path / "s.trp"
    path.write_text(f'theory "{BOTTLE}"\n' + body + "proof\n  sorry\nqed\n",
                    encoding="utf-8")
    return path


@pytest.mark.parametrize("body, where, words", BAD.values(), ids=BAD.keys())
def test_a_formula_of_a_script_that_does_not_resolve_is_bad_input(capsys, tmp_path, body, where, words):
    path = script(tmp_path, body)
    for command in ("check", "explain"):
        ran = in_process(capsys, command, path)
        assert_input_error(ran, where, words)
        assert ran.err.count("error:") == 1, ran.err  # once, at its place: not again where it is used
    ran = in_process(capsys, "check", path, "--json")
    assert ran.code == 2 and json.loads(ran.out)["error"], ran


def test_a_good_definition_beside_them_still_checks(capsys, tmp_path):
    path = script(tmp_path, "define d = rot_spd = 0\ntheorem t: G(d => rot_spd = 0)\n")
    ran = in_process(capsys, "check", path, "--allow-sorry")
    assert ran.code == 0, ran


def test_a_theorem_name_given_twice_is_one_error_at_the_second(capsys, tmp_path):
    path = tmp_path / "twice.trp"
    path.write_text(f'theory "{BOTTLE}"\ntheorem t: G true\nproof\n  sorry\nqed\ntheorem t: G true\nproof\n  sorry\nqed\n',
                    encoding="utf-8")
    ran = in_process(capsys, "check", path)
    assert_input_error(ran, "twice.trp:6:9:", "a theorem named t is already stated at line 2")
    assert ran.err.count("error:") == 1, ran.err
