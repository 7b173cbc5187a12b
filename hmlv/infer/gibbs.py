"""Gibbs sampling, as Alchemy's ``-p`` (``infer/gibbssampler.h``, ``infer/mcmc.h``).

``num_chains`` independent chains.  Each starts, as in Alchemy, from a
MaxWalkSAT solution (:mod:`hmlv.infer.maxwalksat`, ``init="maxwalksat"``), or
from a random state that respects the blocks, repaired by a WalkSAT walk over
the broken hard clauses (``init="walksat"``), then runs
``burn_max_steps`` burn-in sweeps and ``max_steps`` counted sweeps, each
rounded up to a multiple of ``samples_per_test`` as in Alchemy.  A sweep
resamples every block as one multi-valued variable (which member is true),
then every other variable in order, from its conditional distribution.  Hard
clauses carry Alchemy's finite weight, the sum of the absolute soft weights
plus 10 (``hard_weight``), always in the direction of satisfying them.  The
marginal of a variable is the fraction of counted sweeps, over all chains, in
which it was true (raw, not smoothed).

The inner loops are numba kernels (:mod:`hmlv.infer._gibbs_kernels`) seeded
from ``rng``, so a run is deterministic for a given generator state.
With ``test_convergence`` (Alchemy's ``-testConvergence``, off by default) a
chain stops sampling once, after ``min_steps`` sweeps, a fraction
``frac_converged`` of its variables' estimates is within ``epsilon_error``
with probability ``1 - delta`` (:func:`converged_fraction`), tested every
``samples_per_test`` sweeps; each chain is tested on its own counts (hmlv runs
the chains one after the other), and burn-in always runs ``burn_max_steps``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError, did_you_mean
from hmlv.ground.network import GroundNetwork
from hmlv.infer import _gibbs_kernels as kernels
from hmlv.infer._common import formula_var_lits
from hmlv.infer.result import InferenceResult

__all__ = ["Options", "run", "alchemy_hard_weight", "converged_fraction", "INITS"]

#: ways to start a chain
INITS = ("maxwalksat", "walksat")


@dataclass(frozen=True)
class Options:
    """Settings of Gibbs sampling (Alchemy's defaults).

    Attributes
    ----------
    num_chains : int
        Independent chains (``-numChains``).
    burn_min_steps, burn_max_steps : int
        Burn-in sweeps per chain (``-burnMinSteps``/``-burnMaxSteps``); without
        convergence tests, ``burn_max_steps`` sweeps are run.
    max_steps : int
        Counted sweeps per chain (``-maxSteps``).
    hard_weight : float or None
        Weight of a hard clause; ``None``: sum of the absolute soft weights + 10.
    samples_per_test : int
        Alchemy checks its stopping rules only every this many sweeps
        (``-samplesPerTest``), so burn-in and sampling lengths are rounded up
        to a multiple of it.
    init : str
        ``"maxwalksat"`` (Alchemy's ``-walksatType 1``) or ``"walksat"``.
    init_max_flips : int
        Flips of each chain's MaxWalkSAT run, or largest number of flips of the
        repairing walk.  Alchemy runs the full ``-mwsMaxSteps`` (10^6) per chain;
        a short run is enough for a starting point and keeps small problems fast.
    init_noise : float
        Probability of a random (rather than greedy) flip in the repairing walk.
    test_convergence : bool
        ``-testConvergence``: a chain stops sampling, after at least
        ``min_steps`` counted sweeps, at the first multiple of
        ``samples_per_test`` where a fraction ``frac_converged`` of the
        variables has converged (see :func:`converged_fraction`).
    min_steps : int
        ``-minSteps``: fewest counted sweeps per chain before the test may stop
        it (-1, Alchemy's default: no minimum).
    delta, epsilon_error, frac_converged : float
        ``-delta`` (0.05), ``-epsilonError`` (0.01), ``-fracConverged`` (0.95).
    """

    num_chains: int = 10
    burn_min_steps: int = 100
    burn_max_steps: int = 100
    max_steps: int = 1000
    hard_weight: float | None = None
    samples_per_test: int = 100
    init: str = "maxwalksat"
    init_max_flips: int = 10_000
    init_noise: float = 0.5
    test_convergence: bool = False
    min_steps: int = -1
    delta: float = 0.05
    epsilon_error: float = 0.01
    frac_converged: float = 0.95


def alchemy_hard_weight(network: GroundNetwork) -> float:
    """Alchemy's weight for hard clauses: sum of ``|w|`` over the soft ground clauses + 10."""
    return float(np.sum(np.abs(network.weight[~network.hard]))) + 10.0


def _maxwalksat_start(network: GroundNetwork, options: Options,
                      rng: np.random.Generator) -> np.ndarray:
    """A chain's start: a MaxWalkSAT state (Alchemy's default tabu heuristic)."""
    from hmlv.infer import maxwalksat

    result = maxwalksat.run(network, None, maxwalksat.Options(max_steps=options.init_max_flips),
                            rng)
    return np.asarray(result.state, dtype=np.int8)


def converged_fraction(counts: np.ndarray, n_samples: int, delta: float,
                       epsilon_error: float) -> float:
    """Fraction of variables whose estimate ``p = counts / n_samples`` has converged.

    A variable has converged when the half-width of the two-sided ``1 - delta``
    normal confidence interval of its probability, ``z sqrt(p (1 - p) / n)``, is
    at most ``epsilon_error * max(p, 1 - p)`` (a fractional error of the more
    likely value, so that a variable never seen true converges too).
    """
    if not len(counts) or n_samples <= 0:
        return 1.0
    from statistics import NormalDist

    z = NormalDist().inv_cdf(1.0 - delta / 2.0)
    p = counts / float(n_samples)
    half_width = z * np.sqrt(p * (1.0 - p) / n_samples)
    return float(np.mean(half_width <= epsilon_error * np.maximum(p, 1.0 - p)))


def _chain_converged(chain_counts: np.ndarray, n_samples: int, options: Options) -> bool:
    if n_samples < options.min_steps:
        return False
    fraction = converged_fraction(chain_counts, n_samples, options.delta,
                                  options.epsilon_error)
    return fraction >= options.frac_converged


def _sweeps_text(counted: list[int]) -> str:
    low, high = min(counted), max(counted)
    return str(low) if low == high else f"{low}..{high} (converged)"


def _round_up(steps: int, multiple: int) -> int:
    """``steps`` rounded up to a multiple of ``multiple`` (Alchemy's check interval)."""
    return -(-steps // multiple) * multiple


def _check(options: Options) -> None:
    for name in ("num_chains", "max_steps", "samples_per_test"):
        if getattr(options, name) < 1:
            raise ConfigError(f"option {name} must be at least 1, got {getattr(options, name)}")
    for name in ("burn_min_steps", "burn_max_steps", "init_max_flips"):
        if getattr(options, name) < 0:
            raise ConfigError(f"option {name} must be non-negative, got {getattr(options, name)}")
    if options.init not in INITS:
        raise ConfigError(f"option init must be one of {', '.join(INITS)}, got "
                          f"'{options.init}'{did_you_mean(options.init, INITS)}")
    if not 0.0 <= options.init_noise <= 1.0:
        raise ConfigError(f"option init_noise must be in [0, 1], got {options.init_noise}")
    for name in ("delta", "epsilon_error", "frac_converged"):
        if not 0.0 < getattr(options, name) <= 1.0:
            raise ConfigError(f"option {name} must be in (0, 1], got {getattr(options, name)}")


def run(network: GroundNetwork, queries: np.ndarray | None, options: Options | None = None,
        rng: np.random.Generator | None = None, *, progress=None) -> InferenceResult:
    """Estimate every variable's marginal by Gibbs sampling.

    Parameters
    ----------
    network : GroundNetwork
    queries : int array or None
        Ignored: every variable is sampled and counted.
    options : Options, optional
        Defaults to ``Options()``.
    rng : numpy.random.Generator
        Source of the kernels' seed (required).
    progress : callable, optional
        ``progress(done, total)`` over the sweeps of all chains.

    Returns
    -------
    InferenceResult
        ``marginals``, ``n_iter`` = counted sweeps per chain,
        ``extra["hard_weight"]`` and ``extra["init_hard_broken"]`` (per chain,
        hard clauses the start left broken).
    """
    options = options or Options()
    _check(options)
    if rng is None:
        raise ConfigError("gibbs.run needs a numpy.random.Generator")
    start = time.perf_counter()
    n, nc = network.n_vars, network.n_clauses
    hard_weight = (alchemy_hard_weight(network) if options.hard_weight is None
                   else float(options.hard_weight))
    # a hard clause is a constraint to satisfy, whatever the sign of its stored weight
    weight = np.where(network.hard, hard_weight, network.weight).astype(np.float64)
    hard = network.hard.astype(np.bool_)
    lits = network.lits.astype(np.int64)
    lit_ptr = network.lit_ptr.astype(np.int64)
    occ_ptr, occ = network.occurrences()
    occ_ptr = occ_ptr.astype(np.int64)
    occ = occ.astype(np.int64)
    block_ptr = network.block_ptr.astype(np.int64)
    block_vars = network.block_vars.astype(np.int64)
    var_block = np.full(n, -1, dtype=np.int64)
    var_block[block_vars] = np.repeat(np.arange(network.n_blocks), np.diff(block_ptr))

    formulas = formula_var_lits(network)
    f_ptr = np.zeros(len(formulas) + 1, dtype=np.int64)
    np.cumsum([len(lits) for lits, _ in formulas], out=f_ptr[1:])
    f_lits = np.array([lit for lits, _ in formulas for lit in lits], dtype=np.int64)
    f_counts = np.zeros(len(formulas), dtype=np.int64)
    kernels.seed(int(rng.integers(0, 2**31 - 1)))
    counts = np.zeros(n, dtype=np.int64)
    x = np.zeros(n, dtype=np.int8)
    nsat = np.zeros(nc, dtype=np.int64)
    burn = _round_up(options.burn_max_steps, options.samples_per_test)
    n_steps = _round_up(options.max_steps, options.samples_per_test)
    per_chain = burn + n_steps
    total = options.num_chains * per_chain
    chunk = per_chain if progress is None else max(1, total // 100)
    broken = []
    counted: list[int] = []
    done = 0
    for _chain in range(options.num_chains):
        if options.init == "maxwalksat":
            x[:] = _maxwalksat_start(network, options, rng)
            kernels.count_true_literals(x, nsat, lit_ptr, lits)
            broken.append(int(np.count_nonzero(hard & (nsat == 0))))
        else:
            broken.append(int(kernels.init_chain(
                x, nsat, lit_ptr, lits, occ_ptr, occ, weight, hard, block_ptr, block_vars,
                var_block, int(options.init_max_flips), float(options.init_noise))))
        swept = 0
        start_counts = counts.copy() if options.test_convergence else None
        while swept < per_chain:
            counting = swept >= burn
            limit = per_chain if counting else burn
            steps = min(chunk, limit - swept)
            if counting and start_counts is not None:
                # stop at test points only: the next multiple of samples_per_test
                steps = min(steps, options.samples_per_test
                            - (swept - burn) % options.samples_per_test)
            kernels.sweeps(steps, counting, x, nsat, occ_ptr, occ, weight, block_ptr,
                           block_vars, var_block, counts, f_ptr, f_lits, f_counts)
            swept += steps
            done += steps
            if progress is not None:
                progress(done, total)
            if counting and start_counts is not None and _chain_converged(
                    counts - start_counts, swept - burn, options):
                break
        counted.append(swept - burn)
    n_samples = float(sum(counted))
    marginals = counts / n_samples
    free = np.array([0.5 ** n_free for _, n_free in formulas])
    formula_probabilities = tuple(float(p) for p in f_counts / n_samples * free)
    elapsed = time.perf_counter() - start
    return InferenceResult(
        method="gibbs",
        marginals=marginals,
        state=None,
        converged=True,
        n_iter=max(counted),
        message=(f"Gibbs sampling: {options.num_chains} chains x ({burn} burn-in + "
                 f"{_sweeps_text(counted)}) sweeps"),
        timings={"infer": elapsed},
        formula_probabilities=formula_probabilities,
        extra={"hard_weight": hard_weight, "init_hard_broken": tuple(broken),
               "sweeps_per_chain": tuple(counted)},
    )
