"""Expected counts for discriminative learning: exact, MC-SAT samples, or a MAP state.

An engine turns parameters ``w`` into :class:`CountStats`: the expected true
count of every parameter's clauses under ``P_w(non-evidence | evidence)``, their
variances, Hessian-vector products (the Hessian of the negative conditional
log-likelihood is the covariance of the counts), and, when the engine can,
the conditional log-likelihood of the training labels.

* :class:`ExactEngine` enumerates each connected component of the network
  (components of at most ``max_component`` variables).
* :class:`MCSatEngine` samples with MC-SAT (:mod:`hmlv.learn.kernels`) on 32
  persistent chains that continue from one call to the next, or (Alchemy's
  semantics, ``sampler="samplesat"`` in the options) on one chain whose every
  step jumps to a WalkSAT solution from a random start, keeping the samples
  of the last accepted weights when the optimiser comes back to them.
* :class:`MapEngine` returns the counts of a MAP state (voted perceptron):
  exact per component when components are small, else MaxWalkSAT.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import connected_components

from hmlv.errors import LearningError
from hmlv.learn import kernels
from hmlv.learn.network import LearningNetwork, valid_block_state

#: elements per batch of enumerated components (bounds the memory of ExactEngine)
_BATCH_ELEMENTS = 4_000_000

__all__ = ["CountStats", "ExactEngine", "MCSatEngine", "MapEngine", "components", "default_samples"]


@dataclass(frozen=True)
class CountStats:
    """Moments of the per-parameter true counts under the current weights.

    ``centered`` (samples) or ``cov`` (exact) gives the covariance; ``hvp``
    works with either.  ``log_likelihood`` is the conditional log-likelihood
    of the training labels (``nan`` when unknown); ``n_samples`` is 0 for exact.
    """

    mean: np.ndarray
    var: np.ndarray
    cov: np.ndarray | None = None
    centered: np.ndarray | None = None
    log_likelihood: float = float("nan")
    n_samples: int = 0

    def hvp(self, d: np.ndarray) -> np.ndarray:
        """Covariance of the counts times ``d``."""
        if self.cov is not None:
            return self.cov @ d
        if self.centered is None or self.centered.shape[0] == 0:
            return np.zeros_like(d)
        return self.centered.T @ (self.centered @ d) / self.centered.shape[0]


def components(lnet: LearningNetwork) -> tuple[int, np.ndarray]:
    """Connected components of the variables (two variables share a clause)."""
    import scipy.sparse as sp
    net = lnet.network
    n = net.n_vars
    if n == 0:
        return 0, np.zeros(0, dtype=np.int64)
    clause_of_lit = np.repeat(np.arange(net.n_clauses), np.diff(net.lit_ptr))
    first = net.lits[net.lit_ptr[:-1]] >> 1 if net.n_clauses else np.zeros(0, np.int64)
    rows = net.lits >> 1
    cols = first[clause_of_lit]
    if net.n_blocks:
        block_of_member = np.repeat(np.arange(net.n_blocks), np.diff(net.block_ptr))
        rows = np.concatenate([rows, net.block_vars])
        cols = np.concatenate([cols, net.block_vars[net.block_ptr[:-1]][block_of_member]])
    graph = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    return connected_components(graph, directed=False)


class ExactEngine:
    """Exact moments by enumerating every connected component.

    Parameters
    ----------
    lnet : LearningNetwork
    max_component : int
        Largest component (in variables) it agrees to enumerate.
    """

    def __init__(self, lnet: LearningNetwork, max_component: int = 16) -> None:
        self.lnet = lnet
        n_comp, label = components(lnet)
        net = lnet.network
        order = np.argsort(label, kind="stable")
        bounds = np.searchsorted(label[order], np.arange(n_comp + 1))
        clause_comp = label[net.lits[net.lit_ptr[:-1]] >> 1] if net.n_clauses else label[:0]
        corder = np.argsort(clause_comp, kind="stable")
        cbounds = np.searchsorted(clause_comp[corder], np.arange(n_comp + 1))
        self._comp_blocks: dict[int, list[np.ndarray]] = {}
        for b in range(net.n_blocks):
            members = net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]
            self._comp_blocks.setdefault(int(label[members[0]]), []).append(members)
        self._groups: dict[tuple, list] = {}
        for k in range(n_comp):
            variables = order[bounds[k]:bounds[k + 1]]
            if len(variables) > max_component:
                raise LearningError(
                    f"exact learning needs components of at most {max_component} atoms; "
                    f"one has {len(variables)}")
            clauses = corder[cbounds[k]:cbounds[k + 1]]
            self._add_component(variables, clauses, self._comp_blocks.get(k, []))
        self._finish()

    def _add_component(self, variables: np.ndarray, clauses: np.ndarray,
                       blocks: list[np.ndarray]) -> None:
        net, lnet = self.lnet.network, self.lnet
        local = {int(v): i for i, v in enumerate(variables)}
        m = len(variables)
        states = ((np.arange(2 ** m)[:, None] >> np.arange(m)[None, :]) & 1).astype(bool)
        valid = np.ones(2 ** m, dtype=bool)
        for members in blocks:      # exactly one true member
            valid &= states[:, [local[int(v)] for v in members]].sum(axis=1) == 1
        sat = np.zeros((2 ** m, len(clauses)), dtype=bool)
        for j, c in enumerate(clauses.tolist()):
            for lit in net.lits[net.lit_ptr[c]:net.lit_ptr[c + 1]].tolist():
                sat[:, j] |= states[:, local[lit >> 1]] != bool(lit & 1)
        train = int(np.sum(lnet.train_state[variables].astype(np.int64) << np.arange(m)))
        key = (m, len(clauses))
        self._groups.setdefault(key, []).append((clauses, sat, train, variables, valid))

    def _finish(self) -> None:
        lnet = self.lnet
        self._packed = []
        for (m, n_clauses), group in self._groups.items():
            # batches of components small enough that (batch, states, clauses/weights) fits
            width = 2 ** m * max(n_clauses, lnet.n_weights, 1)
            step = max(1, _BATCH_ELEMENTS // width)
            for start in range(0, len(group), step):
                self._pack(group[start:start + step])

    def _pack(self, entries: list) -> None:
        lnet = self.lnet
        if entries:
            clauses = np.stack([e[0] for e in entries])          # (B, C)
            sat = np.stack([e[1] for e in entries])              # (B, S, C)
            train = np.array([e[2] for e in entries])
            variables = np.stack([e[3] for e in entries])        # (B, m)
            param = lnet.param[clauses]
            coef = lnet.coef[clauses]
            hard = lnet.network.hard[clauses]
            fixed = lnet.fixed[clauses]
            violates = (~sat & hard[:, None, :]).any(axis=2)     # (B, S)
            violates |= ~np.stack([e[4] for e in entries])       # block constraints
            self._packed.append((clauses, sat, train, variables, param, coef, fixed, violates))

    def _per_state(self, w: np.ndarray):
        for clauses, sat, train, variables, param, coef, fixed, violates in self._packed:
            weight = np.where(param >= 0, coef * w[np.maximum(param, 0)], fixed)
            weight = np.where(self.lnet.network.hard[clauses], 0.0, weight)
            score = np.einsum("bsc,bc->bs", sat.astype(np.float64), weight)
            score = np.where(violates, -np.inf, score)
            yield clauses, sat, train, variables, param, coef, score

    def stats(self, w: np.ndarray) -> CountStats:
        """Exact moments at ``w``."""
        w = np.asarray(w, dtype=np.float64)
        k = self.lnet.n_weights
        mean = np.zeros(k)
        cov = np.zeros((k, k))
        loglik = 0.0
        for _clauses, sat, train, _v, param, coef, score in self._per_state(w):
            top = score.max(axis=1, keepdims=True)
            logz = top[:, 0] + np.log(np.exp(score - top).sum(axis=1))
            prob = np.exp(score - logz[:, None])                 # (B, S)
            loglik += float(np.sum(score[np.arange(len(train)), train] - logz))
            feats = self._features(sat, param, coef)            # (B, S, K)
            m = np.einsum("bs,bsk->bk", prob, feats)
            mean += m.sum(axis=0)
            cov += np.einsum("bs,bsk,bsl->kl", prob, feats, feats) - m.T @ m
        return CountStats(mean, np.maximum(np.diag(cov), 0.0), cov=cov, log_likelihood=loglik)

    def map_counts(self, w: np.ndarray) -> np.ndarray:
        """Per-parameter counts of the most probable state (first maximum on ties)."""
        w = np.asarray(w, dtype=np.float64)
        out = np.zeros(self.lnet.n_weights)
        for _clauses, sat, _train, _v, param, coef, score in self._per_state(w):
            best = np.argmax(score, axis=1)
            feats = self._features(sat, param, coef)
            out += feats[np.arange(len(best)), best].sum(axis=0)
        return out

    def sample(self, w: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        """One exact sample (int8 per network variable) from ``P_w``."""
        w = np.asarray(w, dtype=np.float64)
        state = np.zeros(self.lnet.network.n_vars, dtype=np.int8)
        for _clauses, _sat, _train, variables, _param, _coef, score in self._per_state(w):
            prob = np.exp(score - score.max(axis=1, keepdims=True))
            prob /= prob.sum(axis=1, keepdims=True)
            u = rng.random(len(prob))[:, None]
            pick = np.minimum((np.cumsum(prob, axis=1) < u).sum(axis=1), prob.shape[1] - 1)
            bits = (pick[:, None] >> np.arange(variables.shape[1])[None, :]) & 1
            state[variables] = bits
        return state

    def _features(self, sat, param, coef):
        b, s, c = sat.shape
        feats = np.zeros((b, s, self.lnet.n_weights))
        for j in range(c):
            learned = param[:, j] >= 0
            if not learned.any():
                continue
            rows = np.flatnonzero(learned)
            feats[rows, :, param[rows, j]] += sat[rows, :, j] * coef[rows, j][:, None]
        return feats

    def log_likelihood(self, w: np.ndarray) -> float:
        """Conditional log-likelihood of the training labels at ``w``."""
        return self.stats(w).log_likelihood


class MCSatEngine:
    """Moments from MC-SAT samples of several persistent chains.

    Every chain starts at the training labels and continues from one call to
    the next (the weights change little between iterations).  Splitting the
    samples of a call among ``n_chains`` independent chains gives estimates
    with less autocorrelation than one long chain at the same cost.

    Parameters
    ----------
    lnet : LearningNetwork
    n_samples : int
        Samples per call (Alchemy: ``-maxSteps``, see :func:`default_samples`),
        shared among the chains.
    rng : numpy.random.Generator
    burn_in : int
        Samples dropped at the start of each call (Alchemy: none inside ``-d``).
    sweeps : int
        Single-flip proposals per variable inside each MC-SAT step.
    walk_steps : int
        WalkSAT flips for a random-restart jump of each step (0: no jump; the
        jump mixes faster but biases the chain, so it is off by default).
    n_chains : int
    persistent : bool
        Continue the chains between calls (default); otherwise restart them at
        the training labels every call (then ``burn_in`` matters).
    pair_moves : float
        Pair proposals per variable inside each MC-SAT step (two variables
        of one clause flipped together, see :func:`hmlv.learn.kernels.mcsat_counts`).
    accumulate : bool
        A call at exactly the weights of one of the two previous calls adds its
        samples to that call's instead of replacing them: Alchemy keeps the
        counts of the last accepted weights when it backtracks to them (or
        finds no descent step there), so the estimate at those weights improves.
    """

    def __init__(self, lnet: LearningNetwork, n_samples: int, rng: np.random.Generator,
                 burn_in: int = 0, sweeps: int = 1, walk_steps: int = 0,
                 n_chains: int = 32, persistent: bool = True,
                 accumulate: bool = False, pair_moves: float = 0.0) -> None:
        self.lnet = lnet
        self.n_samples = int(n_samples)
        self.rng = rng
        self.burn_in = int(burn_in)
        self.sweeps = int(sweeps)
        self.pair_moves = int(round(float(pair_moves) * lnet.network.n_vars))
        self.walk_steps = int(walk_steps)
        self.n_chains = max(1, min(int(n_chains), self.n_samples))
        self.persistent = bool(persistent)
        self.accumulate = bool(accumulate)
        self._recent: list[tuple[np.ndarray, np.ndarray]] = []
        net = lnet.network
        self._block_of = np.full(net.n_vars, -1, dtype=np.int64)
        for b in range(net.n_blocks):
            self._block_of[net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]] = b
        self._fresh = lambda: valid_block_state(lnet.train_state, net.block_ptr, net.block_vars,
                                                rng)
        self.states = np.stack([self._fresh() for _ in range(self.n_chains)])
        self._occ = lnet.network.occurrences()
        self._block_vars = net.block_vars.astype(np.int64)
        self._lits = net.lits.astype(np.int64)
        self._occ64 = self._occ[1].astype(np.int64)

    def stats(self, w: np.ndarray) -> CountStats:
        """Sample moments at ``w``."""
        lnet, net = self.lnet, self.lnet.network
        if net.n_vars == 0 or net.n_clauses == 0:
            k = lnet.n_weights
            return CountStats(np.zeros(k), np.zeros(k), centered=np.zeros((1, k)), n_samples=1)
        occ_ptr, occ = self._occ
        weights = lnet.clause_weights(w)
        lits, occ64 = self._lits, self._occ64
        share = np.full(self.n_chains, self.n_samples // self.n_chains)
        share[: self.n_samples % self.n_chains] += 1
        if not self.persistent:
            self.states = np.stack([self._fresh() for _ in range(self.n_chains)])
        samples = kernels.mcsat_chains(
            self.rng, self.states, share, net.lit_ptr, lits, occ_ptr, occ64, weights, net.hard,
            lnet.param, lnet.coef, lnet.n_weights, self.burn_in, self.sweeps, self.walk_steps,
            self._block_of, net.block_ptr, self._block_vars, self.pair_moves)
        if self.accumulate:
            w_now = np.array(w, dtype=np.float64, copy=True)
            for old_w, old_samples in reversed(self._recent):
                if np.array_equal(old_w, w_now):
                    samples = np.concatenate([old_samples, samples], axis=0)
                    break
            self._recent = [*self._recent[-1:], (w_now, samples)]
        mean = samples.mean(axis=0)
        centered = samples - mean
        return CountStats(mean, centered.var(axis=0), centered=centered,
                          n_samples=samples.shape[0])


class MapEngine:
    """Counts of a MAP state: exact per component when small, else MaxWalkSAT.

    MaxWalkSAT starts every call from a random state (Alchemy's MaxWalkSAT
    does), so at w = 0, where every state ties, the MAP counts are not
    simply the training counts.  With ``tries`` > 1 (``-tries``) it runs that
    many times from fresh random starts and keeps the state of the highest
    satisfied weight.
    """

    def __init__(self, lnet: LearningNetwork, rng: np.random.Generator,
                 max_steps: int = 100_000, noise: float = 0.5, max_component: int = 16,
                 tries: int = 1) -> None:
        self.lnet = lnet
        self.rng = rng
        self.max_steps = int(max_steps)
        self.noise = float(noise)
        self.tries = max(1, int(tries))
        try:
            self._exact: ExactEngine | None = ExactEngine(lnet, max_component)
        except LearningError:
            self._exact = None

    def map_counts(self, w: np.ndarray) -> np.ndarray:
        """Per-parameter counts of the MAP state at ``w``."""
        if self._exact is not None:
            return self._exact.map_counts(w)
        net = self.lnet.network
        if net.n_blocks:
            raise LearningError("voted perceptron over '!' blocks needs components of at most "
                                "16 atoms (exact MAP); MaxWalkSAT here has no block moves")
        occ_ptr, occ = net.occurrences()
        weights = self.lnet.clause_weights(w)
        best, best_score = None, -np.inf
        for _ in range(self.tries):
            start = (self.rng.random(net.n_vars) < 0.5).astype(np.int8)  # random, as Alchemy
            state = kernels.maxwalksat(self.rng, start, net.lit_ptr,
                                       net.lits.astype(np.int64), occ_ptr,
                                       occ.astype(np.int64), weights, net.hard,
                                       self.max_steps, self.noise)
            score = _satisfied_weight(net, weights, state) if self.tries > 1 else 0.0
            if best is None or score > best_score:
                best, best_score = state, score
        return self.lnet.counts(best[None, :])[0]


def _satisfied_weight(net, weights: np.ndarray, state: np.ndarray) -> float:
    """Total weight of the clauses ``state`` satisfies (a broken hard clause: minus infinity)."""
    lits = net.lits.astype(np.int64)
    true_lit = np.asarray(state, dtype=np.int8)[lits >> 1] != (lits & 1)
    sat = np.add.reduceat(true_lit.astype(np.int64), net.lit_ptr[:-1]) > 0 \
        if net.n_clauses else np.zeros(0, dtype=bool)
    if np.any(net.hard & ~sat):
        return -np.inf
    return float(np.sum(weights[sat & ~net.hard]))


def default_samples(max_steps: int, min_groundings: int) -> int:
    """Alchemy's MC-SAT sample count inside ``-d``.

    With ``-maxSteps`` left at its default 1000, Alchemy uses
    ``max(100, 10000 // (fewest groundings of any clause))``.
    """
    if max_steps != 1000:
        return max_steps
    return max(100, 10000 // max(1, min_groundings))
