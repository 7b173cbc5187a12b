"""The Python API and the flag rules of learnwts."""

from __future__ import annotations

import numpy as np
import pytest
from learn_data import db_text, mln_text, state_counts

import hmlv
from hmlv.errors import ConfigError, UnknownPredicateError
from hmlv.ground.compile import compile_program
from hmlv.lang.api import parse_db, parse_mln
from hmlv.learn.api import options_from_flags
from hmlv.learn.expect import ExactEngine, MCSatEngine, default_samples
from hmlv.learn.learner import build_networks
from hmlv.learn.options import LearnOptions
from hmlv.learn.templates import ground_templates
from hmlv.learn.weights import weight_map_of


def test_flag_rules():
    assert options_from_flags({}).method == "cg"                  # -d and CG by default
    assert options_from_flags({"d": True, "dNewton": True}).method == "dn"
    assert options_from_flags({"dVP": True}).method == "vp"
    g = options_from_flags({"g": True, "ne": "A,B"})
    assert g.method == "pll" and g.non_evidence == ("A", "B")
    assert g.effective_prior_std == 100.0
    assert options_from_flags({}).effective_prior_std == 2.0
    assert options_from_flags({"priorStdDev": 0.5}).effective_prior_std == 0.5
    o = options_from_flags({"noPrior": True, "noAddUnitClauses": True, "dNumIter": 7,
                            "dLearningRate": 0.1, "cgLambda": 5.0, "gMaxIter": 3})
    assert (o.use_prior, o.add_unit_clauses, o.n_iter, o.learning_rate, o.cg_lambda,
            o.g_max_iter) == (False, False, 7, 0.1, 5.0, 3)
    with pytest.raises(ConfigError):
        options_from_flags({"g": True, "d": True})
    timed = options_from_flags({"dMaxSec": 1.0, "dMaxMin": 1.0, "-vp-mcsat": True})
    assert timed.max_seconds == 61.0 and timed.vp_inference == "mcsat"


def test_time_limit_stops_learning():
    program, db = _program_and_db(state_counts(100, 1.5, -0.5))
    result = hmlv.learn(program, [db], method="vp", non_evidence=["Smokes", "Cancer"],
                        n_iter=10 ** 7, max_seconds=0.3)
    assert 0 < result.n_iter < 10 ** 7 and "time limit" in result.message
    assert len(result.history) == result.n_iter


def test_alchemy_sample_rule():
    # -maxSteps left at 1000: max(100, 10000 // fewest groundings); else as given
    assert default_samples(1000, 15) == 666
    assert default_samples(1000, 500) == 100
    assert default_samples(250, 15) == 250


def test_misspelt_option_and_method():
    with pytest.raises(ConfigError, match="did you mean 'n_iter'"):
        LearnOptions.from_kwargs(n_iters=3)
    with pytest.raises(ConfigError, match="unknown learning method"):
        LearnOptions(method="lbfgs")


def _program_and_db(counts):
    return parse_mln(mln_text(), "s.mln"), parse_db(db_text(counts), "t.db")


def test_hmlv_learn_is_callable_and_checks_input():
    program, db = _program_and_db(state_counts(200, 1.5, -0.5))
    result = hmlv.learn(program, [db], method="pll")
    assert result.weights[0] == pytest.approx(1.5, abs=0.15) and result.success
    assert len(result.history) == result.n_iter
    with pytest.raises(ConfigError, match="no training database"):
        hmlv.learn(program, [], method="pll")
    with pytest.raises(ConfigError, match="non-evidence"):
        hmlv.learn(program, [db], method="cg")
    with pytest.raises(UnknownPredicateError, match="did you mean 'Cancer'"):
        hmlv.learn(program, [db], method="dn", non_evidence=["Cancr"])


def test_multiple_databases_sum_their_statistics():
    counts = state_counts(300, 1.5, -0.5)
    program, db = _program_and_db(counts)
    one = hmlv.learn(program, [db], method="dn", non_evidence=["Smokes", "Cancer"],
                     inference="exact", cg_min_ll_change=1e-9)
    # the same people twice as separate domains: the data term doubles, the prior does not
    two = hmlv.learn(program, [db, db], method="dn", non_evidence=["Smokes", "Cancer"],
                     inference="exact", multiple_databases=True, cg_min_ll_change=1e-9)
    merged_twice = hmlv.learn(program, [db], method="dn", non_evidence=["Smokes", "Cancer"],
                              inference="exact", prior_std=2.0 * np.sqrt(2.0),
                              cg_min_ll_change=1e-9)
    assert two.weights == pytest.approx(merged_twice.weights, abs=1e-3)
    assert not np.allclose(one.weights, two.weights, atol=1e-4)


