"""Marginals by MC-SAT (Poon and Domingos 2006), Alchemy's default ``-ms``.

The chain starts from a MaxWalkSAT solution of the hard clauses alone
(:mod:`hmlv.infer.maxwalksat`, Alchemy's tabu defaults).  Each step then

1. keeps every clause that is *good* in the current state (a positive clause
   satisfied, a negative clause unsatisfied) with probability
   ``1 - exp(-|w|)``, and every good hard clause always;
2. replaces the state by a SampleSAT solution of the kept clauses
   (:mod:`hmlv.infer.samplesat`: unit propagation, random start, WalkSAT and
   simulated-annealing moves, ``num_solutions`` solution steps).

``burn_in`` steps are thrown away, then ``max_steps`` samples are counted.
The marginal of an atom is the fraction of counted samples in which it is
true (raw; Alchemy's printed smoothing ``(10000 p + 0.5) / 10001`` is the
caller's business), and a query formula's probability the fraction of samples
satisfying its conjunction (an atom of it that is not a network variable is
a free atom, drawn as a fair coin in every sample).  ``!`` blocks hold
exactly one true member in every sample.

Hard clauses that MaxWalkSAT cannot satisfy raise
:class:`~hmlv.errors.InferenceError`.  With ``max_seconds``, burn-in ends
early once the time is used up and sampling stops then too (after at least one
sample), as in Alchemy; the result then depends on the machine's speed.

The loops run in numba (:mod:`hmlv.infer._sat_kernels`).  Small networks
without hard clauses and blocks take a numpy path instead
(:mod:`hmlv.infer._mcsat_numpy`: the same kept clauses, a Gibbs sweep on the
slice instead of SampleSAT, several chains, Rao-Blackwellised marginals), since
there numba's start-up costs more than the whole run; ``engine`` chooses.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError, InferenceError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import maxwalksat, samplesat
from hmlv.infer._sat_common import (
    Workspace,
    check_queries,
    formula_arrays,
    prepare,
    score_state,
    seed_state,
)
from hmlv.infer.result import InferenceResult

__all__ = ["Options", "run"]

_CHUNK_SECONDS = 0.25   # aim for a progress call about this often


@dataclass(frozen=True)
class Options:
    """Settings of MC-SAT, with Alchemy's defaults (``infer`` flags in brackets).

    Attributes
    ----------
    burn_in : int
        Steps thrown away before counting [``-burnMaxSteps``, 100].
    max_steps : int
        Samples counted [``-maxSteps``, 1000].
    max_seconds : float or None
        Time limit for burn-in and sampling [``-maxSeconds``, none].
    num_solutions : int
        SampleSAT solution steps per sample [``-numSolutions``, 10].
    sa_ratio : int
        SampleSAT's percent of annealing moves off a solution (only without
        ``late_sa``) [``-saRatio``, 50].
    sa_temperature : int
        SampleSAT's annealing temperature times 100 [``-saTemperature``, 80].
    late_sa : bool
        SampleSAT anneals only at a solution [``-lateSa``, true].
    tabu_length : int
        Tabu tenure of the WalkSAT moves [``-tabuLength``, 10].
    mws_max_steps : int
        Flips of the initial MaxWalkSAT and of each SampleSAT run
        [``-mwsMaxSteps``, 1000000].
    mws_tries : int
        Tries of the initial MaxWalkSAT [``-tries``, 1].
    init_heuristic : int
        Heuristic of the initial MaxWalkSAT [``-heuristic``, 2 (tabu)].
    engine : str
        ``"numba"`` (SampleSAT kernels), ``"numpy"`` (networks without hard
        clauses or blocks only) or ``"auto"``: numpy when
        :func:`hmlv.infer._mcsat_numpy.eligible` holds, else numba.
    """

    burn_in: int = 100
    max_steps: int = 1000
    max_seconds: float | None = None
    num_solutions: int = 10
    sa_ratio: int = 50
    sa_temperature: int = 80
    late_sa: bool = True
    tabu_length: int = 10
    mws_max_steps: int = 1_000_000
    mws_tries: int = 1
    init_heuristic: int = 2
    engine: str = "auto"

    def __post_init__(self) -> None:
        if self.engine not in ("auto", "numba", "numpy"):
            raise ConfigError(f"engine must be 'auto', 'numba' or 'numpy', got {self.engine!r}")
        if self.burn_in < 0:
            raise ConfigError(f"burn_in must be >= 0, got {self.burn_in}")
        if self.max_steps < 1:
            raise ConfigError(f"max_steps must be >= 1, got {self.max_steps}")
        if self.max_seconds is not None and self.max_seconds <= 0:
            raise ConfigError(f"max_seconds must be > 0, got {self.max_seconds}")
        self.samplesat_options()   # validates the SampleSAT settings
        self.maxwalksat_options()

    def samplesat_options(self) -> samplesat.Options:
        """The settings of each step's SampleSAT run."""
        return samplesat.Options(max_steps=self.mws_max_steps, num_solutions=self.num_solutions,
                                 sa_ratio=self.sa_ratio, sa_temperature=self.sa_temperature,
                                 late_sa=self.late_sa, tabu_length=self.tabu_length)

    def maxwalksat_options(self) -> maxwalksat.Options:
        """The settings of the initial MaxWalkSAT on the hard clauses."""
        return maxwalksat.Options(max_steps=self.mws_max_steps, tries=self.mws_tries,
                                  heuristic=self.init_heuristic, tabu_length=self.tabu_length,
                                  sa_ratio=self.sa_ratio, sa_temperature=self.sa_temperature,
                                  late_sa=self.late_sa)


