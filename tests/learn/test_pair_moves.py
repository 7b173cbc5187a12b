"""MC-SAT's pair moves: the slice stays uniform, and the chain crosses what single flips cannot.

Two atoms ``a``, ``b`` with ``a v b`` and ``!a v !b`` (weight 3 each) and the
unit clause ``a`` (0.5).  The log-weights of the states (a, b) are 3 (0, 0),
6 (0, 1), 6.5 (1, 0) and 3.5 (1, 1), so ``P(a) = (e^6.5 + e^3.5) / (e^3 + e^6 +
e^6.5 + e^3.5)``.  With both binary clauses kept (probability ``(1 - e^-3)^2 =
0.90`` per step) the slice is {(0,1), (1,0)}, which single flips cannot cross.
"""

from __future__ import annotations

import numpy as np

from hmlv.learn import kernels

# clauses: 0 = a v b, 1 = !a v !b, 2 = a; lit = 2 * var + negated
LIT_PTR = np.array([0, 2, 4, 5], dtype=np.int64)
LITS = np.array([0, 2, 1, 3, 0], dtype=np.int64)
OCC_PTR = np.array([0, 2, 3, 4, 5], dtype=np.int64)      # lits 0 (a), 1 (!a), 2 (b), 3 (!b)
OCC = np.array([0, 2, 1, 0, 1], dtype=np.int64)
WEIGHT = np.array([3.0, 3.0, 0.5])
LOGW = np.array([3.0, 6.0, 6.5, 3.5])                    # (0,0), (0,1), (1,0), (1,1)
P_A = float(np.exp(LOGW[2:]).sum() / np.exp(LOGW).sum())
P_XOR = float(np.exp(LOGW[1:3]).sum() / np.exp(LOGW).sum())


def _samples(pair_moves: int, n: int, seed: int) -> np.ndarray:
    state = np.array([0, 1], dtype=np.int8)
    return kernels.mcsat_counts(
        np.random.default_rng(seed), state, LIT_PTR, LITS, OCC_PTR, OCC, WEIGHT,
        np.zeros(3, dtype=bool), np.arange(3, dtype=np.int64), np.ones(3), 3, n, 0, 1, 0,
        np.full(2, -1, dtype=np.int64), np.zeros(1, dtype=np.int64),
        np.zeros(0, dtype=np.int64), pair_moves)


def test_pair_moves_keep_the_distribution():
    n = 40000
    out = _samples(1, n, seed=1)
    a = out[:, 2]                               # the unit clause a: true iff a is true
    xor = out[:, 0] * out[:, 1]                 # both binary clauses true iff exactly one atom
    se_a = np.sqrt(P_A * (1 - P_A) / n)
    assert abs(a.mean() - P_A) < 8 * se_a       # P(a) = 0.635; single flips alone get it too,
    assert abs(xor.mean() - P_XOR) < 0.01       # but only slowly (next test)


def test_pair_moves_cross_between_the_two_likely_states():
    n = 20000
    switches = {}
    for moves in (0, 1):
        a = _samples(moves, n, seed=2)[:, 2]
        switches[moves] = int(np.count_nonzero(np.diff(a)))
    # single flips leave {(0,1), (1,0)} only through (0,0) or (1,1), on the ~10% of steps
    # where a binary clause is not kept; a pair move jumps across on most steps
    assert switches[1] > 4 * switches[0]
