"""A network with dependencies: held-out conditional log-likelihood of learned weights."""

from __future__ import annotations

import numpy as np
import pytest
from learn_data import evidence_of, friends_model

from hmlv.learn.expect import ExactEngine
from hmlv.learn.learner import build_networks, learn_compiled
from hmlv.learn.options import LearnOptions
from hmlv.learn.templates import ground_templates
from hmlv.learn.weights import weight_map_of

TRUE_W = np.array([1.5, 1.1, -0.8, -0.3])
ARITY = {"Friends": 2, "Smokes": 1, "Cancer": 1}
NE = {"Smokes", "Cancer"}


def _sampled_domain(seed: int):
    """A database whose Smokes/Cancer are an exact sample from the true model."""
    rng = np.random.default_rng(seed)
    model, friends = friends_model(n_groups=150, group_size=3, rng=rng)
    blank = ground_templates(model, evidence_of(friends, ARITY))
    lnet = build_networks([blank], [weight_map_of(model)], NE)[0]
    state = ExactEngine(lnet).sample(TRUE_W, rng)
    true_atoms = lnet.network.var_atom[state == 1]
    tuples = dict(friends)
    for p, name in ((1, "Smokes"), (2, "Cancer")):
        lo, hi = blank.atoms.offsets[p], blank.atoms.offsets[p + 1]
        tuples[name] = (true_atoms[(true_atoms >= lo) & (true_atoms < hi)] - lo)[:, None]
    return model, evidence_of(tuples, ARITY)


def _cll(domain, w):
    world = ground_templates(*domain)
    lnet = build_networks([world], [weight_map_of(domain[0])], NE)[0]
    return ExactEngine(lnet).log_likelihood(w)


@pytest.fixture(scope="module")
def domains():
    return _sampled_domain(11), _sampled_domain(12)


def test_network_has_real_dependencies(domains):
    train, _ = domains
    lnet = build_networks([ground_templates(*train)], [weight_map_of(train[0])], NE)[0]
    engine = ExactEngine(lnet)
    sizes = {len(v) for (_, _, _, variables, *_r) in engine._packed for v in variables}
    assert max(sizes) == 6          # a group of 3 friends couples all 6 atoms


@pytest.mark.parametrize("method,inference", [("dn", "exact"), ("cg", "exact"), ("cg", "mcsat")])
def test_held_out_cll_within_two_percent(domains, method, inference):
    train, test = domains
    result = learn_compiled([train], LearnOptions(method=method, non_evidence=tuple(NE),
                                                  inference=inference),
                            np.random.default_rng(3))
    truth = _cll(test, TRUE_W)
    learned = _cll(test, result.weights)
    assert learned >= truth * 1.02      # both negative: at most 2 % worse
    assert _cll(test, np.zeros(4)) < truth * 1.05   # zero weights would be clearly worse


def test_pll_learns_sensible_weights(domains):
    train, test = domains
    result = learn_compiled([train], LearnOptions(method="pll"), np.random.default_rng(0))
    # PLL is consistent but less efficient than the CLL: looser bounds
    assert result.weights[:4] == pytest.approx(TRUE_W, abs=0.6)
    assert _cll(test, result.weights) >= _cll(test, TRUE_W) * 1.05
