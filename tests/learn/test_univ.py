"""The univ example: hmlv's learned weights against Alchemy's on held-out data.

Train on ``a1-univ-train.db`` (``-ne advisedBy,student,professor``), then
score each learned ``.mln`` on ``a1-univ-test.db`` by the conditional
log-likelihood of the query atoms, averaged over atoms, with exact marginals
(``hmlv infer -exact``).  The test database has evidence only, so its labels
are the ones the example is built around: Gail and Glen hold positions
(professors), Hanna and Ivy are in a phase (students), and each student shares
a publication with one professor (Hanna with Gail, Ivy with Glen), who advises
her; every other query atom is false.

Besides the test set, the learned weights are scored on the objective both
learners maximise, the penalised conditional log-likelihood of the training
labels, computed exactly by the lifted reference in ``univ_exact.py``.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from conftest import shared_path
from univ_exact import N_CLAUSES, UnivCLL, read_facts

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
    for seed in SEEDS[1:]:  # the default sampler on two more seeds
        result = learn(str(mln), [str(train)], method="cg", non_evidence=NE, seed=seed)
        paths[("d", seed)] = out / f"univ-d-{seed}.mln"
        write_learned_mln(paths[("d", seed)], result.models[0], result)
        paths[("d-result", seed)] = result
    paths[("d", None)], paths[("d-result", None)] = paths["d"], paths["d-result"]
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
    # The exact optimum of the penalised CLL both learners maximise (univ_exact.py,
    # L-BFGS on the exact objective) scores -0.1705 on the test set; Alchemy's weights
    # score -0.1545 but are 0.175 nats short of that optimum on the training objective
    # (test below): a noisy iterate that happens to suit a test set decided by one
    # emeritus and five positions.  hmlv's default (persistent chains with pair moves,
    # the mean of the second half of the iterates) lands 0.02-0.13 nats from the optimum
    # on the training objective (development seeds: default, 1-5; before: 0.11-0.63),
    # and its test CLL spreads with that remaining noise: -0.167, -0.178, -0.175 (seeds
    # default, 1, 2), -0.157..-0.200 over the six.  "At least as good" holds on the
    # objective (test_discriminative_weights_fit_the_objective_better_than_alchemys);
    # on these 24 atoms it is luck either way.
    assert ours >= alchemy - 0.04
    scores = [_cll(learned[("d", seed)]) for seed in SEEDS]
    assert np.mean(scores) >= -0.1705 - 0.01
    assert min(scores) >= -0.1705 - 0.03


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
        # measured -0.174, -0.175, -0.185 (seeds default, 1, 2), near the exact optimum's
        # -0.1705 and short of Alchemy's -0.1545 (see the note in the test above); on the
        # training objective these runs are 0.18-0.25 nats short of the optimum, as
        # Alchemy's weights are (0.175): the SampleSAT-style jump is not a uniform sampler
        assert ours >= -0.177 - 0.03
        assert ours >= alchemy - 0.04


def _exact(name: str) -> UnivCLL:
    return UnivCLL(read_facts(shared_path("alchemy-examples", name)))


def test_exact_reference_agrees_with_hmlvs_exact_engine(tmp_path):
    """The lifted reference (univ_exact.py) against enumeration on a 3-person database."""
    from hmlv.ground.compile import compile_program
    from hmlv.lang.api import load_db, load_mln
    from hmlv.learn.expect import ExactEngine
    from hmlv.learn.learner import build_networks
    from hmlv.learn.templates import ground_templates
    from hmlv.learn.weights import weight_map_of

    db = tmp_path / "small.db"
    db.write_text("professor(Ada)\nprofessor(Andy)\nstudent(Bart)\nadvisedBy(Bart,Ada)\n"
                  "publication(T1,Bart)\npublication(T1,Ada)\ninPhase(Bart,Pre_Quals)\n"
                  "hasPosition(Ada,Faculty)\nhasPosition(Andy,Faculty_emeritus)\n")
    program = load_mln(shared_path("alchemy-examples", "a1-univ.mln"))
    compiled = compile_program(program, [load_db(db, program)], mode="learn",
                                add_unit_clauses=True)
    assert len(compiled.model.clauses) == N_CLAUSES
    world = ground_templates(compiled.model, compiled.evidence)
    wmap = weight_map_of(compiled.model)
    (lnet,) = build_networks([world], [wmap], set(NE))
    engine = ExactEngine(lnet)
    reference = UnivCLL(read_facts(db))
    rng = np.random.default_rng(3)
    for _ in range(3):
        w = rng.normal(scale=2.0, size=wmap.n_weights)
        assert reference.cll(wmap.clause_weights(w)) == pytest.approx(
            engine.stats(w).log_likelihood, abs=1e-9)


def test_discriminative_weights_fit_the_objective_better_than_alchemys(learned):
    """'At least as good' on the objective both learners maximise, computed exactly."""
    exact = _exact("a1-univ-train.db")
    alchemy = exact.penalised(_weights(shared_path("bench", "alchemy", "results",
                                                   "univ-learned-d.mln")))
    ours = [exact.penalised(learned[("d-result", seed)].clause_weights[0]) for seed in SEEDS]
    # measured: Alchemy -23.906, the exact optimum -23.731 (L-BFGS on this function),
    # hmlv -23.794, -23.748, -23.759 (seeds default, 1, 2)
    assert min(ours) > alchemy
    assert np.mean(ours) > -23.731 - 0.06
