"""Pure-numpy engine of :mod:`hmlv.infer.bp`: the kernels of :mod:`hmlv.infer._bp_kernels`
vectorised over whole groups of factors, for runs too short to repay loading numba.

The formulas, the schedule and the order of every product are those of the
numba kernels (see there for the closed forms): clauses are grouped by length
into ``(k, n)`` index matrices (row ``j``: literal ``j`` of every clause, so each
row is contiguous), and the leave-one-out prefix and suffix products are built
row by row, multiplied in the kernels' order, a slice of clauses at a time;
blocks are grouped by size as ``(n, k)`` matrices.  The two engines agree to
rounding (numpy's and LLVM's ``exp``/``log`` may differ in the last bit), and
:func:`iterate` takes and updates the same state arrays as
:func:`hmlv.infer._bp_kernels.iterate` (``new_f2n``/``new_bf2n`` are scratch), so a
run may start here and continue there.  Without damping, each slice's new
messages are compared with the ones they replace and written in place, with
no whole-array copy.  Two shortcuts keep the numbers exact: a unit clause's
message depends on its weight only, so it is computed once; and once an
iteration changes no factor message at all (a fixed point), the remaining
iterations would repeat it bit for bit, so they are only counted.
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
    # one column per clause, one row per literal position: every row is contiguous
    edges: np.ndarray | None   # int64 (k, n): edge of each clause's literals, in order;
    #                            None when the group's edges are base + j*n + c
    sign: np.ndarray    # float64 (k, n): +1 for a positive literal, -1 for a negative one
    em: np.ndarray      # float64 (1, n): expm1(-w)
    weight: np.ndarray  # float64 (n,)
    big: np.ndarray     # int64: rows whose weight is above LOG_PATH_WEIGHT
    const: np.ndarray | None = None  # unit clauses: their message never changes
    base: int = -1      # first edge of a contiguous group (edges is None)

    @property
    def n(self) -> int:
        return int(self.sign.shape[1])

    def view(self, arr: np.ndarray, lo: int, hi: int) -> np.ndarray:
        """``arr[edges[:, lo:hi]]`` of a contiguous group, as a view."""
        k, n = self.sign.shape
        return arr[self.base:self.base + k * n].reshape(k, n)[:, lo:hi]

    def take(self, arr: np.ndarray, lo: int, hi: int) -> np.ndarray:
        """``arr`` at the edges of clauses ``lo:hi`` (a view when contiguous)."""
        if self.edges is None:
            return self.view(arr, lo, hi)
        return arr[self.edges[:, lo:hi]]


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
    #: with a contiguous layout, the network's edge of each plan edge (else None):
    #: the state arrays are then indexed by plan edge
    perm: np.ndarray | None = None


def _rows_by_length(ptr: np.ndarray) -> list[tuple[int, np.ndarray]]:
    lengths = np.diff(ptr)
    present = [k for k in np.flatnonzero(np.bincount(lengths)).tolist() if k] \
        if len(lengths) else []
    if len(present) == 1 and lengths.min() == present[0]:
        return [(present[0], np.arange(len(lengths), dtype=np.int64))]
    return [(k, np.flatnonzero(lengths == k)) for k in present]


def make_plan(lit_ptr: np.ndarray, edge_neg: np.ndarray, weight: np.ndarray,
              block_ptr: np.ndarray, edge_var: np.ndarray, block_var: np.ndarray,
              n_vars: int, contiguous: bool = False) -> Plan:
    """Group clauses and blocks by length (vectorised; no loop over factors).

    With ``contiguous``, the plan numbers the edges afresh so that row ``j`` of
    every group is one contiguous run (the group's clauses ordered by the
    variable of their first literal, for locality): messages are then read and
    written through views instead of gathers.  ``Plan.perm`` maps the new edge
    numbers to the network's, and the caller indexes its edge state arrays by
    the new numbers (messages per clause and variable, so the results are the
    same).
    """
    clauses = []
    perm_parts = []
    base = 0
    for k, rows in _rows_by_length(lit_ptr):
        if contiguous:
            rows = rows[np.argsort(edge_var[lit_ptr[rows]], kind="stable")]
        edges = np.arange(k, dtype=np.int64)[:, None] + lit_ptr[rows][None, :]
        w = weight[rows]
        group = _ClauseGroup(
            edges=None if contiguous else edges,
            sign=1.0 - 2.0 * edge_neg[edges].astype(np.float64),
            em=np.expm1(-w)[None, :], weight=w,
            big=np.flatnonzero(w > LOG_PATH_WEIGHT), base=base if contiguous else -1)
        if contiguous:
            perm_parts.append(edges.ravel())
            base += edges.size
        if k == 1:
            # a unit clause's message depends on its weight only: the kernels' formula
            # with empty leave-one-out products (1, or log 1 = 0 on the log path)
            msg = _unit_messages(group)
            group = _ClauseGroup(group.edges, group.sign, group.em, group.weight, group.big,
                                 const=msg, base=group.base)
        clauses.append(group)
    perm = None
    if contiguous:
        perm = (np.concatenate(perm_parts) if perm_parts else np.zeros(0, dtype=np.int64))
        edge_var = edge_var[perm]
    blocks = []
    for k, rows in _rows_by_length(block_ptr):
        edges = block_ptr[rows][:, None] + np.arange(k, dtype=np.int64)[None, :]
        blocks.append(_BlockGroup(edges=edges))
    return Plan(tuple(clauses), tuple(blocks), np.concatenate([edge_var, block_var]),
                int(n_vars), perm)


def _softplus(x: np.ndarray) -> np.ndarray:
    return np.maximum(x, 0.0) + np.log1p(np.exp(-np.abs(x)))


def _clause_logodds_positive(w: np.ndarray, log_p: np.ndarray) -> np.ndarray:
    """``w - log(e^w (1-P) + P)`` for ``P = exp(log_p)`` and ``w >= 0``."""
    return -np.log(-np.expm1(log_p) + np.exp(log_p - w))


def _unit_messages(g: _ClauseGroup) -> np.ndarray:
    msg = -np.log(1.0 + g.em)  # empty leave-one-out products: 1 * 1 * em
    if g.big.size:
        msg[:, g.big] = _clause_logodds_positive(g.weight[g.big][None, :],
                                                 np.zeros((1, g.big.size)))
    return msg * g.sign


#: clauses per slice of a group: the slice's temporaries stay in the processor's cache
_CHUNK = 65536


def _slice_messages(g: _ClauseGroup, n2f: np.ndarray, lo: int, hi: int) -> np.ndarray:
    """The messages of clauses ``lo:hi`` of group ``g`` (one row per literal position).

    The leave-one-out products are built row by row in the kernels' order (prefix
    from the left, suffix from the right, then prefix * suffix * em).
    """
    sign = g.sign[:, lo:hi]
    q = g.take(n2f, lo, hi) * sign
    np.exp(q, out=q)
    q += 1.0
    np.divide(1.0, q, out=q)  # P(literal false)
    k = q.shape[0]
    ps = np.empty_like(q)
    ps[0] = 1.0
    for j in range(1, k):
        np.multiply(ps[j - 1], q[j - 1], out=ps[j])
    if k > 1:
        suffix = q[k - 1].copy()
        for j in range(k - 2, -1, -1):
            ps[j] *= suffix
            if j:
                suffix *= q[j]
    ps *= g.em[:, lo:hi]
    ps += 1.0
    np.log(ps, out=ps)
    big = g.big[np.searchsorted(g.big, lo):np.searchsorted(g.big, hi)] - lo
    if big.size:
        # large positive weights: leave-one-out sums of log P(literal false)
        db = g.take(n2f, lo, hi)[:, big]
        lq = np.where(sign[:, big] < 0.0, -_softplus(-db), -_softplus(db))
        total = np.zeros(lq.shape[1])
        for j in range(k):
            total = total + lq[j]
        log_p = np.minimum(total[None, :] - lq, 0.0)
        ps[:, big] = -_clause_logodds_positive(g.weight[lo:hi][big][None, :], log_p)
    ps *= sign
    np.negative(ps, out=ps)
    return ps


def clause_messages(plan: Plan, n2f: np.ndarray, out: np.ndarray) -> float:
    """Every clause-to-variable message (log-odds) from ``n2f`` into ``out``.

    Per group of clauses of ``k`` literals, row ``j`` holds literal ``j`` of every
    clause, handled a cache-sized slice of clauses at a time.  Returns the
    largest change of a message from what ``out`` held before.
    """
    change = 0.0
    for g in plan.clauses:
        n = g.n
        for lo in range(0, n, _CHUNK):
            hi = min(lo + _CHUNK, n)
            msg = g.const[:, lo:hi] if g.const is not None else _slice_messages(g, n2f, lo, hi)
            if g.edges is None:
                view = g.view(out, lo, hi)
                change = max(change, _largest_change(msg, view))
                view[...] = msg
            else:
                edges = g.edges[:, lo:hi]
                change = max(change, _largest_change(msg, out[edges]))
                out[edges] = msg
    return change


def block_messages(plan: Plan, bn2f: np.ndarray, out: np.ndarray) -> float:
    """Every exactly-one block-to-member message from ``bn2f`` into ``out``; returns the
    largest change of a message from what ``out`` held before."""
    change = 0.0
    for g in plan.blocks:
        k = g.edges.shape[1]
        if k == 1:
            change = max(change, _largest_change(np.full(g.edges.shape, BIG), out[g.edges]))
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
        msg = np.clip(-lse, -BIG, BIG)
        change = max(change, _largest_change(msg, out[g.edges]))
        out[g.edges] = msg
    return change


def alchemy_belief(x: np.ndarray) -> np.ndarray:
    """Alchemy's reading of summed log-odds: clipped, then smoothed by ``1e-6``."""
    p = np.clip(x, MINEXP, -MINEXP)
    np.negative(p, out=p)
    np.exp(p, out=p)
    p += 1.0
    np.divide(1.0, p, out=p)
    p += SMOOTHTERM / 2.0
    p /= 1.0 + SMOOTHTERM
    return p


