"""Numba kernels of :mod:`hmlv.infer.gibbs`: one chain's state and its sweeps.

A chain is a 0/1 vector ``x`` and the true-literal count ``nsat`` of every
clause.  Variables outside blocks are resampled one at a time from their
conditional; a block is resampled as one multi-valued variable (which member
is true).  Hard clauses carry a large finite weight.  Random numbers come
from numba's generator, seeded once per run by :func:`seed`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def seed(value):
    """Seed numba's random generator (drawn from the caller's numpy Generator)."""
    np.random.seed(value)


@njit(cache=True, inline="always")
def _assign(v, val, x, nsat, occ_ptr, occ):
    """Set variable ``v`` and keep the clauses' true-literal counts ``nsat`` current."""
    if x[v] == val:
        return
    x[v] = val
    neg_start = occ_ptr[2 * v + 1]
    up = 1 if val == 1 else -1
    for k in range(occ_ptr[2 * v], neg_start):
        nsat[occ[k]] += up
    for k in range(neg_start, occ_ptr[2 * v + 2]):
        nsat[occ[k]] -= up


@njit(cache=True, inline="always")
def _flip(v, x, nsat, occ_ptr, occ, weight):
    """Flip variable ``v`` (keeping ``nsat`` current); return the change of the score.

    The score is the sum of the weights of the satisfied clauses, so the
    returned value is ``log P(after) - log P(before)``.  Counting transitions
    clause by clause keeps clauses with both ``v`` and ``!v`` right.
    """
    up = 1 if x[v] == 0 else -1
    x[v] = 1 - x[v]
    neg_start = occ_ptr[2 * v + 1]
    change = 0.0
    for k in range(occ_ptr[2 * v], occ_ptr[2 * v + 2]):
        c = occ[k]
        before = nsat[c]
        after = before + (up if k < neg_start else -up)
        nsat[c] = after
        change += weight[c] * ((1.0 if after > 0 else 0.0) - (1.0 if before > 0 else 0.0))
    return change


@njit(cache=True)
def _set_var(v, val, x, nsat, occ_ptr, occ, hard, viol, viol_pos, n_viol):
    """Set variable ``v``; keeps ``nsat`` and the list of broken hard clauses current.

    ``n_viol`` is a one-element array holding the list's length.
    """
    if x[v] == val:
        return
    x[v] = val
    pos_start = occ_ptr[2 * v]
    neg_start = occ_ptr[2 * v + 1]
    end = occ_ptr[2 * v + 2]
    for k in range(pos_start, end):
        c = occ[k]
        negated = k >= neg_start
        now_true = (val == 1) != negated
        if now_true:
            nsat[c] += 1
            if nsat[c] == 1 and hard[c]:
                # remove c from the broken list
                i = viol_pos[c]
                last = viol[n_viol[0] - 1]
                viol[i] = last
                viol_pos[last] = i
                viol_pos[c] = -1
                n_viol[0] -= 1
        else:
            nsat[c] -= 1
            if nsat[c] == 0 and hard[c]:
                viol[n_viol[0]] = c
                viol_pos[c] = n_viol[0]
                n_viol[0] += 1


@njit(cache=True, inline="always")
def _gain(v, x, nsat, occ_ptr, occ, weight):
    """Weight change of ``v`` true against ``v`` false, others fixed (WalkSAT's greedy pick).

    Approximate for a clause holding both ``v`` and ``!v``; sampling uses :func:`_flip`.
    """
    pos_start = occ_ptr[2 * v]
    neg_start = occ_ptr[2 * v + 1]
    end = occ_ptr[2 * v + 2]
    gain = 0.0
    for k in range(pos_start, end):
        c = occ[k]
        negated = k >= neg_start
        own = 1 if ((x[v] == 1) != negated) else 0
        if nsat[c] - own > 0:
            continue
        if negated:
            gain -= weight[c]
        else:
            gain += weight[c]
    return gain


