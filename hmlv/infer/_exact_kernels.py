"""Numba kernel of :mod:`hmlv.infer.exact`: enumerate the states of one connected component.

The component's state is a mixed-radix number: one binary digit per variable
outside every block and one digit of radix ``k`` per block of ``k`` members
(which member is true), so block constraints never need checking.  The block
digits are visited in odometer order and, for each of their configurations,
the binary variables in reflected Gray-code order (one flip per state).  Every
flip updates the clauses' true-literal counts, the soft score and the number
of broken hard clauses incrementally.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def _set_var(v, val, x, occ_ptr, occ_clause, occ_neg, nsat, soft_w, hard_f, acc):
    """Set local variable ``v`` to ``val``; ``acc[0]`` is the score, ``acc[1]`` broken hard.

    ``soft_w`` is a clause's weight (0 for hard clauses), ``hard_f`` 1.0 for
    hard clauses and 0.0 otherwise: the update is branch-free.
    """
    if x[v] == val:
        return
    x[v] = val
    sign = 1 if val == 1 else -1
    score = 0.0
    broken = 0.0
    for k in range(occ_ptr[v], occ_ptr[v + 1]):
        c = occ_clause[k]
        old = nsat[c]
        new = old + (sign if occ_neg[k] == 0 else -sign)
        nsat[c] = new
        change = (1.0 if new > 0 else 0.0) - (1.0 if old > 0 else 0.0)
        score += soft_w[c] * change
        broken -= hard_f[c] * change
    acc[0] += score
    acc[1] += broken


@njit(cache=True)
def enumerate_component(n_local, lit_ptr, lits, weight, hard, occ_ptr, occ_clause, occ_neg,
                        digit_ptr, digit_vars, digit_block, f_ptr, f_lits):
    """Sum over every state of a component.

    Parameters
    ----------
    n_local : int
        Number of local variables.
    lit_ptr, lits, weight, hard :
        The component's clauses in CSR form over local literals ``2*v+neg``.
    occ_ptr, occ_clause, occ_neg :
        Per local variable, the clauses it occurs in and whether negated.
    digit_ptr, digit_vars, digit_block :
        Digits of the state: the variables of each digit, and whether it is a
        block (exactly one of them true, radix ``k``) rather than one binary
        variable.
    f_ptr, f_lits :
        Conjunctions (local literals) whose probabilities are wanted.

    Returns
    -------
    log_z : float
        Log of the sum of ``exp(score)`` over the valid states (``-inf`` if none).
    marg : float64[n_local]
        P(variable true).
    best_x : int8[n_local]
        The first valid state of highest score.
    best_score : float
        Its score (sum of the weights of the satisfied soft clauses).
    fprob : float64[n_formulas]
        Probability of each conjunction.
    """
    n_clauses = weight.shape[0]
    n_digits = digit_ptr.shape[0] - 1
    soft_w = np.where(hard, 0.0, weight)
    hard_f = np.where(hard, 1.0, 0.0)
    n_formulas = f_ptr.shape[0] - 1
    x = np.zeros(n_local, dtype=np.int8)
    nsat = np.zeros(n_clauses, dtype=np.int64)
    acc = np.zeros(2)
    # start: every binary digit false, every block with its first member true
    for c in range(n_clauses):
        for k in range(lit_ptr[c], lit_ptr[c + 1]):
            if lits[k] & 1:
                nsat[c] += 1
        if nsat[c] > 0:
            if not hard[c]:
                acc[0] += weight[c]
        elif hard[c]:
            acc[1] += 1.0
    for d in range(n_digits):
        if digit_block[d]:
            _set_var(digit_vars[digit_ptr[d]], 1, x, occ_ptr, occ_clause, occ_neg,
                     nsat, soft_w, hard_f, acc)
    n_bin = 0
    for d in range(n_digits):
        if not digit_block[d]:
            n_bin += 1
    bin_vars = np.empty(n_bin, dtype=np.int64)
    blk_digits = np.empty(n_digits - n_bin, dtype=np.int64)
    i_bin = 0
    i_blk = 0
    n_outer = 1
    for d in range(n_digits):
        if digit_block[d]:
            blk_digits[i_blk] = d
            i_blk += 1
            n_outer *= digit_ptr[d + 1] - digit_ptr[d]
        else:
            bin_vars[i_bin] = digit_vars[digit_ptr[d]]
            i_bin += 1
    n_inner = 1 << n_bin
    digit = np.zeros(n_digits, dtype=np.int64)
    shift = -np.inf
    z = 0.0
    marg = np.zeros(n_local)
    fsum = np.zeros(n_formulas)
    best_x = np.zeros(n_local, dtype=np.int8)
    best_score = -np.inf
    for _ in range(n_outer):
        # the binary variables in reflected Gray-code order: one flip per state
        for i in range(n_inner):
            if i > 0:
                bit = 0
                while ((i >> bit) & 1) == 0:
                    bit += 1
                v = bin_vars[bit]
                _set_var(v, 1 - x[v], x, occ_ptr, occ_clause, occ_neg, nsat, soft_w, hard_f, acc)
            if acc[1] != 0.0:
                continue
            score = acc[0]
            if score > shift:
                scale = np.exp(shift - score) if shift > -np.inf else 0.0
                z *= scale
                marg *= scale
                fsum *= scale
                shift = score
            p = np.exp(score - shift)
            z += p
            for v in range(n_local):
                marg[v] += p * x[v]
            for f in range(n_formulas):
                ok = True
                for k in range(f_ptr[f], f_ptr[f + 1]):
                    lit = f_lits[k]
                    if x[lit >> 1] == (lit & 1):
                        ok = False
                        break
                if ok:
                    fsum[f] += p
            if score > best_score:
                best_score = score
                best_x[:] = x
        if n_bin > 0:
            # the Gray code ends with only the last bit set: flip it back to all false
            v = bin_vars[n_bin - 1]
            _set_var(v, 0, x, occ_ptr, occ_clause, occ_neg, nsat, soft_w, hard_f, acc)
        # next configuration of the blocks (odometer)
        for j in range(blk_digits.shape[0]):
            d = blk_digits[j]
            start = digit_ptr[d]
            size = digit_ptr[d + 1] - start
            old = digit[d]
            new = old + 1 if old + 1 < size else 0
            digit[d] = new
            if new == old:
                continue
            _set_var(digit_vars[start + new], 1, x, occ_ptr, occ_clause, occ_neg,
                     nsat, soft_w, hard_f, acc)
            _set_var(digit_vars[start + old], 0, x, occ_ptr, occ_clause, occ_neg,
                     nsat, soft_w, hard_f, acc)
            if new != 0:
                break
    if z == 0.0:
        return -np.inf, marg, best_x, best_score, fsum
    return shift + np.log(z), marg / z, best_x, best_score, fsum / z
