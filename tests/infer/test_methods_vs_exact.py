"""Every registered inference method against exact enumeration on small networks.

Tolerances (absolute, per marginal):

* BP on trees (and on a block factor with trees hanging off it): 1e-6 against
  exact enumeration, reading hard clauses as weight 10 like BP does (U3).
* BP on loopy graphs: 0.1 (loopy BP is an approximation; the weights are
  kept moderate, |w| <= 1).
* Sampling methods (Gibbs, MC-SAT) at their default sample counts (Gibbs 10
  chains x 1000 sweeps, MC-SAT 1000 samples): 0.06.
* MAP methods (MaxWalkSAT): the state's cost equals the exact MAP cost
  (1e-9), with no hard clause broken.
"""

from __future__ import annotations

import importlib
import random

import numpy as np
import pytest
from oracle import random_network, random_tree

from hmlv.ground.network import GroundNetwork
from hmlv.infer import METHODS, exact

SAMPLING_TOL = 0.06
LOOPY_BP_TOL = 0.1
MARGINAL_METHODS = ("bp", "gibbs", "mcsat")
MAP_METHODS = ("maxwalksat", "toulbar2")


def _module(name):
    try:
        return importlib.import_module(METHODS[name])
    except ModuleNotFoundError as err:
        pytest.skip(f"inference method {name!r} is not available yet ({err})")


def _options(name, module):
    if name == "bp":
        return module.Options(alchemy_beliefs=False)
    if name == "maxwalksat":
        return module.Options(max_steps=100_000)
    return module.Options()


def _run(name, net, seed=7):
    module = _module(name)
    return module.run(net, None, _options(name, module), np.random.default_rng(seed))


def _grid(seed, side=3):
    """A side x side grid of pairwise clauses (loopy) with unit clauses."""
    rnd = random.Random(seed)
    n = side * side
    clauses, weights = [], []
    for r in range(side):
        for c in range(side):
            v = r * side + c + 1
            for u in ((v + 1) if c + 1 < side else None, (v + side) if r + 1 < side else None):
                if u is not None:
                    clauses.append([v * rnd.choice((1, -1)), u * rnd.choice((1, -1))])
                    weights.append(round(rnd.uniform(-1, 1), 3))
            if rnd.random() < 0.4:
                clauses.append([v * rnd.choice((1, -1))])
                weights.append(round(rnd.uniform(-1, 1), 3))
    return GroundNetwork.from_clauses(n, clauses, weights)


def _negative_tree(seed):
    net = random_tree(seed)
    return GroundNetwork.from_clauses(
        net.n_vars, [[(int(lit) // 2 + 1) * (-1 if lit & 1 else 1) for lit in net.clause_lits(c)]
                     for c in range(net.n_clauses)],
        [-abs(float(w)) - 0.2 for w in net.weight])


def _block_tree(seed):
    rnd = random.Random(seed)
    clauses = [[1], [2], [-3], [4, 5], [-5, 6], [-6, 7]]
    weights = [round(rnd.uniform(-2, 2), 3) for _ in clauses]
    return GroundNetwork.from_clauses(7, clauses, weights, blocks=[[0, 1, 2, 3]])


def _units(seed):
    rnd = random.Random(seed)
    n = 6
    clauses = [[(v + 1) * rnd.choice((1, -1))] for v in range(n) for _ in range(rnd.randint(1, 2))]
    weights = [round(rnd.uniform(-3, 3), 3) for _ in clauses]
    return GroundNetwork.from_clauses(n, clauses, weights)


def _hard_chain(seed):
    rnd = random.Random(seed)
    clauses = [[-1, 2], [-2, 3], [-3, 4], [1], [-4], [2, 3], [-1, 5]]
    weights = [10.0, 10.0, 10.0] + [round(rnd.uniform(-1.5, 1.5), 3) for _ in range(4)]
    return GroundNetwork.from_clauses(5, clauses, weights, hard=[True] * 3 + [False] * 4)


# family -> (builder, is_tree)
FAMILIES = {
    "tree": (lambda s: random_tree(s), True),
    "negative-weights": (_negative_tree, True),
    "unit-clauses": (_units, True),
    "hard-tree": (lambda s: random_tree(s, hard_every=3), True),
    "hard-chain": (_hard_chain, False),
    "block-tree": (_block_tree, True),
    "loopy-grid": (_grid, False),
    "loopy-random": (lambda s: random_network(s, n_vars=7, n_clauses=9, max_len=3,
                                              weight_scale=1.0), False),
    "blocks-loopy": (lambda s: random_network(s, n_vars=8, n_clauses=8, max_len=3, n_blocks=2,
                                              weight_scale=1.0), False),
}


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("method", MARGINAL_METHODS)
@pytest.mark.parametrize("seed", range(2))
def test_marginals_against_exact(method, family, seed):
    build, is_tree = FAMILIES[family]
    net = build(40 + seed)
    has_hard = bool(net.hard.any())
    if method == "bp":
        # BP reads hard clauses as weight 10 (U3); compare with that reading
        truth = exact.run(net, None, exact.Options(hard_as_weight=10.0 if has_hard else None),
                          None).marginals
        tol = 1e-6 if is_tree else LOOPY_BP_TOL
    else:
        truth = exact.run(net, None, exact.Options(), None).marginals
        tol = SAMPLING_TOL
    res = _run(method, net)
    assert res.marginals.shape == (net.n_vars,)
    np.testing.assert_allclose(res.marginals, truth, atol=tol)


@pytest.mark.parametrize("family", sorted(FAMILIES))
@pytest.mark.parametrize("method", MAP_METHODS)
def test_map_reaches_exact_map_weight(method, family):
    net = FAMILIES[family][0](40)
    truth = exact.run(net, None, exact.Options(), None)
    res = _run(method, net)
    cost, broken = exact.score_state(net, res.state)
    assert broken == 0
    assert cost == pytest.approx(truth.unsat_weight, abs=1e-9)
    assert res.unsat_weight == pytest.approx(cost, abs=1e-9)


def test_exact_map_state_is_a_most_probable_state():
    # the exact MAP cost is the smallest over all states respecting hard clauses and blocks
    net = random_network(9, n_vars=8, n_clauses=12, p_hard=0.2, n_blocks=1)
    truth = exact.run(net, None, exact.Options(), None)
    best = np.inf
    for code in range(2 ** net.n_vars):
        state = np.array([(code >> v) & 1 for v in range(net.n_vars)], dtype=np.int8)
        members = net.block_vars[net.block_ptr[0]:net.block_ptr[1]]
        if state[members].sum() != 1:
            continue
        cost, broken = exact.score_state(net, state)
        if broken == 0:
            best = min(best, cost)
    assert truth.unsat_weight == pytest.approx(best)


@pytest.mark.parametrize("method", MARGINAL_METHODS + MAP_METHODS)
def test_same_seed_same_result(method):
    net = random_network(3, n_vars=7, n_clauses=10, p_hard=0.2, n_blocks=1)
    a, b = _run(method, net, seed=11), _run(method, net, seed=11)
    if a.marginals is not None:
        np.testing.assert_array_equal(a.marginals, b.marginals)
    if a.state is not None:
        np.testing.assert_array_equal(a.state, b.state)
    assert a.n_iter == b.n_iter
