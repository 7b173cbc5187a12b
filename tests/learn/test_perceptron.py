"""Voted perceptron follows MAP counts: what it converges to, and why.

The update is ``w += lr * (train counts - MAP counts) / train counts`` (per
weight), minus the prior's pull; the answer is the average of the iterates.

* When the training world is itself the MAP state of some weights (every person
  smokes and has cancer), the perceptron stops as soon as the MAP state
  reproduces the data: from then on the counts cancel and only the prior's
  pull ``w/sigma^2`` acts, so every later iterate is the previous one times
  ``1 - lr/sigma^2`` and the averaged weights are known in closed form.
* When the data mix four states (the independent smokers at w = 1.5/-0.5), no
  single MAP state reproduces them.  Since ``w_T = -lr * sum_t (scaled
  gradient)`` stays bounded, the time average of the MAP counts must approach
  the training counts: the perceptron cycles between MAP states with the data's
  frequencies.  That needs weights at which all four states tie, which for this
  model is w = 0, so the weights hover within a few learning rates of 0, far
  from the maximum-likelihood weights.  This is why VP is not a likelihood
  optimiser on such data.
"""

from __future__ import annotations

import numpy as np
import pytest
from learn_data import compiled, state_counts

from hmlv.learn.expect import MapEngine
from hmlv.learn.learner import build_networks, learn_compiled
from hmlv.learn.objective import GaussianPrior
from hmlv.learn.optimize import voted_perceptron
from hmlv.learn.options import LearnOptions
from hmlv.learn.templates import ground_templates
from hmlv.learn.weights import weight_map_of

NE = ("Smokes", "Cancer")


def _network(counts):
    model, ev = compiled(counts)
    world = ground_templates(model, ev)
    wmap = weight_map_of(model)
    return build_networks([world], [wmap], set(NE))[0], wmap


def test_realisable_data_stops_after_map_matches():
    lnet, wmap = _network({(0, 0): 0, (0, 1): 0, (1, 0): 0, (1, 1): 40})
    lr, sigma, n_iter = 0.01, 2.0, 50
    trace: list = []
    out = voted_perceptron(MapEngine(lnet, np.random.default_rng(0)).map_counts,
                           lnet.train_counts, GaussianPrior.of(wmap.prior_mean, sigma),
                           n_iter=n_iter, learning_rate=lr,
                           rescale_counts=lnet.total_train_counts, trace=trace)
    # iteration 1 at w = 0: every state ties, the first (nobody smokes, no cancer) is taken
    assert trace[0] == pytest.approx([40, 0, 0])
    # from iteration 2 on the MAP state is the data: counts cancel exactly
    assert all(np.array_equal(t, lnet.train_counts) for t in trace[1:])
    decay = (1 - lr / sigma ** 2) ** np.arange(n_iter)
    assert out.weights == pytest.approx(lr * np.array([0.0, 1.0, 1.0]) * decay.mean(), rel=1e-9)


def test_mixed_data_average_map_counts_match_training_counts():
    lnet, wmap = _network(state_counts(400, 1.5, -0.5))
    trace: list = []
    lr = 0.01
    out = voted_perceptron(MapEngine(lnet, np.random.default_rng(0)).map_counts,
                           lnet.train_counts, GaussianPrior.of(wmap.prior_mean, 2.0),
                           n_iter=400, learning_rate=lr,
                           rescale_counts=lnet.total_train_counts, trace=trace)
    average_map = np.mean(trace, axis=0)
    assert average_map == pytest.approx(lnet.train_counts, rel=0.02)
    assert np.max(np.abs(out.weights)) < 5 * lr
    # every single MAP state gives all 400 people the same state: never the data itself
    assert not any(np.array_equal(t, lnet.train_counts) for t in trace)


def test_learnwts_vp_defaults_move_weights_at_most_one_rate_per_iteration():
    counts = state_counts(400, 1.5, -0.5)
    model, ev = compiled(counts)
    result = learn_compiled([(model, ev)], LearnOptions(method="vp", non_evidence=NE),
                            np.random.default_rng(0))
    assert result.n_iter == 100
    # per-weight rates divide by the training count, so each step is at most 0.001 * (1 + ...)
    assert np.max(np.abs(result.weights)) < 100 * 0.001 * 2.5
    assert len(result.history) == 100
