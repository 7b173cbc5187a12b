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
    return paths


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
    # cannot promise "at least as good".  hmlv's 32 persistent MC-SAT chains (gradient noise
    # ~0.6 against ~4 for one chain) land near the optimum: require that.
    assert ours >= -0.177 - 0.03
    assert ours >= alchemy - 0.04
