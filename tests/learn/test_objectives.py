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


def test_mcsat_engine_matches_exact_moments():
    rng = np.random.default_rng(9)
    lnet, wmap = _network(rng)
    w = np.array([1.5, 1.1, -0.8, -0.3, 0.7, 0.4])
    exact = ExactEngine(lnet).stats(w)
    engine = MCSatEngine(lnet, 20000, np.random.default_rng(1))
    engine.stats(w)                                    # burn in
    stats = engine.stats(w)
    se = np.sqrt(exact.var / 20000) + 1e-9
    # 32 persistent chains: samples are correlated, so allow 10 iid standard errors
    assert np.all(np.abs(stats.mean - exact.mean) < 10 * se + 1e-6)
    assert stats.var == pytest.approx(exact.var, rel=0.1, abs=0.02)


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