def run(network: GroundNetwork, queries: np.ndarray | None, options: Options | None = None,
        rng: np.random.Generator | None = None, *,
        progress: Callable[[int, int], None] | None = None) -> InferenceResult:
    """Marginals of every network variable by MC-SAT.

    Parameters
    ----------
    network : GroundNetwork
    queries : int array or None
        Network variables of interest (checked; all marginals are computed).
    options : Options, optional
        Defaults to Alchemy's settings.
    rng : numpy.random.Generator
        The only source of randomness (one seed is drawn for the kernels).
    progress : callable, optional
        Called as ``progress(steps done, burn_in + max_steps)`` now and then.

    Returns
    -------
    InferenceResult
        ``marginals``, ``state`` (the last sample), ``n_iter`` = samples
        counted, ``formula_probabilities``; ``extra`` holds the burn-in steps
        done, ``samplesat_failures`` (steps whose SampleSAT found no solution),
        ``init_flips``, ``samplesat_flips``, ``hard_weight`` and ``engine``
        (``"numba"`` or ``"numpy"``; the numpy engine adds ``chains`` and
        counts no flips).

    Raises
    ------
    InferenceError
        If the hard clauses (with the blocks) cannot be satisfied.
    """
    o = options or Options()
    if rng is None:
        raise ConfigError("mcsat.run needs a numpy.random.Generator")
    check_queries(network, queries)
    t0 = time.perf_counter()
    a = prepare(network)
    if _use_numpy(a, o.engine):
        return _run_numpy(network, a, o, rng, progress, t0)
    from hmlv.infer import _sat_kernels as K

    ws = Workspace(a)
    rs = seed_state(rng)

    init_flips = 0
    if a.hard.any():
        init_flips, _ = maxwalksat.solve(a, ws, o.maxwalksat_options(), rs, alive=a.hard.copy())
        broken = score_state(network, ws.low)[1]
        if broken:
            raise InferenceError(
                f"MC-SAT: the hard clauses cannot be satisfied (MaxWalkSAT left {broken} of "
                f"{int(network.hard.sum())} broken after {init_flips} flips)")
    else:
        ws.fixed[:] = 0
        ws.random_state(a, rs)
        ws.low[:] = ws.x
    ws.x[:] = ws.low
    t_init = time.perf_counter()

    f_ptr, f_var, f_pos, n_free = formula_arrays(network)
    f_counts = np.zeros(f_ptr.shape[0] - 1, dtype=np.int64)
    free_vals = np.zeros(n_free, dtype=np.int8)
    counts = np.zeros(a.n_vars, dtype=np.int64)
    keep_prob = -np.expm1(-a.w_abs)
    ss_args = ws.samplesat_args(a, rs, o.samplesat_options())
    tail = (a.hard, keep_prob, counts, f_ptr, f_var, f_pos, f_counts, free_vals)
    total = o.burn_in + o.max_steps
    chunked = progress is not None or o.max_seconds is not None

    def phase(n_wanted: int, counting: bool, done_before: int, need_one: bool) -> int:
        done = 0
        chunk = n_wanted if not chunked else 1
        while done < n_wanted:
            if (o.max_seconds is not None and time.perf_counter() - t_init >= o.max_seconds
                    and not (need_one and done == 0)):
                break
            n = min(chunk, n_wanted - done)
            t = time.perf_counter()
            K.mcsat_steps(n, counting, *ss_args, *tail)
            done += n
            if progress is not None:
                progress(done_before + done, total)
            if chunked and time.perf_counter() - t < _CHUNK_SECONDS / 2:
                chunk *= 2
        return done

    burned = phase(o.burn_in, False, 0, False)
    samples = phase(o.max_steps, True, burned, True)
    t_end = time.perf_counter()

    marginals = counts / samples
    formula_probabilities = tuple((f_counts / samples).tolist())
    failures = int(ws.stats[0])
    message = (f"MC-SAT: {burned} burn-in steps, {samples} samples"
               + (f", {failures} SampleSAT runs without a solution" if failures else ""))
    return InferenceResult(
        method="mcsat",
        marginals=marginals,
        state=ws.x.copy(),
        converged=samples == o.max_steps and failures == 0,
        n_iter=samples,
        message=message,
        timings={"init": t_init - t0, "infer": t_end - t_init},
        formula_probabilities=formula_probabilities,
        extra={"burn_in": burned, "samplesat_failures": failures,
               "unit_propagation_conflicts": int(ws.stats[1]), "init_flips": init_flips,
               "samplesat_flips": int(ws.stats[2]), "hard_weight": a.hard_weight,
               "engine": "numba"},
    )


