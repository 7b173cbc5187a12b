"""The union-find behind query-relevant pruning, against scipy's connected components."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from hmlv.ground.prune import connected_labels, relevant_components


@pytest.mark.parametrize("seed", range(6))
def test_labels_give_scipy_partition(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 3000))
    m = int(rng.integers(0, 2 * n))
    u, v = rng.integers(0, n, m), rng.integers(0, n, m)
    label = connected_labels(n, u, v)
    k, ref = connected_components(coo_matrix((np.ones(m), (u, v)), shape=(n, n)), directed=False)
    pairs = set(zip(label.tolist(), ref.tolist(), strict=True))
    assert len(pairs) == k == len(set(label.tolist()))
    # the label is the smallest node of its component
    for lab in set(label.tolist()):
        assert lab == np.flatnonzero(label == lab).min()


def test_relevant_components_clauses_and_blocks():
    # clauses {0,1}, {2,3}; block {3,4}; node 5 alone; query node 4
    clause_ptr = np.array([0, 2, 4])
    clause_nodes = np.array([0, 1, 2, 3])
    block_ptr = np.array([0, 2])
    block_nodes = np.array([3, 4])
    keep = relevant_components(6, clause_ptr, clause_nodes, block_ptr, block_nodes, np.array([4]))
    assert keep.tolist() == [False, False, True, True, True, False]
