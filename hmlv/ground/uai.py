"""Write a ground network in the UAI ``MARKOV`` format (probabilistic-inference competitions).

Every network variable is binary.  Each ground clause is one factor over its
variables with value ``exp(w)`` where the clause is satisfied and 1 where it
is not (hard clauses: 1 and 0); each ``!`` block is one factor that is 1
exactly where one member is true.  Scopes are canonical: the variables of a
factor in ascending order, each once (a repeated literal is written once, a
clause holding an atom and its negation is always satisfied and left out),
and the table lists the last scope variable fastest, as the format requires.
Some solvers (Debian's toulbar2 1.1.1 among them) misread factors over the
same variables written in different orders, which a ``<=>`` formula's two
clauses would otherwise be.

Beside ``net.uai``, :func:`write_uai` writes ``net.uai.names`` (line ``i`` is
``i Atom(A,B)``: the ground atom of UAI variable ``i``) and, when evidence was
given, ``net.uai.evid``.  Evidence atoms are not UAI variables: grounding has
already put their values into the factors (a clause an evidence atom
satisfies is gone, a false literal is dropped), so the evidence file records
that no variable of the exported network remains observed (``0``), which is
what solvers reading the pair expect.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hmlv._io import atomic_output, check_writable
from hmlv.errors import GroundingError
from hmlv.ground.network import GroundNetwork, canonical_clauses

__all__ = ["MAX_FACTOR_VARS", "uai_lines", "name_lines", "write_uai"]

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
    ptr, lits, keep = canonical_clauses(network)
    weight = network.weight[keep]
    hard = network.hard[keep]
    for c in range(ptr.shape[0] - 1):
        cl = lits[ptr[c]:ptr[c + 1]]
        if len(cl) > MAX_FACTOR_VARS:
            raise GroundingError(f"a ground clause has {len(cl)} literals; the UAI export "
                                 f"writes factors of at most {MAX_FACTOR_VARS} variables")
        scopes.append(cl >> 1)
        tables.append(_clause_table(cl & 1, float(weight[c]), bool(hard[c])))
    for b in range(network.n_blocks):
        members = np.sort(network.block_vars[network.block_ptr[b]:network.block_ptr[b + 1]])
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


def name_lines(network: GroundNetwork) -> list[str]:
    """``i Atom(A,B)`` for every UAI variable ``i`` (the network's variables, in order)."""
    return [f"{v} {network.atom_name(int(a))}" for v, a in enumerate(network.var_atom.tolist())]


def write_uai(network: GroundNetwork, path: str | Path, *, evidence: bool = False) -> list[Path]:
    """Write ``network`` to ``path`` in UAI MARKOV format, with ``path.names`` beside it
    and, when ``evidence`` (the network was grounded with evidence), ``path.evid``.

    Every file is written atomically; returns the paths written.
    """
    target = Path(path)
    files = [(target, uai_lines(network)), (Path(f"{target}.names"), name_lines(network))]
    if evidence:
        files.append((Path(f"{target}.evid"), ["0"]))
    for file, _ in files:
        check_writable(file, "UAI file")
    for file, lines in files:
        with atomic_output(file, what="UAI file") as handle:
            handle.write("\n".join(lines))
            handle.write("\n")
    return [file for file, _ in files]
