"""The ground network as text (``hmlv infer -outputNetwork``): weighted ground clauses.

One line per ground clause, ``weight  literal v literal ...`` with Alchemy's atom
names (``!`` for a negated literal); a hard clause is written without its weight
and with a closing period, as a hard formula of an ``.mln`` file.  Each ``!``
block follows as a comment listing its unknown members, of which exactly one is
true.  Identical ground clauses are merged (their weights summed), as MC-SAT and
MaxWalkSAT see them.
"""

from __future__ import annotations

import numpy as np

from hmlv.ground.network import GroundNetwork
from hmlv.infer.output import atom_names, format_number

__all__ = ["network_lines"]


def network_lines(network: GroundNetwork) -> list[str]:
    """The lines of ``network``: a header comment, its clauses, then its blocks."""
    names = np.array(atom_names(network, network.var_atom), dtype=object)
    lits = network.lits.astype(np.int64)
    text = np.where(lits & 1, "!", "").astype(object) + names[lits >> 1]
    lines = [f"// ground network: {network.n_vars} ground atoms, {network.n_clauses} ground "
             f"clauses, {network.n_blocks} blocks"]
    ptr = network.lit_ptr.tolist()
    weights = network.weight.tolist()
    hard = network.hard.tolist()
    for c in range(network.n_clauses):
        body = " v ".join(text[ptr[c]:ptr[c + 1]].tolist())
        lines.append(f"{body}." if hard[c] else f"{format_number(weights[c])}  {body}")
    bptr = network.block_ptr.tolist()
    members = names[network.block_vars.astype(np.int64)] if network.n_blocks else names[:0]
    for b in range(network.n_blocks):
        lines.append("// exactly one of: " + ", ".join(members[bptr[b]:bptr[b + 1]].tolist()))
    return lines
