"""The paper's tolerance ``A = B ± C`` (Section 4.1) in formulas."""

import pytest

from tr_proofs.diagnostics import InputError
from tr_proofs.lang import ast as A
from tr_proofs.lang import formula as L
from tr_proofs.syntax.parser import parse_formula


def _bounds(f):
    """The (low, high) pairs of the two intervals the tolerance reads as."""
    assert isinstance(f, L.Or)
    out = []
    for side in (f.left, f.right):
        assert isinstance(side, L.And)
        out.append((side.left.left, side.right.right))
    return out


def test_tolerance_reads_as_the_interval_either_way_round():
    f = parse_formula("rot_spd = S ± S * 0.1")
    (lo1, hi1), (lo2, hi2) = _bounds(f)
    assert isinstance(lo1, A.BinOp) and lo1.op == "-" and isinstance(hi1, A.BinOp) and hi1.op == "+"
    # the second interval swaps the ends: a negative C means |C|
    assert lo2 == hi1 and hi2 == lo1


def test_ascii_spelling_is_the_same_formula():
    assert parse_formula("rot_spd = 0.5 +/- 0.05") == parse_formula("rot_spd = 0.5 ± 0.05")


def test_tolerance_with_another_comparison_is_a_located_error():
    with pytest.raises(InputError) as exc:
        parse_formula("rot_spd < 0.5 ± 0.1")
    assert "tolerance" in str(exc.value) and "<formula>:1:1" in str(exc.value)
