"""MC-SAT's numpy engine (small soft networks) against exact enumeration.

Margins come from the runs themselves: R independent runs (own seeds) give R
estimates of each marginal; their mean must lie within 6 standard errors of
the exact value (the standard error estimated from the spread of the R runs,
which accounts for the chains' autocorrelation), with a floor of 0.004.  A
sampler that drops a weight's sign, a negative clause's meaning or the pinning
of a kept clause moves these marginals by 0.05 or more.
"""

from __future__ import annotations

import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest
from test_mcsat import HARD, LOOP, MIXED, NEGATIVE, TREE, brute_force, exact_marginals

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import _mcsat_numpy, mcsat
from hmlv.infer._sat_common import prepare

RUNS = 8
SAMPLES = 4000

# longer clauses, heavier weights, a free atom (5) and two atoms in one clause only
WIDE = GroundNetwork.from_clauses(
    6, [[1, 2, 3], [-1, -2], [-3, 5, -2], [-5], [2, -5, 1], [5, 2], [4]],
    [1.7, 2.2, -0.9, 0.6, 1.4, -1.2, 0.3])



def _smokers(n: int = 7) -> GroundNetwork:
    """Friends-and-smokers without evidence: Smokes(i) => Cancer(i) (1.5) for atoms
    i and n + i, Smokes(i) <=> Smokes(j) (two clauses of 1.1) on a ring with chords."""
    clauses, weights = [], []
    for i in range(n):
        clauses.append([-(i + 1), n + i + 1])
        weights.append(1.5)
    for i, j in sorted({(i, (i + 1) % n) for i in range(n)} | {(0, 3), (2, 5)}):
        clauses += [[-(i + 1), j + 1], [i + 1, -(j + 1)]]
        weights += [1.1, 1.1]
    return GroundNetwork.from_clauses(2 * n, clauses, weights)


SMOKERS = _smokers()


def _numpy_runs(net, seed0=100, **kw):
    return [mcsat.run(net, None, mcsat.Options(max_steps=SAMPLES, engine="numpy", **kw),
                      np.random.default_rng(seed0 + r)) for r in range(RUNS)]


def _assert_close(estimates: np.ndarray, exact: np.ndarray) -> None:
    mean = estimates.mean(axis=0)
    se = estimates.std(axis=0, ddof=1) / np.sqrt(len(estimates))
    margin = np.maximum(6 * se, 0.004)
    assert np.all(np.abs(mean - exact) <= margin), (mean, exact, margin)


@pytest.mark.parametrize("net", [TREE, LOOP, NEGATIVE, WIDE, SMOKERS],
                         ids=["tree", "loop", "negative", "wide", "smokers"])
def test_numpy_engine_matches_exact_enumeration(net):
    runs = _numpy_runs(net)
    assert all(r.extra["engine"] == "numpy" and r.n_iter == SAMPLES for r in runs)
    _assert_close(np.array([r.marginals for r in runs]), exact_marginals(net))


def test_numpy_engine_query_formulas():
    formulas = (((0, True), (1, True)), ((1, False), (4, True)), ((0, True), (99, True)))
    net = replace(WIDE, query_formulas=formulas)
    states, p = brute_force(net)
    expected = np.array([p[(states[:, 0] == 1) & (states[:, 1] == 1)].sum(),
                         p[(states[:, 1] == 0) & (states[:, 4] == 1)].sum(),
                         0.5 * p[states[:, 0] == 1].sum()])   # atom 99: a free coin
    runs = _numpy_runs(net, seed0=7)
    _assert_close(np.array([r.formula_probabilities for r in runs]), expected)
    # a one-literal formula is its atom's marginal (the same numbers, as in Alchemy's output)
    one = mcsat.run(replace(WIDE, query_formulas=(((2, False),), ((3, True),))), None,
                    mcsat.Options(max_steps=500, engine="numpy"), np.random.default_rng(0))
    assert one.formula_probabilities == pytest.approx(
        (1 - one.marginals[2], one.marginals[3]), abs=1e-12)


