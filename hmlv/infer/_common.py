"""Helpers shared by hmlv's own inference modules (BP, exact, Gibbs)."""

from __future__ import annotations

import numpy as np

from hmlv.ground.network import GroundNetwork


def clause_satisfied(network: GroundNetwork, state: np.ndarray) -> np.ndarray:
    """Boolean per clause: is it satisfied by ``state`` (0/1 per variable)?"""
    if network.n_clauses == 0:
        return np.zeros(0, dtype=bool)
    lits = network.lits.astype(np.int64)
    true_lit = np.asarray(state, dtype=np.int8)[lits >> 1] != (lits & 1)
    counts = np.add.reduceat(true_lit.astype(np.int64), network.lit_ptr[:-1])
    return counts > 0


def formula_var_lits(network: GroundNetwork) -> list[tuple[list[int], int]]:
    """Each query formula as ``(literals, n_free)``.

    ``literals`` are network-variable literals ``2*v + negated``; a conjunct
    whose atom is not a network variable is left out and counted in
    ``n_free`` as a free atom (probability 1/2).
    """
    if not network.query_formulas:
        return []
    var_of_atom = {int(a): v for v, a in enumerate(network.var_atom.tolist())}
    out = []
    for formula in network.query_formulas:
        lits: list[int] = []
        n_free = 0
        for atom, positive in formula:
            v = var_of_atom.get(int(atom))
            if v is None:
                n_free += 1
            else:
                lits.append(2 * v + (0 if positive else 1))
        out.append((lits, n_free))
    return out


def independent_formula_probabilities(network: GroundNetwork,
                                      marginals: np.ndarray) -> tuple[float, ...]:
    """Probability of each query formula as the product of its atoms' marginals.

    This is Alchemy's reading for BP (an auxiliary factor that multiplies
    the beliefs of the conjuncts).  A conjunction containing both an atom and
    its negation has probability 0.
    """
    probs = []
    for lits, n_free in formula_var_lits(network):
        vars_seen: dict[int, int] = {}
        p = 0.5 ** n_free
        for lit in lits:
            v, neg = lit >> 1, lit & 1
            if v in vars_seen:
                if vars_seen[v] != neg:
                    p = 0.0
                continue
            vars_seen[v] = neg
            m = float(marginals[v])
            p *= (1.0 - m) if neg else m
        probs.append(p)
    return tuple(probs)
