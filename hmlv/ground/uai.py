"""Write a ground network in the UAI ``MARKOV`` format (probabilistic-inference competitions).

Every network variable is binary.  Each ground clause is one factor over its
variables with value ``exp(w)`` where the clause is satisfied and 1 where it
is not (hard clauses: 1 and 0); each ``!`` block is one factor that is 1
exactly where one member is true.  Tables list the last scope variable
fastest, as the format requires.  Solvers such as toulbar2 then give MAP
states comparable with hmlv's.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hmlv.errors import GroundingError
from hmlv.ground.network import GroundNetwork

__all__ = ["MAX_FACTOR_VARS", "uai_lines", "write_uai"]

#: largest factor scope written (2**k table entries)
MAX_FACTOR_VARS = 20


def _clause_table(neg: np.ndarray, weight: float, hard: bool) -> np.ndarray:
    k = len(neg)
    table = np.full(1 << k, 1.0 if hard else math.exp(weight))
    # the one unsatisfying assignment: every literal false (x = 1 for a negated literal)
    index = int(sum(int(b) << (k - 1 - i) for i, b in enumerate(neg)))
    table[index] = 0.0 if hard else 1.0
    return table


def _block_table(k: int) -> np.ndarray:
    table = np.zeros(1 << k)
    for i in range(k):
        table[1 << (k - 1 - i)] = 1.0
    return table


def uai_lines(network: GroundNetwork) -> list[str]:
    """The UAI MARKOV text of ``network``, one list entry per line."""
    scopes: list[np.ndarray] = []
    tables: list[np.ndarray] = []
    for c in range(network.n_clauses):
        lits = network.clause_lits(c).astype(np.int64)
        if len(lits) > MAX_FACTOR_VARS:
            raise GroundingError(f"ground clause {c} has {len(lits)} literals; the UAI export "
                                 f"writes factors of at most {MAX_FACTOR_VARS} variables")
        scopes.append(lits >> 1)
        tables.append(_clause_table(lits & 1, float(network.weight[c]), bool(network.hard[c])))
    for b in range(network.n_blocks):
        members = network.block_vars[network.block_ptr[b]:network.block_ptr[b + 1]]
        if len(members) > MAX_FACTOR_VARS:
            raise GroundingError(f"block {b} has {len(members)} members; the UAI export "
                                 f"writes factors of at most {MAX_FACTOR_VARS} variables")
        scopes.append(members.astype(np.int64))
        tables.append(_block_table(len(members)))
    lines = ["MARKOV", str(network.n_vars), " ".join(["2"] * network.n_vars), str(len(scopes))]
    lines.extend(f"{len(s)} " + " ".join(map(str, s.tolist())) for s in scopes)
    for t in tables:
        lines.append("")
        lines.append(str(len(t)))
        lines.append(" ".join(f"{v:.17g}" for v in t.tolist()))
    return lines


def write_uai(network: GroundNetwork, path: str | Path) -> None:
    """Write ``network`` to ``path`` in UAI MARKOV format (temp file, then rename)."""
    from hmlv._io import write_lines

    write_lines(path, uai_lines(network), what="UAI file")
