"""numba kernels of the WalkSAT family: MaxWalkSAT, SampleSAT and MC-SAT.

Private to :mod:`hmlv.infer.maxwalksat`, :mod:`hmlv.infer.samplesat` and
:mod:`hmlv.infer.mcsat`.  Everything here works on flat arrays prepared by
:mod:`hmlv.infer._sat_common`; there are no per-atom Python objects.

Search state (Alchemy's ``VariableState`` rebuilt as arrays)
------------------------------------------------------------
``x[v]``
    current value (0/1) of variable ``v``.
``cs[c]`` (int64, packed for cache locality: one load per clause visit)
    bits 0-23 the number of true literals of clause ``c``, bits 24-55 the
    XOR of their variables (so that with one true literal it *is* that
    variable), bit 56 live, bit 57 negative weight, bit 58 hard.
``false_list[:n_false]``, ``where_false[c]``
    the *bad* live clauses (positive clause unsatisfied, negative clause
    satisfied) with a back-index for O(1) removal.
``mb[v, 0]``, ``mb[v, 1]`` (soft cost) and ``mb[v, 2]``, ``mb[v, 3]`` (count of hard clauses)
    cost of the clauses that flipping ``v`` would make good / bad (make, break).
``alive[c]``
    clauses taking part (MC-SAT's kept clauses; hard clauses only in
    MC-SAT's initialisation); copied into ``cs`` by :func:`init_search`.
``fixed[v]``
    0 free, 1 fixed true, -1 fixed false (SampleSAT's unit propagation).

Counters live in the int64 array ``st`` and the float64 array ``fs`` (indices
below) so that a walk can stop after a budget of flips and resume.

Randomness comes from a splitmix64 generator whose state is ``rs[0]``
(seeded from the caller's ``numpy.random.Generator``).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

# --- counters in ``st`` (int64) --------------------------------------------
ST_NFALSE = 0      # number of bad live clauses
ST_NFALSE_HARD = 1  # of which hard
ST_EPOCH = 2       # stamp for the pair-flip scratch arrays
ST_FLIPS = 3       # flips done in the current try
ST_NSUCC = 4       # steps that ended at or below the target cost
ST_LOGN = 5        # flips logged since the low state
ST_LAZY = 6        # 1 while low = x with the logged flips undone
ST_LOW_HARD = 7    # bad hard clauses in the low state
ST_MV = 8          # the chosen move: atom, partner, scratch partner (8, 9, 10)
ST_SIZE = 11

# --- counters in ``fs`` (float64) ------------------------------------------
FS_SOFT = 0        # cost of bad soft live clauses
FS_LOW = 1         # cost of the low state
FS_HARDWT = 2      # cost of one bad hard clause
FS_NOISE = 3       # percent of noisy (random-walk) moves; Alchemy's fixed 50
FS_SIZE = 4

# --- packed clause state ``cs`` ---------------------------------------------
_NT_MASK = np.int64((1 << 24) - 1)
_TX_SHIFT = np.int64(24)
_TX_MASK = np.int64((1 << 32) - 1)
_ALIVE = np.int64(1 << 56)
_NEG = np.int64(1 << 57)
_HARD = np.int64(1 << 58)

# columns of ``mb``
MB_MAKE = 0
MB_BRK = 1

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_MIX1 = np.uint64(0xBF58476D1CE4E5B9)
_MIX2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0
_NEG_INF = -np.inf
_SUCCESS_EPS = 1e-4   # Alchemy adds 0.0001 to the target cost
_ZERO_BREAK = 1e-9    # a break cost below this counts as zero (tabu rule)

HEUR_RANDOM = 0
HEUR_BEST = 1
HEUR_TABU = 2
HEUR_SS = 3


# --- random numbers ----------------------------------------------------------

@njit(cache=True, _nrt=False)
def _next(rs):
    s = rs[0] + _GOLDEN
    rs[0] = s
    z = (s ^ (s >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    return z ^ (z >> _S31)


@njit(cache=True, _nrt=False)
def rand_float(rs):
    """Uniform float in [0, 1)."""
    return float(_next(rs) >> _S11) * _INV53


@njit(cache=True, _nrt=False)
def rand_int(rs, n):
    """Uniform int in [0, n)."""
    k = int(rand_float(rs) * n)
    return k if k < n else n - 1


# --- clause bookkeeping --------------------------------------------------------

@njit(cache=True, _nrt=False)
def _bump(mb, u, col, hard, w, s):
    """Add ``s`` times the clause's cost to make (col 0) or break (col 1) of ``u``."""
    if hard:
        mb[u, col + 2] += s
    else:
        mb[u, col] += s * w


