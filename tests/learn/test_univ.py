"""The univ example: hmlv's learned weights against Alchemy's on held-out data.

Train on ``a1-univ-train.db`` (``-ne advisedBy,student,professor``), then
score each learned ``.mln`` on ``a1-univ-test.db`` by the conditional
log-likelihood of the query atoms, averaged over atoms, with exact marginals
(``hmlv infer -exact``).  The test database has evidence only, so its labels
are the ones the example is built around: Gail and Glen hold positions
(professors), Hanna and Ivy are in a phase (students), and each student shares
a publication with one professor (Hanna with Gail, Ivy with Glen), who advises
her; every other query atom is false.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import shared_path

from hmlv.infer.api import infer
from hmlv.learn.api import learn
from hmlv.learn.writer import write_learned_mln

NE = ("advisedBy", "student", "professor")
TRUE = {"professor(Gail)", "professor(Glen)", "student(Hanna)", "student(Ivy)",
        "advisedBy(Hanna,Gail)", "advisedBy(Ivy,Glen)"}


def _cll(mln_path) -> float:
    test_db = shared_path("alchemy-examples", "a1-univ-test.db")
    result = infer(str(mln_path), [str(test_db)], ",".join(NE), method="exact")
    assert len(result.query_atoms) == 24 and TRUE <= set(result.query_atoms)
    p = np.clip(result.query_marginals, 1e-4, 1 - 1e-4)
    label = np.array([a in TRUE for a in result.query_atoms])
    return float(np.mean(np.where(label, np.log(p), np.log(1 - p))))


@pytest.fixture(scope="module")
def learned(tmp_path_factory):
    mln = shared_path("alchemy-examples", "a1-univ.mln")
    train = shared_path("alchemy-examples", "a1-univ-train.db")
    out = tmp_path_factory.mktemp("univ")
    paths = {}
    for flag, method in (("g", "pll"), ("d", "cg")):
        result = learn(str(mln), [str(train)], method=method,
                       non_evidence=NE if method != "pll" else ())
        paths[flag] = out / f"univ-{flag}.mln"
        write_learned_mln(paths[flag], result.models[0], result)
        paths[flag + "-result"] = result
    for seed in SEEDS:      # Alchemy's sampler semantics (fresh SampleSAT-style samples)
        result = learn(str(mln), [str(train)], method="cg", non_evidence=NE, seed=seed,
                       sampler="samplesat")
        paths[("ss", seed)] = out / f"univ-ss-{seed}.mln"
        write_learned_mln(paths[("ss", seed)], result.models[0], result)
        paths[("ss-result", seed)] = result
    return paths


SEEDS = (None, 1, 2)


def _weights(path) -> np.ndarray:
    """The weight of every formula line of a learned .mln, in file order."""
    lines = open(path).read().splitlines()
    return np.array([float(m.group(1)) for m in
                     (re.match(r"^(-?\d[\d.e+-]*)\s+\S", line) for line in lines) if m])


def test_generative_weights_score_at_least_as_well_as_alchemys(learned):
    alchemy = _cll(shared_path("bench", "alchemy", "results", "univ-learned-g.mln"))
    ours = _cll(learned["g"])
    assert ours >= alchemy
    # Alchemy's log reports PLL -0.314135 at its optimum; hmlv's objective is the same function
    assert learned["g-result"].history[-1].objective == pytest.approx(0.3141, abs=0.002)


def test_discriminative_weights_are_close_to_alchemys_quality(learned):
    alchemy = _cll(shared_path("bench", "alchemy", "results", "univ-learned-d.mln"))
    ours = _cll(learned["d"])
    assert ours > np.log(0.5) + 0.4          # far better than knowing nothing (log 1/2)
    # Alchemy's -d stops after 37 noisy iterations, short of the optimum of the penalised
    # CLL; near that optimum (CG with 64 chains x 5000 samples per iteration) the test CLL
    # is -0.177, against Alchemy's -0.1545, so on this 24-atom test set a better optimiser
    # cannot promise "at least as good".  Following Alchemy's sampling too (fresh
    # SampleSAT-style samples each iteration, kept on backtracks: sampler="samplesat", test
    # below) reproduces its stop (34-84 iterations) and its weights clause by clause within
    # 0.5, and settles at -0.174..-0.188 over six seeds: the optimum, not Alchemy's value.
    # With persistent chains the test CLL of the iterates wanders over -0.22..-0.14 (the
    # chains' correlated noise), and Alchemy's -0.1545 lies inside that spread: it is the
    # luck of one noisy run on a test set decided by one emeritus and five positions.
    assert ours >= -0.177 - 0.03
    assert ours >= alchemy - 0.04


def test_discriminative_weights_match_alchemys_clause_by_clause(learned):
    alchemy = _weights(shared_path("bench", "alchemy", "results", "univ-learned-d.mln"))
    assert len(alchemy) == 23
    for path in (learned["d"], *(learned[("ss", seed)] for seed in SEEDS)):
        ours = _weights(path)
        assert ours.shape == alchemy.shape
        # every clause within 0.5 of Alchemy's (one emeritus, five positions: noisy weights)
        assert np.max(np.abs(ours - alchemy)) < 0.5


def test_samplesat_sampler_stops_like_alchemy_and_scores_near_the_optimum(learned):
    alchemy = _cll(shared_path("bench", "alchemy", "results", "univ-learned-d.mln"))
    for seed in SEEDS:
        result = learned[("ss-result", seed)]
        # Alchemy: 37 iterations, "upper bound < 1e-5"; hmlv with its sampling: 34-84
        assert result.success and result.message.startswith("upper bound")
        assert 20 <= result.n_iter < 100
        ours = _cll(learned[("ss", seed)])
        # measured -0.174, -0.175, -0.185 (seeds default, 1, 2): the optimum's -0.177 within
        # noise, still short of Alchemy's -0.1545 (see the note in the test above)
        assert ours >= -0.177 - 0.03
        assert ours >= alchemy - 0.04
