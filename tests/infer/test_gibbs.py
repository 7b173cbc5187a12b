"""hmlv.infer.gibbs: marginals against exact enumeration, determinism, blocks, hard clauses."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from oracle import random_network

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import exact, gibbs

# 10 chains x 1000 sweeps: standard error <= 0.005 per marginal on these small,
# fast-mixing networks; 0.04 leaves room for autocorrelation
TOL = 0.04


def _gibbs(net, seed=1, **options):
    return gibbs.run(net, None, gibbs.Options(**options), np.random.default_rng(seed))


def _exact(net, **options):
    return exact.run(net, None, exact.Options(**options), np.random.default_rng(0)).marginals


@pytest.mark.parametrize("seed", range(4))
def test_marginals_match_exact(seed):
    net = random_network(300 + seed, n_vars=7, n_clauses=10, max_len=3, weight_scale=1.5)
    res = _gibbs(net)
    np.testing.assert_allclose(res.marginals, _exact(net), atol=TOL)
    assert res.n_iter == 1000


def test_blocks_sampled_as_one_variable():
    net = random_network(11, n_vars=8, n_clauses=10, max_len=3, n_blocks=2, block_size=3)
    res = _gibbs(net)
    np.testing.assert_allclose(res.marginals, _exact(net), atol=TOL)
    # every counted sample had exactly one true member per block
    for b in range(net.n_blocks):
        members = net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]
        assert res.marginals[members].sum() == pytest.approx(1.0, abs=1e-12)


def test_hard_clauses_hold_and_match_exact():
    # a chain of hard implications with soft evidence at both ends
    clauses = [[-1, 2], [-2, 3], [-3, 4], [1], [-4], [2, 3]]
    weights = [10.0, 10.0, 10.0, 1.0, 0.5, -0.7]
    net = GroundNetwork.from_clauses(4, clauses, weights, hard=[True, True, True] + [False] * 3)
    res = _gibbs(net)
    np.testing.assert_allclose(res.marginals, _exact(net), atol=TOL)
    assert res.extra["hard_weight"] == pytest.approx(1.0 + 0.5 + 0.7 + 10.0)
    assert res.extra["init_hard_broken"] == (0,) * 10


@pytest.mark.parametrize("init", gibbs.INITS)
def test_start_repairs_hard_clauses_with_blocks(init):
    # the hard clauses force block member v1 true and v3; random starts rarely have both
    clauses = [[2], [-3, 4], [4]]
    net = GroundNetwork.from_clauses(5, clauses, [10.0, 0.3, 10.0], hard=[True, False, True],
                                     blocks=[[0, 1, 2, 4]])
    res = _gibbs(net, num_chains=3, max_steps=50, burn_max_steps=0, init=init,
                 init_max_flips=1000)
    assert res.extra["init_hard_broken"] == (0, 0, 0)
    assert res.marginals[1] == pytest.approx(1.0, abs=1e-3)
    assert res.marginals[3] == pytest.approx(1.0, abs=1e-3)


@pytest.mark.parametrize("init", gibbs.INITS)
def test_both_starts_match_exact(init):
    net = random_network(12, n_vars=8, n_clauses=10, max_len=3, p_hard=0.2, n_blocks=1)
    res = _gibbs(net, init=init, init_max_flips=10_000)
    np.testing.assert_allclose(res.marginals, _exact(net), atol=TOL)


def test_query_formula_is_a_joint_estimate():
    # A and B strongly tied: P(A ^ B) is far from P(A) P(B)
    net = GroundNetwork.from_clauses(2, [[-1, 2], [1, -2]], [3.0, 3.0])
    net = replace(net, query_formulas=(((0, True), (1, True)),))
    res = _gibbs(net)
    truth = exact.run(net, None, exact.Options(), np.random.default_rng(0))
    assert res.formula_probabilities[0] == pytest.approx(truth.formula_probabilities[0], abs=TOL)
    assert abs(res.formula_probabilities[0] - res.marginals[0] * res.marginals[1]) > 0.15


def test_same_seed_same_result_and_other_seed_differs():
    net = random_network(21, n_vars=6, n_clauses=8, n_blocks=1)
    a, b = _gibbs(net, seed=5, max_steps=200), _gibbs(net, seed=5, max_steps=200)
    c = _gibbs(net, seed=6, max_steps=200)
    np.testing.assert_array_equal(a.marginals, b.marginals)
    assert not np.array_equal(a.marginals, c.marginals)


def test_lengths_round_up_like_alchemy():
    # Alchemy tests its stopping rule every samplesPerTest (100) sweeps
    net = random_network(2)
    res = gibbs.run(net, None, gibbs.Options(num_chains=1, max_steps=150, burn_max_steps=10),
                    np.random.default_rng(0))
    assert res.n_iter == 200
    # every marginal is a count out of 200 samples
    np.testing.assert_allclose(res.marginals * 200, np.round(res.marginals * 200), atol=1e-9)


def test_progress_and_bad_options():
    calls = []
    net = random_network(2)
    gibbs.run(net, None, gibbs.Options(num_chains=2, max_steps=100, burn_max_steps=10,
                                       samples_per_test=10),
              np.random.default_rng(0), progress=lambda d, t: calls.append((d, t)))
    assert calls[-1] == (220, 220)
    with pytest.raises(ConfigError, match="num_chains"):
        _gibbs(net, num_chains=0)
    with pytest.raises(ConfigError, match="did you mean 'walksat'"):
        _gibbs(net, init="walksta")


def test_tautology_and_repeated_variable_clauses():
    # v0 v !v0 is always satisfied and must not bias v0; v1 v !v1 v v2 likewise
    net = GroundNetwork.from_clauses(3, [[1, -1], [2, -2, 3], [1], [-3]], [2.5, 1.7, 0.4, 0.8],
                                     blocks=None)
    res = _gibbs(net)
    np.testing.assert_allclose(res.marginals, _exact(net), atol=TOL)