@njit(cache=True, _nrt=False)
def _add_false(c, false_list, where_false, hard, w, st, fs):
    n = st[ST_NFALSE]
    false_list[n] = c
    where_false[c] = n
    st[ST_NFALSE] = n + 1
    if hard:
        st[ST_NFALSE_HARD] += 1
    else:
        fs[FS_SOFT] += w


@njit(cache=True, _nrt=False)
def _remove_false(c, false_list, where_false, hard, w, st, fs):
    i = where_false[c]
    n = st[ST_NFALSE] - 1
    last = false_list[n]
    false_list[i] = last
    where_false[last] = i
    where_false[c] = -1
    st[ST_NFALSE] = n
    if hard:
        st[ST_NFALSE_HARD] -= 1
    else:
        fs[FS_SOFT] -= w
    if st[ST_NFALSE] == st[ST_NFALSE_HARD]:
        fs[FS_SOFT] = 0.0   # no soft clause is bad: remove rounding drift


@njit(cache=True, _nrt=False)
def current_cost(st, fs):
    """Cost of the bad live clauses (exactly 0.0 when there are none)."""
    if st[ST_NFALSE] == 0:
        return 0.0
    return fs[FS_SOFT] + fs[FS_HARDWT] * st[ST_NFALSE_HARD]


@njit(cache=True, _nrt=False)
def init_search(lit_ptr, lits, sign, cost, hardm, alive, x, cs, false_list, where_false,
                mb, st, fs):
    """Build the search state of assignment ``x`` over the live clauses."""
    for v in range(mb.shape[0]):
        for j in range(4):
            mb[v, j] = 0.0
    st[ST_NFALSE] = 0
    st[ST_NFALSE_HARD] = 0
    fs[FS_SOFT] = 0.0
    nc = sign.shape[0]
    for c in range(nc):
        where_false[c] = -1
        if not alive[c]:
            cs[c] = 0
            continue
        n = 0
        tx = 0
        for k in range(lit_ptr[c], lit_ptr[c + 1]):
            lit = lits[k]
            v = lit >> 1
            if x[v] != (lit & 1):
                n += 1
                tx ^= v
        h = hardm[c]
        cs[c] = (n | (np.int64(tx) << _TX_SHIFT) | _ALIVE | (_NEG if sign[c] < 0 else 0)
                 | (_HARD if h else 0))
        w = cost[c]
        if sign[c] > 0:
            if n == 0:
                _add_false(c, false_list, where_false, h, w, st, fs)
                for k in range(lit_ptr[c], lit_ptr[c + 1]):
                    _bump(mb, lits[k] >> 1, MB_MAKE, h, w, 1.0)
            elif n == 1:
                _bump(mb, tx, MB_BRK, h, w, 1.0)
        else:
            if n > 0:
                _add_false(c, false_list, where_false, h, w, st, fs)
                if n == 1:
                    _bump(mb, tx, MB_MAKE, h, w, 1.0)
            else:
                for k in range(lit_ptr[c], lit_ptr[c + 1]):
                    _bump(mb, lits[k] >> 1, MB_BRK, h, w, 1.0)


