"""Python side of the WalkSAT family: prepared arrays, workspaces, scoring.

Shared by :mod:`hmlv.infer.maxwalksat`, :mod:`hmlv.infer.samplesat` and
:mod:`hmlv.infer.mcsat`; the loops themselves are in
:mod:`hmlv.infer._sat_kernels`, imported only when a walk runs (numba's start-up
is spared to callers that only need the prepared arrays, such as the exact MAP
solver).

Conventions
-----------
* A clause with weight ``w >= 0`` is *good* when satisfied, one with
  ``w < 0`` when unsatisfied (all its literals false); a bad soft clause costs
  ``|w|``.  The same holds for hard clauses (a hard clause with a negative
  stored weight must stay unsatisfied).
* A bad hard clause costs ``hard_weight`` = the sum of ``|w|`` over the soft
  ground clauses of the network, plus 10.  This is Alchemy's ``hardWt``
  computed over the ground network (Alchemy sums over the groundings of the
  first-order clauses, which the network no longer has; the two differ only
  by the clauses that evidence settled, and either exceeds the cost of all
  soft clauses together, which is what the rule is for).
* ``!`` blocks: exactly one member true; a move inside a block swaps the
  true member (two atoms flip), scored exactly (clauses shared by the two
  atoms counted once).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork, canonical_clauses

__all__ = ["SatArrays", "Workspace", "prepare", "score_state", "check_queries", "seed_state",
           "formula_arrays"]


@dataclass(frozen=True)
class SatArrays:
    """The network's clauses and blocks as the kernels read them.

    Duplicate literals inside a clause are merged and tautological clauses
    (``a v !a``) dropped: they are satisfied in every state, so they change
    neither the MAP state nor the distribution.  See :func:`prepare` for the
    merged form.
    """

    n_vars: int
    lit_ptr: np.ndarray      # int32 (int64 for huge networks)[nc+1]
    lits: np.ndarray         # int32[nnz]
    occ_ptr: np.ndarray      # int32 (int64 for huge networks)[2*nv+1]
    occ: np.ndarray          # int32[nnz]
    sign: np.ndarray         # int8[nc], +1 good when satisfied, -1 good when unsatisfied
    w_abs: np.ndarray        # float64[nc]
    hard: np.ndarray         # bool[nc]
    block_of: np.ndarray     # int32[nv], -1 outside blocks
    block_ptr: np.ndarray    # int64[nb+1]
    block_vars: np.ndarray   # int32[...]
    max_len: int
    hard_weight: float
    kept: np.ndarray         # bool[network.n_clauses]: network clauses kept (unmerged only)

    @property
    def n_clauses(self) -> int:
        return int(self.sign.shape[0])


_MERGE_LIMIT = 50_000_000   # entries of the key matrix above which clauses are not merged


def _merge_clauses(lit_ptr, lits, weight, hard):
    """Alchemy's clause form: soft unit clauses made positive (``!a`` with ``w`` becomes
    ``a`` with ``-w``) and identical clauses merged (soft weights added, merged soft
    clauses of weight 0 dropped).  Neither changes the distribution or the MAP state;
    both shorten the walk (fewer, better-weighted bad clauses)."""
    nc = weight.shape[0]
    lens = np.diff(lit_ptr)
    width = int(lens.max()) if nc else 0
    if nc == 0 or nc * (width + 1) > _MERGE_LIMIT:
        return lit_ptr, lits, weight, hard
    lits = lits.copy()
    weight = weight.copy()
    unit_neg = (lens == 1) & ~hard & ((lits[lit_ptr[:-1]] & 1) == 1)
    lits[lit_ptr[:-1][unit_neg]] ^= 1
    weight[unit_neg] = -weight[unit_neg]
    key = np.full((nc, width + 1), -1, dtype=np.int64)
    key[:, 0] = np.where(hard, np.where(weight >= 0, 1, 2), 0)
    clause_of = np.repeat(np.arange(nc), lens)
    key[clause_of, 1 + np.arange(lits.size) - lit_ptr[:-1][clause_of]] = lits
    rows, first, inverse = np.unique(key, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.ravel()
    if rows.shape[0] == nc and not unit_neg.any():
        return lit_ptr, lits, weight, hard
    m_hard = rows[:, 0] > 0
    m_weight = np.bincount(inverse, weights=weight, minlength=rows.shape[0])
    m_weight[m_hard] = weight[first[m_hard]]
    live = m_hard | (m_weight != 0.0)
    rows, m_weight, m_hard = rows[live], m_weight[live], m_hard[live]
    body = rows[:, 1:]
    present = body >= 0
    new_ptr = np.zeros(rows.shape[0] + 1, dtype=np.int64)
    np.cumsum(present.sum(axis=1), out=new_ptr[1:])
    return new_ptr, body[present], m_weight, m_hard


def prepare(network: GroundNetwork, merge: bool = True) -> SatArrays:
    """Kernel arrays of ``network`` (computed once per network and cached on it).

    With ``merge`` (MaxWalkSAT, MC-SAT) clauses are put in Alchemy's form by
    :func:`_merge_clauses`; without it (SampleSAT on given clauses) each kept
    clause keeps its own sign, and ``kept`` maps the network's clauses to them.
    """
    cache_key = "_sat_arrays_cache_merged" if merge else "_sat_arrays_cache"
    cached = network.__dict__.get(cache_key)
    if cached is not None:
        return cached
    nv = network.n_vars
    lit_ptr, lits, keep = canonical_clauses(network)
    weight = network.weight[keep].astype(np.float64)
    hard = network.hard[keep].astype(bool)
    if merge:
        lit_ptr, lits, weight, hard = _merge_clauses(lit_ptr, lits, weight, hard)
    lits = lits.astype(np.int32)
    nc = weight.shape[0]
    order = np.argsort(lits, kind="stable")
    clause_of = np.repeat(np.arange(nc, dtype=np.int32), np.diff(lit_ptr))
    occ_ptr = np.zeros(2 * nv + 1, dtype=np.int64)
    np.cumsum(np.bincount(lits, minlength=2 * nv), out=occ_ptr[1:])
    block_ptr = network.block_ptr.astype(np.int64)
    block_vars = network.block_vars.astype(np.int32)
    block_of = np.full(nv, -1, dtype=np.int32)
    if block_vars.size:
        block_of[block_vars] = np.repeat(np.arange(network.n_blocks, dtype=np.int32),
                                         np.diff(block_ptr))
    # int32 offsets halve the cache footprint of the hot loops when they fit
    ptr_type = np.int32 if lits.size < 2**31 - 1 else np.int64
    arrays = SatArrays(
        n_vars=nv,
        lit_ptr=lit_ptr.astype(ptr_type),
        lits=lits,
        occ_ptr=occ_ptr.astype(ptr_type),
        occ=clause_of[order].astype(np.int32),
        sign=np.where(weight >= 0, 1, -1).astype(np.int8),
        w_abs=np.abs(weight),
        hard=hard,
        block_of=block_of,
        block_ptr=block_ptr,
        block_vars=block_vars,
        max_len=int(np.diff(lit_ptr).max()) if nc else 1,
        hard_weight=float(np.abs(network.weight[~network.hard]).sum()) + 10.0,
        kept=keep if not merge else np.zeros(0, dtype=bool),
    )
    object.__setattr__(network, cache_key, arrays)
    return arrays


class Workspace:
    """Every mutable array a walk needs, allocated once per run."""

    def __init__(self, a: SatArrays) -> None:
        from hmlv.infer import _sat_kernels as K

        nv, nc, nb = a.n_vars, a.n_clauses, a.block_ptr.shape[0] - 1
        self.x = np.zeros(nv, dtype=np.int8)
        self.low = np.zeros(nv, dtype=np.int8)
        self.cs = np.zeros(nc, dtype=np.int64)
        self.false_list = np.zeros(max(nc, 1), dtype=np.int32)
        self.where_false = np.full(nc, -1, dtype=np.int32)
        self.mb = np.zeros((nv, 4), dtype=np.float64)
        self.fixed = np.zeros(nv, dtype=np.int8)
        self.block_true = np.full(nb, -1, dtype=np.int32)
        self.changed = np.zeros(nv, dtype=np.int64)
        self.stamp = np.zeros(nc, dtype=np.int64)
        self.dtrue = np.zeros(nc, dtype=np.int32)
        self.touched = np.zeros(max(nc, 1), dtype=np.int32)
        self.cand_v = np.zeros(a.max_len, dtype=np.int32)
        self.cand_p = np.zeros(a.max_len, dtype=np.int32)
        self.flip_log = np.zeros(max(1024, nv), dtype=np.int32)
        self.st = np.zeros(K.ST_SIZE, dtype=np.int64)
        self.fs = np.zeros(K.FS_SIZE, dtype=np.float64)
        self.fs[K.FS_LOW] = np.inf
        self.fs[K.FS_HARDWT] = a.hard_weight
        self.fs[K.FS_NOISE] = 50.0
        # SampleSAT: live clauses, unit propagation, unit costs, counters
        self.alive = np.ones(nc, dtype=bool)
        self.satfix = np.zeros(nc, dtype=bool)
        self.nff = np.zeros(nc, dtype=np.int32)
        self.bnff = np.zeros(nb, dtype=np.int32)
        self.bft = np.full(nb, -1, dtype=np.int32)
        self.queue = np.zeros(max(nv, 1), dtype=np.int32)
        self.qc = np.zeros(1, dtype=np.int64)
        self.stats = np.zeros(3, dtype=np.int64)
        self.unit_cost = np.ones(nc, dtype=np.float64)
        self.no_hard = np.zeros(nc, dtype=bool)

    def samplesat_args(self, a: SatArrays, rs: np.ndarray, o) -> tuple:
        """Leading arguments of the SampleSAT kernels, from options ``o`` (``max_steps``,
        ``num_solutions``, ``tabu_length``, ``sa_ratio``, ``sa_temperature``, ``late_sa``)."""
        return (rs, o.max_steps, o.num_solutions, o.tabu_length, o.sa_ratio,
                o.sa_temperature / 100.0, o.late_sa,
                a.lit_ptr, a.lits, a.occ_ptr, a.occ, a.sign, self.unit_cost, self.no_hard,
                self.alive, self.x, self.low, self.cs, self.false_list, self.where_false,
                self.mb, self.fixed, a.block_of, a.block_ptr, a.block_vars, self.block_true,
                self.changed,
                self.stamp, self.dtrue, self.touched, self.cand_v, self.cand_p, self.flip_log,
                self.st, self.fs, self.satfix, self.nff, self.bnff, self.bft, self.queue,
                self.qc, self.stats)

    def init_search(self, a: SatArrays, cost: np.ndarray, hardm: np.ndarray,
                    alive: np.ndarray) -> None:
        """Build the search state of ``self.x`` over the ``alive`` clauses."""
        from hmlv.infer import _sat_kernels as K

        K.init_search(a.lit_ptr, a.lits, a.sign, cost, hardm, alive, self.x, self.cs,
                      self.false_list, self.where_false, self.mb, self.st, self.fs)

    def random_state(self, a: SatArrays, rs: np.ndarray) -> None:
        """Random block-respecting assignment of the free atoms."""
        from hmlv.infer import _sat_kernels as K

        K.random_state(rs, self.x, self.fixed, a.block_of, a.block_ptr, a.block_vars,
                       self.block_true)

    def walk(self, a: SatArrays, budget: int, heuristic: int, rs: np.ndarray, *,
             max_steps: int, num_solutions: int, target: float, break_hard: bool,
             tabu_length: int, sa_ratio: int, sa_temp: float, late_sa: bool,
             cost: np.ndarray) -> int:
        """Run up to ``budget`` flips of the current try (live clauses and hard flags as
        set by :meth:`init_search`); returns the flips done."""
        from hmlv.infer import _sat_kernels as K

        return int(K.walk(budget, heuristic, rs, max_steps, num_solutions, target, break_hard,
                          tabu_length, sa_ratio, sa_temp, late_sa,
                          a.lit_ptr, a.lits, a.occ_ptr, a.occ, cost, self.x, self.low,
                          self.cs, self.false_list, self.where_false, self.mb,
                          self.fixed, a.block_of, a.block_ptr, a.block_vars, self.block_true,
                          self.changed, self.stamp, self.dtrue, self.touched, self.cand_v,
                          self.cand_p, self.flip_log, self.st, self.fs))


def seed_state(rng: np.random.Generator) -> np.ndarray:
    """The kernels' generator state (uint64[1]), drawn from ``rng``."""
    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    return np.array([rng.integers(0, 2**63, dtype=np.int64)], dtype=np.uint64)


