"""numba kernels for the inference inside discriminative learning.

* :func:`mcsat_counts`: MC-SAT (Poon & Domingos 2006).  Each step keeps every
  satisfied clause of positive weight with probability ``1 - exp(-w)`` (every
  unsatisfied clause of negative weight with ``1 - exp(w)``; hard clauses
  always), then moves through the states that respect the kept clauses with
  single-variable flips accepted only when every kept clause still holds (a
  symmetric proposal restricted to the slice, so the uniform distribution on
  the slice is left invariant), and optionally with pair moves (two variables
  of one clause flipped together, also symmetric).  Returns the per-parameter
  counts of every sample, for the gradient and the Hessian-vector products.
  :func:`mcsat_chains` runs several chains in one call (same draws as one
  call per chain).  Speed: a single flip is checked before any count changes
  (one read of the variable's clauses when it is refused); a pair move is dropped before any count
  changes when a clause of one atom without the other surely breaks; the
  proposals draw one uniform each (``rng.integers`` costs ~40 ns in numba).
* :func:`maxwalksat`: MaxWalkSAT (Kautz et al. 1997) for the MAP state voted
  perceptron follows.

Clauses are CSR (``lit_ptr``, ``lits`` with ``lit = 2*var + negated``);
``occ_ptr``/``occ`` list the clauses of each literal.  Randomness comes only
from the ``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import numba
import numpy as np

__all__ = ["mcsat_counts", "mcsat_chains", "maxwalksat"]


@numba.njit(cache=True)
def _true_counts(state, lit_ptr, lits, n_clauses):
    ntrue = np.zeros(n_clauses, dtype=np.int32)
    for c in range(n_clauses):
        k = 0
        for j in range(lit_ptr[c], lit_ptr[c + 1]):
            lit = lits[j]
            if state[lit >> 1] != (lit & 1):
                k += 1
        ntrue[c] = k
    return ntrue


@numba.njit(cache=True)
def _restart(rng, state, lit_ptr, lits, occ_ptr, occ, selected, walk_steps, noise):
    """SampleSAT-style jump: WalkSAT from a random state to a solution of the kept clauses.

    Returns True (and overwrites ``state``) when a solution was found.
    """
    n_clauses = lit_ptr.shape[0] - 1
    goal = np.zeros(n_clauses)
    no_hard = np.zeros(n_clauses, dtype=np.bool_)
    for c in range(n_clauses):
        if selected[c] == 1:
            goal[c] = 1.0
        elif selected[c] == 2:
            goal[c] = -1.0
    trial = np.empty_like(state)
    for v in range(state.shape[0]):
        trial[v] = 1 if rng.random() < 0.5 else 0
    for c in range(n_clauses):   # kept unit clauses fix their atom (SampleSAT's propagation)
        if selected[c] != 0 and lit_ptr[c + 1] - lit_ptr[c] == 1:
            lit = lits[lit_ptr[c]]
            want_true = selected[c] == 1
            trial[lit >> 1] = (1 - (lit & 1)) if want_true else (lit & 1)
    best = maxwalksat(rng, trial, lit_ptr, lits, occ_ptr, occ, goal, no_hard, walk_steps, noise)
    ntrue = _true_counts(best, lit_ptr, lits, n_clauses)
    for c in range(n_clauses):
        if (selected[c] == 1 and ntrue[c] == 0) or (selected[c] == 2 and ntrue[c] > 0):
            return False
    state[:] = best
    return True


@numba.njit(cache=True, inline="always")
def _apply(v, state, ntrue, occ_ptr, occ):
    """Flip variable ``v`` and update the true-literal counts (its own inverse)."""
    t_lit = 2 * v + (1 - state[v])
    f_lit = t_lit ^ 1
    for j in range(occ_ptr[t_lit], occ_ptr[t_lit + 1]):
        ntrue[occ[j]] -= 1
    for j in range(occ_ptr[f_lit], occ_ptr[f_lit + 1]):
        ntrue[occ[j]] += 1
    state[v] = 1 - state[v]


@numba.njit(cache=True, inline="always")
def _below(rng, n):
    """A uniform integer in [0, n) (cheaper than ``rng.integers`` inside numba)."""
    return min(int(rng.random() * n), n - 1)


@numba.njit(cache=True, inline="always")
def _broken_by(v, state, ntrue, occ_ptr, occ, selected):
    """Whether the flip of ``v`` just made violated a kept clause that holds ``v``.

    A kept-satisfied clause can only break where ``v``'s literal went false, a
    kept-unsatisfied one only where it went true, so each list is checked for
    one condition.  Exact in every case:
    the counts are the ones after the flip (of one variable or of a pair).
    """
    lost = 2 * v + state[v]          # the literal of v that was true before the flip
    for j in range(occ_ptr[lost], occ_ptr[lost + 1]):
        c = occ[j]
        if selected[c] == 1 and ntrue[c] == 0:
            return True
    gained = lost ^ 1
    for j in range(occ_ptr[gained], occ_ptr[gained + 1]):
        c = occ[j]
        if selected[c] == 2 and ntrue[c] > 0:
            return True
    return False


@numba.njit(cache=True, inline="always")
def _flip_pair_or_undo(a, b, state, ntrue, occ_ptr, occ, selected):
    """Flip atoms ``a`` and ``b`` together; flip both back if that breaks a selected clause."""
    _apply(a, state, ntrue, occ_ptr, occ)
    _apply(b, state, ntrue, occ_ptr, occ)
    if (_broken_by(a, state, ntrue, occ_ptr, occ, selected)
            or _broken_by(b, state, ntrue, occ_ptr, occ, selected)):
        _apply(b, state, ntrue, occ_ptr, occ)
        _apply(a, state, ntrue, occ_ptr, occ)


@numba.njit(cache=True, inline="always")
def _flip_keeps(v, state, ntrue, occ_ptr, occ, selected):
    """Whether flipping ``v`` keeps every kept clause as kept, without flipping it.

    Exact for a variable no clause holds twice (every count it touches moves by one).
    """
    t_lit = 2 * v + (1 - state[v])
    for j in range(occ_ptr[t_lit], occ_ptr[t_lit + 1]):
        c = occ[j]
        if selected[c] == 1 and ntrue[c] == 1:
            return False
    f_lit = t_lit ^ 1
    for j in range(occ_ptr[f_lit], occ_ptr[f_lit + 1]):
        if selected[occ[j]] == 2:
            return False
    return True


@numba.njit(cache=True, inline="always")
def _holds(c, v, lit_ptr, lits):
    for j in range(lit_ptr[c], lit_ptr[c + 1]):
        if lits[j] >> 1 == v:
            return True
    return False


@numba.njit(cache=True, inline="always")
def _pair_may_keep(u, v, state, ntrue, lit_ptr, lits, occ_ptr, occ, selected):
    """False when flipping ``u`` and ``v`` surely breaks a kept clause of ``u`` without ``v``.

    For a variable no clause holds twice; it reads ``u``'s clauses only and
    stops at the first sure break, so most doomed pair moves cost little.
    True does not promise the move is accepted (clauses holding both decide).
    """
    t_lit = 2 * u + (1 - state[u])
    for j in range(occ_ptr[t_lit], occ_ptr[t_lit + 1]):
        c = occ[j]
        if selected[c] == 1 and ntrue[c] == 1 and not _holds(c, v, lit_ptr, lits):
            return False
    f_lit = t_lit ^ 1
    for j in range(occ_ptr[f_lit], occ_ptr[f_lit + 1]):
        c = occ[j]
        if selected[c] == 2 and not _holds(c, v, lit_ptr, lits):
            return False
    return True


@numba.njit(cache=True)
def _single_vars(n_vars, lit_ptr, lits):
    """True for every variable that no clause holds twice (as ``v v ...`` or ``v v !v``)."""
    single = np.ones(n_vars, dtype=np.bool_)
    for c in range(lit_ptr.shape[0] - 1):
        for j in range(lit_ptr[c], lit_ptr[c + 1]):
            for k in range(j + 1, lit_ptr[c + 1]):
                if lits[j] >> 1 == lits[k] >> 1:
                    single[lits[j] >> 1] = False
    return single


@numba.njit(cache=True)
def _clause_kinds(weight, hard):
    """Per clause: 0 never kept (weight 0), 1 hard, 2 positive weight, 3 negative weight."""
    kind = np.zeros(weight.shape[0], dtype=np.int8)
    for c in range(weight.shape[0]):
        if hard[c]:
            kind[c] = 1
        elif weight[c] > 0.0:
            kind[c] = 2
        elif weight[c] < 0.0:
            kind[c] = 3
    return kind


@numba.njit(cache=True)
def _mcsat_chain(rng, state, out, row0, n_samples, n_burn, sweeps, walk_steps, pair_moves,
                 lit_ptr, lits, occ_ptr, occ, param, coef, block_of, block_ptr, block_vars,
                 kind, keep_prob, multi, single, selected):
    """One chain of :func:`mcsat_counts`: its samples go to rows ``row0 ...`` of ``out``."""
    n_clauses = lit_ptr.shape[0] - 1
    n_vars = state.shape[0]
    ntrue = _true_counts(state, lit_ptr, lits, n_clauses)
    n_multi = multi.shape[0]
    for step in range(n_burn + n_samples):
        for c in range(n_clauses):
            k = kind[c]
            sel = 0
            if k == 2:
                if ntrue[c] > 0 and rng.random() < keep_prob[c]:
                    sel = 1
            elif k == 1:
                if ntrue[c] > 0:
                    sel = 1
            elif k == 3:
                if ntrue[c] == 0 and rng.random() < keep_prob[c]:
                    sel = 2
            selected[c] = sel
        if walk_steps > 0 and block_vars.shape[0] == 0:
            if _restart(rng, state, lit_ptr, lits, occ_ptr, occ, selected, walk_steps, 0.5):
                ntrue = _true_counts(state, lit_ptr, lits, n_clauses)
        for _ in range(sweeps * n_vars):
            # the SampleSAT-style chain (walk_steps > 0) keeps its former draw, so its
            # results stay as they were; the persistent chains use the cheaper one
            v = rng.integers(0, n_vars) if walk_steps > 0 else _below(rng, n_vars)
            b = block_of[v]
            if b < 0:
                if single[v]:
                    if _flip_keeps(v, state, ntrue, occ_ptr, occ, selected):
                        _apply(v, state, ntrue, occ_ptr, occ)
                    continue
                _apply(v, state, ntrue, occ_ptr, occ)
                if _broken_by(v, state, ntrue, occ_ptr, occ, selected):
                    _apply(v, state, ntrue, occ_ptr, occ)
                continue
            if state[v] == 1:
                continue
            t = -1
            for j in range(block_ptr[b], block_ptr[b + 1]):
                if state[block_vars[j]] == 1:
                    t = block_vars[j]
            if t < 0:
                continue
            _flip_pair_or_undo(t, v, state, ntrue, occ_ptr, occ, selected)
        if n_multi > 0:
            for _ in range(pair_moves):
                # one uniform picks the clause, its fraction the two literals: a choice
                # that does not depend on the state, so the proposal stays symmetric
                r = rng.random() * n_multi
                ci = min(int(r), n_multi - 1)
                c = multi[ci]
                start = lit_ptr[c]
                length = lit_ptr[c + 1] - start
                r = (r - ci) * (length * (length - 1))
                pick = min(int(r), length * (length - 1) - 1)
                i = pick // (length - 1)
                j = pick - i * (length - 1)
                if j >= i:
                    j += 1
                u = lits[start + i] >> 1
                v = lits[start + j] >> 1
                if u == v:
                    continue
                if single[u] and single[v] and not (
                        _pair_may_keep(u, v, state, ntrue, lit_ptr, lits, occ_ptr, occ, selected)
                        and _pair_may_keep(v, u, state, ntrue, lit_ptr, lits, occ_ptr, occ,
                                           selected)):
                    continue
                _flip_pair_or_undo(u, v, state, ntrue, occ_ptr, occ, selected)
        if step >= n_burn:
            row = row0 + step - n_burn
            for c in range(n_clauses):
                if ntrue[c] > 0 and param[c] >= 0:
                    out[row, param[c]] += coef[c]


@numba.njit(cache=True)
def _setup(lit_ptr, lits, weight, hard, n_vars):
    n_clauses = lit_ptr.shape[0] - 1
    keep_prob = np.empty(n_clauses)
    for c in range(n_clauses):
        keep_prob[c] = 1.0 - np.exp(-abs(weight[c]))
    multi = np.flatnonzero(lit_ptr[1:] - lit_ptr[:-1] >= 2)
    return (_clause_kinds(weight, hard), keep_prob, multi, _single_vars(n_vars, lit_ptr, lits),
            np.zeros(n_clauses, dtype=np.int8))


@numba.njit(cache=True)
def mcsat_counts(rng, state, lit_ptr, lits, occ_ptr, occ, weight, hard, param, coef,
                 n_weights, n_samples, n_burn, sweeps, walk_steps, block_of, block_ptr,
                 block_vars, pair_moves=0):
    """Run MC-SAT from ``state`` (updated in place); return float64[n_samples, n_weights].

    A proposal picks a variable; outside a ``!`` block it flips it, inside one
    it moves the block's true member to it (a symmetric proposal).  It is
    accepted when every kept clause still holds.  With ``walk_steps > 0`` (and
    no blocks) every step first jumps to a WalkSAT solution of the kept clauses
    from a random start, as SampleSAT does.  ``state`` must respect the blocks.

    ``pair_moves`` pair proposals follow the single flips: pick a clause of
    two or more literals, two of its literals, and flip both variables (a
    choice that does not depend on the state); accept when every kept clause
    still holds.  The proposal is symmetric, so the uniform distribution on
    the slice stays invariant, and it crosses what single flips cannot: two
    kept clauses ``a v b`` and ``!a v !b`` allow only ``(1,0)`` and ``(0,1)``,
    which differ in two variables.
    """
    kind, keep_prob, multi, single, selected = _setup(lit_ptr, lits, weight, hard,
                                                      state.shape[0])
    out = np.zeros((n_samples, n_weights))
    if block_vars.shape[0] > 0:
        pair_moves = 0
    _mcsat_chain(rng, state, out, 0, n_samples, n_burn, sweeps, walk_steps, pair_moves,
                 lit_ptr, lits, occ_ptr, occ, param, coef, block_of, block_ptr, block_vars,
                 kind, keep_prob, multi, single, selected)
    return out


@numba.njit(cache=True)
def mcsat_chains(rng, states, shares, lit_ptr, lits, occ_ptr, occ, weight, hard, param, coef,
                 n_weights, n_burn, sweeps, walk_steps, block_of, block_ptr, block_vars,
                 pair_moves=0):
    """:func:`mcsat_counts` for the chains ``states[k]`` (rows, updated in place) in one call.

    Chain ``k`` gives ``shares[k]`` samples; the result stacks them chain after
    chain, and draws from ``rng`` in the order the calls of
    :func:`mcsat_counts` chain by chain would (the same samples, less overhead).
    """
    kind, keep_prob, multi, single, selected = _setup(lit_ptr, lits, weight, hard,
                                                      states.shape[1])
    out = np.zeros((shares.sum(), n_weights))
    if block_vars.shape[0] > 0:
        pair_moves = 0
    row = 0
    for k in range(states.shape[0]):
        if shares[k] > 0:
            _mcsat_chain(rng, states[k], out, row, shares[k], n_burn, sweeps, walk_steps,
                         pair_moves, lit_ptr, lits, occ_ptr, occ, param, coef, block_of,
                         block_ptr, block_vars, kind, keep_prob, multi, single, selected)
            row += shares[k]
    return out


@numba.njit(cache=True)
def _cost_of(c, ntrue, weight, hard, hard_weight):
    if hard[c]:
        return hard_weight if ntrue[c] == 0 else 0.0
    if weight[c] > 0.0:
        return weight[c] if ntrue[c] == 0 else 0.0
    if weight[c] < 0.0:
        return -weight[c] if ntrue[c] > 0 else 0.0
    return 0.0


@numba.njit(cache=True)
def _flip_delta(v, state, ntrue, occ_ptr, occ, weight, hard, hard_weight):
    t_lit = 2 * v + (1 - state[v])
    f_lit = t_lit ^ 1
    delta = 0.0
    for j in range(occ_ptr[t_lit], occ_ptr[t_lit + 1]):
        c = occ[j]
        before = _cost_of(c, ntrue, weight, hard, hard_weight)
        ntrue[c] -= 1
        delta += _cost_of(c, ntrue, weight, hard, hard_weight) - before
    for j in range(occ_ptr[f_lit], occ_ptr[f_lit + 1]):
        c = occ[j]
        before = _cost_of(c, ntrue, weight, hard, hard_weight)
        ntrue[c] += 1
        delta += _cost_of(c, ntrue, weight, hard, hard_weight) - before
    for j in range(occ_ptr[t_lit], occ_ptr[t_lit + 1]):
        ntrue[occ[j]] += 1
    for j in range(occ_ptr[f_lit], occ_ptr[f_lit + 1]):
        ntrue[occ[j]] -= 1
    return delta


@numba.njit(cache=True)
def maxwalksat(rng, state, lit_ptr, lits, occ_ptr, occ, weight, hard, max_steps, noise):
    """MaxWalkSAT from ``state``; return the best state found (``state`` is changed)."""
    n_clauses = lit_ptr.shape[0] - 1
    ntrue = _true_counts(state, lit_ptr, lits, n_clauses)
    hard_weight = 10.0
    for c in range(n_clauses):
        if not hard[c]:
            hard_weight += abs(weight[c])
    bad = np.empty(n_clauses, dtype=np.int64)
    pos = np.full(n_clauses, -1, dtype=np.int64)
    n_bad = 0
    cost = 0.0
    for c in range(n_clauses):
        k = _cost_of(c, ntrue, weight, hard, hard_weight)
        if k > 0.0:
            bad[n_bad] = c
            pos[c] = n_bad
            n_bad += 1
            cost += k
    best = state.copy()
    best_cost = cost
    for _ in range(max_steps):
        if n_bad == 0:
            break
        c = bad[rng.integers(0, n_bad)]
        start, stop = lit_ptr[c], lit_ptr[c + 1]
        if rng.random() < noise:
            v = lits[start + rng.integers(0, stop - start)] >> 1
            d = _flip_delta(v, state, ntrue, occ_ptr, occ, weight, hard, hard_weight)
        else:
            v = -1
            d = np.inf
            for j in range(start, stop):
                u = lits[j] >> 1
                du = _flip_delta(u, state, ntrue, occ_ptr, occ, weight, hard, hard_weight)
                if du < d:
                    d = du
                    v = u
        t_lit = 2 * v + (1 - state[v])
        f_lit = t_lit ^ 1
        state[v] = 1 - state[v]
        for side in range(2):
            lit = t_lit if side == 0 else f_lit
            for j in range(occ_ptr[lit], occ_ptr[lit + 1]):
                cc = occ[j]
                ntrue[cc] += -1 if side == 0 else 1
                k = _cost_of(cc, ntrue, weight, hard, hard_weight)
                if k > 0.0 and pos[cc] < 0:
                    bad[n_bad] = cc
                    pos[cc] = n_bad
                    n_bad += 1
                elif k == 0.0 and pos[cc] >= 0:
                    last = bad[n_bad - 1]
                    bad[pos[cc]] = last
                    pos[last] = pos[cc]
                    pos[cc] = -1
                    n_bad -= 1
        cost += d
        if cost < best_cost - 1e-12:
            best_cost = cost
            best[:] = state
    return best