@njit(cache=True, _nrt=False)
def flip(v, lit_ptr, lits, occ_ptr, occ, cost, x, cs, false_list, where_false, mb, st, fs):
    """Flip variable ``v`` and update the search state incrementally."""
    old = x[v]
    lt = 2 * v + (1 - old)   # the literal of v that is true before the flip
    lf = 2 * v + old         # the literal of v that is true after it
    x[v] = 1 - old
    vx = np.int64(v) << _TX_SHIFT
    for k in range(occ_ptr[lt], occ_ptr[lt + 1]):
        c = occ[k]
        s = cs[c]
        if (s & _ALIVE) == 0:
            continue
        s = (s - 1) ^ vx
        cs[c] = s
        n = s & _NT_MASK
        if n > 1:
            continue
        h = (s & _HARD) != 0
        w = cost[c]
        if (s & _NEG) == 0:
            if n == 0:
                _add_false(c, false_list, where_false, h, w, st, fs)
                _bump(mb, v, MB_BRK, h, w, -1.0)
                for j in range(lit_ptr[c], lit_ptr[c + 1]):
                    _bump(mb, lits[j] >> 1, MB_MAKE, h, w, 1.0)
            else:
                _bump(mb, (s >> _TX_SHIFT) & _TX_MASK, MB_BRK, h, w, 1.0)
        else:
            if n == 0:
                _remove_false(c, false_list, where_false, h, w, st, fs)
                _bump(mb, v, MB_MAKE, h, w, -1.0)
                for j in range(lit_ptr[c], lit_ptr[c + 1]):
                    _bump(mb, lits[j] >> 1, MB_BRK, h, w, 1.0)
            else:
                _bump(mb, (s >> _TX_SHIFT) & _TX_MASK, MB_MAKE, h, w, 1.0)
    for k in range(occ_ptr[lf], occ_ptr[lf + 1]):
        c = occ[k]
        s = cs[c]
        if (s & _ALIVE) == 0:
            continue
        t_old = (s >> _TX_SHIFT) & _TX_MASK
        s = (s + 1) ^ vx
        cs[c] = s
        n = s & _NT_MASK
        if n > 2:
            continue
        h = (s & _HARD) != 0
        w = cost[c]
        if (s & _NEG) == 0:
            if n == 1:
                _remove_false(c, false_list, where_false, h, w, st, fs)
                _bump(mb, v, MB_BRK, h, w, 1.0)
                for j in range(lit_ptr[c], lit_ptr[c + 1]):
                    _bump(mb, lits[j] >> 1, MB_MAKE, h, w, -1.0)
            else:
                _bump(mb, t_old, MB_BRK, h, w, -1.0)
        else:
            if n == 1:
                _add_false(c, false_list, where_false, h, w, st, fs)
                _bump(mb, v, MB_MAKE, h, w, 1.0)
                for j in range(lit_ptr[c], lit_ptr[c + 1]):
                    _bump(mb, lits[j] >> 1, MB_BRK, h, w, -1.0)
            else:
                _bump(mb, t_old, MB_MAKE, h, w, -1.0)


# --- move evaluation -----------------------------------------------------------

@njit(cache=True, _nrt=False)
def _single_improvement(v, break_hard, mb, fs):
    if not break_hard and mb[v, 3] > 0.0:
        return _NEG_INF
    return (mb[v, 0] - mb[v, 1]) + fs[FS_HARDWT] * (mb[v, 2] - mb[v, 3])


@njit(cache=True, _nrt=False)
def _pair_improvement(a, b, break_hard, occ_ptr, occ, cost, x, cs, stamp, dtrue, touched,
                      fs, st):
    """Exact cost decrease of flipping ``a`` and ``b`` together (-inf if forbidden)."""
    st[ST_EPOCH] += 1
    epoch = st[ST_EPOCH]
    nt = 0
    for r in range(2):
        v = a if r == 0 else b
        lt = 2 * v + (1 - x[v])
        for q in range(2):
            lit = lt if q == 0 else lt ^ 1
            d = -1 if q == 0 else 1
            for k in range(occ_ptr[lit], occ_ptr[lit + 1]):
                c = occ[k]
                if (cs[c] & _ALIVE) == 0:
                    continue
                if stamp[c] != epoch:
                    stamp[c] = epoch
                    dtrue[c] = 0
                    touched[nt] = c
                    nt += 1
                dtrue[c] += d
    soft = 0.0
    hard = 0
    broke_hard = False
    for i in range(nt):
        c = touched[i]
        s = cs[c]
        n0 = s & _NT_MASK
        n1 = n0 + dtrue[c]
        if (s & _NEG) == 0:
            bad0 = n0 == 0
            bad1 = n1 == 0
        else:
            bad0 = n0 > 0
            bad1 = n1 > 0
        if bad0 == bad1:
            continue
        if (s & _HARD) != 0:
            if bad1:
                hard -= 1
                broke_hard = True
            else:
                hard += 1
        else:
            soft += cost[c] if bad0 else -cost[c]
    if broke_hard and not break_hard:
        return _NEG_INF
    return soft + fs[FS_HARDWT] * hard


