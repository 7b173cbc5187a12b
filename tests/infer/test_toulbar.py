"""Exact MAP by toulbar2 (``hmlv.infer.toulbar``) against exact enumeration.

Random networks mix clauses of one to six literals, both weight signs, hard clauses
and ``!`` blocks of two to five members, so every kind of cost table
(unary, binary, ternary, n-ary; summed over a shared scope; forbidden tuples) is
exercised; the state toulbar2 returns must have the exact MAP cost and break nothing.
"""

from __future__ import annotations

import random

import numpy as np
import pytest
from oracle import random_network

from hmlv.ground.network import GroundNetwork
from hmlv.infer import exact, toulbar
from hmlv.infer._cost_network import cost_network, state_cost
from hmlv.infer._toulbar_solvers import binary_path, have_module


def _mixed(seed: int) -> GroundNetwork:
    rnd = random.Random(seed)
    n = 11
    blocks = [[0, 1], [2, 3, 4, 5, 6]] if seed % 2 else [[0, 1, 2]]
    clauses, weights, hard = [], [], []
    for _ in range(16):
        size = rnd.randint(1, 6)
        chosen = rnd.sample(range(n), size)
        clauses.append([(v + 1) * rnd.choice((1, -1)) for v in chosen])
        is_hard = rnd.random() < 0.12
        weights.append(10.0 if is_hard else round(rnd.uniform(-2, 2), 2))
        hard.append(is_hard)
    # the two clauses of a <=> over the same atoms, written in opposite orders
    clauses += [[-8, 9], [9, -8], [8, -9]]
    weights += [0.55, 0.3, 0.55]
    hard += [False, False, False]
    return GroundNetwork.from_clauses(n, clauses, weights, hard=hard, blocks=blocks)


def _feasible(net) -> bool:
    return exact.run(net, None, exact.Options(), None).hard_violated == 0


SOLVERS = [pytest.param("pytoulbar2", marks=pytest.mark.skipif(
               not have_module(), reason="pytoulbar2 is not installed (pip install pytoulbar2)")),
           pytest.param("toulbar2", marks=pytest.mark.skipif(
               binary_path() is None, reason="the toulbar2 program is not installed"))]


@pytest.mark.parametrize("solver", SOLVERS)
@pytest.mark.parametrize("seed", range(8))
def test_state_has_the_exact_map_cost(solver, seed):
    net = _mixed(seed)
    if not _feasible(net):
        pytest.skip("hard clauses of this draw cannot all hold")
    truth = exact.run(net, None, exact.Options(), None)
    res = toulbar.run(net, None, toulbar.Options(solver=solver), np.random.default_rng(seed))
    cost, broken = exact.score_state(net, res.state)
    assert broken == 0
    members = [net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]] for b in range(net.n_blocks)]
    assert all(res.state[m].sum() == 1 for m in members)
    assert cost == pytest.approx(truth.unsat_weight, abs=1e-9)
    assert res.unsat_weight == pytest.approx(cost, abs=1e-12)
    assert res.converged and res.extra["optimal"] and res.extra["gap"] == 0.0
    assert res.extra["solver"] == solver
    assert res.extra["lower_bound"] == pytest.approx(truth.unsat_weight, abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_integer_costs_are_the_weights_scaled(seed):
    # every soft state's integer cost is its unsatisfied weight times the scale; a state
    # breaking a hard clause or a block costs at least top
    net = random_network(seed, n_vars=7, n_clauses=12, max_len=5, p_hard=0.15, n_blocks=1)
    cn = cost_network(net)
    assert cn.scale == 1000.0 and cn.rounding_bound == 0.0   # weights have 3 decimals
    rng = np.random.default_rng(seed)
    for _ in range(40):
        state = rng.integers(0, 2, net.n_vars).astype(np.int8)
        unsat, broken = exact.score_state(net, state)
        members = net.block_vars[net.block_ptr[0]:net.block_ptr[1]] if net.n_blocks else []
        block_ok = not net.n_blocks or state[members].sum() == 1
        got = state_cost(cn, state)
        if broken or not block_ok:
            assert got >= cn.top
        else:
            assert got == round(unsat * cn.scale)


def test_scale_is_the_fewest_decimals_and_rounding_is_bounded():
    net = GroundNetwork.from_clauses(2, [[1, 2], [-1], [2]], [1.5, 0.25, 2.0])
    assert cost_network(net).scale == 100.0
    net = GroundNetwork.from_clauses(2, [[1, 2], [-1]], [1.5, 1.0])
    assert cost_network(net).scale == 10.0
    # a weight no decimal writes: the bound covers the rounding of each factor
    third = GroundNetwork.from_clauses(3, [[1, 2], [-2, 3], [3]], [1 / 3, 2 / 7, np.pi])
    cn = cost_network(third)
    assert 0 < cn.rounding_bound <= 3 * 0.5 / cn.scale
    res = toulbar.run(third, None, toulbar.Options(solver="auto"), np.random.default_rng(1))
    truth = exact.run(third, None, exact.Options(), None)
    if res.extra["solver"] != "maxwalksat":
        assert res.unsat_weight == pytest.approx(truth.unsat_weight, abs=1e-9)


def test_scopes_are_sorted_and_shared_scopes_summed():
    # "a v !b" and "!b v a" and "!a v b": one binary table over (a, b) = (0, 1)
    net = GroundNetwork.from_clauses(2, [[1, -2], [-2, 1], [-1, 2]], [1.0, 0.5, 2.0])
    cn = cost_network(net)
    scopes, costs = cn.tables[2]
    assert scopes.tolist() == [[0, 1]]
    # (a, b) = 00, 01, 10, 11: a v !b fails at 01 (cost 1.5), !a v b fails at 10 (cost 2)
    assert costs.tolist() == [[0, 15, 20, 0]]


def test_unsatisfiable_hard_clauses_fall_back_to_maxwalksat():
    net = GroundNetwork.from_clauses(2, [[1], [-1], [2]], [10.0, 10.0, 1.0],
                                     hard=[True, True, False])
    res = toulbar.run(net, None, toulbar.Options(mws_max_steps=2000),
                      np.random.default_rng(3))
    assert res.extra["solver"] == "maxwalksat"
    assert not res.converged
    assert res.hard_violated == 1 and res.unsat_weight == 0.0
    assert "MaxWalkSAT used instead" in res.message


def test_maxwalksat_solver_choice_is_honoured():
    net = random_network(4, n_vars=6, n_clauses=9)
    res = toulbar.run(net, None, toulbar.Options(solver="maxwalksat", mws_max_steps=5000),
                      np.random.default_rng(2))
    truth = exact.run(net, None, exact.Options(), None)
    assert res.extra["solver"] == "maxwalksat" and not res.extra["optimal"]
    assert res.unsat_weight == pytest.approx(truth.unsat_weight, abs=1e-9)


def test_bad_options_are_config_errors():
    from hmlv.errors import ConfigError

    with pytest.raises(ConfigError, match="max_seconds"):
        toulbar.Options(max_seconds=0)
    with pytest.raises(ConfigError, match="solver"):
        toulbar.Options(solver="cplex")
