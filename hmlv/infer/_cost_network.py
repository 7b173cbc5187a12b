"""A ground network as a weighted constraint network with integer costs (for toulbar2).

MAP in Markov logic is the minimisation of the weight of the bad ground clauses
(a clause with ``w >= 0`` is bad when unsatisfied, one with ``w < 0`` when
satisfied).  Here every clause becomes a cost table over its variables, sorted
ascending (the canonical scope order; the table lists the last variable
fastest), and clauses over the same scope of up to three variables are summed
into one table.  A bad soft clause costs ``|w|`` times the scale; a tuple that
breaks a hard clause or leaves a ``!`` block without exactly one true member
costs :attr:`CostNetwork.top`, which exceeds the cost of every soft clause
together, and ``top`` is also the solver's initial upper bound, so such a tuple
is forbidden outright.

Integer costs
-------------
The weights are multiplied by ``scale = 10**d`` and rounded.  ``d`` is the
fewest decimals that write every summed table entry exactly (to 1e-6 of a unit;
weights read from ``.mln`` text have a few decimals, and a weight divided among
CNF clauses is summed back before rounding), so the integer optimum is the
true optimum.  Where no ``d <= 6`` does, ``d`` is the largest that keeps the
total within :data:`MAX_TOTAL`, and ``rounding_bound`` (in weight units) says
by how much the rounded cost of any state can differ from its true cost.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmlv.ground.network import GroundNetwork, canonical_clauses

__all__ = ["CostNetwork", "NaryFactor", "cost_network", "state_cost", "MAX_TOTAL"]

#: largest total soft cost (integer units); far below toulbar2's int64 costs' top
MAX_TOTAL = 10.0 ** 14
_MAX_DECIMALS = 6
_EXACT_TOL = 1e-6


@dataclass(frozen=True)
class NaryFactor:
    """A clause or block of more than three variables: a default cost and listed tuples."""

    scope: tuple[int, ...]
    default: int
    tuples: tuple[tuple[int, ...], ...]
    costs: tuple[int, ...]


@dataclass(frozen=True)
class CostNetwork:
    """Integer cost tables of a ground network (see the module docstring).

    Attributes
    ----------
    n_vars : int
        Binary variables (the network's variables).
    tables : dict
        Arity ``k`` (1, 2, 3) -> ``(scopes int64[n, k], costs int64[n, 2**k])``; scopes
        are sorted and distinct, costs list the last variable fastest.
    nary : tuple of NaryFactor
        Factors over more than three variables.
    scale : float
        Integer cost units per unit of weight.
    top : int
        The cost of a forbidden tuple and the initial upper bound.
    rounding_bound : float
        Largest difference, in weight units, between a state's rounded and true cost.
    """

    n_vars: int
    tables: dict
    nary: tuple
    scale: float
    top: int
    rounding_bound: float

    @property
    def n_factors(self) -> int:
        return sum(int(s.shape[0]) for s, _ in self.tables.values()) + len(self.nary)


def _clauses(network: GroundNetwork):
    """(lit_ptr, lits, weight, hard): literals sorted in each clause, duplicates merged,
    tautologies dropped (the sorted order of literals is the sorted order of variables)."""
    lit_ptr, lits, keep = canonical_clauses(network)
    return lit_ptr, lits, network.weight[keep].astype(np.float64), network.hard[keep]


def _choose_scale(entries: np.ndarray) -> tuple[float, bool]:
    """(scale, exact): the fewest decimals writing every entry exactly, else the most
    that keep the total within :data:`MAX_TOTAL`."""
    total = float(entries.sum()) if entries.size else 0.0
    limit = _MAX_DECIMALS if total <= 0 else int(np.floor(np.log10(MAX_TOTAL / max(total, 1e-300))))
    limit = max(0, min(limit, 12))
    for d in range(0, min(limit, _MAX_DECIMALS) + 1):
        scaled = entries * 10.0 ** d
        if entries.size == 0 or np.abs(scaled - np.rint(scaled)).max() <= _EXACT_TOL:
            return 10.0 ** d, True
    return 10.0 ** limit, False


def _falsifying_index(neg: np.ndarray) -> np.ndarray:
    """Table index (last variable fastest) of the tuple making every literal false:
    ``neg`` (n, k) is 1 for a negated literal, whose variable is then 1."""
    k = neg.shape[1]
    return (neg.astype(np.int64) << np.arange(k - 1, -1, -1, dtype=np.int64)).sum(axis=1)


def _small_tables(k, scopes, neg, weight, hard, block_scopes):
    """Summed float tables and forbidden masks over the distinct scopes of arity ``k``."""
    all_scopes = scopes if block_scopes is None else np.vstack([scopes, block_scopes])
    uniq, inverse = np.unique(all_scopes, axis=0, return_inverse=True)
    inverse = inverse.ravel()
    n, size = uniq.shape[0], 1 << k
    table = np.zeros((n, size))
    forbidden = np.zeros((n, size), dtype=bool)
    m = scopes.shape[0]
    inv_c = inverse[:m]
    idx = _falsifying_index(neg) if m else np.zeros(0, dtype=np.int64)
    positive = weight >= 0
    soft = ~hard
    # w >= 0: |w| on the falsifying tuple; w < 0: |w| everywhere else
    sel = soft & positive
    np.add.at(table, (inv_c[sel], idx[sel]), weight[sel])
    sel = soft & ~positive
    np.add.at(table, inv_c[sel], -weight[sel][:, None])
    np.add.at(table, (inv_c[sel], idx[sel]), weight[sel])
    sel = hard & positive
    forbidden[inv_c[sel], idx[sel]] = True
    sel = hard & ~positive
    rows = inv_c[sel]
    mask = np.ones((rows.shape[0], size), dtype=bool)
    mask[np.arange(rows.shape[0]), idx[sel]] = False
    forbidden[rows] |= mask
    if block_scopes is not None and block_scopes.shape[0]:
        inv_b = inverse[m:]
        one_true = np.zeros(size, dtype=bool)
        one_true[1 << np.arange(k)] = True
        forbidden[inv_b] |= ~one_true
    return uniq, table, forbidden


def cost_network(network: GroundNetwork) -> CostNetwork:
    """The integer cost network of ``network`` (computed once and cached on it)."""
    cached = network.__dict__.get("_cost_network_cache")
    if cached is not None:
        return cached
    lit_ptr, lits, weight, hard = _clauses(network)
    lens = np.diff(lit_ptr)
    block_sizes = np.diff(network.block_ptr)
    float_tables = {}
    for k in (1, 2, 3):
        rows = np.flatnonzero(lens == k)
        start = lit_ptr[:-1][rows]
        lit_k = lits[start[:, None] + np.arange(k)] if rows.size else np.zeros((0, k), np.int64)
        b_rows = np.flatnonzero(block_sizes == k)
        b_scopes = None
        if b_rows.size:
            b_start = network.block_ptr[:-1][b_rows]
            b_scopes = np.sort(network.block_vars[b_start[:, None] + np.arange(k)], axis=1)
        if rows.size == 0 and b_scopes is None:
            continue
        float_tables[k] = _small_tables(k, (lit_k >> 1).astype(np.int64), lit_k & 1,
                                        weight[rows], hard[rows],
                                        None if b_scopes is None else b_scopes.astype(np.int64))
    long_rows = np.flatnonzero(lens > 3).tolist()
    entries = [t[~f] for _, t, f in float_tables.values()]
    entries.append(np.abs(weight[long_rows])[~hard[long_rows]])
    flat = np.concatenate(entries) if entries else np.zeros(0)
    scale, exact = _choose_scale(flat[flat > 0])
    # soft total: per factor its largest entry, summed
    soft_max = sum(float(np.where(f, 0.0, t).max(axis=1).sum()) for _, t, f in
                   float_tables.values())
    soft_max += float(np.abs(weight[long_rows])[~hard[long_rows]].sum())
    top = int(np.rint(soft_max * scale)) + len(weight) + 1
    tables = {}
    bound = 0.0
    for k, (scopes, t, f) in float_tables.items():
        scaled = t * scale
        ints = np.rint(scaled)
        if not exact:
            bound += float(np.abs(np.where(f, 0.0, scaled - ints)).max(axis=1).sum()) / scale
        tables[k] = (scopes, np.where(f, top, ints).astype(np.int64))
    nary = []
    for c in long_rows:
        cl = lits[lit_ptr[c]:lit_ptr[c + 1]]
        scope = tuple((cl >> 1).tolist())
        falsifying = tuple((cl & 1).tolist())
        cost = top if hard[c] else int(np.rint(abs(weight[c]) * scale))
        if not exact and not hard[c]:
            bound += abs(abs(weight[c]) * scale - cost) / scale
        if weight[c] >= 0:
            nary.append(NaryFactor(scope, 0, (falsifying,), (cost,)))
        else:
            nary.append(NaryFactor(scope, cost, (falsifying,), (0,)))
    for b in np.flatnonzero(block_sizes > 3).tolist():
        members = sorted(network.block_vars[network.block_ptr[b]:network.block_ptr[b + 1]]
                         .tolist())
        k = len(members)
        one_hot = tuple(tuple(int(i == j) for j in range(k)) for i in range(k))
        nary.append(NaryFactor(tuple(members), top, one_hot, (0,) * k))
    result = CostNetwork(n_vars=network.n_vars, tables=tables, nary=tuple(nary), scale=scale,
                         top=top, rounding_bound=bound)
    object.__setattr__(network, "_cost_network_cache", result)
    return result


def state_cost(cn: CostNetwork, state: np.ndarray) -> int:
    """Integer cost of a 0/1 state (``>= cn.top`` when it breaks a hard constraint)."""
    x = np.asarray(state, dtype=np.int64)
    total = 0
    for k, (scopes, costs) in cn.tables.items():
        idx = (x[scopes] << np.arange(k - 1, -1, -1, dtype=np.int64)).sum(axis=1)
        total += int(costs[np.arange(costs.shape[0]), idx].sum())
    for f in cn.nary:
        values = tuple(x[list(f.scope)].tolist())
        total += next((c for t, c in zip(f.tuples, f.costs, strict=True) if t == values),
                      f.default)
    return total
