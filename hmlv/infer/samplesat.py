"""SampleSAT (Wei, Erenrich and Selman 2004) as Alchemy runs it inside MC-SAT.

SampleSAT draws a near-uniform random *solution* of a set of clauses that
must all stay good: a positive-weight clause good when satisfied, a
negative-weight clause good when unsatisfied (all its literals false).  Any
``!`` block keeps exactly one member true.  One draw goes as Alchemy's MC-SAT
step does (``logic/variablestate.h``, ``infer/maxwalksat.h``):

1. unit propagation: a negative clause fixes its atoms so that every literal
   is false; a clause left with one free literal fixes it true; a block
   member fixed true fixes the others false (and a block's last free member
   is fixed true).  Fixed atoms never move;
2. a random start (one random free member per block, fair coins elsewhere);
3. MaxWalkSAT with the SampleSat heuristic at unit clause cost and target 0:
   while the state is not a solution, a tabu WalkSAT move (or, when
   ``late_sa`` is off, a simulated-annealing move with probability
   ``sa_ratio`` percent); at a solution, a simulated-annealing move on a
   random atom, accepted with probability ``min(1, exp(delta / T))``,
   ``T = sa_temperature / 100``;
4. the run stops once ``num_solutions`` moves have ended in a solution (the
   last one is returned) or after ``max_steps`` flips (then the state with
   fewest bad clauses is returned, and the run counts as failed).

``sample`` draws independent solutions; ``run`` wraps it in the common
inference interface (marginals = fraction of draws in which an atom is true).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer._sat_common import Workspace, check_queries, prepare, seed_state
from hmlv.infer.result import InferenceResult

__all__ = ["Options", "run", "sample"]


@dataclass(frozen=True)
class Options:
    """Settings of SampleSAT, with Alchemy's defaults (``infer`` flags in brackets).

    Attributes
    ----------
    max_steps : int
        Flips per draw [``-mwsMaxSteps``, 1000000].
    num_solutions : int
        Moves that must end in a solution before a draw stops
        [``-numSolutions``, 10].
    sa_ratio : int
        Percent of simulated-annealing moves off a solution, used only when
        ``late_sa`` is off [``-saRatio``, 50].
    sa_temperature : int
        Annealing temperature times 100 [``-saTemperature``, 80].
    late_sa : bool
        Anneal only at a solution [``-lateSa``, true].
    tabu_length : int
        Tabu tenure of the WalkSAT moves [``-tabuLength``, 10].
    n_samples : int
        Independent draws made by :func:`run` (hmlv's addition).
    """

    max_steps: int = 1_000_000
    num_solutions: int = 10
    sa_ratio: int = 50
    sa_temperature: int = 80
    late_sa: bool = True
    tabu_length: int = 10
    n_samples: int = 1

    def __post_init__(self) -> None:
        if self.max_steps < 0:
            raise ConfigError(f"max_steps must be >= 0, got {self.max_steps}")
        if self.num_solutions < 1:
            raise ConfigError(f"num_solutions must be >= 1, got {self.num_solutions}")
        if not 0 <= self.sa_ratio <= 100:
            raise ConfigError(f"sa_ratio must be a percentage, got {self.sa_ratio}")
        if self.sa_temperature <= 0:
            raise ConfigError(f"sa_temperature must be > 0, got {self.sa_temperature}")
        if self.tabu_length < 0:
            raise ConfigError(f"tabu_length must be >= 0, got {self.tabu_length}")
        if self.n_samples < 1:
            raise ConfigError(f"n_samples must be >= 1, got {self.n_samples}")


def sample(network: GroundNetwork, options: Options | None, rng: np.random.Generator, *,
           n_samples: int | None = None, clause_mask: np.ndarray | None = None,
           ) -> tuple[np.ndarray, int]:
    """Draw independent SampleSAT solutions.

    Parameters
    ----------
    network : GroundNetwork
        Its clauses (all, or those in ``clause_mask``) must stay good; hard
        flags and weight sizes are ignored, only the weight's sign counts.
    options : Options or None
    rng : numpy.random.Generator
    n_samples : int, optional
        Number of draws (default ``options.n_samples``).
    clause_mask : bool array, optional
        The clauses that must stay good (default: all).

    Returns
    -------
    (int8[n_samples, n_vars], int)
        The draws and how many of them found no solution within ``max_steps``.
    """
    options = options or Options()
    n = options.n_samples if n_samples is None else int(n_samples)
    if n < 0:
        raise ConfigError(f"n_samples must be >= 0, got {n}")
    a = prepare(network, merge=False)
    if clause_mask is None:
        mask = np.ones(a.n_clauses, dtype=bool)
    else:
        mask = np.asarray(clause_mask, dtype=bool)
        if mask.shape != (network.n_clauses,):
            raise ConfigError(f"clause_mask must have {network.n_clauses} entries")
        mask = mask[a.kept]
    ws = Workspace(a)
    rs = seed_state(rng)
    out = np.zeros((n, a.n_vars), dtype=np.int8)
    if a.n_vars:
        from hmlv.infer import _sat_kernels as K

        K.samplesat_draws(n, out, mask, *ws.samplesat_args(a, rs, options))
    return out, int(ws.stats[0])


def run(network: GroundNetwork, queries: np.ndarray | None, options: Options | None = None,
        rng: np.random.Generator | None = None, *,
        progress: Callable[[int, int], None] | None = None) -> InferenceResult:
    """``options.n_samples`` SampleSAT solutions of all the network's clauses.

    Returns an :class:`InferenceResult` whose ``marginals`` are the fraction
    of draws in which each variable is true, ``state`` the last draw,
    ``n_iter`` the number of draws, ``converged`` whether every draw found a
    solution (``extra["failed"]`` counts those that did not).
    """
    options = options or Options()
    if rng is None:
        raise ConfigError("samplesat.run needs a numpy.random.Generator")
    check_queries(network, queries)
    start = time.perf_counter()
    draws, failed = sample(network, options, rng)
    if progress is not None:
        progress(options.n_samples, options.n_samples)
    return InferenceResult(
        method="samplesat",
        marginals=draws.mean(axis=0) if draws.size else np.zeros(network.n_vars),
        state=draws[-1].copy(),
        converged=failed == 0,
        n_iter=options.n_samples,
        message=f"SampleSAT: {options.n_samples} draws, {failed} without a solution",
        timings={"infer": time.perf_counter() - start},
        extra={"failed": failed},
    )
