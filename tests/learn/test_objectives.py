"""Objectives and expectation engines against brute force."""

from __future__ import annotations

import dataclasses
import itertools

import numpy as np
import pytest
from learn_data import evidence_of, friends_model

from hmlv.ground.model import Clause, Literal, Var
from hmlv.learn import kernels
from hmlv.learn.expect import ExactEngine, MapEngine, MCSatEngine
from hmlv.learn.learner import build_networks
from hmlv.learn.objective import GaussianPrior
from hmlv.learn.pll import PseudoLikelihood
from hmlv.learn.templates import ground_templates
from hmlv.learn.weights import weight_map_of

ARITY = {"Friends": 2, "Smokes": 1, "Cancer": 1}


def _model(rng):
    model, friends = friends_model(n_groups=2, group_size=3, rng=rng)
    a1, a2 = Var(0), Var(1)
    t2 = ("person", "person")
    extra = (
        # symmetric friendship: the grounding a1 = a2 holds the same atom twice (a tautology)
        Clause((Literal("Friends", False, (a1, a2), t2), Literal("Friends", True, (a2, a1), t2)),
               t2, 0.0, False, (4,)),
        # a built-in literal: satisfied outright when a1 = a2
        Clause((Literal("Smokes", True, (a1,), ("person",)),
                Literal("Smokes", False, (a2,), ("person",)),
                Literal("=", True, (a1, a2), t2)), t2, 0.0, False, (5,)),
    )
    return dataclasses.replace(model, clauses=model.clauses + extra), friends


def _random_world(rng):
    model, friends = _model(rng)
    n = model.types["person"].size
    tuples = dict(friends)
    tuples["Smokes"] = np.flatnonzero(rng.random(n) < 0.5)[:, None]
    tuples["Cancer"] = np.flatnonzero(rng.random(n) < 0.4)[:, None]
    return model, evidence_of(tuples, ARITY)


def _brute_pll(world, wmap, w):
    weights = wmap.clause_weights(w)
    pred = world.predicate_of_atoms()
    total = 0.0
    for p in range(len(world.model.predicates)):
        atoms = np.flatnonzero(pred == p)
        terms = []
        for a in atoms:
            flipped = world.truth.copy()
            flipped[a] = ~flipped[a]
            s0 = weights @ world.clause_true_counts(world.truth)
            s1 = weights @ world.clause_true_counts(flipped)
            terms.append(s0 - np.logaddexp(s0, s1))
        total += np.mean(terms)
    return total


def test_pll_value_gradient_hessian_against_brute_force():
    rng = np.random.default_rng(5)
    model, ev = _random_world(rng)
    world = ground_templates(model, ev)
    wmap = weight_map_of(model)
    prior = GaussianPrior.of(wmap.prior_mean, 100.0, enabled=False)
    pll = PseudoLikelihood([world], [wmap], prior)
    w = rng.normal(size=wmap.n_weights)
    ev_w = pll.evaluate(w, hessian=True)
    assert -ev_w.value == pytest.approx(_brute_pll(world, wmap, w), rel=1e-10)
    eps = 1e-6
    for k in range(wmap.n_weights):
        step = np.zeros_like(w)
        step[k] = eps
        up, down = pll.evaluate(w + step, True), pll.evaluate(w - step, True)
        assert ev_w.gradient[k] == pytest.approx((up.value - down.value) / (2 * eps), abs=1e-6)
        assert ev_w.hess_diag[k] == pytest.approx(
            (up.gradient[k] - down.gradient[k]) / (2 * eps), abs=1e-5)


def test_prior_terms():
    prior = GaussianPrior.of(np.array([1.0, -2.0]), 2.0)
    w = np.array([3.0, 0.0])
    assert prior.loss(w) == pytest.approx((4 + 4) / 8)
    assert prior.gradient(w) == pytest.approx([0.5, 0.5])
    assert prior.precision() == pytest.approx([0.25, 0.25])


def _network(rng):
    model, ev = _random_world(rng)
    world = ground_templates(model, ev)
    wmap = weight_map_of(model)
    return build_networks([world], [wmap], {"Smokes", "Cancer"})[0], wmap


def _brute_moments(lnet, w):
    n = lnet.network.n_vars
    states = np.array(list(itertools.product([0, 1], repeat=n)), dtype=np.int8)
    counts = lnet.counts(states)
    score = counts @ w
    p = np.exp(score - score.max())
    p /= p.sum()
    mean = p @ counts
    cov = (counts * p[:, None]).T @ counts - np.outer(mean, mean)
    train = int(np.flatnonzero((states == lnet.train_state).all(axis=1))[0])
    return mean, cov, float(np.log(p[train])), counts[np.argmax(score)]


