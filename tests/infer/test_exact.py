"""hmlv.infer.exact against the independent brute-force oracle and hand-computed values."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from oracle import brute_force, random_network

from hmlv.errors import InferenceError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import exact, get_method

RNG = np.random.default_rng(0)

CONFIGS = [
    dict(n_vars=5, n_clauses=6, max_len=3),
    dict(n_vars=7, n_clauses=10, max_len=4, p_hard=0.2),
    dict(n_vars=8, n_clauses=9, max_len=4, n_blocks=2, block_size=3),
    dict(n_vars=9, n_clauses=12, max_len=4, p_hard=0.15, n_blocks=1, block_size=4),
    dict(n_vars=10, n_clauses=6, max_len=2, weight_scale=4.0),
    dict(n_vars=6, n_clauses=7, max_len=3, n_blocks=2, block_size=1),
]


def _run(net, **options):
    return exact.run(net, None, exact.Options(**options), RNG)


@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: "-".join(f"{k}{v}" for k, v in c.items()))
@pytest.mark.parametrize("seed", range(8))
def test_agrees_with_brute_force(config, seed):
    net = random_network(1000 * seed + len(config), **config)
    truth = brute_force(net)
    if truth is None:
        with pytest.raises(InferenceError, match="cannot all be satisfied"):
            _run(net)
        return
    res = _run(net)
    np.testing.assert_allclose(res.marginals, truth["marginals"], atol=1e-10)
    assert res.extra["log_z"] == pytest.approx(truth["log_z"], abs=1e-9)
    assert tuple(int(x) for x in res.state) in truth["map_states"]
    assert res.unsat_weight == pytest.approx(truth["min_cost"], abs=1e-9)
    assert res.hard_violated == 0


@pytest.mark.parametrize("seed", range(6))
def test_hard_as_weight_agrees_with_brute_force(seed):
    net = random_network(77 + seed, n_vars=7, n_clauses=9, p_hard=0.3, n_blocks=1)
    truth = brute_force(net, hard_as_weight=10.0)
    res = _run(net, hard_as_weight=10.0)
    np.testing.assert_allclose(res.marginals, truth["marginals"], atol=1e-10)
    assert res.extra["log_z"] == pytest.approx(truth["log_z"], abs=1e-9)


def test_hand_computed_network():
    # x1 v x2 (1), !x1 v x3 (-0.5), x2 hard: x2 is true; states over (x1, x3) weigh
    # e^.5, e^.5 (x1=0), e^1 (x1=1,x3=0), e^.5 (x1=1,x3=1)
    net = GroundNetwork.from_clauses(3, [[1, 2], [-1, 3], [2]], [1.0, -0.5, 10.0],
                                     hard=[False, False, True])
    res = _run(net)
    z = 3 * math.exp(0.5) + math.e
    assert res.extra["log_z"] == pytest.approx(math.log(z))
    assert res.marginals[0] == pytest.approx((math.e + math.exp(0.5)) / z)
    assert res.marginals[1] == pytest.approx(1.0)
    assert res.marginals[2] == pytest.approx(2 * math.exp(0.5) / z)
    assert res.state.tolist() == [1, 1, 0]
    assert res.unsat_weight == pytest.approx(0.0)


def test_block_marginals_are_softmax():
    # a block of three colours with unit weights 1, 0.5, 0 (exactly one true)
    net = GroundNetwork.from_clauses(3, [[1], [2]], [1.0, 0.5], blocks=[[0, 1, 2]])
    res = _run(net)
    e = np.exp([1.0, 0.5, 0.0])
    np.testing.assert_allclose(res.marginals, e / e.sum())
    assert res.state.tolist() == [1, 0, 0]


def test_free_variables_and_components():
    # v0 alone in no clause; {v1, v2} and {v3} are separate components
    net = GroundNetwork.from_clauses(4, [[2, 3], [4]], [1.0, -2.0])
    res = _run(net)
    assert res.marginals[0] == 0.5
    assert res.marginals[3] == pytest.approx(1 / (1 + math.e ** 2))
    assert res.marginals[1] == pytest.approx(2 * math.e / (3 * math.e + 1))
    assert res.extra["n_components"] == 2
    assert res.extra["log_z"] == pytest.approx(
        math.log(2) + math.log(3 * math.e + 1) + math.log(1 + math.exp(-2)))


def test_formula_probabilities_agree_with_brute_force():
    net = random_network(5, n_vars=6, n_clauses=8, n_blocks=1, block_size=2)
    net = replace(net, query_formulas=(((0, True), (3, False)), ((2, True), (4, True), (5, False)),
                                       ((1, True), (1, False))))
    truth = brute_force(net)
    res = _run(net)
    expected = [truth["prob"]([(0, 1), (3, 0)]), truth["prob"]([(2, 1), (4, 1), (5, 0)]), 0.0]
    np.testing.assert_allclose(res.formula_probabilities, expected, atol=1e-10)


def test_too_many_variables_says_how_many():
    n = 12
    clauses = [[i + 1, i + 2] for i in range(n - 1)]
    net = GroundNetwork.from_clauses(n, clauses, [0.5] * (n - 1))
    with pytest.raises(InferenceError, match="12 free variables"):
        _run(net, max_vars=10)
    assert _run(net, max_vars=12).marginals.shape == (n,)


def test_unsatisfiable_hard_clauses():
    net = GroundNetwork.from_clauses(1, [[1], [-1]], [10.0, 10.0], hard=[True, True])
    with pytest.raises(InferenceError, match="cannot all be satisfied"):
        _run(net)


def test_score_state_convention():
    # positive clause unsatisfied costs w; negative clause satisfied costs |w|; hard excluded
    net = GroundNetwork.from_clauses(2, [[1, 2], [-1], [2], [1]], [1.5, -0.5, 10.0, -2.0],
                                     hard=[False, False, True, False])
    assert exact.score_state(net, np.array([0, 0])) == (pytest.approx(2.0), 1)
    assert exact.score_state(net, np.array([1, 1])) == (pytest.approx(2.0), 0)
    assert exact.score_state(net, np.array([0, 1])) == (pytest.approx(0.5), 0)


def test_registry_loads_exact():
    assert get_method("exact") is exact


def test_tautologies_and_repeated_variables_agree_with_brute_force():
    net = GroundNetwork.from_clauses(3, [[1, -1], [2, -2, 3], [1, 3, 1], [-3]],
                                     [2.5, 1.7, -0.9, 0.8], hard=[False, True, False, False])
    truth = brute_force(net)
    res = _run(net)
    np.testing.assert_allclose(res.marginals, truth["marginals"], atol=1e-12)
    assert res.extra["log_z"] == pytest.approx(truth["log_z"], abs=1e-12)
