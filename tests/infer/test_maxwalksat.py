"""MaxWalkSAT against exact enumeration (its own brute force, below).

The exact MAP cost is the smallest ``unsat_weight`` (soft clauses: weight of
the unsatisfied positive ones plus |w| of the satisfied negative ones) over
the states that keep every hard clause and every block; MaxWalkSAT must reach
it to 1e-9 on random small networks and never return a state breaking a hard
clause when one exists that does not.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import maxwalksat


def enumerate_costs(net: GroundNetwork):
    """(states, soft cost, hard clauses broken, block-valid) of all 2**n states."""
    n = net.n_vars
    states = np.array(list(itertools.product((0, 1), repeat=n)), dtype=np.int8).reshape(-1, n)
    cost = np.zeros(len(states))
    broken = np.zeros(len(states), dtype=np.int64)
    valid = np.ones(len(states), dtype=bool)
    for b in range(net.n_blocks):
        members = net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]
        valid &= states[:, members].sum(axis=1) == 1
    for c in range(net.n_clauses):
        lits = net.clause_lits(c)
        sat = (states[:, lits >> 1] != (lits & 1)).any(axis=1)
        w = net.weight[c]
        bad = ~sat if w >= 0 else sat
        if net.hard[c]:
            broken += bad
        else:
            cost += abs(w) * bad
    return states, cost, broken, valid


def random_network(rng, n, m):
    """Random clauses of 1-3 literals, weights of both signs, hard clauses kept
    satisfiable by a planted state, and up to two blocks."""
    order = rng.permutation(n)
    blocks = []
    if n >= 4:
        k = int(rng.integers(2, 4))
        blocks.append(sorted(order[:k].tolist()))
        if n - k >= 3 and rng.random() < 0.5:
            blocks.append(sorted(order[k:k + 2].tolist()))
    planted = rng.integers(0, 2, n)
    for block in blocks:
        planted[block] = 0
        planted[rng.choice(block)] = 1
    clauses, weights, hard = [], [], []
    for _ in range(m):
        size = int(rng.integers(1, 4))
        chosen = rng.choice(n, size=min(size, n), replace=False)
        clause = [int(v + 1) * (1 if rng.random() < 0.5 else -1) for v in chosen]
        is_hard = rng.random() < 0.2
        if is_hard and not any((planted[abs(x) - 1] == 1) == (x > 0) for x in clause):
            clause[0] = -clause[0]
        clauses.append(clause)
        weights.append(10.0 if is_hard else float(np.round(rng.normal(0, 1.5), 3)))
        hard.append(is_hard)
    return GroundNetwork.from_clauses(n, clauses, weights, hard, blocks)


def _run(net, seed=0, **kw):
    return maxwalksat.run(net, None, maxwalksat.Options(**kw), np.random.default_rng(seed))


def test_reaches_exact_map_on_random_networks():
    rng = np.random.default_rng(2024)
    for i in range(60):
        net = random_network(rng, int(rng.integers(3, 11)), int(rng.integers(2, 25)))
        states, cost, broken, valid = enumerate_costs(net)
        best = cost[valid & (broken == 0)].min()
        result = _run(net, seed=i, max_steps=20_000)
        assert result.hard_violated == 0, i
        assert result.unsat_weight == pytest.approx(best, abs=1e-9), i
        # the reported figures are those of the returned state
        k = int(result.state.astype(np.int64) @ (1 << np.arange(net.n_vars)[::-1]))
        assert valid[k] and broken[k] == 0
        assert cost[k] == pytest.approx(result.unsat_weight, abs=1e-9)


@pytest.mark.parametrize("heuristic", [0, 1, 3])
def test_other_heuristics(heuristic):
    # best (1) and SampleSat (3) reach the exact MAP; the pure random walk (0) only
    # flips atoms of bad clauses and never breaks a hard one, so it may stall above it
    rng = np.random.default_rng(7 + heuristic)
    for i in range(15):
        net = random_network(rng, int(rng.integers(3, 9)), int(rng.integers(2, 16)))
        states, cost, broken, valid = enumerate_costs(net)
        best = cost[valid & (broken == 0)].min()
        result = _run(net, seed=i, max_steps=20_000, heuristic=heuristic)
        assert result.hard_violated == 0
        if heuristic == 0:
            assert result.unsat_weight >= best - 1e-9
        else:
            assert result.unsat_weight == pytest.approx(best, abs=1e-9)


def test_many_hard_clauses_are_all_kept():
    # 200 atoms, ~120 satisfiable hard clauses among 600: a walk started from a random
    # state with every clause in play tends to leave some hard clauses broken; the
    # hard-clauses-first start keeps them all
    for seed in range(3):
        net = random_network(np.random.default_rng(100 + seed), 200, 600)
        assert net.hard.sum() > 80
        result = _run(net, seed=seed, max_steps=100_000)
        assert result.hard_violated == 0


def test_hand_computed_negative_weights_and_blocks():
    # -2 x0 (wants x0 false), 1 (x0 v x1), 0.5 !x2 with block {x2, x3}, 3 (x3 => x1)
    net = GroundNetwork.from_clauses(4, [[1], [1, 2], [-3], [-4, 2]], [-2.0, 1.0, 0.5, 3.0],
                                     blocks=[[2, 3]])
    result = _run(net)
    np.testing.assert_array_equal(result.state, [0, 1, 0, 1])
    assert result.unsat_weight == 0.0 and result.hard_violated == 0
    assert result.converged   # cost 0 reached, so it stopped early
    assert result.n_iter < 1000


def test_hard_clause_beats_heavy_soft_clauses():
    # soft weights pull both x0 and x1 true; the hard clause allows one only
    net = GroundNetwork.from_clauses(2, [[-1, -2], [1], [2]], [10.0, 5.0, 4.0],
                                     hard=[True, False, False])
    for break_hard in (False, True):
        result = _run(net, break_hard=break_hard, max_steps=5000)
        np.testing.assert_array_equal(result.state, [1, 0])
        assert result.hard_violated == 0 and result.unsat_weight == pytest.approx(4.0)
    assert result.extra["hard_weight"] == pytest.approx(19.0)   # 5 + 4 + 10


def test_unsatisfiable_hard_clauses_break_as_few_as_possible():
    # x0 and !x0 both hard: one must break; the soft clause then decides nothing else
    net = GroundNetwork.from_clauses(2, [[1], [-1], [2], [-1, -2]], [10.0, 10.0, 2.0, 1.0],
                                     hard=[True, True, False, False])
    result = _run(net, max_steps=5000)
    assert result.hard_violated == 1
    states, cost, broken, valid = enumerate_costs(net)
    assert result.unsat_weight == pytest.approx(cost[broken == 1].min())
    assert not result.converged


def test_block_of_one_and_tautologies():
    # a one-member block must be true; the tautology and the repeated literal change nothing
    net = GroundNetwork.from_clauses(3, [[-1], [2, -2], [3, 3], [-3, 2]], [4.0, 1.0, 1.5, 0.7],
                                     blocks=[[0]])
    result = _run(net, max_steps=2000)
    np.testing.assert_array_equal(result.state, [1, 1, 1])
    assert result.unsat_weight == pytest.approx(4.0)


def test_target_weight_stops_early():
    rng = np.random.default_rng(3)
    net = random_network(rng, 8, 20)
    result = _run(net, target_weight=1000.0)
    assert result.converged and result.n_iter <= 1


def test_tries_restart_until_success():
    # every state leaves weight 1 unsatisfied, so no try reaches the target 0
    net = GroundNetwork.from_clauses(2, [[1, 2], [-1], [-2]], [1.0, 1.0, 1.0])
    result = _run(net, max_steps=50, tries=3)
    assert result.n_iter == 150 and not result.converged
    assert result.unsat_weight == pytest.approx(1.0)


def test_opposite_units_cancel():
    # x0 (w 1) and !x0 (w 1) together are a constant: any state is optimal at cost 1,
    # Alchemy's clause form merges them away and the walk stops at once
    net = GroundNetwork.from_clauses(2, [[1], [-1], [2]], [1.0, 1.0, 0.5])
    result = _run(net)
    assert result.converged and result.state[1] == 1
    assert result.unsat_weight == pytest.approx(1.0)


def test_determinism_and_progress():
    rng = np.random.default_rng(11)
    net = random_network(rng, 10, 30)
    calls = []
    a = maxwalksat.run(net, None, maxwalksat.Options(max_steps=3000), np.random.default_rng(5),
                       progress=lambda d, t: calls.append((d, t)))
    b = _run(net, seed=5, max_steps=3000)
    np.testing.assert_array_equal(a.state, b.state)
    assert a.n_iter == b.n_iter and a.unsat_weight == b.unsat_weight
    # a walk on the hard clauses, then one on all: up to 2 x 3000 flips, reported to the end
    assert calls and {t for _, t in calls} == {6000} and calls[-1] == (6000, 6000)


def test_bad_options():
    with pytest.raises(ConfigError):
        maxwalksat.Options(heuristic=4)
    with pytest.raises(ConfigError):
        maxwalksat.Options(tries=0)
    with pytest.raises(TypeError):
        maxwalksat.Options(maxSteps=10)
    with pytest.raises(ConfigError):
        maxwalksat.run(GroundNetwork.from_clauses(1, [[1]], [1.0]), None, None, None)


def test_atoms_forced_by_hard_clauses_are_fixed_before_the_walk():
    # x1 hard, x_i => x_{i+1} hard, and a soft pull of 5 towards false on every atom: the
    # hard clauses force all ten atoms true, so even a walk of one flip returns them true
    n = 10
    clauses = [[1]] + [[-i, i + 1] for i in range(1, n)] + [[-i] for i in range(1, n + 1)]
    hard = [True] * n + [False] * n
    weights = [10.0] * n + [5.0] * n
    net = GroundNetwork.from_clauses(n, clauses, weights, hard=hard)
    res = maxwalksat.run(net, None, maxwalksat.Options(max_steps=1), np.random.default_rng(4))
    assert res.extra["fixed_by_hard"] == n
    assert res.state.tolist() == [1] * n
    assert res.hard_violated == 0 and res.unsat_weight == pytest.approx(5.0 * n)
    # contradictory hard clauses fix nothing; the walk breaks as few as it can
    bad = GroundNetwork.from_clauses(2, [[1], [-1], [2]], [10.0, 10.0, 1.0],
                                     hard=[True, True, False])
    res = maxwalksat.run(bad, None, maxwalksat.Options(max_steps=500), np.random.default_rng(4))
    assert res.extra["fixed_by_hard"] == 0
    assert res.hard_violated == 1 and res.unsat_weight == 0.0


def test_noise_is_a_percentage_and_fifty_is_alchemys_walk():
    from oracle import random_network

    net = random_network(6, n_vars=9, n_clauses=20, max_len=3)
    runs = [maxwalksat.run(net, None, maxwalksat.Options(max_steps=3000, **kw),
                           np.random.default_rng(8)) for kw in ({}, {"noise": 50}, {"noise": 0})]
    np.testing.assert_array_equal(runs[0].state, runs[1].state)
    assert runs[0].n_iter == runs[1].n_iter
    # without noise the tabu walk still reaches the optimum of this small network
    from hmlv.infer import exact

    truth = exact.run(net, None, exact.Options(), None)
    assert runs[2].unsat_weight == pytest.approx(truth.unsat_weight, abs=1e-9)
    with pytest.raises(ConfigError, match="noise"):
        maxwalksat.Options(noise=101)