@njit(cache=True, _nrt=False)
def _block_partner(v, rs, x, fixed, block_of, block_ptr, block_vars, block_true):
    """Atom to flip together with block member ``v``: -1 when v is in no block, -2 if none."""
    b = block_of[v]
    if b < 0:
        return -1
    lo = block_ptr[b]
    hi = block_ptr[b + 1]
    if hi - lo <= 1:
        return -2
    if x[v] == 0:
        p = block_true[b]
        if p < 0 or fixed[p] != 0:
            return -2
        return p
    count = 0
    for k in range(lo, hi):
        u = block_vars[k]
        if u != v and fixed[u] == 0:
            count += 1
    if count == 0:
        return -2
    r = rand_int(rs, count)
    for k in range(lo, hi):
        u = block_vars[k]
        if u != v and fixed[u] == 0:
            if r == 0:
                return u
            r -= 1
    return -2


@njit(cache=True, _nrt=False)
def _evaluate(v, rs, break_hard, occ_ptr, occ, cost, x, cs, mb, fixed, block_of, block_ptr,
              block_vars, block_true, stamp, dtrue, touched, st, fs):
    """Improvement of the move that flips ``v`` (its block partner goes to st[ST_MV + 2])."""
    p = _block_partner(v, rs, x, fixed, block_of, block_ptr, block_vars, block_true)
    st[ST_MV + 2] = p
    if p == -1:
        return _single_improvement(v, break_hard, mb, fs)
    if p == -2:
        return _NEG_INF
    return _pair_improvement(v, p, break_hard, occ_ptr, occ, cost, x, cs, stamp, dtrue,
                             touched, fs, st)


# --- the walk --------------------------------------------------------------------

@njit(cache=True, _nrt=False)
def random_state(rs, x, fixed, block_of, block_ptr, block_vars, block_true):
    """Random assignment: one random free member true per block, fair coins elsewhere.

    Fixed atoms keep their fixed value.  Returns False if some block has no
    member that can be true.
    """
    nb = block_ptr.shape[0] - 1
    for v in range(x.shape[0]):
        if fixed[v] != 0:
            x[v] = 1 if fixed[v] > 0 else 0
        elif block_of[v] < 0:
            x[v] = 1 if rand_float(rs) < 0.5 else 0
    ok = True
    for b in range(nb):
        lo = block_ptr[b]
        hi = block_ptr[b + 1]
        chosen = -1
        count = 0
        for k in range(lo, hi):
            u = block_vars[k]
            if fixed[u] > 0:
                chosen = u
            elif fixed[u] == 0:
                count += 1
        if chosen < 0:
            if count == 0:
                ok = False
            else:
                r = rand_int(rs, count)
                for k in range(lo, hi):
                    u = block_vars[k]
                    if fixed[u] == 0:
                        if r == 0:
                            chosen = u
                            break
                        r -= 1
        for k in range(lo, hi):
            u = block_vars[k]
            x[u] = 1 if u == chosen else 0
        block_true[b] = chosen
    return ok


@njit(cache=True, _nrt=False)
def start_try(tabu_length, changed, st):
    """Reset the per-try counters (flips, successes, tabu marks)."""
    st[ST_FLIPS] = 0
    st[ST_NSUCC] = 0
    for v in range(changed.shape[0]):
        changed[v] = -(tabu_length + 1)


@njit(cache=True, _nrt=False)
def finish_low(x, low, flip_log, st):
    """Write the low state into ``low`` (materialise the lazy copy)."""
    if st[ST_LAZY] == 1:
        for v in range(x.shape[0]):
            low[v] = x[v]
        for i in range(st[ST_LOGN]):
            u = flip_log[i]
            low[u] = 1 - low[u]
        st[ST_LAZY] = 0
        st[ST_LOGN] = 0


@njit(cache=True, _nrt=False)
def _mark_low(cost, st, fs):
    fs[FS_LOW] = cost
    st[ST_LOW_HARD] = st[ST_NFALSE_HARD]
    st[ST_LAZY] = 1
    st[ST_LOGN] = 0


@njit(cache=True, _nrt=False)
def _log_flip(u, x, low, flip_log, st):
    if st[ST_LAZY] == 0:
        return
    n = st[ST_LOGN]
    if n < flip_log.shape[0]:
        flip_log[n] = u
        st[ST_LOGN] = n + 1
    else:
        for v in range(x.shape[0]):
            low[v] = x[v]
        for i in range(n):
            w = flip_log[i]
            low[w] = 1 - low[w]
        low[u] = 1 - low[u]
        st[ST_LAZY] = 0
        st[ST_LOGN] = 0