def test_exact_engine_against_brute_force():
    rng = np.random.default_rng(9)
    lnet, wmap = _network(rng)
    assert lnet.network.n_vars == 12
    w = rng.normal(size=wmap.n_weights)
    stats = ExactEngine(lnet).stats(w)
    mean, cov, loglik, map_counts = _brute_moments(lnet, w)
    assert stats.mean == pytest.approx(mean, abs=1e-9)
    assert stats.cov == pytest.approx(cov, abs=1e-9)
    assert stats.log_likelihood == pytest.approx(loglik, abs=1e-9)
    assert ExactEngine(lnet).map_counts(w) == pytest.approx(map_counts)
    d = rng.normal(size=wmap.n_weights)
    assert stats.hvp(d) == pytest.approx(cov @ d, abs=1e-9)


#: the squared deviations of a rare count are heavily skewed, which skews the z-score of its
#: variance (negative tail: a run that rarely visits the count also underestimates its spread);
#: at 80,000 samples a correct sampler still reached |z| = 6.8 once in 100 seeds, at 320,000
#: its largest |z| of the 12 over 60 seeds was 3.6 (single flips) and 3.1 (with pair moves)
N_CHAINS, PER_CHAIN = 512, 625
#: |z| allowed for every mean and variance.  Samplers biased on purpose (a clause type never
#: kept, pair moves that check only one atom's clauses, negative-weight clauses kept with
#: probability 1 - exp(-0.8|w|)) gave |z| of 32 to 215 on 10 seeds each
Z_MAX = 6.0


def moment_z_scores(samples: np.ndarray, exact, n_chains: int = N_CHAINS) -> np.ndarray:
    """z-scores of the sampled means and variances against the exact ones, by chain means.

    ``samples`` holds ``n_chains`` independent chains one after another (as
    :class:`MCSatEngine` concatenates them).  The chains are the independent
    replicates: each chain's mean count and mean squared deviation from the
    exact mean are one draw each, so their spread over the chains gives the
    standard error of the pooled estimate, whatever the autocorrelation inside
    a chain.  Returns (2, K): row 0 the means, row 1 the variances; a
    parameter that never varies gets 0 when it matches exactly and inf otherwise.
    """
    per_chain = samples.reshape(n_chains, -1, samples.shape[1])
    stats = (per_chain.mean(axis=1), ((per_chain - exact.mean) ** 2).mean(axis=1))
    z = np.zeros((2, samples.shape[1]))
    for row, (batch, target) in enumerate(zip(stats, (exact.mean, exact.var), strict=True)):
        diff = batch.mean(axis=0) - target
        se = batch.std(axis=0, ddof=1) / np.sqrt(n_chains)
        flat = se < 1e-12
        z[row] = np.where(flat, np.where(np.abs(diff) < 1e-9, 0.0, np.inf),
                          diff / np.where(flat, 1.0, se))
    return z


def _mcsat_samples(lnet, w, seed, pair_moves):
    engine = MCSatEngine(lnet, N_CHAINS * PER_CHAIN, np.random.default_rng(seed),
                         n_chains=N_CHAINS, pair_moves=pair_moves)
    engine.stats(w)                                    # burn in
    stats = engine.stats(w)
    return stats.centered + stats.mean


W_MOMENTS = np.array([1.5, 1.1, -0.8, -0.3, 0.7, 0.4])


@pytest.mark.parametrize("pair_moves", [0.0, 0.25])
def test_mcsat_engine_matches_exact_moments(pair_moves):
    rng = np.random.default_rng(9)
    lnet, wmap = _network(rng)
    exact = ExactEngine(lnet).stats(W_MOMENTS)
    samples = _mcsat_samples(lnet, W_MOMENTS, 1, pair_moves)
    z = moment_z_scores(samples, exact)
    assert np.all(np.abs(z) < Z_MAX), z


def test_moment_check_rejects_a_slightly_wrong_distribution():
    # the same sampler aimed at a weight 0.1 off (z near 55): a bias far
    # smaller than a sampler mistake gives must fail the check above, with room to spare
    rng = np.random.default_rng(9)
    lnet, wmap = _network(rng)
    exact = ExactEngine(lnet).stats(W_MOMENTS)
    off = W_MOMENTS + np.array([0.0, 0.0, 0.0, 0.1, 0.0, 0.0])
    z = moment_z_scores(_mcsat_samples(lnet, off, 1, 0.25), exact)
    assert np.max(np.abs(z)) > 2 * Z_MAX, z


def test_maxwalksat_finds_the_map_state():
    rng = np.random.default_rng(9)
    lnet, wmap = _network(rng)
    w = np.array([1.5, 1.1, -0.8, -0.3, 0.7, 0.4])
    engine = MapEngine(lnet, np.random.default_rng(2), max_component=0)   # force MaxWalkSAT
    assert engine.map_counts(w) @ w == pytest.approx(_brute_moments(lnet, w)[3] @ w)


