"""MC-SAT in numpy for small soft networks, where numba's start-up costs more than it saves.

Importing numba and loading the cached SampleSAT kernels costs about 0.4 CPU
seconds, while a network of a few hundred clauses needs only tens of
milliseconds of sampling.  This module runs the same slice sampler as
:mod:`hmlv.infer.mcsat` without numba:

1. every clause good in the current state is kept with probability
   ``1 - exp(-|w|)`` (MC-SAT's auxiliary variables, unchanged);
2. the state then moves by a chromatic Gibbs sweep *on the slice*: the atoms
   are coloured so that no two of one colour share a clause, and each colour
   in turn flips every atom whose flip keeps all kept clauses good, with
   probability 1/2 (a uniform choice between its two values, both in the
   slice).

Step 2 leaves the uniform distribution over the kept clauses' solutions
invariant, which is all MC-SAT's correctness needs (slice sampling with an
invariant inner kernel instead of SampleSAT's near-uniform draw); since with
positive probability no clause is kept, after which one sweep reaches every
state, the chain is ergodic.  One sweep moves less than a SampleSAT run, so
several chains (:data:`CHAINS`) run side by side in one set of arrays, each
with the full burn-in, and share the samples; that also makes each numpy call
do more work per call.

The marginals are Rao-Blackwellised: each counted sample adds, per atom, its
probability of being true given all the other atoms of the sample (the
network's Gibbs conditional, from the clauses in which the atom's literal is
decisive), whose mean over a stationary chain is the marginal too; this
averages out most of the chains' sampling noise (at Alchemy's 1,000 samples the
largest marginal error on the small networks of ``tests/infer`` is several
times below a count of true samples).  A query formula of one network atom
gets that atom's marginal (Alchemy prints the two from the same numbers);
longer ones are counted on the samples themselves.

Only networks without hard clauses and without ``!`` blocks take this path
(single-atom moves cannot cross the gaps hard clauses and blocks leave in the
state space); :func:`eligible` says which.  Randomness comes from the caller's
numpy Generator.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from hmlv.infer._sat_common import SatArrays

__all__ = ["CHAINS", "MAX_LITERALS", "eligible", "sample"]

CHAINS = 20
# Literal occurrences of the merged network up to which ``engine="auto"`` takes this
# path.  Measured on smokers-N (CPU seconds of ``mcsat.run`` alone, Alchemy's 100 + 1000
# steps, 20 chains; ``python benchmarks/bench_infer.py --startup`` prints the figures,
# load average 3 on 2 cores): numpy 0.04 s at 341 literals (N=100), 0.07 at 729, 0.17
# at 1,831 (N=500), 0.35 at 3,535 (N=1000); numba 0.008 / 0.02 / 0.05 / 0.09 s plus
# 0.4-0.7 s (machine load) to import numba and load its cached kernels once per
# process.  The two break even near 4,000 literals in a fresh process; the limit sits
# lower so that a process that has loaded numba already loses at most about 0.15 s.
MAX_LITERALS = 2000


def eligible(a: SatArrays) -> bool:
    """True when ``a`` has no hard clause, no block and at most :data:`MAX_LITERALS`."""
    return (not bool(a.hard.any()) and a.block_ptr.shape[0] <= 1
            and int(a.lits.shape[0]) <= MAX_LITERALS)


def _colour_classes(a: SatArrays) -> list[np.ndarray]:
    """Greedy colouring of the atoms that occur in a clause (no two of a colour share one)."""
    lit_ptr = a.lit_ptr.tolist()
    var = (a.lits >> 1).tolist()
    neighbours: list[set[int]] = [set() for _ in range(a.n_vars)]
    for c in range(a.n_clauses):
        members = var[lit_ptr[c]:lit_ptr[c + 1]]
        for v in members:
            neighbours[v].update(members)
    colour = [-1] * a.n_vars
    classes: list[list[int]] = []
    for v in range(a.n_vars):
        if not neighbours[v]:
            continue   # in no clause: redrawn as a fair coin every step
        used = {colour[u] for u in neighbours[v]}
        k = 0
        while k in used:
            k += 1
        colour[v] = k
        if k == len(classes):
            classes.append([])
        classes[k].append(v)
    return [np.array(members, dtype=np.int64) for members in classes]


def _padded(groups: list[np.ndarray], fill: int) -> np.ndarray:
    """Rows of ``groups`` as one int64 matrix, short rows padded with ``fill``."""
    width = max((g.size for g in groups), default=0)
    out = np.full((len(groups), max(width, 1)), fill, dtype=np.int64)
    for i, g in enumerate(groups):
        out[i, :g.size] = g
    return out


class _Chains:
    """The chains' states and the index arrays of one network for the vectorised sweep.

    Literal positions and clauses each get one sentinel at the end (a literal
    that is never true, in a clause that is never kept), so that padded index
    matrices replace the per-segment reductions (``np.add.reduceat`` along an
    axis is slow for many short segments).
    """

    def __init__(self, a: SatArrays, x: np.ndarray) -> None:
        nnz, nc = int(a.lits.shape[0]), a.n_clauses
        lit_ptr = a.lit_ptr.astype(np.int64)
        self.var = np.r_[(a.lits >> 1).astype(np.int64), 0]
        self.neg = np.r_[(a.lits & 1).astype(bool), False]
        clause_of = np.r_[np.repeat(np.arange(nc), np.diff(lit_ptr)), nc]
        self.positive = np.r_[a.sign > 0, True]
        self.keep_prob = np.r_[-np.expm1(-a.w_abs), 0.0]
        self.clause_pos = _padded([np.arange(lit_ptr[c], lit_ptr[c + 1]) for c in range(nc)]
                                  + [np.zeros(0, np.int64)], nnz)
        in_clause = np.zeros(a.n_vars, dtype=bool)
        in_clause[self.var[:-1]] = True
        self.free_vars = np.flatnonzero(~in_clause)
        occurrences = np.split(np.argsort(self.var[:-1], kind="stable"),
                               np.cumsum(np.bincount(self.var[:-1], minlength=a.n_vars))[:-1])
        self.negative = ~self.positive
        self.colours = []
        for members in _colour_classes(a):
            occ = _padded([occurrences[v] for v in members], nnz)
            pos = np.concatenate([occurrences[v] for v in members])
            local = np.repeat(np.arange(members.size), [occurrences[v].size for v in members])
            self.colours.append((members, occ, clause_of[occ], self.negative[clause_of[occ]],
                                 pos, local))
        # each literal's weight with the sign of its atom's effect (the estimator below)
        weight = np.r_[a.sign * a.w_abs, 0.0]
        self.clause_of = clause_of
        self.effect = np.where(self.neg, -1.0, 1.0) * weight[clause_of]
        self.effect[-1] = 0.0
        self.var_pos = _padded(occurrences, nnz)
        self.x = x
        self.t = x[:, self.var] != self.neg
        self.t[:, -1] = False
        self.nt = self._true_counts()

    def _true_counts(self) -> np.ndarray:
        """True literals per clause (int8, the sentinel clause last) from ``t``."""
        t8 = self.t.view(np.int8)
        nt = t8[:, self.clause_pos[:, 0]]
        for j in range(1, self.clause_pos.shape[1]):
            nt += t8[:, self.clause_pos[:, j]]
        return nt

    def conditionals(self, rows: int) -> np.ndarray:
        """P(atom true | all other atoms) under the network, per chain (first ``rows``).

        A clause whose other literals are all false is satisfied exactly when the
        atom's literal is true, so it moves the atom's log-odds by its weight
        (negated for a negative literal); any other clause does not.
        """
        decisive = self.nt[:rows, self.clause_of] == self.t[:rows]
        log_odds = (decisive * self.effect)[:, self.var_pos].sum(axis=2)
        return 1.0 / (1.0 + np.exp(-log_odds))

    def step(self, rng: np.random.Generator) -> None:
        """One MC-SAT step of every chain (rows of ``x``), in place.

        A kept clause pins an atom when flipping it would make the clause bad:
        a kept negative clause pins all its atoms, a kept positive clause with
        one true literal pins that literal's atom.
        """
        x, t = self.x, self.t
        nt = self.nt
        good = (nt > 0) != self.negative
        kept = good & (rng.random(good.shape) < self.keep_prob)
        n = x.shape[0]
        for members, occ, clause, negc, pos, local in self.colours:
            pinning = kept & ((nt == 1) | self.negative)
            pinned = (pinning[:, clause] & (t[:, occ] | negc)).any(axis=2)
            flip = (rng.random((n, members.size)) < 0.5) > pinned
            x[:, members] ^= flip
            t[:, pos] ^= flip[:, local]
            nt = self._true_counts()
        self.nt = nt
        if self.free_vars.size:
            x[:, self.free_vars] = rng.random((n, self.free_vars.size)) < 0.5


def sample(a: SatArrays, formulas: tuple, burn_in: int, max_steps: int,
           max_seconds: float | None, rng: np.random.Generator,
           progress: Callable[[int, int], None] | None) -> dict:
    """Run :data:`CHAINS` chains (fewer if ``max_steps`` is smaller) from random states.

    ``formulas`` is :func:`hmlv.infer._sat_common.formula_arrays`' tuple.  Each
    chain does ``burn_in`` steps, then the chains count samples together until
    ``max_steps`` are counted (or ``max_seconds`` since the start is used up,
    after at least one sample round).  Progress is ``(burn-in steps + samples
    counted, burn_in + max_steps)``.  Returns ``counts``, ``f_counts``,
    ``samples``, ``burned``, ``state`` (chain 0's last sample) and ``chains``;
    ``counts`` sums each atom's conditional probability over the samples.
    """
    t0 = time.perf_counter()
    f_ptr, f_var, f_pos, n_free = formulas
    n_chains = min(CHAINS, max_steps)
    chains = _Chains(a, rng.random((n_chains, a.n_vars)) < 0.5)
    x = chains.x
    counts = np.zeros(a.n_vars, dtype=np.float64)
    n_formulas = f_ptr.shape[0] - 1
    f_counts = np.zeros(n_formulas, dtype=np.int64)
    nonempty = np.diff(f_ptr) > 0
    total = burn_in + max_steps

    def out_of_time() -> bool:
        return max_seconds is not None and time.perf_counter() - t0 >= max_seconds

    burned = 0
    while burned < burn_in and not out_of_time():
        chains.step(rng)
        burned += 1
        if progress is not None:
            progress(burned, total)
    samples = 0
    while samples < max_steps and not (samples and out_of_time()):
        chains.step(rng)
        rows = min(n_chains, max_steps - samples)
        counted = x[:rows]
        counts += chains.conditionals(rows).sum(axis=0)
        if n_formulas:
            coins = rng.random((rows, n_free)) < 0.5
            values = np.concatenate([counted, coins], axis=1)[:, f_var] == f_pos.astype(bool)
            holds = np.ones((rows, n_formulas), dtype=bool)
            if values.shape[1]:
                holds[:, nonempty] = np.logical_and.reduceat(
                    values, f_ptr[:-1][nonempty], axis=1)
            f_counts += holds.sum(axis=0)
        samples += rows
        if progress is not None:
            progress(burned + samples, total)
    # a one-literal formula over a network atom is that atom's (Rao-Blackwellised) marginal
    f_counts = f_counts.astype(np.float64)
    lengths = np.diff(f_ptr)
    for f in np.flatnonzero(lengths == 1).tolist():
        v, positive = int(f_var[f_ptr[f]]), bool(f_pos[f_ptr[f]])
        if v < a.n_vars:
            f_counts[f] = counts[v] if positive else samples - counts[v]
    return {"counts": counts, "f_counts": f_counts, "samples": samples, "burned": burned,
            "state": x[0].astype(np.int8), "chains": n_chains}