@njit(cache=True, _nrt=False)
def note_start(st, fs, target):
    """Let the state a try starts from be the low state if it beats it."""
    cost = current_cost(st, fs)
    if cost < fs[FS_LOW]:
        _mark_low(cost, st, fs)
    return cost <= target + _SUCCESS_EPS


@njit(cache=True, _nrt=False)
def _pick(heuristic, rs, target, break_hard, tabu_length, sa_ratio, sa_temp, late_sa,
          lit_ptr, lits, occ_ptr, occ, cost, x, cs, false_list, mb, fixed, block_of,
          block_ptr, block_vars, block_true, changed, stamp, dtrue, touched, cand_v, cand_p,
          st, fs):
    """Choose a move: ``st[ST_MV]`` the atom (-1: null move), ``st[ST_MV + 1]``
    its partner or -1."""
    st[ST_MV] = -1
    st[ST_MV + 1] = -1
    nv = x.shape[0]
    nf = st[ST_NFALSE]
    heur = heuristic
    if heur == HEUR_SS:
        if (current_cost(st, fs) <= target + _SUCCESS_EPS
                or (not late_sa and rand_int(rs, 100) < sa_ratio)):
            # simulated-annealing move on a random atom
            if nv == 0:
                return
            v = rand_int(rs, nv)
            if fixed[v] != 0:
                return
            if block_of[v] < 0:   # the common case, without a call
                st[ST_MV + 2] = -1
                imp = _single_improvement(v, break_hard, mb, fs)
            else:
                imp = _evaluate(v, rs, break_hard, occ_ptr, occ, cost, x, cs, mb, fixed,
                                block_of, block_ptr, block_vars, block_true, stamp, dtrue,
                                touched, st, fs)
            if imp == _NEG_INF:
                return
            if imp >= 0.0 or rand_float(rs) <= math.exp(imp / sa_temp):
                st[ST_MV] = v
                st[ST_MV + 1] = st[ST_MV + 2] if st[ST_MV + 2] >= 0 else -1
            return
        heur = HEUR_TABU
    if nf == 0:
        return
    noisy = rand_int(rs, 100) < fs[FS_NOISE]
    if heur == HEUR_BEST and noisy:
        heur = HEUR_RANDOM
    c = false_list[rand_int(rs, nf)]
    neg_clause = (cs[c] & _NEG) != 0
    lo = lit_ptr[c]
    hi = lit_ptr[c + 1]
    if heur == HEUR_RANDOM:
        count = 0
        for k in range(lo, hi):
            lit = lits[k]
            v = lit >> 1
            if fixed[v] != 0 or (neg_clause and x[v] == (lit & 1)):
                continue
            cand_v[count] = v
            count += 1
        if count == 0:
            return
        v = cand_v[rand_int(rs, count)]
        if block_of[v] < 0:   # the common case, without a call
            st[ST_MV + 2] = -1
            imp = _single_improvement(v, break_hard, mb, fs)
        else:
            imp = _evaluate(v, rs, break_hard, occ_ptr, occ, cost, x, cs, mb, fixed, block_of,
                            block_ptr, block_vars, block_true, stamp, dtrue, touched, st, fs)
        if imp == _NEG_INF:
            return
        st[ST_MV] = v
        st[ST_MV + 1] = st[ST_MV + 2] if st[ST_MV + 2] >= 0 else -1
        return
    flips = st[ST_FLIPS]
    use_tabu = heur == HEUR_TABU
    nbest = 0
    best = _NEG_INF
    for k in range(lo, hi):
        lit = lits[k]
        v = lit >> 1
        if neg_clause and x[v] == (lit & 1):
            continue   # negative clause: only its true literals can fix it
        if fixed[v] != 0:
            continue
        if use_tabu:
            allowed = (tabu_length < flips - changed[v]
                       or (mb[v, 1] < _ZERO_BREAK and mb[v, 3] == 0.0))
            if not allowed:
                continue
            if noisy:
                cand_v[nbest] = v
                nbest += 1
                continue
        if block_of[v] < 0:   # the common case, without a call
            st[ST_MV + 2] = -1
            imp = _single_improvement(v, break_hard, mb, fs)
        else:
            imp = _evaluate(v, rs, break_hard, occ_ptr, occ, cost, x, cs, mb, fixed, block_of,
                            block_ptr, block_vars, block_true, stamp, dtrue, touched, st, fs)
        if not use_tabu and imp == _NEG_INF:
            continue
        if imp >= best:
            if imp > best:
                nbest = 0
            best = imp
            cand_v[nbest] = v
            cand_p[nbest] = st[ST_MV + 2]
            nbest += 1
    if nbest == 0:
        return
    i = rand_int(rs, nbest)
    v = cand_v[i]
    if use_tabu and noisy:
        p = -1 if block_of[v] < 0 else _block_partner(v, rs, x, fixed, block_of, block_ptr,
                                                      block_vars, block_true)
    else:
        p = cand_p[i]
    if p == -2:
        return   # a block member that cannot move: null flip
    st[ST_MV] = v
    st[ST_MV + 1] = p