def test_mcsat_respects_hard_clauses():
    # x0 v x1 hard, x0 soft negative: x1 must be true whenever x0 is false
    lit_ptr = np.array([0, 2, 3], dtype=np.int64)
    lits = np.array([0, 2, 0], dtype=np.int64)
    occ_ptr = np.array([0, 2, 2, 3, 3], dtype=np.int64)
    occ = np.array([0, 1, 0], dtype=np.int64)
    state = np.array([1, 1], dtype=np.int8)
    out = kernels.mcsat_counts(np.random.default_rng(0), state, lit_ptr, lits, occ_ptr, occ,
                               np.array([10.0, -1.0]), np.array([True, False]),
                               np.array([0, 1]), np.array([1.0, 1.0]), 2, 4000, 0, 1, 0,
                               np.full(2, -1, dtype=np.int64), np.zeros(1, dtype=np.int64),
                               np.zeros(0, dtype=np.int64))
    assert np.all(out[:, 0] == 1.0)
    # allowed states (1,0), (0,1), (1,1) weigh e^-1, 1, e^-1: P(x0) = 2e^-1 / (2e^-1 + 1)
    assert out[:, 1].mean() == pytest.approx(2 * np.exp(-1) / (2 * np.exp(-1) + 1), abs=0.03)


def _csr(clauses, n_vars):
    """lit_ptr, lits, occ_ptr, occ of clauses given as lists of literals ``2*var + negated``."""
    lit_ptr = np.cumsum([0] + [len(c) for c in clauses]).astype(np.int64)
    lits = np.array([lit for c in clauses for lit in c], dtype=np.int64)
    by_lit = [[c for c, lits_c in enumerate(clauses) for lit in lits_c if lit == target]
              for target in range(2 * n_vars)]
    occ_ptr = np.cumsum([0] + [len(x) for x in by_lit]).astype(np.int64)
    occ = np.array([c for x in by_lit for c in x], dtype=np.int64)
    return lit_ptr, lits, occ_ptr, occ


def test_mcsat_with_a_variable_held_twice_by_a_clause():
    # a v !a v b (a tautology, weight -1: never unsatisfied, never kept), a v a (1.2: the count
    # moves by two when a flips), !a v b (0.7), b (-0.4); vars a = 0, b = 1
    clauses = [[0, 1, 2], [0, 0], [1, 2], [2]]
    weight = np.array([-1.0, 1.2, 0.7, -0.4])
    lit_ptr, lits, occ_ptr, occ = _csr(clauses, 2)
    states = np.array(list(itertools.product([0, 1], repeat=2)), dtype=np.int8)
    sat = np.array([[any(s[lit >> 1] != (lit & 1) for lit in c) for c in clauses]
                    for s in states], dtype=float)
    p = np.exp(sat @ weight)
    p /= p.sum()
    n_chains, per_chain = 64, 1000
    out = kernels.mcsat_chains(np.random.default_rng(4), np.zeros((n_chains, 2), dtype=np.int8),
                               np.full(n_chains, per_chain), lit_ptr, lits, occ_ptr, occ,
                               weight, np.zeros(4, dtype=bool), np.arange(4), np.ones(4), 4,
                               200, 1, 0, np.full(2, -1, dtype=np.int64),
                               np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64), 1)
    assert np.all(out[:, 0] == 1.0)
    chain_means = out.reshape(n_chains, per_chain, 4).mean(axis=1)
    se = chain_means.std(axis=0, ddof=1) / np.sqrt(n_chains)
    expected = p @ sat                    # P(a) for clause 1, P(!a v b), P(b)
    assert np.all(np.abs(chain_means.mean(axis=0)[1:] - expected[1:]) < 6 * se[1:] + 1e-9)
    assert np.all(se[1:] < 0.01)          # tight enough that the check above means something


def test_mcsat_chains_draws_what_chain_by_chain_calls_draw():
    lnet, wmap = _network(np.random.default_rng(9))
    net = lnet.network
    occ_ptr, occ = net.occurrences()
    args = (net.lit_ptr, net.lits.astype(np.int64), occ_ptr, occ.astype(np.int64),
            lnet.clause_weights(W_MOMENTS), net.hard, lnet.param, lnet.coef, lnet.n_weights)
    tail = (np.full(net.n_vars, -1, dtype=np.int64), net.block_ptr,
            net.block_vars.astype(np.int64), 3)
    start = np.stack([lnet.train_state.astype(np.int8)] * 3)
    shares = np.array([5, 0, 7])
    states = start.copy()
    together = kernels.mcsat_chains(np.random.default_rng(3), states, shares, *args, 2, 1, 0,
                                    *tail)
    rng = np.random.default_rng(3)
    apart, ends = [], []
    for k in range(3):
        s = start[k].copy()
        if shares[k]:
            apart.append(kernels.mcsat_counts(rng, s, *args, int(shares[k]), 2, 1, 0, *tail))
        ends.append(s)
    assert together.shape == (12, lnet.n_weights)
    assert np.array_equal(together, np.concatenate(apart))
    assert np.array_equal(states, np.stack(ends))
    assert not np.array_equal(states[0], start[0]) or not np.array_equal(states[2], start[2])