def check_queries(network: GroundNetwork, queries) -> None:
    """Raise :class:`ConfigError` unless ``queries`` is None or valid variable indices."""
    if queries is None:
        return
    q = np.asarray(queries)
    if q.size and (not np.issubdtype(q.dtype, np.integer) or q.min() < 0
                   or q.max() >= network.n_vars):
        raise ConfigError(f"queries must be network variables in [0, {network.n_vars})")


def score_state(network: GroundNetwork, state: np.ndarray) -> tuple[float, int]:
    """``(unsat_weight, hard_violated)`` of a 0/1 state of ``network``.

    ``unsat_weight`` sums ``w`` over the unsatisfied soft clauses with
    ``w > 0`` and ``|w|`` over the satisfied ones with ``w < 0``;
    ``hard_violated`` counts the hard clauses that are bad in the same sense.
    """
    if network.n_clauses == 0:
        return 0.0, 0
    lits = network.lits.astype(np.int64)
    true_lit = np.asarray(state, dtype=np.int8)[lits >> 1] != (lits & 1)
    sat = np.add.reduceat(true_lit.astype(np.int64), network.lit_ptr[:-1]) > 0
    w = network.weight
    bad = np.where(w >= 0, ~sat, sat)
    soft_bad = bad & ~network.hard
    return float(np.abs(w[soft_bad]).sum()), int((bad & network.hard).sum())


def formula_arrays(network: GroundNetwork) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
    """Query formulas as CSR ``(f_ptr, f_var, f_pos, n_free)``.

    ``f_var`` is a network variable, or ``n_vars + i`` for the i-th atom that
    is not a network variable (sampled as an independent fair coin).
    """
    formulas = network.query_formulas
    f_ptr = np.zeros(len(formulas) + 1, dtype=np.int64)
    if not formulas:
        return f_ptr, np.zeros(0, np.int64), np.zeros(0, np.int8), 0
    var_of_atom = {int(a): v for v, a in enumerate(network.var_atom.tolist())}
    free: dict[int, int] = {}
    f_var: list[int] = []
    f_pos: list[int] = []
    for i, formula in enumerate(formulas):
        for atom, positive in formula:
            v = var_of_atom.get(int(atom))
            if v is None:
                v = network.n_vars + free.setdefault(int(atom), len(free))
            f_var.append(v)
            f_pos.append(1 if positive else 0)
        f_ptr[i + 1] = len(f_var)
    return (f_ptr, np.array(f_var, dtype=np.int64), np.array(f_pos, dtype=np.int8),
            len(free))