@njit(cache=True, _nrt=False)
def walk(budget, heuristic, rs, max_steps, num_solutions, target, break_hard, tabu_length,
         sa_ratio, sa_temp, late_sa,
         lit_ptr, lits, occ_ptr, occ, cost, x, low, cs, false_list, where_false, mb, fixed,
         block_of, block_ptr, block_vars, block_true, changed, stamp, dtrue, touched, cand_v,
         cand_p, flip_log, st, fs):
    """Run up to ``budget`` flips of one MaxWalkSAT / SampleSAT try; returns the flips done.

    The try ends (``st[ST_FLIPS] == max_steps`` or ``st[ST_NSUCC] ==
    num_solutions``) or the budget runs out; calling again resumes it.  The
    lowest-cost state is kept lazily (see :func:`finish_low`).
    """
    done = 0
    while done < budget and st[ST_FLIPS] < max_steps and st[ST_NSUCC] < num_solutions:
        st[ST_FLIPS] += 1
        done += 1
        _pick(heuristic, rs, target, break_hard, tabu_length, sa_ratio, sa_temp, late_sa,
              lit_ptr, lits, occ_ptr, occ, cost, x, cs, false_list, mb, fixed, block_of,
              block_ptr, block_vars, block_true, changed, stamp, dtrue, touched, cand_v,
              cand_p, st, fs)
        for r in range(2):
            u = st[ST_MV + r]
            if u < 0:
                break
            flip(u, lit_ptr, lits, occ_ptr, occ, cost, x, cs, false_list, where_false, mb,
                 st, fs)
            changed[u] = st[ST_FLIPS]
            _log_flip(u, x, low, flip_log, st)
            b = block_of[u]
            if b >= 0 and x[u] == 1:
                block_true[b] = u
        c = current_cost(st, fs)
        success = c <= target + _SUCCESS_EPS
        if (success and c <= fs[FS_LOW]) or c < fs[FS_LOW]:
            _mark_low(c, st, fs)
        if success:
            st[ST_NSUCC] += 1
    return done


# --- SampleSAT's unit propagation ---------------------------------------------

@njit(cache=True, _nrt=False)
def _fix(v, val, fixed, queue, qc):
    f = fixed[v]
    if f == val:
        return True
    if f != 0:
        return False
    fixed[v] = val
    queue[qc[0]] = v
    qc[0] += 1
    return True