def _block_data():
    program = parse_mln("Color(thing, col!)\nRound(thing)\nRound(x) => Color(x, Red)\n",
                        "c.mln")
    lines = []
    for i in range(30):                           # round things: 20 red, 10 blue/green
        colour = "Red" if i < 20 else ("Blue" if i % 2 else "Green")
        lines += [f"Round(R{i})", f"Color(R{i}, {colour})"]
    for i in range(12):                           # other things: colours evenly
        lines.append(f"Color(S{i}, {('Red', 'Blue', 'Green')[i % 3]})")
    return program, parse_db("\n".join(lines) + "\n", "c.db")


@pytest.mark.parametrize("inference,tol", [("exact", 1e-3), ("mcsat", 0.15)])
def test_blocks_learned_as_exactly_one(inference, tol):
    program, db = _block_data()
    result = hmlv.learn(program, [db], method="dn", non_evidence=["Color"], inference=inference,
                        use_prior=False, cg_min_ll_change=1e-9)
    model = result.models[0]
    rule = next(i for i, c in enumerate(model.clauses) if len(c.literals) == 2)
    # with exactly one colour per thing, a round thing is red with e^w / (e^w + 2):
    # 20 red of 30 gives w = log(2 * 20 / 10)
    assert result.clause_weights[0][rule] == pytest.approx(np.log(4.0), abs=tol)


def test_exact_engine_with_blocks_against_brute_force():
    program, db = _block_data()
    compiled = compile_program(program, [db], mode="learn", add_unit_clauses=True)
    world = ground_templates(compiled.model, compiled.evidence)
    lnet = build_networks([world], [weight_map_of(compiled.model)], {"Color"})[0]
    net = lnet.network
    assert net.n_blocks == 42 and np.all(np.diff(net.block_ptr) == 3)
    assert lnet.n_weights == 3           # the rule and the added unit clauses of both predicates
    w = np.array([0.9, -0.4, 0.3])
    exact = ExactEngine(lnet).stats(w)
    # brute force: each thing independently picks one of its three colour atoms
    mean = np.zeros(lnet.n_weights)
    for b in range(net.n_blocks):
        members = net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]
        states = []
        for pick in members:
            state = np.zeros(net.n_vars, dtype=np.int8)
            for other in range(net.n_blocks):
                if other != b:          # other blocks: their first member (a constant offset)
                    state[net.block_vars[net.block_ptr[other]]] = 1
            state[pick] = 1
            states.append(state)
        counts = lnet.counts(np.array(states))
        score = counts @ w
        p = np.exp(score - score.max())
        p /= p.sum()
        base = lnet.counts(np.array(states[:1]))[0]
        mean += p @ (counts - base)
    first = np.zeros(net.n_vars, dtype=np.int8)
    first[net.block_vars[net.block_ptr[:-1]]] = 1
    mean += lnet.counts(first[None, :])[0]
    assert exact.mean == pytest.approx(mean, abs=1e-8)
    assert np.all(exact.var >= 0)
    sampled = MCSatEngine(lnet, 20000, np.random.default_rng(3))
    sampled.stats(w)
    assert sampled.stats(w).mean == pytest.approx(exact.mean, abs=0.6)


@pytest.mark.parametrize("inference,tol", [("exact", 0.02), ("mcsat", 0.15)])
def test_hard_formula_stays_hard_and_units_are_ml(inference, tol):
    program = parse_mln("Smokes(person)\nCancer(person)\nSmokes(x) => Cancer(x).\n", "h.mln")
    counts = {(0, 0): 50, (0, 1): 30, (1, 0): 0, (1, 1): 40}
    db = parse_db(db_text(counts), "h.db")
    result = hmlv.learn(program, [db], method="cg", non_evidence=["Smokes", "Cancer"],
                        inference=inference, use_prior=False)
    model = result.models[0]
    hard = [i for i, c in enumerate(model.clauses) if c.hard]
    assert len(hard) == 1 and result.clause_weights[0][hard[0]] == 10.0
    units = {c.literals[0].predicate: result.clause_weights[0][i]
             for i, c in enumerate(model.clauses) if len(c.literals) == 1}
    # allowed states (S,C): (0,0) weight 1, (0,1) e^wC, (1,1) e^(wS+wC)
    assert units["Cancer"] == pytest.approx(np.log(30 / 50), abs=tol)
    assert units["Smokes"] == pytest.approx(np.log(40 / 30), abs=tol)