def _use_numpy(a, engine: str) -> bool:
    from hmlv.infer import _mcsat_numpy

    if engine == "numpy":
        if a.hard.any() or a.block_ptr.shape[0] > 1:
            raise ConfigError("MC-SAT's numpy engine takes networks without hard clauses "
                              "and blocks only")
        return True
    return engine == "auto" and _mcsat_numpy.eligible(a)


def _run_numpy(network: GroundNetwork, a, o: Options, rng: np.random.Generator,
               progress, t0: float) -> InferenceResult:
    """:func:`run` by :mod:`hmlv.infer._mcsat_numpy`."""
    from hmlv.infer import _mcsat_numpy

    if not isinstance(rng, np.random.Generator):
        raise ConfigError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    t_init = time.perf_counter()
    out = _mcsat_numpy.sample(a, formula_arrays(network), o.burn_in, o.max_steps,
                              o.max_seconds, rng, progress)
    t_end = time.perf_counter()
    samples = out["samples"]
    return InferenceResult(
        method="mcsat",
        marginals=out["counts"] / samples,
        state=out["state"],
        converged=samples == o.max_steps,
        n_iter=samples,
        message=(f"MC-SAT (numpy, {out['chains']} chains): {out['burned']} burn-in steps "
                 f"each, {samples} samples"),
        timings={"init": t_init - t0, "infer": t_end - t_init},
        formula_probabilities=tuple((out["f_counts"] / samples).tolist()),
        extra={"burn_in": out["burned"], "samplesat_failures": 0,
               "unit_propagation_conflicts": 0, "init_flips": 0, "samplesat_flips": 0,
               "hard_weight": a.hard_weight, "engine": "numpy", "chains": out["chains"]},
    )
