"""The grounder's and the output's array shortcuts give their general versions' results."""

from __future__ import annotations

import numpy as np
import pytest

from hmlv.ground import clause_grounding, grounder
from hmlv.ground.compile import _has_repeats
from hmlv.infer.output import name_value_lines


def _reference_numbering(seq, more):
    """Distinct values in order of first appearance, and positions (one Python loop)."""
    order: dict[int, int] = {}
    for v in seq.tolist():
        order.setdefault(v, len(order))
    distinct = np.array(list(order), dtype=np.int64)
    pos = [order.get(v, -1) for v in np.concatenate([seq, more]).tolist()]
    return distinct, np.array(pos, dtype=np.int64)


@pytest.mark.parametrize("bound", [50, 1 << 40])  # dense tables, then sorting
@pytest.mark.parametrize("seed", range(4))
def test_number_in_order(seed, bound):
    rng = np.random.default_rng(seed)
    seq = rng.integers(0, min(bound, 40), size=rng.integers(0, 200)).astype(np.int64)
    if bound > 50:
        seq = seq * 7919 + (1 << 35)
    more = rng.integers(0, min(bound, 60), size=30).astype(np.int64)
    if bound > 50:
        more = more * 7919 + (1 << 35)
    distinct, pos = grounder._number_in_order(seq, more, bound)
    want_distinct, want_pos = _reference_numbering(seq, more)
    assert distinct.tolist() == want_distinct.tolist()
    assert pos.tolist() == want_pos.tolist()


@pytest.mark.parametrize("width", [0, 1, 2, 5, 9])
def test_row_counts(width):
    mask = np.random.default_rng(width).random((37, width)) < 0.4
    got = grounder._row_counts(mask)
    assert got.dtype == np.int64
    assert got.tolist() == mask.sum(axis=1).tolist()


@pytest.mark.parametrize("sizes", [(3, 4, 5), (2, 7), (1 << 31, 1 << 31, 3)])
@pytest.mark.parametrize("presorted", [False, True])
def test_lexicographic_order(sizes, presorted):
    rng = np.random.default_rng(len(sizes))
    n = 60
    cols = [rng.integers(0, min(s, 6), size=n) for s in sizes]
    if presorted:
        order = np.lexsort(cols[::-1])
        cols = [c[order] for c in cols]
    bound = dict(enumerate(cols))
    got = clause_grounding._lexicographic_order(bound, list(range(len(sizes))),
                                                dict(enumerate(sizes)))
    want = np.lexsort(cols[::-1])  # stable, first variable first
    if got is None:
        assert presorted or (want == np.arange(n)).all()
        got = np.arange(n)
    assert got.tolist() == want.tolist()


@pytest.mark.parametrize("bound", [100, 1 << 50])
def test_has_repeats(bound):
    base = np.array([3, 17, 99, 42], dtype=np.int64) * (1 if bound == 100 else 1 << 40)
    assert not _has_repeats(base, bound)
    assert _has_repeats(np.append(base, base[2]), bound)
    assert not _has_repeats(base[:0], bound)


def test_name_value_lines_text():
    names = np.array(["P(A)", "P(B)", "Q", "R(C,D)", "S"], dtype=object)
    values = np.array([0.5, 1e-7, -0.0, 0.123456789, 0.5])
    assert name_value_lines(names, values) == [
        "P(A) 0.5", "P(B) 1e-07", "Q -0", "R(C,D) 0.123457", "S 0.5"]