def test_auto_engine_takes_numpy_only_for_small_soft_networks():
    assert _mcsat_numpy.eligible(prepare(TREE))
    assert not _mcsat_numpy.eligible(prepare(HARD))     # hard clauses
    assert not _mcsat_numpy.eligible(prepare(MIXED))    # blocks
    n = _mcsat_numpy.MAX_LITERALS // 2 + 1                # chain of 2-literal clauses
    big = GroundNetwork.from_clauses(n + 1, [[-(i + 1), i + 2] for i in range(n)], [0.5] * n)
    assert not _mcsat_numpy.eligible(prepare(big))
    run = mcsat.run(TREE, None, mcsat.Options(max_steps=20), np.random.default_rng(0))
    assert run.extra["engine"] == "numpy"
    run = mcsat.run(HARD, None, mcsat.Options(max_steps=20), np.random.default_rng(0))
    assert run.extra["engine"] == "numba"


def test_numpy_engine_refuses_hard_clauses_and_blocks():
    for net in (HARD, MIXED):
        with pytest.raises(ConfigError, match="numpy engine"):
            mcsat.run(net, None, mcsat.Options(max_steps=5, engine="numpy"),
                      np.random.default_rng(0))
    with pytest.raises(ConfigError, match="engine"):
        mcsat.Options(engine="cuda")


def test_numpy_engine_is_deterministic_under_a_seed():
    def once(seed):
        return mcsat.run(WIDE, None, mcsat.Options(max_steps=500, engine="numpy"),
                         np.random.default_rng(seed))
    a, b, c = once(5), once(5), once(6)
    np.testing.assert_array_equal(a.marginals, b.marginals)
    np.testing.assert_array_equal(a.state, b.state)
    assert not np.array_equal(a.marginals, c.marginals)


def test_numpy_engine_counts_exactly_max_steps_and_reports_progress():
    calls = []
    run = mcsat.run(LOOP, None, mcsat.Options(burn_in=7, max_steps=53, engine="numpy"),
                    np.random.default_rng(0), progress=lambda d, t: calls.append((d, t)))
    assert run.n_iter == 53 and run.extra["burn_in"] == 7
    assert run.extra["chains"] == min(_mcsat_numpy.CHAINS, 53)
    assert calls[-1] == (60, 60)
    assert run.state.shape == (LOOP.n_vars,) and set(np.unique(run.state)) <= {0, 1}
    one = mcsat.run(LOOP, None, mcsat.Options(max_steps=1, engine="numpy"),
                    np.random.default_rng(0))
    assert one.n_iter == 1 and one.extra["chains"] == 1


def test_numpy_engine_max_seconds_stops_early():
    run = mcsat.run(LOOP, None, mcsat.Options(max_steps=10**9, max_seconds=0.2,
                                              engine="numpy"), np.random.default_rng(0))
    assert 0 < run.n_iter < 10**9 and not run.converged


def test_numpy_engine_network_without_clauses():
    net = GroundNetwork.from_clauses(3, [], [])
    run = mcsat.run(net, None, mcsat.Options(max_steps=4000, engine="numpy"),
                    np.random.default_rng(1))
    np.testing.assert_allclose(run.marginals, 0.5, atol=0.04)


@pytest.mark.parametrize("method", ["-ms", "-m"])
def test_small_command_imports_neither_numba_nor_tqdm(tmp_path, method):
    """A small -ms or -m run stays off numba, scipy and tqdm (progress bar left on)."""
    (tmp_path / "p.mln").write_text("person = {Ann, Bob, Cy}\nSmokes(person)\n"
                                    "Friends(person, person)\nCancer(person)\n"
                                    "1.5 Smokes(x) => Cancer(x)\n"
                                    "1.1 Friends(x, y) => (Smokes(x) <=> Smokes(y))\n")
    (tmp_path / "e.db").write_text("Smokes(Ann)\nFriends(Ann, Bob)\nFriends(Bob, Cy)\n")
    code = ("import sys\n"
            "from hmlv.cli import main\n"
            "try:\n"
            f"    main(['infer', '-i', 'p.mln', '-e', 'e.db', '-r', 'out.result', '-q',\n"
            f"          'Smokes,Cancer', '{method}'])\n"
            "except SystemExit:\n"
            "    pass\n"
            "print(sorted(m for m in ('numba', 'scipy', 'tqdm', 'matplotlib') "
            "if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == "[]"
    names = [line.split()[0] for line in (tmp_path / "out.result").read_text().splitlines()]
    assert "Smokes(Bob)" in names
