"""The Alchemy-style sampler of ``-dCG`` / ``-dNewton`` (``sampler="samplesat"``).

Alchemy's MC-SAT inside discriminative learning starts every SampleSAT step
from a random state, so one iteration's samples hardly depend on the last
one's, and it keeps (and extends) the counts of the last accepted weights when
the optimiser backtracks to them.  hmlv's ``samplesat`` sampler does both.
"""

from __future__ import annotations

import numpy as np
import pytest
from learn_data import compiled, state_counts
from test_objectives import _network

from hmlv.learn.expect import ExactEngine, MCSatEngine
from hmlv.learn.learner import learn_compiled
from hmlv.learn.options import LearnOptions

W = np.array([1.5, 1.1, -0.8, -0.3, 0.7, 0.4])


def _samplesat(lnet, n, seed, sweeps=3, accumulate=True):
    return MCSatEngine(lnet, n, np.random.default_rng(seed), n_chains=1, walk_steps=1000,
                       sweeps=sweeps, accumulate=accumulate)


def test_samples_accumulate_at_the_last_accepted_weights():
    lnet, _ = _network(np.random.default_rng(9))
    engine = _samplesat(lnet, 300, 4)
    w0, w1, w2, w3 = W, W + 0.5, W - 0.5, W * 2
    first = engine.stats(w0)
    again = engine.stats(w0)                      # no step taken: the estimate grows
    assert (first.n_samples, again.n_samples) == (300, 600)
    # the first 300 rows are the first call's samples (re-centred on the larger sample's mean)
    assert again.centered[:300] + again.mean == pytest.approx(first.centered + first.mean)
    assert engine.stats(w1).n_samples == 300      # a step: fresh samples
    assert engine.stats(w0).n_samples == 900      # backtrack to w0: its 600 samples + 300
    engine.stats(w2)
    engine.stats(w3)
    assert engine.stats(w0).n_samples == 300      # w0 is no longer one of the last two calls
    plain = _samplesat(lnet, 300, 4, accumulate=False)
    assert [plain.stats(w0).n_samples for _ in range(2)] == [300, 300]


def test_samplesat_moments_are_close_to_exact_and_the_sweeps_reduce_the_jump_bias():
    lnet, _ = _network(np.random.default_rng(9))
    assert lnet.network.n_vars == 12 and lnet.network.n_blocks == 0
    exact = ExactEngine(lnet).stats(W)
    error = {sweeps: np.abs(_samplesat(lnet, 20000, 1, sweeps).stats(W).mean - exact.mean)
             for sweeps in (0, 3)}
    # a WalkSAT solution is not a uniform draw from the kept clauses' solutions (Alchemy's
    # SampleSAT has the same bias); three sweeps of single flips inside the slice shrink it
    assert error[3].max() < 0.08
    assert error[0].max() > 1.5 * error[3].max()


@pytest.mark.parametrize("method", ["cg", "dn"])
def test_samplesat_learning_recovers_true_weights_and_stops_as_alchemy(method):
    domain = compiled(state_counts(300, 1.5, -0.5))       # ML weights 1.516 / -0.495
    options = LearnOptions(method=method, non_evidence=("Smokes", "Cancer"), sampler="samplesat")
    result = learn_compiled([domain], options, np.random.default_rng(7))
    assert result.weights[0] == pytest.approx(1.5, abs=0.1)
    assert result.weights[1] == pytest.approx(-0.5, abs=0.1)
    # fresh samples every iteration: the noise ends the run by Alchemy's upper-bound rule
    assert result.success and result.n_iter < 100
    assert result.message.startswith("upper bound")


def test_samplesat_flag_and_option_check():
    from hmlv.errors import ConfigError
    from hmlv.learn.api import options_from_flags

    assert options_from_flags({"-samplesat": True}).sampler == "samplesat"
    assert options_from_flags({}).sampler == "persistent"
    with pytest.raises(ConfigError, match="did you mean 'samplesat'"):
        LearnOptions(sampler="samplesta")
