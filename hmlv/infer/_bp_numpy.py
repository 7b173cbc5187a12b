"""Pure-numpy engine of :mod:`hmlv.infer.bp`: the kernels of :mod:`hmlv.infer._bp_kernels`
vectorised over whole groups of factors, for runs too short to repay loading numba.

The formulas, the schedule and the order of every product are those of the
numba kernels (see there for the closed forms): clauses are grouped by length
into ``(n, k)`` index matrices, so the leave-one-out prefix and suffix products
are running products along the rows, multiplied in the kernels' order; blocks
are grouped by size the same way.  The two engines agree to rounding (numpy's
and LLVM's ``exp``/``log`` may differ in the last bit), and :func:`iterate` takes
and updates the same state arrays as :func:`hmlv.infer._bp_kernels.iterate`, so a
run may start here and continue there.  Two shortcuts keep the numbers
exact: a unit clause's message depends on its weight only, so it is computed
once; and once an iteration changes no factor message at all (a fixed point),
the remaining iterations would repeat it bit for bit, so they are only counted.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: the numba kernels' constants, repeated so that this module never imports numba
BIG = 500.0
MINEXP = math.log(1e-6)
SMOOTHTERM = 1e-6
LOG_PATH_WEIGHT = 12.0


@dataclass(frozen=True)
class _ClauseGroup:
    edges: np.ndarray   # int64 (n, k): edge index of each clause's literals, in order
    sign: np.ndarray    # float64 (n, k): +1 for a positive literal, -1 for a negative one
    em: np.ndarray      # float64 (n, 1): expm1(-w)
    weight: np.ndarray  # float64 (n,)
    big: np.ndarray     # int64: rows whose weight is above LOG_PATH_WEIGHT
    const: np.ndarray | None = None  # unit clauses: their message never changes


@dataclass(frozen=True)
class _BlockGroup:
    edges: np.ndarray   # int64 (n, k): block-edge index of each block's members


@dataclass(frozen=True)
class Plan:
    """The grouped index arrays of one network (built once per run)."""

    clauses: tuple[_ClauseGroup, ...]
    blocks: tuple[_BlockGroup, ...]
    all_vars: np.ndarray    # int64: edge_var then block_var (one bincount for msgprod)
    n_vars: int


def _rows_by_length(ptr: np.ndarray) -> list[tuple[int, np.ndarray]]:
    lengths = np.diff(ptr)
    out = []
    for k in np.unique(lengths).tolist():
        if k == 0:
            continue
        rows = np.flatnonzero(lengths == k)
        out.append((int(k), rows))
    return out


def make_plan(lit_ptr: np.ndarray, edge_neg: np.ndarray, weight: np.ndarray,
              block_ptr: np.ndarray, edge_var: np.ndarray, block_var: np.ndarray,
              n_vars: int) -> Plan:
    """Group clauses and blocks by length (vectorised; no loop over factors)."""
    clauses = []
    for k, rows in _rows_by_length(lit_ptr):
        edges = lit_ptr[rows][:, None] + np.arange(k, dtype=np.int64)[None, :]
        w = weight[rows]
        group = _ClauseGroup(
            edges=edges, sign=1.0 - 2.0 * edge_neg[edges].astype(np.float64),
            em=np.expm1(-w)[:, None], weight=w,
            big=np.flatnonzero(w > LOG_PATH_WEIGHT))
        if k == 1:
            # a unit clause's message depends on its weight only: the kernels' formula
            # with empty leave-one-out products (1, or log 1 = 0 on the log path)
            msg = _unit_messages(group)
            group = _ClauseGroup(group.edges, group.sign, group.em, group.weight, group.big,
                                 const=msg)
        clauses.append(group)
    blocks = []
    for k, rows in _rows_by_length(block_ptr):
        edges = block_ptr[rows][:, None] + np.arange(k, dtype=np.int64)[None, :]
        blocks.append(_BlockGroup(edges=edges))
    return Plan(tuple(clauses), tuple(blocks), np.concatenate([edge_var, block_var]),
                int(n_vars))


def _softplus(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0) + np.log1p(np.exp(-np.abs(x)))


def _clause_logodds_positive(w: np.ndarray, log_p: np.ndarray) -> np.ndarray:
    """``w - log(e^w (1-P) + P)`` for ``P = exp(log_p)`` and ``w >= 0``."""
    return -np.log(-np.expm1(log_p) + np.exp(log_p - w))


def _unit_messages(g: _ClauseGroup) -> np.ndarray:
    one = np.ones((g.edges.shape[0], 1))
    msg = -np.log(1.0 + one * one * g.em)
    if g.big.size:
        msg[g.big] = _clause_logodds_positive(g.weight[g.big][:, None],
                                              np.zeros((g.big.size, 1)))
    return msg * g.sign


def clause_messages(plan: Plan, n2f: np.ndarray, out: np.ndarray) -> None:
    """Every clause-to-variable message (log-odds) from ``n2f`` into ``out``."""
    for g in plan.clauses:
        if g.const is not None:
            out[g.edges] = g.const
            continue
        d = n2f[g.edges] * g.sign
        q = 1.0 / (1.0 + np.exp(d))
        k = q.shape[1]
        prefix = np.ones_like(q)
        if k > 1:
            np.cumprod(q[:, :-1], axis=1, out=prefix[:, 1:])
        suffix = np.ones_like(q)
        if k > 1:
            np.cumprod(q[:, :0:-1], axis=1, out=suffix[:, -2::-1])
        msg = -np.log(1.0 + prefix * suffix * g.em)
        if g.big.size:
            # large positive weights: leave-one-out sums of log P(literal false)
            db = n2f[g.edges[g.big]]
            lq = np.where(g.sign[g.big] < 0.0, -_softplus(-db), -_softplus(db))
            total = np.zeros(lq.shape[0])
            for j in range(k):
                total = total + lq[:, j]
            log_p = np.minimum(total[:, None] - lq, 0.0)
            msg[g.big] = _clause_logodds_positive(g.weight[g.big][:, None], log_p)
        out[g.edges] = msg * g.sign


def block_messages(plan: Plan, bn2f: np.ndarray, out: np.ndarray) -> None:
    """Every exactly-one block-to-member message from ``bn2f`` into ``out``."""
    for g in plan.blocks:
        k = g.edges.shape[1]
        if k == 1:
            out[g.edges] = BIG
            continue
        x = bn2f[g.edges]
        rows = np.arange(x.shape[0])
        i1 = np.argmax(x, axis=1)
        m1 = x[rows, i1]
        others = x.copy()
        others[rows, i1] = -np.inf
        i2 = np.argmax(others, axis=1)
        m2 = x[rows, i2]
        e1 = np.exp(x - m1[:, None])
        s1 = np.zeros(x.shape[0])
        for j in range(k):
            s1 = s1 + e1[:, j]
        e2 = np.exp(others - m2[:, None])
        s2 = np.zeros(x.shape[0])
        for j in range(k):
            s2 = s2 + e2[:, j]
        with np.errstate(divide="ignore"):
            lse = m1[:, None] + np.log(s1[:, None] - e1)
        lse[rows, i1] = m2 + np.log(s2)
        out[g.edges] = np.clip(-lse, -BIG, BIG)


def alchemy_belief(x: np.ndarray) -> np.ndarray:
    """Alchemy's reading of summed log-odds: clipped, then smoothed by ``1e-6``."""
    p = 1.0 / (1.0 + np.exp(-np.clip(x, MINEXP, -MINEXP)))
    return (p + SMOOTHTERM / 2.0) / (1.0 + SMOOTHTERM)


