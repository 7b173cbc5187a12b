"""hmlv.infer.lifted_bp: ground BP's marginals from the colour-passing network, compressed
as far as the symmetry allows and no further."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import SHARED
from oracle import random_network

from hmlv.cli import run_infer_command
from hmlv.ground.network import GroundNetwork
from hmlv.infer import bp, lifted_bp

COMPAT = SHARED / "compat"
CASES = sorted(p.name for p in COMPAT.iterdir() if (p / "ev.db").exists()) \
    if COMPAT.exists() else []


def _both(net, **options):
    ground = bp.run(net, None, bp.Options(engine="numpy", **options))
    lifted = lifted_bp.run(net, None, lifted_bp.Options(**options))
    return ground, lifted


@pytest.mark.parametrize("seed", range(10))
@pytest.mark.parametrize("options", [{}, {"damping": 0.4}, {"hard_weight": 3.0},
                                     {"stop_on_convergence": False, "max_steps": 60}])
def test_random_networks_give_ground_bp_marginals(seed, options):
    net = random_network(seed, n_vars=8, n_clauses=12, p_hard=0.2, n_blocks=seed % 3)
    ground, lifted = _both(net, **options)
    np.testing.assert_allclose(lifted.marginals, ground.marginals, atol=1e-12)
    assert (lifted.n_iter, lifted.converged) == (ground.n_iter, ground.converged)
    assert lifted.formula_probabilities == pytest.approx(ground.formula_probabilities)


def _ring(n, weight=0.7, extra=()):
    # v_i => v_{i+1} around a ring, plus a unit clause on every variable
    clauses = [[-(i + 1), (i + 1) % n + 1] for i in range(n)] + [[i + 1] for i in range(n)]
    weights = [weight] * n + [-0.3] * n
    for clause, w in extra:
        clauses.append(clause)
        weights.append(w)
    return GroundNetwork.from_clauses(n, clauses, weights)


def test_a_ring_lifts_to_one_supervariable():
    net = _ring(40)
    lifted = lifted_bp.lift(net)
    assert (lifted.n_supervars, lifted.n_superclauses) == (1, 2)
    # each variable takes part in one implication as premise and one as conclusion
    assert sorted(lifted.edge_count.tolist()) == [1.0, 1.0, 1.0]
    ground, res = _both(net)
    np.testing.assert_allclose(res.marginals, ground.marginals, atol=1e-12)
    assert res.extra["supervariables"] == 1


def test_one_unit_clause_breaks_the_ring_by_distance():
    # evidence-like pull on variable 0: the others differ by their distance along the
    # ring (a directed one: ahead and behind are different), so all 40 stay apart
    net = _ring(40, extra=[([1], 2.0)])
    lifted = lifted_bp.lift(net)
    assert lifted.n_supervars == 40
    ground, res = _both(net)
    np.testing.assert_allclose(res.marginals, ground.marginals, atol=1e-12)


def test_two_disjoint_rings_of_different_sizes_share_colours():
    # BP cannot tell a variable of a ring of 5 from one of a ring of 7 (its messages
    # see the same tree), and colour passing merges them too
    clauses = [[-(i + 1), (i + 1) % 5 + 1] for i in range(5)] + \
              [[-(6 + i), 6 + (i + 1) % 7] for i in range(7)] + [[i + 1] for i in range(12)]
    weights = [0.7] * 12 + [-0.3] * 12
    net = GroundNetwork.from_clauses(12, clauses, weights)
    lifted = lifted_bp.lift(net)
    assert lifted.n_supervars == 1
    ground, res = _both(net)
    np.testing.assert_allclose(res.marginals, ground.marginals, atol=1e-12)


def test_blocks_count_their_members():
    # three blocks of 3 over 9 variables, each variable with the same unit clause:
    # one supervariable, one superblock of 3 members
    clauses = [[i + 1] for i in range(9)]
    net = GroundNetwork.from_clauses(9, clauses, [0.5] * 9,
                                     blocks=[[0, 1, 2], [3, 4, 5], [6, 7, 8]])
    lifted = lifted_bp.lift(net)
    assert (lifted.n_supervars, lifted.n_superblocks) == (1, 1)
    assert lifted.block_size_count.tolist() == [3]
    ground, res = _both(net)
    np.testing.assert_allclose(res.marginals, ground.marginals, atol=1e-12)
    assert res.marginals.sum() == pytest.approx(3.0, abs=1e-3)


def test_different_weights_are_different_colours():
    net = GroundNetwork.from_clauses(4, [[1], [2], [3], [4]], [0.5, 0.5, 0.5, 0.6])
    assert lifted_bp.lift(net).n_supervars == 2


def test_colour_rounds_limit_may_merge_what_ground_bp_separates():
    net = _ring(40, extra=[([1], 2.0)])
    assert lifted_bp.lift(net, max_rounds=1).n_supervars < 40


def _run(case, tmp_path, monkeypatch, *method):
    folder = COMPAT / case
    monkeypatch.chdir(folder)
    out = tmp_path / f"{'_'.join(method)}.result"
    args = ["-i", "prog.mln", "-e", "ev.db", "-r", str(out), "--quiet"]
    return run_infer_command(args + (folder / "cmd.txt").read_text().split() + list(method))


@pytest.mark.parametrize("case", CASES or ["none"])
def test_compat_cases_lifted_equals_bp(case, tmp_path, monkeypatch):
    if not CASES:
        pytest.skip(f"{COMPAT} is absent (../shared is only in the developers' and CI's "
                    "checkout)")
    from hmlv.errors import HmlvError

    try:
        ground = _run(case, tmp_path, monkeypatch, "-bp")
    except HmlvError:
        pytest.skip(f"{case} is a case of rejected input")
    lifted = _run(case, tmp_path, monkeypatch, "-bp", "-lifted")
    assert lifted.result.method == "lifted_bp"
    np.testing.assert_allclose(lifted.result.marginals, ground.result.marginals, atol=1e-6)
    assert [line.rpartition(" ")[0] for line in lifted.lines] == \
        [line.rpartition(" ")[0] for line in ground.lines]
    assert lifted.result.extra["supervariables"] <= ground.network.n_vars
