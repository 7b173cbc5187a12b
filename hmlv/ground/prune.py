"""Query-relevant pruning: keep the part of the ground network connected to the query atoms.

This is the thesis' "minimal network" (section 2.3.4) and Alchemy's MRF
construction (``infer/mrf.h``): evidence has already been substituted, so
connectivity runs only through unknown atoms.  Components are found by a
vectorised union-find (hooking plus pointer jumping), without scipy, so that
the command line starts fast.
"""

from __future__ import annotations

import numpy as np

__all__ = ["connected_labels", "relevant_components"]


def connected_labels(n_nodes: int, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Component label (the smallest node of the component) of every node.

    Parameters
    ----------
    n_nodes : int
    u, v : int arrays
        Edge end points.

    Examples
    --------
    >>> connected_labels(5, np.array([3, 1]), np.array([4, 3])).tolist()
    [0, 1, 2, 1, 1]
    """
    label = np.arange(n_nodes, dtype=np.int64)
    u = np.asarray(u, dtype=np.int64)
    v = np.asarray(v, dtype=np.int64)
    while len(u):
        lu, lv = label[u], label[v]
        differ = lu != lv
        if not differ.any():
            break
        lu, lv = lu[differ], lv[differ]
        low = np.minimum(lu, lv)
        # hook both roots onto the smaller one (labels only ever decrease)
        np.minimum.at(label, lu, low)
        np.minimum.at(label, lv, low)
        while True:
            jumped = label[label]
            if np.array_equal(jumped, label):
                break
            label = jumped
        u, v = u[differ], v[differ]
    return label


def relevant_components(n_nodes: int, clause_ptr: np.ndarray, clause_nodes: np.ndarray,
                        block_ptr: np.ndarray, block_nodes: np.ndarray,
                        query_nodes: np.ndarray) -> np.ndarray:
    """Bool mask of nodes whose connected component holds a query node.

    Parameters
    ----------
    n_nodes : int
        Number of atom nodes (numbered 0..n_nodes-1).
    clause_ptr, clause_nodes : arrays
        CSR of the nodes of each ground clause.
    block_ptr, block_nodes : arrays
        CSR of the nodes of each block (exactly-one constraint).
    query_nodes : array
        Nodes that are query atoms.
    """
    if n_nodes == 0:
        return np.zeros(0, dtype=bool)
    us, vs = [], []
    for ptr, nodes in ((clause_ptr, clause_nodes), (block_ptr, block_nodes)):
        if len(nodes) == 0:
            continue
        lengths = np.diff(ptr)
        nonempty = lengths > 0
        us.append(np.repeat(nodes[ptr[:-1][nonempty]], lengths[nonempty]))
        vs.append(nodes)
    u = np.concatenate(us) if us else np.zeros(0, np.int64)
    v = np.concatenate(vs) if vs else np.zeros(0, np.int64)
    label = connected_labels(n_nodes, u, v)
    wanted = np.zeros(n_nodes, dtype=bool)
    wanted[label[np.asarray(query_nodes, dtype=np.int64)]] = True
    return wanted[label]
