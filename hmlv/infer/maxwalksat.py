"""MAP inference by MaxWalkSAT (Alchemy's ``-m`` / ``-a``).

A try starts from a random block-respecting state and makes up to
``max_steps`` moves.  Each move picks a random *bad* clause (a positive
clause that is unsatisfied or a negative clause that is satisfied) and, with
the default tabu heuristic, flips the atom of that clause with the best
improvement (cost of clauses made good minus cost of clauses made bad) that
was not flipped in the last ``tabu_length`` moves or breaks nothing; with
probability 1/2 the move is a random legal atom of the clause instead
(Alchemy's fixed 50/100 noise).  A flip inside a ``!`` block swaps the true
member, so two atoms move.  The lowest-cost state seen is returned; a try
stops early once the cost is at most ``target_weight`` (so at cost 0).

Hard clauses cost ``hard_weight`` (see :mod:`hmlv.infer._sat_common`: the
sum of the soft clauses' ``|w|`` plus 10) and, unless ``break_hard``, a
greedy move that would break a satisfied hard clause is scored ``-inf``
(Alchemy's rule: such moves are taken only when nothing else is possible,
and never by the random or SampleSat heuristics).  Since one hard clause
outweighs all soft ones, the returned state breaks as few hard clauses as the
walk could manage, and none when it found a way.  hmlv's additions, unless
``break_hard``: the atoms that the hard clauses force (unit propagation from
the hard unit clauses, through hard clauses and blocks) are fixed before the
walk and never flipped; and each try first walks on the hard clauses alone
(tabu, up to ``max_steps`` flips) and starts the full walk from there, so a
satisfiable set of hard clauses is kept even in large networks where
Alchemy's walk from a random state never repairs them all.

The walk runs on Alchemy's clause form (soft unit clauses made positive,
identical clauses merged; :func:`hmlv.infer._sat_common.prepare`), which
changes the cost only by a constant, so ``target_weight`` is compared with
the cost in that form, as in Alchemy; ``unsat_weight`` is always computed on
the network's own clauses.

The kernels are in :mod:`hmlv.infer._sat_kernels`.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer._sat_common import (
    SatArrays,
    Workspace,
    check_queries,
    prepare,
    score_state,
    seed_state,
)
from hmlv.infer.result import InferenceResult

__all__ = ["Options", "run", "solve", "propagate_hard"]

_HEURISTICS = {0: "random", 1: "best", 2: "tabu", 3: "samplesat"}
_CHUNK = 200_000   # flips between two progress calls


@dataclass(frozen=True)
class Options:
    """Settings of MaxWalkSAT, with Alchemy's defaults (``infer`` flags in brackets).

    Attributes
    ----------
    max_steps : int
        Flips per try [``-mwsMaxSteps``, 1000000].
    tries : int
        Tries; a new try (from a fresh random state) starts only while no try
        has reached the target [``-tries``, 1].
    target_weight : float
        A try succeeds once the cost of the bad clauses is at most this
        [``-targetWt``, 0].
    heuristic : int
        0 random walk, 1 best, 2 tabu, 3 SampleSat [``-heuristic``, 2].
    tabu_length : int
        Flips before an atom may flip again under tabu [``-tabuLength``, 10].
    break_hard : bool
        Let greedy moves break hard clauses like any others
        [``-breakHardClauses``, false].
    sa_ratio : int
        Percent of simulated-annealing moves for heuristic 3 when
        ``late_sa`` is off [``-saRatio``, 50].
    sa_temperature : int
        Simulated-annealing temperature times 100 for heuristic 3
        [``-saTemperature``, 80].
    late_sa : bool
        Heuristic 3 anneals only at a solution [``-lateSa``, true].
    noise : int
        Percent of moves that are random walk moves (heuristic 1) or pick any
        allowed atom of the clause (tabu) instead of the best; Alchemy's fixed 50.
    """

    max_steps: int = 1_000_000
    tries: int = 1
    target_weight: float = 0.0
    heuristic: int = 2
    tabu_length: int = 10
    break_hard: bool = False
    sa_ratio: int = 50
    sa_temperature: int = 80
    late_sa: bool = True
    noise: int = 50

    def __post_init__(self) -> None:
        if self.max_steps < 0:
            raise ConfigError(f"max_steps must be >= 0, got {self.max_steps}")
        if self.tries < 1:
            raise ConfigError(f"tries must be >= 1, got {self.tries}")
        if self.heuristic not in _HEURISTICS:
            raise ConfigError(f"heuristic must be 0, 1, 2 or 3, got {self.heuristic}")
        if self.tabu_length < 0:
            raise ConfigError(f"tabu_length must be >= 0, got {self.tabu_length}")
        if not 0 <= self.sa_ratio <= 100:
            raise ConfigError(f"sa_ratio must be a percentage, got {self.sa_ratio}")
        if not 0 <= self.noise <= 100:
            raise ConfigError(f"noise must be a percentage, got {self.noise}")
        if self.sa_temperature <= 0:
            raise ConfigError(f"sa_temperature must be > 0, got {self.sa_temperature}")


def _walk_try(a: SatArrays, ws: Workspace, o: Options, rs: np.ndarray, target: float,
              cost_alive: np.ndarray, flips: int, total: int,
              progress: Callable[[int, int], None] | None, heuristic: int | None = None) -> int:
    """Walk from ``ws.x`` until the target or ``o.max_steps`` flips; returns ``flips`` so far."""
    from hmlv.infer import _sat_kernels as K

    heuristic = o.heuristic if heuristic is None else heuristic
    ws.init_search(a, a.w_abs, a.hard, cost_alive)
    K.start_try(o.tabu_length, ws.changed, ws.st)
    if K.note_start(ws.st, ws.fs, target):
        ws.st[K.ST_NSUCC] = 1   # the start state already meets the target
        return flips
    while ws.st[K.ST_FLIPS] < o.max_steps and ws.st[K.ST_NSUCC] < 1:
        flips += ws.walk(a, _CHUNK, heuristic, rs, max_steps=o.max_steps, num_solutions=1,
                         target=target, break_hard=o.break_hard, tabu_length=o.tabu_length,
                         sa_ratio=o.sa_ratio, sa_temp=o.sa_temperature / 100.0,
                         late_sa=o.late_sa, cost=a.w_abs)
        if progress is not None:
            progress(min(flips, total), total)
    return flips


def _satisfy_hard_first(a: SatArrays, ws: Workspace, o: Options, rs: np.ndarray,
                        alive: np.ndarray, flips: int, total: int, progress) -> int:
    """Replace the random start ``ws.x`` by the best state of a walk on the hard clauses.

    The low state of the whole run (``ws.low``, ``fs[FS_LOW]``) is kept aside
    meanwhile, since the hard-only costs are not comparable with it.
    """
    from hmlv.infer import _sat_kernels as K

    K.finish_low(ws.x, ws.low, ws.flip_log, ws.st)
    saved_low = ws.low.copy()
    saved_cost = ws.fs[K.FS_LOW]
    ws.fs[K.FS_LOW] = np.inf
    flips = _walk_try(a, ws, o, rs, 0.0, alive & a.hard, flips, total, progress,
                      heuristic=K.HEUR_TABU)
    K.finish_low(ws.x, ws.low, ws.flip_log, ws.st)
    ws.x[:] = ws.low
    ws.low[:] = saved_low
    ws.fs[K.FS_LOW] = saved_cost
    return flips


def propagate_hard(a: SatArrays, ws: Workspace) -> int:
    """Fix in ``ws.fixed`` the atoms that the hard clauses and blocks force (unit
    propagation from the hard unit clauses); returns how many.

    Every state satisfying the hard clauses has these values, so the walk never
    needs to flip them.  On a contradiction (the hard clauses cannot all hold)
    nothing is fixed and 0 is returned: the walk then breaks as few as it can.
    """
    if not a.hard.any():
        return 0
    from hmlv.infer import _sat_kernels as K

    ok = K.unit_propagate(a.lit_ptr, a.lits, a.occ_ptr, a.occ, a.sign, a.hard, ws.fixed,
                          ws.satfix, ws.nff, a.block_of, a.block_ptr, a.block_vars, ws.bnff,
                          ws.bft, ws.queue, ws.qc)
    if not ok:
        ws.fixed[:] = 0
        return 0
    return int(np.count_nonzero(ws.fixed))


def solve(a: SatArrays, ws: Workspace, options: Options, rs: np.ndarray, *,
          alive: np.ndarray | None = None,
          progress: Callable[[int, int], None] | None = None,
          keep_fixed: bool = False) -> tuple[int, bool]:
    """Run MaxWalkSAT on prepared arrays; the best state ends in ``ws.low``.

    ``alive`` restricts the walk to some clauses (MC-SAT's start uses the
    hard ones).  Unless ``break_hard``, a try on hard and soft clauses first
    walks on the hard clauses alone (tabu heuristic, up to ``max_steps``
    flips) and starts from the best state found there (hmlv's addition:
    Alchemy starts from a random state, where the many soft clauses can keep
    the walk from ever repairing the hard ones).  Returns ``(total flips, whether a try reached
    the target)``.  With ``keep_fixed`` the atoms fixed in ``ws.fixed`` (see
    :func:`propagate_hard`) keep their values; otherwise every atom is free.
    """
    from hmlv.infer import _sat_kernels as K

    if alive is None:
        alive = np.ones(a.n_clauses, dtype=bool)
    o = options
    hard_first = not o.break_hard and bool((alive & a.hard).any()) and bool((alive & ~a.hard).any())
    total = o.max_steps * o.tries * (2 if hard_first else 1)
    flips = 0
    succeeded = False
    ws.fs[K.FS_LOW] = np.inf
    ws.fs[K.FS_NOISE] = float(o.noise)
    if not keep_fixed:
        ws.fixed[:] = 0
    for _ in range(o.tries):
        K.finish_low(ws.x, ws.low, ws.flip_log, ws.st)
        ws.random_state(a, rs)
        if hard_first:
            flips = _satisfy_hard_first(a, ws, o, rs, alive, flips, total, progress)
        flips = _walk_try(a, ws, o, rs, o.target_weight, alive, flips, total, progress)
        if ws.st[K.ST_NSUCC] > 0:
            succeeded = True
            break
    K.finish_low(ws.x, ws.low, ws.flip_log, ws.st)
    if progress is not None and flips < total:
        progress(total, total)   # stopped early: the work is done
    return flips, succeeded


def run(network: GroundNetwork, queries: np.ndarray | None, options: Options | None = None,
        rng: np.random.Generator | None = None, *,
        progress: Callable[[int, int], None] | None = None) -> InferenceResult:
    """MAP state of ``network`` by MaxWalkSAT.

    Parameters
    ----------
    network : GroundNetwork
        The ground network (weights of any sign, hard clauses, blocks).
    queries : int array or None
        Network variables of interest (checked; the whole state is returned).
    options : Options, optional
        Defaults to Alchemy's settings.
    rng : numpy.random.Generator
        The only source of randomness (one seed is drawn for the kernels).
    progress : callable, optional
        Called as ``progress(flips done, max flips)`` every 200,000 flips, and
        with ``(max flips, max flips)`` when the walk stops early.

    Returns
    -------
    InferenceResult
        ``state`` (int8 per variable), ``unsat_weight``, ``hard_violated``,
        ``n_iter`` = flips, ``converged`` = a try reached ``target_weight``;
        ``extra["hard_weight"]`` is the cost given to a bad hard clause,
        ``extra["fixed_by_hard"]`` the atoms unit propagation fixed.
    """
    options = options or Options()
    if rng is None:
        raise ConfigError("maxwalksat.run needs a numpy.random.Generator")
    check_queries(network, queries)
    start = time.perf_counter()
    a = prepare(network)
    ws = Workspace(a)
    rs = seed_state(rng)
    fixed = 0 if options.break_hard else propagate_hard(a, ws)
    flips, succeeded = solve(a, ws, options, rs, progress=progress, keep_fixed=fixed > 0)
    state = ws.low.copy()
    unsat, hard_bad = score_state(network, state)
    message = (f"MaxWalkSAT ({_HEURISTICS[options.heuristic]}): {flips} flips, "
               f"unsatisfied weight {unsat:g}, {hard_bad} hard clauses broken")
    return InferenceResult(
        method="maxwalksat",
        marginals=None,
        state=state,
        converged=succeeded,
        n_iter=flips,
        message=message,
        timings={"infer": time.perf_counter() - start},
        unsat_weight=unsat,
        hard_violated=hard_bad,
        extra={"hard_weight": a.hard_weight, "fixed_by_hard": fixed},
    )
