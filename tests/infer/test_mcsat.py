"""MC-SAT against exact enumeration (its own brute force, below) on small networks.

Tolerance: 0.03 absolute per marginal at 10,000 samples (Alchemy's burn-in of
100).  MC-SAT's samples are correlated and SampleSAT is only near-uniform, so
the error is a few times the iid standard error of 0.005; 0.03 leaves room for
that and still catches a sampler that ignores a weight sign, a hard clause or
a block (those move marginals by 0.1 or more on these networks).
"""

from __future__ import annotations

import itertools
from dataclasses import replace

import numpy as np
import pytest

from hmlv.errors import ConfigError, InferenceError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import mcsat

TOL = 0.03
SAMPLES = 10_000


def brute_force(net: GroundNetwork):
    """(states, probability of each state) by enumerating all 2**n states."""
    n = net.n_vars
    states = np.array(list(itertools.product((0, 1), repeat=n)), dtype=np.int8).reshape(-1, n)
    allowed = np.ones(len(states), dtype=bool)
    for b in range(net.n_blocks):
        members = net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]
        allowed &= states[:, members].sum(axis=1) == 1
    score = np.zeros(len(states))
    for c in range(net.n_clauses):
        lits = net.clause_lits(c)
        sat = (states[:, lits >> 1] != (lits & 1)).any(axis=1)
        if net.hard[c]:
            allowed &= sat
        else:
            score += net.weight[c] * sat
    score = np.where(allowed, score, -np.inf)
    p = np.exp(score - score.max())
    return states, p / p.sum()


def exact_marginals(net):
    states, p = brute_force(net)
    return p @ states


def _run(net, seed=1, **kw):
    return mcsat.run(net, None, mcsat.Options(max_steps=SAMPLES, **kw), np.random.default_rng(seed))


# x_i => x_{i+1} chains and stars: a tree factor graph
TREE = GroundNetwork.from_clauses(
    6, [[-1, 2], [-2, 3], [-2, 4], [-4, 5], [1], [-3, 6], [5]],
    [1.2, 0.8, -0.6, 1.5, 0.7, 1.0, -0.9])
# a 4-cycle of equivalences with a frustrated edge and priors
LOOP = GroundNetwork.from_clauses(
    4, [[-1, 2], [1, -2], [-2, 3], [2, -3], [-3, 4], [3, -4], [-4, -1], [1], [3]],
    [0.9, 0.9, 0.7, 0.7, 1.1, 1.1, 0.8, 0.5, -0.4])
# hard clauses: exactly the assignments with x0 v x1 and x1 => x2
HARD = GroundNetwork.from_clauses(
    4, [[1, 2], [-2, 3], [1], [2], [-3, 4], [4]],
    [10.0, 10.0, -1.0, 0.6, 1.3, -0.7], hard=[True, True, False, False, False, False])
# every soft weight negative (a negative clause is good when all its literals are false)
NEGATIVE = GroundNetwork.from_clauses(
    5, [[1, 2], [-2, 3, 4], [-1, -5], [3], [4, 5], [-4]],
    [-1.1, -0.8, -1.5, -0.4, -0.9, -0.6])
# Alchemy's colour example: 1 Wears(x,Red), 0.5 Wears(x,Green), block {Red, Green, Blue}
COLOURS = GroundNetwork.from_clauses(3, [[1], [2]], [1.0, 0.5], blocks=[[0, 1, 2]])
# two blocks linked by clauses, a free atom, hard and negative clauses together
MIXED = GroundNetwork.from_clauses(
    8, [[1, 4], [-2, 5], [3, -6], [7], [-7, 1], [2, 3], [-1, -5]],
    [1.0, -0.8, 1.2, 0.5, 10.0, 0.9, -0.6],
    hard=[False, False, False, False, True, False, False], blocks=[[0, 1, 2], [3, 4, 5]])


@pytest.mark.parametrize("net", [TREE, LOOP, HARD, NEGATIVE, COLOURS],
                         ids=["tree", "loop", "hard", "negative", "colours"])
def test_marginals_match_exact_enumeration(net):
    result = _run(net)
    exact = exact_marginals(net)
    assert result.n_iter == SAMPLES
    assert result.marginals.shape == (net.n_vars,)
    np.testing.assert_allclose(result.marginals, exact, atol=TOL)


def test_mixed_network_and_samplesat_bias():
    """MIXED (blocks, a hard implication into a block member, negative weights).

    Here Alchemy's SampleSAT (annealing at T = 0.8, then WalkSAT repairs) is
    measurably non-uniform: at 200,000 samples MC-SAT is off by about 0.025
    on x0 and x6, whatever ``num_solutions``.  At ``sa_temperature=30`` the
    annealing rarely leaves the solutions and the bias goes (below 0.005 at
    200,000 samples), which shows the rest of the chain is exact.  So: the
    default within 0.05 at 10,000 samples, the cold one within 0.015 at 50,000.
    """
    exact = exact_marginals(MIXED)
    np.testing.assert_allclose(_run(MIXED).marginals, exact, atol=0.05)
    cold = mcsat.run(MIXED, None, mcsat.Options(max_steps=50_000, sa_temperature=30),
                     np.random.default_rng(2))
    np.testing.assert_allclose(cold.marginals, exact, atol=0.015)