@njit(cache=True, _nrt=False)
def unit_propagate(lit_ptr, lits, occ_ptr, occ, sign, alive, fixed, satfix, nff,
                   block_of, block_ptr, block_vars, bnff, bft, queue, qc):
    """Fix the atoms the live clauses and blocks force; False on a contradiction.

    A live negative clause fixes all its literals false; a live positive
    clause whose literals are all fixed false but one fixes that one true; a
    block member fixed true fixes the others false, and the last free member
    of a block whose others are false is fixed true.  ``satfix[c]`` marks
    positive clauses satisfied by a fixed literal.
    """
    for v in range(fixed.shape[0]):
        fixed[v] = 0
    for c in range(satfix.shape[0]):
        satfix[c] = False
        nff[c] = 0
    for b in range(bnff.shape[0]):
        bnff[b] = 0
        bft[b] = -1
    qc[0] = 0
    nc = sign.shape[0]
    for c in range(nc):
        if not alive[c]:
            continue
        lo = lit_ptr[c]
        hi = lit_ptr[c + 1]
        if sign[c] < 0:
            for k in range(lo, hi):
                lit = lits[k]
                if not _fix(lit >> 1, 1 if (lit & 1) else -1, fixed, queue, qc):
                    return False
        elif hi - lo == 1:
            lit = lits[lo]
            if not _fix(lit >> 1, -1 if (lit & 1) else 1, fixed, queue, qc):
                return False
    head = 0
    while head < qc[0]:
        v = queue[head]
        head += 1
        val = fixed[v]
        lt = 2 * v + (0 if val > 0 else 1)   # literal of v made true
        lf = lt ^ 1
        for k in range(occ_ptr[lt], occ_ptr[lt + 1]):
            c = occ[k]
            if alive[c] and sign[c] > 0:
                satfix[c] = True
        for k in range(occ_ptr[lf], occ_ptr[lf + 1]):
            c = occ[k]
            if not alive[c] or sign[c] < 0 or satfix[c]:
                continue
            nff[c] += 1
            lo = lit_ptr[c]
            hi = lit_ptr[c + 1]
            if nff[c] < hi - lo - 1:
                continue
            free_lit = -1
            n_free = 0
            sat = False
            for j in range(lo, hi):
                lit = lits[j]
                f = fixed[lit >> 1]
                if f == 0:
                    n_free += 1
                    free_lit = lit
                elif (f > 0) == ((lit & 1) == 0):
                    sat = True
                    break
            if sat:
                satfix[c] = True
            elif n_free == 0:
                return False
            elif n_free == 1:
                if not _fix(free_lit >> 1, -1 if (free_lit & 1) else 1, fixed, queue, qc):
                    return False
        b = block_of[v]
        if b >= 0:
            lo = block_ptr[b]
            hi = block_ptr[b + 1]
            if val > 0:
                if bft[b] >= 0 and bft[b] != v:
                    return False
                bft[b] = v
                for k in range(lo, hi):
                    u = block_vars[k]
                    if u != v and not _fix(u, -1, fixed, queue, qc):
                        return False
            else:
                bnff[b] += 1
                if bnff[b] == hi - lo:
                    return False
                if bft[b] < 0 and bnff[b] == hi - lo - 1:
                    for k in range(lo, hi):
                        u = block_vars[k]
                        if fixed[u] == 0:
                            if not _fix(u, 1, fixed, queue, qc):
                                return False
                            break
    return True


# --- SampleSAT and MC-SAT ----------------------------------------------------------

@njit(cache=True, _nrt=False)
def sample_solution(rs, max_steps, num_solutions, tabu_length, sa_ratio, sa_temp, late_sa,
                    lit_ptr, lits, occ_ptr, occ, sign, unit_cost, no_hard,
                    alive, x, low, cs, false_list, where_false, mb, fixed, block_of,
                    block_ptr, block_vars, block_true, changed, stamp, dtrue, touched,
                    cand_v, cand_p, flip_log, st, fs,
                    satfix, nff, bnff, bft, queue, qc, stats):
    """One SampleSAT run: a random state keeping every ``alive`` clause good, into ``x``.

    As in Alchemy's MC-SAT: unit propagation on the live clauses (atoms it
    fixes stay fixed), a random start, then MaxWalkSAT with the SampleSat
    heuristic at unit cost and target 0 until ``num_solutions`` steps have
    ended in a solution (or ``max_steps`` flips).  ``alive`` loses the
    clauses settled by fixed atoms.  ``stats``: [runs without a solution,
    unit-propagation contradictions, flips].
    """
    nc = sign.shape[0]
    if unit_propagate(lit_ptr, lits, occ_ptr, occ, sign, alive, fixed, satfix, nff,
                      block_of, block_ptr, block_vars, bnff, bft, queue, qc):
        for c in range(nc):
            if alive[c] and (satfix[c] or sign[c] < 0):
                alive[c] = False   # settled by fixed atoms
    else:
        for v in range(fixed.shape[0]):
            fixed[v] = 0
        stats[1] += 1
    random_state(rs, x, fixed, block_of, block_ptr, block_vars, block_true)
    init_search(lit_ptr, lits, sign, unit_cost, no_hard, alive, x, cs, false_list,
                where_false, mb, st, fs)
    start_try(tabu_length, changed, st)
    fs[FS_LOW] = np.inf
    st[ST_LAZY] = 0
    st[ST_LOGN] = 0
    note_start(st, fs, 0.0)
    walk(max_steps, HEUR_SS, rs, max_steps, num_solutions, 0.0, False, tabu_length,
         sa_ratio, sa_temp, late_sa,
         lit_ptr, lits, occ_ptr, occ, unit_cost, x, low, cs, false_list, where_false, mb,
         fixed, block_of, block_ptr, block_vars, block_true, changed, stamp, dtrue, touched,
         cand_v, cand_p, flip_log, st, fs)
    stats[2] += st[ST_FLIPS]
    if st[ST_NSUCC] == 0:
        stats[0] += 1
    finish_low(x, low, flip_log, st)
    for v in range(x.shape[0]):
        x[v] = low[v]