@njit(cache=True)
def init_chain(x, nsat, lit_ptr, lits, occ_ptr, occ, weight, hard, block_ptr, block_vars,
               var_block, max_flips, noise):
    """Random start respecting blocks, then a WalkSAT walk on the broken hard clauses.

    Returns the number of hard clauses still broken.
    """
    n_vars = x.shape[0]
    n_clauses = nsat.shape[0]
    for v in range(n_vars):
        x[v] = 0
        if var_block[v] < 0 and np.random.random() < 0.5:
            x[v] = 1
    n_blocks = block_ptr.shape[0] - 1
    for b in range(n_blocks):
        size = block_ptr[b + 1] - block_ptr[b]
        x[block_vars[block_ptr[b] + np.random.randint(size)]] = 1
    viol = np.empty(n_clauses, dtype=np.int64)
    viol_pos = np.full(n_clauses, -1, dtype=np.int64)
    n_viol = np.zeros(1, dtype=np.int64)
    for c in range(n_clauses):
        count = 0
        for k in range(lit_ptr[c], lit_ptr[c + 1]):
            lit = lits[k]
            if (x[lit >> 1] == 1) != ((lit & 1) == 1):
                count += 1
        nsat[c] = count
        if count == 0 and hard[c]:
            viol[n_viol[0]] = c
            viol_pos[c] = n_viol[0]
            n_viol[0] += 1
    for _ in range(max_flips):
        if n_viol[0] == 0:
            break
        c = viol[np.random.randint(n_viol[0])]
        start = lit_ptr[c]
        size = lit_ptr[c + 1] - start
        if np.random.random() < noise:
            k = start + np.random.randint(size)
        else:
            k = start
            best = -np.inf
            for j in range(start, start + size):
                g = _gain(lits[j] >> 1, x, nsat, occ_ptr, occ, weight)
                if lits[j] & 1:
                    g = -g
                if g > best:
                    best = g
                    k = j
        lit = lits[k]
        v = lit >> 1
        b = var_block[v]
        if b < 0:
            _set_var(v, 1 - x[v], x, nsat, occ_ptr, occ, hard, viol, viol_pos, n_viol)
            continue
        bstart = block_ptr[b]
        bsize = block_ptr[b + 1] - bstart
        if bsize == 1:
            continue
        if lit & 1:
            # v is the true member: move the block's truth to another member
            j = block_vars[bstart + np.random.randint(bsize - 1)]
            if j == v:
                j = block_vars[bstart + bsize - 1]
            _set_var(v, 0, x, nsat, occ_ptr, occ, hard, viol, viol_pos, n_viol)
            _set_var(j, 1, x, nsat, occ_ptr, occ, hard, viol, viol_pos, n_viol)
        else:
            for j in range(bstart, bstart + bsize):
                _set_var(block_vars[j], 0, x, nsat, occ_ptr, occ, hard, viol, viol_pos, n_viol)
            _set_var(v, 1, x, nsat, occ_ptr, occ, hard, viol, viol_pos, n_viol)
    return n_viol[0]


@njit(cache=True)
def count_true_literals(x, nsat, lit_ptr, lits):
    """Fill ``nsat`` for the state ``x``; return how many clauses it leaves unsatisfied."""
    broken = 0
    for c in range(nsat.shape[0]):
        count = 0
        for k in range(lit_ptr[c], lit_ptr[c + 1]):
            lit = lits[k]
            if (x[lit >> 1] == 1) != ((lit & 1) == 1):
                count += 1
        nsat[c] = count
        if count == 0:
            broken += 1
    return broken


@njit(cache=True)
def sweeps(n_sweeps, count, x, nsat, occ_ptr, occ, weight, block_ptr, block_vars,
           var_block, counts, f_ptr, f_lits, f_counts):
    """Run ``n_sweeps`` Gibbs sweeps (blocks first, then the other variables in order).

    When ``count`` is true, ``counts[v]`` is incremented after each sweep in
    which ``v`` is true, and ``f_counts[f]`` after each sweep in which the
    conjunction of literals ``f_lits[f_ptr[f]:f_ptr[f+1]]`` holds.
    """
    n_vars = x.shape[0]
    n_blocks = block_ptr.shape[0] - 1
    max_size = 1
    for b in range(n_blocks):
        size = block_ptr[b + 1] - block_ptr[b]
        if size > max_size:
            max_size = size
    gains = np.empty(max_size)
    for _ in range(n_sweeps):
        for b in range(n_blocks):
            start = block_ptr[b]
            size = block_ptr[b + 1] - start
            for j in range(start, start + size):
                _assign(block_vars[j], 0, x, nsat, occ_ptr, occ)
            top = -np.inf
            for j in range(size):
                member = block_vars[start + j]
                gains[j] = _flip(member, x, nsat, occ_ptr, occ, weight)
                _assign(member, 0, x, nsat, occ_ptr, occ)
                if gains[j] > top:
                    top = gains[j]
            total = 0.0
            for j in range(size):
                gains[j] = math.exp(gains[j] - top)
                total += gains[j]
            r = np.random.random() * total
            chosen = size - 1
            acc = 0.0
            for j in range(size):
                acc += gains[j]
                if r < acc:
                    chosen = j
                    break
            _assign(block_vars[start + chosen], 1, x, nsat, occ_ptr, occ)
        for v in range(n_vars):
            if var_block[v] >= 0:
                continue
            # flip, then keep the new value with its conditional probability
            g = _flip(v, x, nsat, occ_ptr, occ, weight)
            if g >= 0.0:
                p_keep = 1.0 / (1.0 + math.exp(-g))
            else:
                e = math.exp(g)
                p_keep = e / (1.0 + e)
            if np.random.random() >= p_keep:
                _flip(v, x, nsat, occ_ptr, occ, weight)
        if count:
            for v in range(n_vars):
                counts[v] += x[v]
            for f in range(f_ptr.shape[0] - 1):
                holds = True
                for k in range(f_ptr[f], f_ptr[f + 1]):
                    if x[f_lits[k] >> 1] == (f_lits[k] & 1):
                        holds = False
                        break
                if holds:
                    f_counts[f] += 1