def test_colour_block_gives_the_exact_softmax():
    # P(colour) proportional to e^1, e^0.5, e^0: 0.506, 0.307, 0.186 (language spec b.4)
    result = _run(COLOURS, seed=3)
    expected = np.exp([1.0, 0.5, 0.0]) / np.exp([1.0, 0.5, 0.0]).sum()
    np.testing.assert_allclose(result.marginals, expected, atol=TOL)
    # one member true in every sample, so the block's marginals add up to one exactly
    assert result.marginals.sum() == pytest.approx(1.0, abs=1e-12)


def test_hard_clauses_hold_in_every_sample():
    # x0 v x1 and x1 => x2 are hard: the conjunctions that break them never occur,
    # while a soft-only reading of the same weights would give them mass
    forbidden = (((0, False), (1, False)), ((1, True), (2, False)))
    net = replace(HARD, query_formulas=forbidden)
    result = _run(net, seed=5)
    assert result.formula_probabilities == (0.0, 0.0)
    s = result.state
    assert (s[0] or s[1]) and ((not s[1]) or s[2])


def test_free_atom_is_a_fair_coin():
    net = MIXED   # variable 7 is in no clause and no block
    result = _run(net, seed=9)
    assert abs(result.marginals[7] - 0.5) < TOL


def test_unsatisfiable_hard_clauses_raise():
    net = GroundNetwork.from_clauses(2, [[1], [-1], [2]], [10.0, 10.0, 1.0],
                                     hard=[True, True, False])
    with pytest.raises(InferenceError, match="hard clauses cannot be satisfied"):
        mcsat.run(net, None, mcsat.Options(mws_max_steps=2000), np.random.default_rng(0))


def test_hard_clauses_unsatisfiable_through_a_block():
    # block {x0, x1} needs one true, hard clauses forbid both
    net = GroundNetwork.from_clauses(2, [[-1], [-2]], [10.0, 10.0], hard=[True, True],
                                     blocks=[[0, 1]])
    with pytest.raises(InferenceError):
        mcsat.run(net, None, mcsat.Options(mws_max_steps=2000), np.random.default_rng(0))


def test_query_formula_probability():
    net = GroundNetwork.from_clauses(
        3, [[-1, 2], [1], [2, 3]], [1.3, 0.4, -0.7])
    formulas = (((0, True), (1, True)), ((1, True), (2, False)), ((0, True), (99, True)))
    net = replace(net, query_formulas=formulas)
    result = _run(net, seed=11)
    states, p = brute_force(net)
    both = p[(states[:, 0] == 1) & (states[:, 1] == 1)].sum()
    mixed = p[(states[:, 1] == 1) & (states[:, 2] == 0)].sum()
    x0 = p[states[:, 0] == 1].sum()
    # atom 99 is not a network variable: a free atom, true half the time
    np.testing.assert_allclose(result.formula_probabilities, [both, mixed, 0.5 * x0],
                               atol=TOL)


def test_same_seed_same_result_and_seeds_differ():
    a = _run(MIXED, seed=42)
    b = _run(MIXED, seed=42)
    c = _run(MIXED, seed=43)
    np.testing.assert_array_equal(a.marginals, b.marginals)
    np.testing.assert_array_equal(a.state, b.state)
    assert not np.array_equal(a.marginals, c.marginals)


def test_burn_in_and_progress():
    calls = []
    result = mcsat.run(TREE, None, mcsat.Options(burn_in=7, max_steps=50),
                       np.random.default_rng(0), progress=lambda d, t: calls.append((d, t)))
    assert result.n_iter == 50 and result.extra["burn_in"] == 7
    assert calls and calls[-1] == (57, 57)
    assert all(b[0] > a[0] for a, b in itertools.pairwise(calls))


def test_max_seconds_stops_sampling_early():
    result = mcsat.run(LOOP, None, mcsat.Options(max_steps=10**9, max_seconds=0.2),
                       np.random.default_rng(0))
    assert 0 < result.n_iter < 10**9  # stopped by the clock, not by the sample count
    assert not result.converged


def test_bad_options_are_rejected():
    with pytest.raises(ConfigError):
        mcsat.Options(max_steps=0)
    with pytest.raises(ConfigError):
        mcsat.Options(sa_ratio=101)
    with pytest.raises(TypeError):
        mcsat.Options(maxSteps=10)   # a misspelt option fails
    with pytest.raises(ConfigError):
        mcsat.run(TREE, np.array([99]), mcsat.Options(max_steps=1), np.random.default_rng(0))
