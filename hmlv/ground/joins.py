"""Vectorised relational operations on binding tables (the grounder's joins).

A *binding table* is a dict ``{variable index: int64 column}`` whose columns
all have the same length (one row per partial grounding).  The grounder grows
it by joining the true-tuple tables of evidence literals (hash-free joins:
sort plus ``searchsorted`` on int64 keys) and by expanding free variables
over their domains.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["Bindings", "combine_keys", "join", "expand", "select"]

Bindings = dict[int, np.ndarray]

_MAX_KEY = 1 << 62


def combine_keys(left: list[np.ndarray], right: list[np.ndarray], sizes: list[int]
                 ) -> tuple[np.ndarray, np.ndarray]:
    """Encode several int64 columns into one comparable key per row, on both sides.

    Uses a mixed-radix number while it fits in int64, and re-numbers the keys
    densely (``np.unique``) whenever the next radix would overflow.
    """
    n_left = len(left[0])
    kl = np.zeros(n_left, dtype=np.int64)
    kr = np.zeros(len(right[0]), dtype=np.int64)
    radix = 1
    for cl, cr, size in zip(left, right, sizes, strict=True):
        if radix * max(size, 1) >= _MAX_KEY:
            both, inverse = np.unique(np.concatenate([kl, kr]), return_inverse=True)
            kl, kr = inverse[:n_left].astype(np.int64), inverse[n_left:].astype(np.int64)
            radix = max(len(both), 1)
        kl = kl * size + cl
        kr = kr * size + cr
        radix *= max(size, 1)
    return kl, kr


def select(bound: Bindings, keep: np.ndarray) -> Bindings:
    """Rows of ``bound`` where ``keep`` (bool or index array) says so."""
    return {v: col[keep] for v, col in bound.items()}


def join(bound: Bindings, n_rows: int, table: Bindings, sizes: dict[int, int],
         check: Callable[[int], None]) -> tuple[Bindings, int]:
    """Natural join of a binding table with a tuple table on their shared variables.

    Parameters
    ----------
    bound : Bindings
        Current partial groundings (``n_rows`` rows).
    table : Bindings
        Tuples of one literal's true (or possible) atoms, keyed by variable.
    sizes : dict
        Domain size of every variable (for the join keys).
    check : callable
        Called with the exact output row count before the output is built
        (the memory guard).
    """
    shared = [v for v in table if v in bound]
    new = [v for v in table if v not in bound]
    n_table = len(next(iter(table.values()))) if table else 0
    if not shared:
        total = n_rows * n_table
        check(total)
        left = np.repeat(np.arange(n_rows, dtype=np.int64), n_table)
        right = np.tile(np.arange(n_table, dtype=np.int64), n_rows)
    else:
        kb, kt = combine_keys([bound[v] for v in shared], [table[v] for v in shared],
                              [sizes[v] for v in shared])
        order = np.argsort(kt, kind="stable")
        kts = kt[order]
        lo = np.searchsorted(kts, kb, side="left")
        hi = np.searchsorted(kts, kb, side="right")
        counts = hi - lo
        total = int(counts.sum())
        check(total)
        left = np.repeat(np.arange(n_rows, dtype=np.int64), counts)
        starts = np.repeat(np.cumsum(counts) - counts, counts)
        right = order[np.repeat(lo, counts) + (np.arange(total, dtype=np.int64) - starts)]
    out = {v: col[left] for v, col in bound.items()}
    for v in new:
        out[v] = table[v][right]
    return out, int(len(left))


def expand(bound: Bindings, n_rows: int, var: int, size: int,
           check: Callable[[int], None]) -> tuple[Bindings, int]:
    """Cross product of the binding table with the whole domain of ``var``."""
    total = n_rows * size
    check(total)
    out = {v: np.repeat(col, size) for v, col in bound.items()}
    out[var] = np.tile(np.arange(size, dtype=np.int64), n_rows)
    return out, total
