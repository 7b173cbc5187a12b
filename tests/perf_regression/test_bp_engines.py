"""The numpy BP engine gives the numba kernels' numbers (it replaces them in cold runs)."""

from __future__ import annotations

import random
import subprocess
import sys

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import bp

RNG = np.random.default_rng(0)


def _network(seed: int, n_vars: int = 14, n_clauses: int = 30, n_blocks: int = 2,
             big_every: int = 5) -> GroundNetwork:
    """A loopy network: clauses of 1..5 literals, weights of both signs, some above the
    kernels' log-domain threshold (12), hard clauses and ``!`` blocks of sizes 1..4."""
    rnd = random.Random(seed)
    blocks, nxt = [], 0
    for b in range(n_blocks):
        size = 1 + (seed + b) % 4
        blocks.append(list(range(nxt, nxt + size)))
        nxt += size
    clauses, weights, hard = [], [], []
    for c in range(n_clauses):
        chosen = rnd.sample(range(n_vars), rnd.randint(1, 5))
        clauses.append([(v + 1) * rnd.choice((1, -1)) for v in chosen])
        is_hard = c % 7 == 3
        hard.append(is_hard)
        if is_hard:
            weights.append(10.0)
        elif c % big_every == 0:
            weights.append(rnd.choice((1, -1)) * rnd.uniform(12.5, 30.0))
        else:
            weights.append(rnd.uniform(-3.0, 3.0))
    return GroundNetwork.from_clauses(n_vars, clauses, weights, hard=hard, blocks=blocks)


def _both(net, **options):
    a = bp.run(net, None, bp.Options(engine="numpy", **options), RNG)
    b = bp.run(net, None, bp.Options(engine="numba", **options), RNG)
    return a, b


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("options", [
    {},
    {"alchemy_beliefs": False},
    {"damping": 0.4, "max_steps": 300},
    {"stop_on_convergence": False, "max_steps": 61},
    {"hard_weight": 3.0, "conv_iterations": 5},
])
def test_numpy_engine_matches_numba(seed, options):
    a, b = _both(_network(seed), **options)
    assert a.n_iter == b.n_iter
    assert a.converged == b.converged
    np.testing.assert_allclose(a.marginals, b.marginals, rtol=0, atol=1e-12)
    assert a.extra["max_belief_change"] == pytest.approx(b.extra["max_belief_change"],
                                                         abs=1e-12)
    assert a.extra["max_message_change"] == pytest.approx(b.extra["max_message_change"],
                                                          abs=1e-9)


def test_engines_agree_with_progress_chunks():
    # progress splits the run into chunks of 1% of max_steps; the odd/even schedule holds
    net = _network(3, n_vars=20, n_clauses=50)
    seen = []
    a = bp.run(net, None, bp.Options(engine="numpy", max_steps=250), RNG,
               progress=lambda done, total: seen.append(done))
    b = bp.run(net, None, bp.Options(engine="numba", max_steps=250), RNG)
    assert seen and seen == sorted(seen) and seen[-1] == a.n_iter
    np.testing.assert_allclose(a.marginals, b.marginals, rtol=0, atol=1e-12)


def test_empty_network_and_blocks_only():
    none = GroundNetwork.from_clauses(3, [], [])
    for net in (none, GroundNetwork.from_clauses(4, [], [], blocks=[[0, 1, 2], [3]])):
        a, b = _both(net)
        np.testing.assert_allclose(a.marginals, b.marginals, rtol=0, atol=1e-12)
    a, _ = _both(GroundNetwork.from_clauses(4, [], [], blocks=[[0, 1, 2], [3]]))
    # an exactly-one block of three free atoms: 1/3 each; a block of one: forced true
    np.testing.assert_allclose(a.marginals[:3].sum(), 1.0, atol=1e-5)
    assert a.marginals[3] > 0.999


def test_unknown_engine_is_refused():
    with pytest.raises(ConfigError, match="engine"):
        bp.run(GroundNetwork.from_clauses(1, [[1]], [1.0]), None, bp.Options(engine="gpu"), RNG)


def test_auto_engine_of_a_fresh_process_never_imports_numba():
    code = ("import sys\n"
            "from hmlv.ground.network import GroundNetwork\n"
            "from hmlv.infer import bp\n"
            "net = GroundNetwork.from_clauses(3, [[1, -2], [2, 3], [-1]], [1.0, 2.0, 0.5])\n"
            "r = bp.run(net, None, bp.Options(), None)\n"
            "print(sorted(m for m in ('numba', 'scipy', 'cv2', 'matplotlib') "
            "if m in sys.modules), round(float(r.marginals.sum()), 6))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out[0] == "[]"


@pytest.mark.parametrize("options", [
    {}, {"stop_on_convergence": False, "max_steps": 57}, {"conv_iterations": 1},
    {"conv_iterations": 40, "max_steps": 30}, {"damping": 0.3, "max_steps": 80}])
def test_fixed_point_shortcut_counts_like_the_kernels(options):
    # unit clauses only: the factor messages are fixed after one update, so the numpy
    # engine stops computing and only counts; iterations and flags must still match
    net = GroundNetwork.from_clauses(5, [[1], [-2], [3], [1], [-5], [4]],
                                     [1.2, -0.7, 14.0, 0.4, 2.5, -13.0])
    a, b = _both(net, **options)
    assert (a.n_iter, a.converged) == (b.n_iter, b.converged)
    assert a.extra == b.extra
    np.testing.assert_allclose(a.marginals, b.marginals, rtol=0, atol=1e-12)
    chunks = bp.run(net, None, bp.Options(engine="numpy", **options), RNG,
                    progress=lambda done, total: None)
    assert (chunks.n_iter, chunks.converged) == (b.n_iter, b.converged)
