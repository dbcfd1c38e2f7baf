"""The differential generator draws every construct the encoder handles.

The encoder's node kinds and built-in names are read from its source
(tests/encode/encoder_coverage.py); a few hundred theories and properties drawn with a
fixed seed must contain each of them.  A construct the encoder learns to
handle and the generator never draws fails this test, named."""

from __future__ import annotations

import pytest

from encoder_coverage import NOT_DRAWN, NOT_ENCODED, case_trees, drawn_constructs, encoder_constructs, sample_cases

BATCH = 25
# batches are drawn until every construct has been seen: a rare construct (a string
# literal is about one batch of 100 in six without one) must not fail the test because
# the installed hypothesis draws a different sequence for the same seed.  Small
# batches stop soon after the last construct is seen (100 cases today, against 300
# in batches of 100); up to 1,200 cases are drawn before a construct is called missing
SEEDS = tuple(range(48))


@pytest.mark.slow
def test_the_generator_draws_every_node_kind_and_built_in_the_encoder_handles():
    kinds, names = encoder_constructs()
    drawn_kinds: set[str] = set()
    drawn_names: set[str] = set()
    for seed in SEEDS:  # batches of cases with fixed seeds, until every construct is drawn
        k, n = drawn_constructs(case_trees(sample_cases(BATCH, seed)))
        drawn_kinds |= k
        drawn_names |= n
        missing_kinds = sorted(kinds - drawn_kinds - set(NOT_DRAWN))
        missing_names = sorted(names - drawn_names)
        if not missing_kinds and not missing_names:
            break
    assert not missing_kinds and not missing_names, (
        f"the encoder handles constructs that {BATCH * len(SEEDS)} generated cases never contain: "
        f"node kinds {missing_kinds}, built-in names {missing_names}")


def test_the_measure_sees_the_encoders_dispatch():
    # the measure itself: kinds and operators the encoder is known to handle
    # are found, refused ones and ones it never names are not
    kinds, names = encoder_constructs()
    assert {"Query", "Comparison", "Negation", "ForallCond", "Once", "BinOp", "FunRule"} <= kinds
    assert {"+", "rem", "**", "abs", "=:=", "in"} <= names
    assert "NOf" not in kinds and "OpaqueCondition" not in kinds and "TypeTest" not in kinds
    assert "inter" not in names and "union" not in names
    assert set(NOT_ENCODED) & kinds == set() and set(NOT_DRAWN) <= kinds