def beliefs(msgprod: np.ndarray, alchemy: bool) -> np.ndarray:
    """P(true) of every variable (as :func:`hmlv.infer._bp_kernels.beliefs`)."""
    if alchemy:
        return alchemy_belief(msgprod)
    e = np.exp(-np.abs(msgprod))
    return np.where(msgprod >= 0.0, 1.0 / (1.0 + e), e / (1.0 + e))


def _sum_messages(plan: Plan, f2n: np.ndarray, bf2n: np.ndarray) -> np.ndarray:
    weights = np.concatenate([f2n, bf2n]) if len(bf2n) else f2n
    return np.bincount(plan.all_vars, weights=weights,
                       minlength=plan.n_vars).astype(np.float64, copy=False)


def _largest_change(new: np.ndarray, old: np.ndarray) -> float:
    """``max |new - old|`` (0 for empty arrays)."""
    if not new.size:
        return 0.0
    d = new - old
    return max(float(d.max()), -float(d.min()))


def _belief_change(msgprod: np.ndarray, prev_belief: np.ndarray) -> float:
    now = alchemy_belief(msgprod)
    diff = _largest_change(now, prev_belief)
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
        step_diff = None
        if not computed:
            # an even iteration repeats the previous one's factor messages: its belief
            # change, 0, counts as Alchemy counts it; the change reported stays the
            # last computed iteration's
            step_diff = 0.0
        elif paired:
            # the new factor messages go straight into f2n (new_f2n is only scratch),
            # each slice compared with the message it replaces
            max_msg = max(clause_messages(plan, n2f, f2n), block_messages(plan, bn2f, bf2n))
            msgprod[:] = _sum_messages(plan, f2n, bf2n)
            np.take(msgprod, edge_var, out=n2f)
            n2f -= f2n
            np.take(msgprod, block_var, out=bn2f)
            bn2f -= bf2n
            max_diff = _belief_change(msgprod, prev_belief)
        else:
            clause_messages(plan, n2f, new_f2n)
            block_messages(plan, bn2f, new_bf2n)
            n2f[:] = msgprod[edge_var] - f2n
            bn2f[:] = msgprod[block_var] - bf2n
            new_f2n = (1.0 - damping) * new_f2n + damping * f2n
            new_bf2n = (1.0 - damping) * new_bf2n + damping * bf2n
            max_msg = max(_largest_change(new_f2n, f2n), _largest_change(new_bf2n, bf2n))
            f2n[:] = new_f2n
            bf2n[:] = new_bf2n
            msgprod[:] = _sum_messages(plan, f2n, bf2n)
            max_diff = _belief_change(msgprod, prev_belief)
        if (max_diff if step_diff is None else step_diff) < conv_thresh:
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