def beliefs(msgprod: np.ndarray, alchemy: bool) -> np.ndarray:
    """P(true) of every variable (as :func:`hmlv.infer._bp_kernels.beliefs`)."""
    if alchemy:
        return alchemy_belief(msgprod)
    e = np.exp(-np.abs(msgprod))
    return np.where(msgprod >= 0.0, 1.0 / (1.0 + e), e / (1.0 + e))


def _sum_messages(plan: Plan, f2n: np.ndarray, bf2n: np.ndarray) -> np.ndarray:
    return np.bincount(plan.all_vars, weights=np.concatenate([f2n, bf2n]),
                       minlength=plan.n_vars).astype(np.float64, copy=False)


def _belief_change(msgprod: np.ndarray, prev_belief: np.ndarray) -> float:
    now = alchemy_belief(msgprod)
    diff = float(np.max(np.abs(now - prev_belief))) if now.size else 0.0
    prev_belief[:] = now
    return diff


def iterate(n_steps, plan: Plan, edge_var, block_var, f2n, n2f, bf2n, bn2f, msgprod,
            new_f2n, new_bf2n, prev_belief, damping, conv_thresh, conv_iterations,
            stop_on_convergence, conv_count, first_step):
    """The numpy twin of :func:`hmlv.infer._bp_kernels.iterate` (same state, same returns)."""
    max_diff = 0.0
    max_msg = 0.0
    converged = False
    steps = 0
    paired = damping == 0.0
    for i in range(n_steps):
        steps += 1
        computed = not (paired and (first_step + i) % 2 == 0)
        if not computed:
            # an even iteration repeats the previous one's factor messages
            max_diff = 0.0
            max_msg = 0.0
        else:
            clause_messages(plan, n2f, new_f2n)
            block_messages(plan, bn2f, new_bf2n)
            if not paired:
                n2f[:] = msgprod[edge_var] - f2n
                bn2f[:] = msgprod[block_var] - bf2n
                new_f2n = (1.0 - damping) * new_f2n + damping * f2n
                new_bf2n = (1.0 - damping) * new_bf2n + damping * bf2n
            max_msg = max(float(np.max(np.abs(new_f2n - f2n), initial=0.0)),
                          float(np.max(np.abs(new_bf2n - bf2n), initial=0.0)))
            f2n[:] = new_f2n
            bf2n[:] = new_bf2n
            msgprod[:] = _sum_messages(plan, f2n, bf2n)
            if paired:
                n2f[:] = msgprod[edge_var] - f2n
                bn2f[:] = msgprod[block_var] - bf2n
            max_diff = _belief_change(msgprod, prev_belief)
        if max_diff < conv_thresh:
            conv_count += 1
        else:
            conv_count = 0
        if conv_count >= conv_iterations:
            converged = True
            if stop_on_convergence:
                break
        if paired and computed and max_msg == 0.0:
            # no factor message changed: a fixed point, and every later iteration
            # repeats this one exactly (belief change 0), so only count them
            left = n_steps - i - 1
            if stop_on_convergence:
                left = min(left, max(conv_iterations - conv_count, 0))
            steps += left
            conv_count += left
            max_diff = 0.0
            if conv_count >= conv_iterations:
                converged = True
            break
    return steps, conv_count, max_diff, max_msg, converged
