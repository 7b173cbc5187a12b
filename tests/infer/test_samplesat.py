"""SampleSAT: only solutions, near-uniform over them, blocks and clause masks respected.

Uniformity tolerance: on a 6-variable formula with 15 solutions, 6,000 draws
must give a chi-square statistic against the uniform distribution below
3 x (degrees of freedom) = 42 and a total-variation distance below 0.06.
Alchemy's default SampleSAT measures about chi2 = 25, TV = 0.027 there (it
is near-uniform, not exactly uniform), while the first solution plain
WalkSAT finds (``num_solutions=1``) gives chi2 ~ 1,100, TV ~ 0.16; the test
checks both.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import samplesat

FORMULA = [[1, 2, 3], [-1, 4], [-2, -5], [5, 6], [-3, -6, 4]]
DRAWS = 6000


def all_states(n):
    return np.array(list(itertools.product((0, 1), repeat=n)), dtype=np.int8).reshape(-1, n)


def good_mask(net, states, clauses=None):
    """States keeping every clause good (positive weight: satisfied; negative: all false)."""
    ok = np.ones(len(states), dtype=bool)
    for c in range(net.n_clauses) if clauses is None else clauses:
        lits = net.clause_lits(c)
        sat = (states[:, lits >> 1] != (lits & 1)).any(axis=1)
        ok &= sat if net.weight[c] >= 0 else ~sat
    for b in range(net.n_blocks):
        members = net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]
        ok &= states[:, members].sum(axis=1) == 1
    return ok


def frequencies(draws, solutions):
    keys = draws.astype(np.int64) @ (1 << np.arange(draws.shape[1]))
    sol_keys = solutions.astype(np.int64) @ (1 << np.arange(solutions.shape[1]))
    return np.array([(keys == k).sum() for k in sol_keys])


def chi2_and_tv(counts, total):
    expected = total / len(counts)
    chi2 = float(((counts - expected) ** 2 / expected).sum())
    tv = 0.5 * float(np.abs(counts / total - 1 / len(counts)).sum())
    return chi2, tv


def test_draws_are_solutions_and_near_uniform():
    net = GroundNetwork.from_clauses(6, FORMULA, [1.0] * len(FORMULA))
    states = all_states(6)
    solutions = states[good_mask(net, states)]
    assert len(solutions) == 15
    draws, failed = samplesat.sample(net, None, np.random.default_rng(0), n_samples=DRAWS)
    assert failed == 0
    counts = frequencies(draws, solutions)
    assert counts.sum() == DRAWS   # nothing but solutions
    chi2, tv = chi2_and_tv(counts, DRAWS)
    assert chi2 < 3 * (len(solutions) - 1)
    assert tv < 0.06


def test_annealing_off_solutions_too():
    # late_sa off: sa_ratio percent of the moves anneal everywhere; still only solutions
    net = GroundNetwork.from_clauses(6, FORMULA, [1.0] * len(FORMULA))
    states = all_states(6)
    solutions = states[good_mask(net, states)]
    opts = samplesat.Options(late_sa=False, sa_ratio=50)
    draws, failed = samplesat.sample(net, opts, np.random.default_rng(4), n_samples=3000)
    counts = frequencies(draws, solutions)
    assert failed == 0 and counts.sum() == 3000
    assert chi2_and_tv(counts, 3000)[1] < 0.06


def test_walksat_alone_is_not_uniform():
    # the annealing steps at a solution are what make SampleSAT near-uniform
    net = GroundNetwork.from_clauses(6, FORMULA, [1.0] * len(FORMULA))
    states = all_states(6)
    solutions = states[good_mask(net, states)]
    draws, _ = samplesat.sample(net, samplesat.Options(num_solutions=1),
                                np.random.default_rng(0), n_samples=DRAWS)
    chi2, tv = chi2_and_tv(frequencies(draws, solutions), DRAWS)
    assert chi2 > 10 * (len(solutions) - 1) and tv > 0.1


def test_negative_clauses_blocks_and_units():
    # negative clause (x0 v x1) must be all false; block {x2, x3, x4}; x5 forced by a unit
    net = GroundNetwork.from_clauses(
        7, [[1, 2], [3, 6], [-6], [4, 7], [-1, 5]], [-0.5, 1.0, 2.0, 1.0, 1.0],
        blocks=[[2, 3, 4]])
    states = all_states(7)
    solutions = states[good_mask(net, states)]
    draws, failed = samplesat.sample(net, None, np.random.default_rng(1), n_samples=3000)
    assert failed == 0
    counts = frequencies(draws, solutions)
    assert counts.sum() == 3000
    assert (counts > 0).all()   # every solution is reached
    assert (draws[:, [0, 1, 5]] == 0).all()
    assert (draws[:, 2:5].sum(axis=1) == 1).all()
    chi2, tv = chi2_and_tv(counts, 3000)
    assert tv < 0.08


def test_clause_mask_selects_the_constraints():
    net = GroundNetwork.from_clauses(3, [[1], [-1, 2], [-2, -3]], [1.0, 1.0, 1.0])
    mask = np.array([True, True, False])
    draws, _ = samplesat.sample(net, None, np.random.default_rng(2), n_samples=2000,
                                clause_mask=mask)
    # solutions of the first two clauses: x0 = x1 = 1, x2 free
    assert (draws[:, :2] == 1).all()
    assert 0.42 < draws[:, 2].mean() < 0.58
    full, _ = samplesat.sample(net, None, np.random.default_rng(2), n_samples=200)
    assert (full == [1, 1, 0]).all()


def test_tautologies_and_repeated_literals():
    # x0 v !x0 constrains nothing; x1 v x1 is the unit x1
    net = GroundNetwork.from_clauses(2, [[1, -1], [2, 2]], [1.0, 1.0])
    draws, _ = samplesat.sample(net, None, np.random.default_rng(3), n_samples=2000)
    assert (draws[:, 1] == 1).all()
    assert 0.42 < draws[:, 0].mean() < 0.58
    mask_draws, _ = samplesat.sample(net, None, np.random.default_rng(3), n_samples=10,
                                     clause_mask=np.array([True, False]))
    assert mask_draws.shape == (10, 2)


def test_run_interface_and_determinism():
    net = GroundNetwork.from_clauses(6, FORMULA, [1.0] * len(FORMULA))
    opts = samplesat.Options(n_samples=500)
    a = samplesat.run(net, None, opts, np.random.default_rng(5))
    b = samplesat.run(net, None, opts, np.random.default_rng(5))
    np.testing.assert_array_equal(a.marginals, b.marginals)
    np.testing.assert_array_equal(a.state, b.state)
    assert a.method == "samplesat" and a.n_iter == 500 and a.converged
    states = all_states(6)
    solutions = states[good_mask(net, states)]
    np.testing.assert_allclose(a.marginals, solutions.mean(axis=0), atol=0.08)


def test_unsatisfiable_set_reports_failure():
    net = GroundNetwork.from_clauses(2, [[1, 2], [-1, 2], [1, -2], [-1, -2]], [1.0] * 4)
    draws, failed = samplesat.sample(net, samplesat.Options(max_steps=300),
                                     np.random.default_rng(0), n_samples=3)
    assert failed == 3 and draws.shape == (3, 2)


def test_bad_options():
    with pytest.raises(ConfigError):
        samplesat.Options(num_solutions=0)
    with pytest.raises(ConfigError):
        samplesat.Options(sa_temperature=0)
    with pytest.raises(TypeError):
        samplesat.Options(saRatio=3)