@njit(cache=True, _nrt=False)
def samplesat_draws(n_draws, out, mask, rs, max_steps, num_solutions, tabu_length, sa_ratio,
                    sa_temp, late_sa,
                    lit_ptr, lits, occ_ptr, occ, sign, unit_cost, no_hard,
                    alive, x, low, cs, false_list, where_false, mb, fixed, block_of,
                    block_ptr, block_vars, block_true, changed, stamp, dtrue, touched,
                    cand_v, cand_p, flip_log, st, fs,
                    satfix, nff, bnff, bft, queue, qc, stats):
    """``n_draws`` independent SampleSAT solutions of the ``mask`` clauses into ``out``."""
    for i in range(n_draws):
        for c in range(mask.shape[0]):
            alive[c] = mask[c]
        sample_solution(rs, max_steps, num_solutions, tabu_length, sa_ratio, sa_temp,
                        late_sa, lit_ptr, lits, occ_ptr, occ, sign, unit_cost, no_hard,
                        alive, x, low, cs, false_list, where_false, mb, fixed, block_of,
                        block_ptr, block_vars, block_true, changed, stamp, dtrue, touched,
                        cand_v, cand_p, flip_log, st, fs, satfix, nff, bnff, bft, queue, qc,
                        stats)
        for v in range(x.shape[0]):
            out[i, v] = x[v]


@njit(cache=True, _nrt=False)
def mcsat_steps(n_steps, counting, rs, max_steps, num_solutions, tabu_length, sa_ratio,
                sa_temp, late_sa,
                lit_ptr, lits, occ_ptr, occ, sign, unit_cost, no_hard,
                alive, x, low, cs, false_list, where_false, mb, fixed, block_of,
                block_ptr, block_vars, block_true, changed, stamp, dtrue, touched,
                cand_v, cand_p, flip_log, st, fs,
                satfix, nff, bnff, bft, queue, qc, stats,
                hard, keep_prob, counts, f_ptr, f_var, f_pos, f_counts, free_vals):
    """Run ``n_steps`` MC-SAT steps from state ``x`` (updated in place).

    Each step keeps every clause that is good in ``x`` with probability
    ``keep_prob`` (always when ``hard``) and replaces ``x`` by a SampleSAT
    solution of the kept clauses.  When ``counting`` is true, ``counts[v]``
    gains the samples' values and ``f_counts[f]`` the samples satisfying query
    formula ``f`` (literals ``f_var`` / ``f_pos``; a variable index
    ``>= n_vars`` refers to ``free_vals``, fair coins redrawn every step).
    """
    nc = sign.shape[0]
    nv = x.shape[0]
    for _ in range(n_steps):
        for c in range(nc):
            sat = False
            for k in range(lit_ptr[c], lit_ptr[c + 1]):
                lit = lits[k]
                if x[lit >> 1] != (lit & 1):
                    sat = True
                    break
            good = sat if sign[c] > 0 else not sat
            alive[c] = good and (hard[c] or rand_float(rs) < keep_prob[c])
        sample_solution(rs, max_steps, num_solutions, tabu_length, sa_ratio, sa_temp,
                        late_sa, lit_ptr, lits, occ_ptr, occ, sign, unit_cost, no_hard,
                        alive, x, low, cs, false_list, where_false, mb, fixed, block_of,
                        block_ptr, block_vars, block_true, changed, stamp, dtrue, touched,
                        cand_v, cand_p, flip_log, st, fs, satfix, nff, bnff, bft, queue, qc,
                        stats)
        if counting:
            for v in range(nv):
                counts[v] += x[v]
            nf = f_ptr.shape[0] - 1
            if nf > 0:
                for i in range(free_vals.shape[0]):
                    free_vals[i] = 1 if rand_float(rs) < 0.5 else 0
                for f in range(nf):
                    holds = True
                    for k in range(f_ptr[f], f_ptr[f + 1]):
                        u = f_var[k]
                        val = x[u] if u < nv else free_vals[u - nv]
                        if val != f_pos[k]:
                            holds = False
                            break
                    if holds:
                        f_counts[f] += 1
