"""Adversarial review, session 5: ``tr-prove modular --contracts`` (branch
h-par, 8a8294b and b2b74a5: tr_proofs/commands/modular.py,
tr_proofs/obligations/contracts.py).

Fixed in obligations/contracts.py: the call is a failed row (exit 1), not
an internal error.  Skipped where obligations/contracts.py does not exist
(main at 494d893)."""

from __future__ import annotations

import os

import pytest

pytest.importorskip("tr_proofs.obligations.contracts")

DATA = os.path.join(os.path.dirname(__file__), "data")


def test_a_task_list_longer_than_max_length_is_a_user_error_not_an_internal_error(cli):
    # p([a]) is on the task's chain, and its rule 2 calls p([]), whose
    # contract the ranked-contract rule proves (every rule of p([]) after the
    # first is dead); the modular theorem covers lists of 0 items only, so
    # the instance rule refuses [a]: that is the user's --max-length
    r = cli("modular", os.path.join(DATA, "adv_s5_short_list.tr"), "--procedure", "p", "--contracts",
            "--max-length", "0")
    text = r.stdout + r.stderr
    assert "internal error" not in text and "Traceback" not in text, text
    assert r.returncode in (1, 2), text
    assert "0" in text and "[a]" in text, text
