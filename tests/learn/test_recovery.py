"""Recovery of known maximum-likelihood weights (independent smokers, see learn_data.py)."""

from __future__ import annotations

import numpy as np
import pytest
from learn_data import compiled, ml_weights, state_counts

from hmlv.learn.expect import ExactEngine
from hmlv.learn.learner import build_networks, learn_compiled
from hmlv.learn.options import LearnOptions
from hmlv.learn.templates import ground_templates
from hmlv.learn.weights import weight_map_of

N_PEOPLE = 1000


@pytest.fixture(scope="module")
def data():
    counts = state_counts(N_PEOPLE, 1.5, -0.5)
    return counts, compiled(counts)


def test_generator_counts_follow_the_model(data):
    counts, _ = data
    assert sum(counts.values()) == N_PEOPLE
    # (S=0,C=0) has weight e^1.5, (0,1) and (1,1) e^1, (1,0) e^0: p = [.415, .252, .093, .252]
    z = np.exp(1.5) + 2 * np.e + 1
    assert counts[(0, 0)] == pytest.approx(N_PEOPLE * np.exp(1.5) / z, abs=1)
    assert counts[(1, 0)] == pytest.approx(N_PEOPLE / z, abs=1)
    w1, w2, w3 = ml_weights(counts)
    assert (w1, w2, w3) == pytest.approx((1.5, -0.5, 0.0), abs=0.01)


@pytest.mark.parametrize("method", ["pll", "dn", "cg"])
def test_exact_expectations_recover_ml_weights(data, method):
    counts, domain = data
    result = learn_compiled([domain], LearnOptions(method=method, non_evidence=("Smokes", "Cancer"),
                                                   inference="exact"), np.random.default_rng(0))
    w1, w2, w3 = ml_weights(counts)
    # the prior (std 2 for -d, 100 for -g) pulls slightly towards 0
    assert result.weights[0] == pytest.approx(w1, abs=0.03)
    assert result.weights[1] == pytest.approx(w2, abs=0.03)
    assert result.weights[2] == pytest.approx(w3, abs=0.03)
    assert result.success


@pytest.mark.parametrize("method", ["dn", "cg"])
def test_mcsat_expectations_recover_true_weights(data, method):
    _, domain = data
    options = LearnOptions(method=method, non_evidence=("Smokes", "Cancer"))
    result = learn_compiled([domain], options, np.random.default_rng(7))
    assert result.weights[0] == pytest.approx(1.5, abs=0.1)
    assert result.weights[1] == pytest.approx(-0.5, abs=0.1)
    assert result.n_iter >= 2
    assert all(np.isfinite(r.grad_norm) for r in result.history)


def test_no_prior_gives_exact_ml_and_prior_is_stationary(data):
    counts, domain = data
    opts = dict(method="dn", non_evidence=("Smokes", "Cancer"), inference="exact")
    free = learn_compiled([domain], LearnOptions(use_prior=False, cg_min_ll_change=1e-9, **opts),
                          np.random.default_rng(0))
    assert free.weights == pytest.approx(ml_weights(counts), abs=2e-3)
    tight = learn_compiled([domain], LearnOptions(prior_std=0.1, cg_min_ll_change=1e-9, **opts),
                           np.random.default_rng(0))
    # at the optimum of the penalised CLL: train counts - E[counts] = (w - 0) / 0.1^2
    world = ground_templates(*domain)
    wmap = weight_map_of(domain[0])
    lnet = build_networks([world], [wmap], {"Smokes", "Cancer"})[0]
    stats = ExactEngine(lnet).stats(tight.weights)
    assert lnet.train_counts - stats.mean == pytest.approx(tight.weights / 0.01, abs=0.05)
    assert np.linalg.norm(tight.weights) < 0.5 * np.linalg.norm(free.weights)
