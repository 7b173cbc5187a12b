"""Exact marginals and MAP by enumeration (hmlv's ``-exact``, the tests' oracle).

The network is split into connected components (variables linked by a
clause or a block); each component's states are enumerated by a numba kernel
(:mod:`hmlv.infer._exact_kernels`) in which a ``!`` block is one digit saying
which member is true, so only block-respecting states are visited.  A
variable in no clause and no block has marginal 1/2 and is false in the MAP
state.

Semantics
---------
* A state's probability is proportional to ``exp(sum of w_c over satisfied
  soft clauses c)``; any sign of ``w_c``.
* Hard clauses are constraints (states breaking one have probability 0),
  unless ``Options.hard_as_weight`` is a number: then every hard clause is a
  soft clause of weight ``copysign(hard_as_weight, stored weight)`` (use 10
  to emulate Alchemy's BP, U3).
* Blocks are exactly-one constraints.

MAP convention (shared with MaxWalkSAT)
----------------------------------------
``unsat_weight`` of a state is the total *cost* of its soft clauses::

    unsat_weight = sum(w_c  for soft c with w_c > 0 that the state leaves unsatisfied)
                 + sum(-w_c for soft c with w_c < 0 that the state satisfies)

Hard clauses never enter it (also not under ``hard_as_weight``); they are
counted in ``hard_violated``.  Maximising the probability is minimising
``unsat_weight`` among the states with ``hard_violated == 0``, because
``sum(w_c * satisfied_c) = sum(w_c for w_c > 0) - unsat_weight``.
See :func:`score_state`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from hmlv.errors import ConfigError, InferenceError
from hmlv.ground.network import GroundNetwork
from hmlv.infer._common import clause_satisfied, formula_var_lits
from hmlv.infer._exact_kernels import enumerate_component
from hmlv.infer.result import InferenceResult

__all__ = ["Options", "run", "score_state"]


@dataclass(frozen=True)
class Options:
    """Settings of exact enumeration.

    Attributes
    ----------
    max_vars : int
        Largest state space per connected component, as a number of bits:
        a component may have at most ``2**max_vars`` block-respecting states
        (25 bits take a few seconds).
    hard_as_weight : float or None
        ``None``: hard clauses are constraints.  A number: hard clauses become
        soft clauses of this weight (sign of the stored weight).
    """

    max_vars: int = 25
    hard_as_weight: float | None = None


def score_state(network: GroundNetwork, state: np.ndarray) -> tuple[float, int]:
    """Return ``(unsat_weight, hard_violated)`` of a 0/1 state (module docstring).

    Examples
    --------
    >>> net = GroundNetwork.from_clauses(2, [[1, 2], [-1], [2]], [1.5, -0.5, 2.0],
    ...                                  hard=[False, False, True])
    >>> score_state(net, np.array([0, 0]))
    (2.0, 1)
    >>> score_state(net, np.array([0, 1]))
    (0.5, 0)
    """
    sat = clause_satisfied(network, state)
    soft = ~network.hard
    w = network.weight
    cost = np.where(w > 0, w * ~sat, -w * sat)
    return float(np.sum(cost[soft])), int(np.count_nonzero(network.hard & ~sat))


def _components(network: GroundNetwork) -> np.ndarray:
    """Component label per variable; -1 for variables in no clause and no block."""
    n = network.n_vars
    lit_var = network.lits.astype(np.int64) >> 1
    clause_of_lit = np.repeat(np.arange(network.n_clauses), np.diff(network.lit_ptr))
    block_of_var = np.repeat(np.arange(network.n_blocks), np.diff(network.block_ptr))
    rows = np.concatenate([lit_var, network.block_vars.astype(np.int64)])
    cols = np.concatenate([n + clause_of_lit, n + network.n_clauses + block_of_var])
    size = n + network.n_clauses + network.n_blocks
    graph = coo_matrix((np.ones(rows.shape[0], dtype=np.int8), (rows, cols)), shape=(size, size))
    _, labels = connected_components(graph, directed=False)
    touched = np.zeros(n, dtype=bool)
    touched[rows] = True
    var_labels = labels[:n].astype(np.int64)
    var_labels[~touched] = -1
    return var_labels


def _effective_clauses(network: GroundNetwork, options: Options) -> tuple[np.ndarray, np.ndarray]:
    """Weights and hard flags used by the enumeration."""
    if options.hard_as_weight is None:
        return network.weight.astype(np.float64), network.hard.astype(np.bool_)
    weight = np.where(network.hard, np.copysign(float(options.hard_as_weight), network.weight),
                      network.weight).astype(np.float64)
    return weight, np.zeros(network.n_clauses, dtype=np.bool_)


def run(network: GroundNetwork, queries: np.ndarray | None, options: Options | None = None,
        rng: np.random.Generator | None = None, *, progress=None) -> InferenceResult:
    """Exact marginals, a MAP state and query-formula probabilities.

    Parameters
    ----------
    network : GroundNetwork
    queries : int array or None
        Ignored: every variable's marginal is computed.
    options : Options, optional
        Defaults to ``Options()``.
    rng : numpy.random.Generator
        Unused (enumeration is deterministic); accepted for the common interface.
    progress : callable, optional
        ``progress(done, total)`` over the components.

    Raises
    ------
    InferenceError
        If a component has more than ``2**max_vars`` states, or the hard
        clauses and blocks cannot all be satisfied.
    """
    options = options or Options()
    if options.max_vars < 0:
        raise ConfigError(f"option max_vars must be non-negative, got {options.max_vars}")
    start = time.perf_counter()
    n = network.n_vars
    weight, hard = _effective_clauses(network, options)
    labels = _components(network)
    comp_ids = np.unique(labels[labels >= 0])
    var_block = np.full(n, -1, dtype=np.int64)
    var_block[network.block_vars] = np.repeat(np.arange(network.n_blocks),
                                              np.diff(network.block_ptr))
    lits_all = network.lits.astype(np.int64)
    clause_label = labels[lits_all[network.lit_ptr[:-1]] >> 1] if network.n_clauses else \
        np.zeros(0, dtype=np.int64)
    block_label = labels[network.block_vars[network.block_ptr[:-1]]] if network.n_blocks else \
        np.zeros(0, dtype=np.int64)

    # size check before any enumeration
    for comp in comp_ids:
        members = np.flatnonzero(labels == comp)
        blocks = np.flatnonzero(block_label == comp)
        bits = float(np.count_nonzero(var_block[members] < 0))
        bits += float(np.sum(np.log2(np.diff(network.block_ptr)[blocks].astype(np.float64))))
        if bits > options.max_vars + 1e-9:
            raise InferenceError(
                f"exact inference enumerates at most 2^{options.max_vars} states per connected "
                f"component, but a component has {members.shape[0]} free variables "
                f"(2^{bits:.1f} states; the network has {n} variables)")

    # split the query formulas into per-component conjunctions
    formulas = formula_var_lits(network)
    fprob = np.ones(len(formulas))
    parts: dict[int, list[tuple[int, list[int]]]] = {}
    for f, (lits, n_free) in enumerate(formulas):
        fprob[f] = 0.5 ** n_free
        by_comp: dict[int, list[int]] = {}
        seen: dict[int, int] = {}
        for lit in lits:
            v, neg = lit >> 1, lit & 1
            if v in seen:
                if seen[v] != neg:
                    fprob[f] = 0.0
                continue
            seen[v] = neg
            if labels[v] < 0:
                fprob[f] *= 0.5
            else:
                by_comp.setdefault(int(labels[v]), []).append(lit)
        for comp, comp_lits in by_comp.items():
            parts.setdefault(comp, []).append((f, comp_lits))

    marginals = np.full(n, 0.5)
    state = np.zeros(n, dtype=np.int8)
    log_z = math.log(2.0) * float(np.count_nonzero(labels < 0))
    local = np.full(n, -1, dtype=np.int64)
    for done, comp in enumerate(comp_ids, start=1):
        members = np.flatnonzero(labels == comp)
        local[members] = np.arange(members.shape[0])
        clauses = np.flatnonzero(clause_label == comp)
        starts, ends = network.lit_ptr[clauses], network.lit_ptr[clauses + 1]
        sizes = ends - starts
        lit_ptr = np.zeros(clauses.shape[0] + 1, dtype=np.int64)
        np.cumsum(sizes, out=lit_ptr[1:])
        idx = np.repeat(starts - lit_ptr[:-1], sizes) + np.arange(lit_ptr[-1])
        glits = lits_all[idx]
        llits = 2 * local[glits >> 1] + (glits & 1)
        lvar = llits >> 1
        order = np.argsort(lvar, kind="stable")
        occ_ptr = np.zeros(members.shape[0] + 1, dtype=np.int64)
        np.cumsum(np.bincount(lvar, minlength=members.shape[0]), out=occ_ptr[1:])
        clause_of_lit = np.repeat(np.arange(clauses.shape[0]), sizes)
        occ_clause = clause_of_lit[order].astype(np.int64)
        occ_neg = (llits[order] & 1).astype(np.int8)
        blocks = np.flatnonzero(block_label == comp)
        digit_lists = [[int(local[v])] for v in members if var_block[v] < 0]
        for b in blocks:
            bvars = network.block_vars[network.block_ptr[b]:network.block_ptr[b + 1]]
            digit_lists.append([int(local[v]) for v in bvars])
        digit_ptr = np.zeros(len(digit_lists) + 1, dtype=np.int64)
        np.cumsum([len(d) for d in digit_lists], out=digit_ptr[1:])
        digit_vars = np.array([v for d in digit_lists for v in d], dtype=np.int64)
        digit_block = np.zeros(len(digit_lists), dtype=np.bool_)
        digit_block[len(digit_lists) - blocks.shape[0]:] = True
        comp_parts = parts.get(int(comp), [])
        f_ptr = np.zeros(len(comp_parts) + 1, dtype=np.int64)
        np.cumsum([len(p[1]) for p in comp_parts], out=f_ptr[1:])
        f_lits = np.array([2 * int(local[lit >> 1]) + (lit & 1)
                           for p in comp_parts for lit in p[1]], dtype=np.int64)
        comp_log_z, marg, best_x, _best, fsum = enumerate_component(
            members.shape[0], lit_ptr, llits, weight[clauses], hard[clauses],
            occ_ptr, occ_clause, occ_neg, digit_ptr, digit_vars, digit_block, f_ptr, f_lits)
        if comp_log_z == -np.inf:
            names = ", ".join(network.atom_name(int(network.var_atom[v])) for v in members[:5])
            more = ", ..." if members.shape[0] > 5 else ""
            raise InferenceError(
                "the hard clauses and blocks cannot all be satisfied (no state of the "
                f"component of {names}{more} satisfies them)")
        log_z += comp_log_z
        marginals[members] = marg
        state[members] = best_x
        for (f, _lits), p in zip(comp_parts, fsum.tolist(), strict=True):
            fprob[f] *= p
        local[members] = -1
        if progress is not None:
            progress(done, len(comp_ids))

    unsat, violated = score_state(network, state)
    elapsed = time.perf_counter() - start
    return InferenceResult(
        method="exact",
        marginals=marginals,
        state=state,
        converged=True,
        n_iter=len(comp_ids),
        message=f"exact enumeration of {len(comp_ids)} component(s)",
        timings={"infer": elapsed},
        unsat_weight=unsat,
        hard_violated=violated,
        formula_probabilities=tuple(float(p) for p in fprob),
        extra={"log_z": log_z, "n_components": len(comp_ids)},
    )

