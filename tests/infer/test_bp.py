"""hmlv.infer.bp: exact on trees, Alchemy's numbers on loopy compat cases, blocks enforced."""

from __future__ import annotations

import itertools
import math
import random
import re

import numpy as np
import pytest
from conftest import shared_path
from oracle import random_network, random_tree

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import bp, exact

RNG = np.random.default_rng(0)


def _bp(net, **options):
    return bp.run(net, None, bp.Options(**options), RNG)


def _exact(net, **options):
    return exact.run(net, None, exact.Options(**options), RNG)


@pytest.mark.parametrize("seed", range(12))
def test_exact_on_trees(seed):
    net = random_tree(seed)
    res = _bp(net, alchemy_beliefs=False)
    assert res.converged
    np.testing.assert_allclose(res.marginals, _exact(net).marginals, atol=1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_hard_clauses_weigh_ten_on_trees(seed):
    net = random_tree(100 + seed, hard_every=3)
    res = _bp(net, alchemy_beliefs=False)
    np.testing.assert_allclose(res.marginals, _exact(net, hard_as_weight=10.0).marginals,
                               atol=1e-6)
    heavier = _bp(net, alchemy_beliefs=False, hard_weight=3.0)
    np.testing.assert_allclose(heavier.marginals, _exact(net, hard_as_weight=3.0).marginals,
                               atol=1e-6)


def test_large_weights_stay_accurate():
    # weights of +-30 and long clauses: no overflow, still exact on a tree
    net = GroundNetwork.from_clauses(6, [[1, 2, 3, 4], [-4, 5, -6], [1], [-2], [6]],
                                     [30.0, -30.0, 25.0, 28.0, -0.5])
    res = _bp(net, alchemy_beliefs=False)
    np.testing.assert_allclose(res.marginals, _exact(net).marginals, atol=1e-9)


def test_unit_clause_belief_reads_like_alchemy():
    net = GroundNetwork.from_clauses(2, [[1], [-2]], [1.5, 20.0])
    res = _bp(net)
    sigma = 1 / (1 + math.exp(-1.5))
    smooth = 1e-6
    assert res.marginals[0] == pytest.approx((sigma + smooth / 2) / (1 + smooth), abs=1e-12)
    # log-odds -20 is clipped to log(1e-6), then smoothed
    clipped = 1e-6 / (1 + 1e-6)
    assert res.marginals[1] == pytest.approx((clipped + smooth / 2) / (1 + smooth), rel=1e-9)
    # unit clauses converge after one iteration, plus conv_iterations quiet ones
    assert res.converged and res.n_iter == 1 + 20


@pytest.mark.parametrize("seed", range(4))
def test_blocks_are_exactly_one_factors(seed):
    # a block of four with unit clauses, plus a clause tree hanging off one member
    rnd = random.Random(seed)
    clauses = [[1], [2], [-3], [4, 5], [-5, 6]]
    weights = [round(rnd.uniform(-2, 2), 3) for _ in clauses]
    net = GroundNetwork.from_clauses(6, clauses, weights, blocks=[[0, 1, 2, 3]])
    res = _bp(net, alchemy_beliefs=False)
    truth = _exact(net).marginals
    np.testing.assert_allclose(res.marginals, truth, atol=1e-6)
    assert res.marginals[:4].sum() == pytest.approx(1.0, abs=1e-6)


def test_block_of_one_is_forced_true():
    net = GroundNetwork.from_clauses(2, [[-1, 2]], [1.0], blocks=[[0]])
    res = _bp(net, alchemy_beliefs=False)
    np.testing.assert_allclose(res.marginals, _exact(net).marginals, atol=1e-9)


def test_damping_reaches_the_same_fixed_point():
    net = random_tree(3)
    plain = _bp(net, alchemy_beliefs=False)
    damped = _bp(net, alchemy_beliefs=False, damping=0.5, conv_thresh=1e-9)
    np.testing.assert_allclose(damped.marginals, plain.marginals, atol=1e-6)
    assert damped.n_iter > plain.n_iter


def test_loopy_graph_is_approximate():
    # two clauses over the same two atoms: a loop; BP differs from exact (compat case 38)
    net = GroundNetwork.from_clauses(2, [[1, 2], [-1, 2]], [3.0, 1.0])
    res = _bp(net, alchemy_beliefs=False)
    truth = _exact(net).marginals
    assert abs(res.marginals[1] - truth[1]) > 0.03
    assert res.marginals[1] == pytest.approx(truth[1], abs=0.1)


def test_runs_all_steps_without_early_stop():
    net = random_tree(1)
    res = _bp(net, stop_on_convergence=False, max_steps=300)
    assert res.n_iter == 300 and res.converged
    early = _bp(net)
    np.testing.assert_allclose(res.marginals, early.marginals, atol=1e-4)
    assert res.extra["max_belief_change"] < 1e-12


def test_progress_is_reported():
    calls = []
    bp.run(random_tree(2), None, bp.Options(stop_on_convergence=False, max_steps=200), RNG,
           progress=lambda done, total: calls.append((done, total)))
    assert calls[-1] == (200, 200) and len(calls) >= 50


def test_bad_options():
    net = random_tree(0)
    with pytest.raises(ConfigError, match="damping"):
        _bp(net, damping=1.0)
    with pytest.raises(ConfigError, match="conv_iterations"):
        _bp(net, conv_iterations=0)


# --- Alchemy's compat cases, ground networks built by hand from alchemy.bp.log ---------

def _ground(atoms, clauses, hard=()):
    """Network over named atoms; clauses are (weight, [(atom, positive), ...])."""
    index = {name: i for i, name in enumerate(atoms)}
    lits = [[(index[a] + 1) * (1 if pos else -1) for a, pos in c] for _, c in clauses]
    weights = [w for w, _ in clauses]
    return GroundNetwork.from_clauses(len(atoms), lits, weights,
                                      hard=[i in hard for i in range(len(clauses))]), index


def _case_04():
    atoms = ["Red(I1)", "Red(I2)", "Round(I1)", "Round(I2)"]
    return _ground(atoms, [(-2.0, [(f"Red({i})", False), (f"Round({i})", False)])
                           for i in ("I1", "I2")])


def _case_05():
    # Red(I1) v Round(I1) is satisfied by the evidence Round(I1) and dropped
    return _ground(["Red(I2)", "Round(I2)"], [(1.0, [("Red(I2)", True), ("Round(I2)", True)])])


def _case_10():
    a, b, c = "A(K1)", "B(K1)", "C(K1)"
    w = 1 / 3
    return _ground([a, b, c], [(w, [(a, False), (b, True), (c, False)]),
                               (w, [(b, False), (c, True)]),
                               (w, [(a, True), (c, True)])])


def _case_20():
    people = ("Anna", "Bob", "Chris")
    atoms = [f"Smokes({p})" for p in people] + [f"Cancer({p})" for p in people]
    clauses = []
    for p in people:
        clauses += [(10.0, [(f"Smokes({p})", False), (f"Cancer({p})", True)]),
                    (-1.0, [(f"Cancer({p})", True)]),
                    (1.0, [(f"Smokes({p})", True)])]
    return _ground(atoms, clauses, hard={0, 3, 6})


def _case_37():
    atoms = ["A(K1)", "B(K1)", "C(K1)", "D(K1)"]
    return _ground(atoms, [(1.0, [("C(K1)", True), ("D(K1)", True)]),
                           (-1.0, [("A(K1)", False), ("B(K1)", False)])])


def _case_38():
    # merged first-order clauses: 3 A v B, 1 !A v B; Alchemy keeps one factor per grounding
    atoms = ["A(K1)", "A(K2)", "B(K1)", "B(K2)"]
    clauses = []
    for k in ("K1", "K2"):
        clauses += [(3.0, [(f"A({k})", True), (f"B({k})", True)]),
                    (1.0, [(f"A({k})", False), (f"B({k})", True)])]
    return _ground(atoms, clauses)


def _case_02():
    atoms = ["Smokes(Anna)", "Smokes(Bob)", "Cancer(Anna)", "Cancer(Bob)"]
    return _ground(atoms, [(2.0, [("Smokes(Anna)", True)]), (-1.5, [("Smokes(Bob)", True)]),
                           (1.0, [("Smokes(Anna)", False), ("Cancer(Anna)", True)]),
                           (0.5, [("Cancer(Anna)", True)]), (0.5, [("Cancer(Bob)", True)])])


def _case_17():
    atoms = ["Likes(Anna,Red)", "Likes(Bob,Red)", "Likes(Anna,Blue)", "Likes(Bob,Blue)"]
    return _ground(atoms, [(1.0, [(a, True)]) for a in atoms]
                   + [(0.5, [("Likes(Anna,Red)", True)]), (0.5, [("Likes(Bob,Red)", True)])])


def _case_22():
    # Call is evidence, so 2 !Alarm v Call is satisfied and dropped
    atoms = ["Burglary", "Earthquake", "Alarm"]
    return _ground(atoms, [(-2.0, [("Burglary", True)]), (-1.5, [("Earthquake", True)]),
                           (10.0, [("Burglary", False), ("Alarm", True)]),
                           (10.0, [("Earthquake", False), ("Alarm", True)])], hard={2, 3})


def _case_35():
    # isPerpendicular true for (L1,L2), (L2,L1), (L3,L4); intersectsOrdered for (L1,L2),
    # (L3,L4), (L4,L3): the L rule leaves a unit clause for (L1,L2) and (L3,L4), the hard
    # rule a hard unit !lstructure for every non-perpendicular pair
    lines = ("L1", "L2", "L3", "L4")
    perpendicular = {("L1", "L2"), ("L2", "L1"), ("L3", "L4")}
    atoms = [f"lstructure({x},{y})" for x in lines for y in lines]
    clauses, hard = [], set()
    for x, y in (("L1", "L2"), ("L3", "L4")):
        clauses.append((2.0, [(f"lstructure({x},{y})", True)]))
    for atom in atoms:
        clauses.append((-1.0, [(atom, True)]))
    for x in lines:
        for y in lines:
            if (x, y) not in perpendicular:
                hard.add(len(clauses))
                clauses.append((10.0, [(f"lstructure({x},{y})", False)]))
    return _ground(atoms, clauses, hard=hard)


CASES = {"02-ground-formulas": _case_02, "17-plus-per-constant": _case_17,
         "22-deterministic-propositional": _case_22, "35-vision-lstructure": _case_35,
         "04-conjunction": _case_04, "05-disjunction": _case_05,
         "10-prec-equiv-lowest": _case_10, "20-hard-implication": _case_20,
         "37-mixed-conjunction-split": _case_37, "38-duplicate-clauses": _case_38}


def _alchemy_bp(case):
    path = shared_path("compat", case, "expected.bp.result")
    values = {}
    for line in path.read_text().splitlines():
        if line.strip():
            name, value = line.split()
            values[name] = float(value)
    return values


@pytest.mark.parametrize("case", sorted(CASES))
def test_alchemy_compat_cases(case):
    expected = _alchemy_bp(case)
    net, index = CASES[case]()
    assert set(expected) == set(index)
    full = _bp(net, stop_on_convergence=False)
    early = _bp(net)
    for name, value in expected.items():
        # Alchemy prints 6 significant digits after 1000 iterations
        assert full.marginals[index[name]] == pytest.approx(value, abs=1e-6, rel=1e-5), name
        assert early.marginals[index[name]] == pytest.approx(value, abs=1e-3), name


def test_alchemy_convergence_iteration_case_38():
    # the iteration at which Alchemy's rule (20 iterations below 1e-4) is first met
    log = shared_path("compat", "38-duplicate-clauses", "alchemy.bp.log").read_text()
    diffs = [float(d) for d in re.findall(r"At Iteration \d+: MaxDiff = (\S+)", log)]
    count, first = 0, None
    for i, d in enumerate(diffs, start=1):
        count = count + 1 if d < 1e-4 else 0
        if count >= 20:
            first = i
            break
    net, _ = _case_38()
    res = _bp(net)
    assert first is not None and res.converged and res.n_iter == first


def test_query_formula_is_product_of_beliefs():
    # Alchemy's auxiliary factor multiplies the conjuncts' beliefs (infer/auxfactor.h)
    from dataclasses import replace

    net = random_tree(5)
    net = replace(net, query_formulas=(((0, True), (2, False)),))
    res = _bp(net)
    expected = res.marginals[0] * (1 - res.marginals[2])
    assert res.formula_probabilities[0] == pytest.approx(expected, rel=1e-12)


def test_blocks_enforced_where_alchemy_ignores_them_case_19():
    # Wears(person, color!): Anna wears Green (evidence), so only Bob's block is unknown;
    # clauses 1 !Wears(Bob,Red) v Bright(Bob), 0.3 Wears(Bob,Green).  EXPECT: skip U7.
    alchemy = _alchemy_bp("19-block-evidence")
    atoms = ["Wears(Bob,Red)", "Wears(Bob,Green)", "Wears(Bob,Blue)", "Bright(Bob)"]
    index = {a: i for i, a in enumerate(atoms)}
    net = GroundNetwork.from_clauses(4, [[-1, 4], [2]], [1.0, 0.3], blocks=[[0, 1, 2]])
    res = _bp(net, alchemy_beliefs=False)
    np.testing.assert_allclose(res.marginals, _exact(net).marginals, atol=1e-6)
    bob = res.marginals[:3]
    assert bob.sum() == pytest.approx(1.0, abs=1e-6)
    # Alchemy's BP treats the colours as independent atoms: its Red + Green alone exceed 0.98
    assert alchemy["Wears(Bob,Red)"] + alchemy["Wears(Bob,Green)"] > 0.98
    assert abs(res.marginals[index["Wears(Bob,Red)"]] - alchemy["Wears(Bob,Red)"]) > 0.05


def _reference_bp(net, n_iter, damping=0.0):
    """Alchemy's BP written out plainly: every factor enumerates its 2^k states.

    Messages are log-odds; one iteration computes all factor->variable messages from
    the previous variable->factor messages and all variable->factor messages from the
    previous factor->variable messages (infer/bp.h, infer/factor.cpp).  Blocks are
    factors whose states with other than one member true have potential 0.
    """
    factors = []  # (variables, log-potential of a state tuple)
    for c in range(net.n_clauses):
        lits = [int(x) for x in net.clause_lits(c)]
        w = float(net.weight[c])
        factors.append(([x // 2 for x in lits],
                        lambda s, lits=lits, w=w: w if any(v != (x & 1) for v, x in
                                                           zip(s, lits, strict=True)) else 0.0))
    for b in range(net.n_blocks):
        members = [int(v) for v in net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]]
        factors.append((members, lambda s: 0.0 if sum(s) == 1 else -math.inf))
    f2n = [[0.0] * len(vs) for vs, _ in factors]
    n2f = [[0.0] * len(vs) for vs, _ in factors]
    prod = [0.0] * net.n_vars

    def logsumexp(values):
        top = max(values)
        return top if top == -math.inf else top + math.log(sum(math.exp(v - top) for v in values))

    for _ in range(n_iter):
        new_f2n = []
        for (vs, pot), inputs in zip(factors, n2f, strict=True):
            out = []
            for i in range(len(vs)):
                sums = {0: [], 1: []}
                for s in itertools.product((0, 1), repeat=len(vs)):
                    val = pot(s) + sum(inputs[j] * s[j] for j in range(len(vs)) if j != i)
                    sums[s[i]].append(val)
                out.append(logsumexp(sums[1]) - logsumexp(sums[0]))
            new_f2n.append(out)
        n2f = [[prod[v] - f2n[f][i] for i, v in enumerate(vs)]
               for f, (vs, _) in enumerate(factors)]
        f2n = [[(1 - damping) * new + damping * old for new, old in zip(nf, of, strict=True)]
               for nf, of in zip(new_f2n, f2n, strict=True)]
        prod = [0.0] * net.n_vars
        for f, (vs, _) in enumerate(factors):
            for i, v in enumerate(vs):
                prod[v] += f2n[f][i]
    return np.array([1 / (1 + math.exp(-x)) for x in prod])


@pytest.mark.parametrize("n_iter", [1, 2, 7, 30])
@pytest.mark.parametrize("seed", range(3))
def test_schedule_matches_plain_alchemy_bp_on_loopy_graphs(seed, n_iter):
    net = random_network(500 + seed, n_vars=6, n_clauses=9, max_len=3, n_blocks=1,
                         weight_scale=1.5)
    res = _bp(net, alchemy_beliefs=False, stop_on_convergence=False, max_steps=n_iter)
    np.testing.assert_allclose(res.marginals, _reference_bp(net, n_iter), atol=1e-9)


@pytest.mark.parametrize("n_iter", [1, 6, 25])
def test_damped_schedule_matches_plain_alchemy_bp(n_iter):
    net = random_network(77, n_vars=6, n_clauses=9, max_len=3, n_blocks=1, weight_scale=1.5)
    res = _bp(net, alchemy_beliefs=False, stop_on_convergence=False, max_steps=n_iter,
              damping=0.3)
    np.testing.assert_allclose(res.marginals, _reference_bp(net, n_iter, damping=0.3),
                               atol=1e-9)


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_unconverged_report_gives_the_last_computed_change(engine):
    # without damping an even iteration repeats the odd one before it (belief change 0):
    # a run stopped at an even iteration reports the change of the odd one before it,
    # not that 0, and says so
    net = random_network(5, n_vars=8, n_clauses=20, max_len=3, weight_scale=4.0)
    odd = _bp(net, max_steps=5, engine=engine, stop_on_convergence=False)
    even = _bp(net, max_steps=6, engine=engine, stop_on_convergence=False)
    assert not even.converged
    assert odd.extra["max_belief_change"] > 1e-3
    assert even.extra["max_belief_change"] == odd.extra["max_belief_change"]
    assert "did not converge after 6 iterations" in even.message
    assert "at the last iteration computed, 5" in even.message
    np.testing.assert_array_equal(odd.marginals, even.marginals)
