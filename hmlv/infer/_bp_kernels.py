"""Numba kernels of :mod:`hmlv.infer.bp`: closed-form messages over the CSR arrays.

Every message is a log-odds number: ``log m(true) - log m(false)``, which is
how Alchemy stores them too (its ``[0]`` entry is always normalised to 0).

Clause factor ``c`` (potential ``e^w`` when satisfied, 1 otherwise) to the
variable of its literal ``i``: with ``P`` the product over the other literals
of the probability that the literal is false (from their variable-to-factor
messages)::

    g = w - log(e^w (1 - P) + P)   (log-odds for "literal i true")

and the message to the variable is ``g`` for a positive literal, ``-g`` for a
negative one.  The leave-one-out products ``P`` come from prefix and suffix
products over the clause's literals (no division, so a zero factor is
harmless); for weights above ``LOG_PATH_WEIGHT`` they are leave-one-out sums
of ``log P(literal false)`` instead, so that ``1 - P`` keeps its accuracy.

Block factor (exactly one member true) to member ``i``: with ``d_j`` the
members' variable-to-factor log-odds, the message is ``-log sum_{j != i} e^{d_j}``
(``+BIG`` for a block of one variable).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

#: stands in for an infinite log-odds message (a forced value)
BIG = 500.0
#: Alchemy's node-belief clipping: log(1e-6) (``infer/node.h``)
MINEXP = math.log(1e-6)
#: Alchemy's belief smoothing term (``infer/node.h``)
SMOOTHTERM = 1e-6
#: above this clause weight the messages are computed in the log domain
LOG_PATH_WEIGHT = 12.0


@njit(cache=True, inline="always")
def _softplus(x):
    if x > 0.0:
        return x + math.log1p(math.exp(-x))
    return math.log1p(math.exp(x))


@njit(cache=True, inline="always")
def _clause_logodds(w, log_p):
    """``w - log(e^w (1-P) + P)`` for ``P = exp(log_p)``, accurately for any sign of w."""
    if w >= 0.0:
        return -math.log(-math.expm1(log_p) + math.exp(log_p - w))
    return -math.log1p(math.exp(log_p) * math.expm1(-w))


@njit(cache=True, inline="always")
def belief(x, alchemy):
    """P(true) from the summed log-odds ``x`` (Alchemy's clipping and smoothing if asked)."""
    if alchemy:
        if x < MINEXP:
            x = MINEXP
        elif x > -MINEXP:
            x = -MINEXP
        p = 1.0 / (1.0 + math.exp(-x))
        return (p + SMOOTHTERM / 2.0) / (1.0 + SMOOTHTERM)
    if x >= 0.0:
        return 1.0 / (1.0 + math.exp(-x))
    e = math.exp(x)
    return e / (1.0 + e)


@njit(cache=True)
def _clause_messages(lit_ptr, edge_neg, weight, n2f, out, work):
    n_clauses = weight.shape[0]
    for c in range(n_clauses):
        start = lit_ptr[c]
        end = lit_ptr[c + 1]
        w = weight[c]
        if w > LOG_PATH_WEIGHT:
            # large positive weight: P close to 1 needs 1 - P to full relative accuracy
            total = 0.0
            for e in range(start, end):
                d = n2f[e]
                lq = -_softplus(-d) if edge_neg[e] else -_softplus(d)
                work[e] = lq
                total += lq
            for e in range(start, end):
                log_p = total - work[e]
                if log_p > 0.0:
                    log_p = 0.0
                g = _clause_logodds(w, log_p)
                out[e] = -g if edge_neg[e] else g
            continue
        # leave-one-out products of P(literal false) by prefix and suffix products
        em = math.expm1(-w)
        prefix = 1.0
        for e in range(start, end):
            d = n2f[e] * (1.0 - 2.0 * edge_neg[e])
            q = 1.0 / (1.0 + math.exp(d))
            work[e] = q
            out[e] = prefix
            prefix *= q
        suffix = 1.0
        for e in range(end - 1, start - 1, -1):
            # log(1 + x) rather than log1p: the absolute error (1e-16) is what matters
            g = -math.log(1.0 + out[e] * suffix * em)
            out[e] = -g if edge_neg[e] else g
            suffix *= work[e]


@njit(cache=True)
def _block_messages(block_ptr, bn2f, out):
    n_blocks = block_ptr.shape[0] - 1
    for b in range(n_blocks):
        start = block_ptr[b]
        end = block_ptr[b + 1]
        if end - start == 1:
            out[start] = BIG
            continue
        # the two largest inputs, for leave-one-out log-sum-exp without cancellation
        i1 = start
        for e in range(start + 1, end):
            if bn2f[e] > bn2f[i1]:
                i1 = e
        m1 = bn2f[i1]
        i2 = -1
        for e in range(start, end):
            if e != i1 and (i2 < 0 or bn2f[e] > bn2f[i2]):
                i2 = e
        m2 = bn2f[i2]
        s1 = 0.0
        s2 = 0.0
        for e in range(start, end):
            s1 += math.exp(bn2f[e] - m1)
            if e != i1:
                s2 += math.exp(bn2f[e] - m2)
        for e in range(start, end):
            if e == i1:
                lse = m2 + math.log(s2)
            else:
                rest = s1 - math.exp(bn2f[e] - m1)
                lse = m1 + math.log(rest)
            msg = -lse
            if msg > BIG:
                msg = BIG
            elif msg < -BIG:
                msg = -BIG
            out[e] = msg


@njit(cache=True)
def _belief_change(msgprod, prev_belief):
    """Largest change of Alchemy's belief reading; updates ``prev_belief``."""
    max_diff = 0.0
    for v in range(msgprod.shape[0]):
        now = belief(msgprod[v], True)
        diff = abs(now - prev_belief[v])
        prev_belief[v] = now
        if diff > max_diff:
            max_diff = diff
    return max_diff


@njit(cache=True)
def _paired_step(lit_ptr, edge_var, edge_neg, weight, block_ptr, block_var, f2n, n2f, bf2n,
                 bn2f, msgprod, new_f2n, new_bf2n, logq):
    """Factor messages from ``n2f``, beliefs, then the next ``n2f``; returns max change."""
    _clause_messages(lit_ptr, edge_neg, weight, n2f, new_f2n, logq)
    _block_messages(block_ptr, bn2f, new_bf2n)
    max_msg = 0.0
    msgprod[:] = 0.0
    for e in range(f2n.shape[0]):
        change = abs(new_f2n[e] - f2n[e])
        if change > max_msg:
            max_msg = change
        f2n[e] = new_f2n[e]
        msgprod[edge_var[e]] += f2n[e]
    for e in range(bf2n.shape[0]):
        change = abs(new_bf2n[e] - bf2n[e])
        if change > max_msg:
            max_msg = change
        bf2n[e] = new_bf2n[e]
        msgprod[block_var[e]] += bf2n[e]
    for e in range(f2n.shape[0]):
        n2f[e] = msgprod[edge_var[e]] - f2n[e]
    for e in range(bf2n.shape[0]):
        bn2f[e] = msgprod[block_var[e]] - bf2n[e]
    return max_msg


@njit(cache=True)
def iterate(n_steps, lit_ptr, edge_var, edge_neg, weight, block_ptr, block_var,
            f2n, n2f, bf2n, bn2f, msgprod, new_f2n, new_bf2n, logq, prev_belief,
            damping, conv_thresh, conv_iterations, stop_on_convergence, conv_count,
            first_step):
    """Run up to ``n_steps`` synchronous (flooding) iterations in Alchemy's order.

    Each iteration computes every factor-to-variable message from the previous
    variable-to-factor messages and every variable-to-factor message from the
    previous factor-to-variable messages, then swaps both in (``infer/bp.h``).
    The arrays are updated in place; ``prev_belief`` holds Alchemy's reading
    of every belief after the previous iteration (0.5 before the first).
    ``first_step`` is the 1-based number of the first iteration of this call.

    Without damping, this schedule from all-zero messages splits into two
    identical interleaved sequences: the factor messages of iteration ``2k``
    equal those of ``2k-1`` (Alchemy's log shows a belief change of exactly 0
    on every even iteration).  The kernel then does the work only on odd
    iterations, as one factor update followed by one variable update, and
    gives exactly Alchemy's messages at half the cost.

    Returns
    -------
    (steps done, consecutive iterations below the threshold, max belief change
    and max factor-message change of the last iteration computed (without
    damping, the last odd one), converged flag)
    """
    n_edges = f2n.shape[0]
    n_bedges = bf2n.shape[0]
    max_diff = 0.0
    max_msg = 0.0
    converged = False
    steps = 0
    paired = damping == 0.0
    for i in range(n_steps):
        steps += 1
        if paired:
            if (first_step + i) % 2 == 0:
                # an even iteration repeats the previous one's factor messages: its
                # belief change, 0, counts as Alchemy counts it, but the change
                # reported stays the last computed iteration's
                step_diff = 0.0
            else:
                max_msg = _paired_step(lit_ptr, edge_var, edge_neg, weight, block_ptr,
                                       block_var, f2n, n2f, bf2n, bn2f, msgprod, new_f2n,
                                       new_bf2n, logq)
                max_diff = _belief_change(msgprod, prev_belief)
                step_diff = max_diff
            if step_diff < conv_thresh:
                conv_count += 1
            else:
                conv_count = 0
            if conv_count >= conv_iterations:
                converged = True
                if stop_on_convergence:
                    break
            continue
        _clause_messages(lit_ptr, edge_neg, weight, n2f, new_f2n, logq)
        _block_messages(block_ptr, bn2f, new_bf2n)
        for e in range(n_edges):
            n2f[e] = msgprod[edge_var[e]] - f2n[e]
        for e in range(n_bedges):
            bn2f[e] = msgprod[block_var[e]] - bf2n[e]
        max_msg = 0.0
        for e in range(n_edges):
            new = new_f2n[e]
            if damping > 0.0:
                new = (1.0 - damping) * new + damping * f2n[e]
            change = abs(new - f2n[e])
            if change > max_msg:
                max_msg = change
            f2n[e] = new
        for e in range(n_bedges):
            new = new_bf2n[e]
            if damping > 0.0:
                new = (1.0 - damping) * new + damping * bf2n[e]
            change = abs(new - bf2n[e])
            if change > max_msg:
                max_msg = change
            bf2n[e] = new
        msgprod[:] = 0.0
        for e in range(n_edges):
            msgprod[edge_var[e]] += f2n[e]
        for e in range(n_bedges):
            msgprod[block_var[e]] += bf2n[e]
        max_diff = _belief_change(msgprod, prev_belief)
        if max_diff < conv_thresh:
            conv_count += 1
        else:
            conv_count = 0
        if conv_count >= conv_iterations:
            converged = True
            if stop_on_convergence:
                break
    return steps, conv_count, max_diff, max_msg, converged


@njit(cache=True)
def beliefs(msgprod, alchemy):
    """P(true) of every variable."""
    out = np.empty(msgprod.shape[0])
    for v in range(msgprod.shape[0]):
        out[v] = belief(msgprod[v], alchemy)
    return out
