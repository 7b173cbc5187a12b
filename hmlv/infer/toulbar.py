"""Exact MAP by toulbar2 (the default of ``hmlv infer -m`` / ``-a``).

The ground network becomes a weighted constraint network with integer costs
(:mod:`hmlv.infer._cost_network`: sorted scopes, hard clauses and ``!`` blocks
as forbidden tuples, weights scaled so that the integer optimum is the true
one) and toulbar2's branch and bound looks for the state of least unsatisfied
weight, within ``max_seconds`` of CPU time.  It ends either with the optimum
proven, or at the limit with its best state and the best lower bound it
proved; the result says which (``extra["optimal"]``, ``extra["gap"]``).

Solvers, first found wins (``solver="auto"``): the ``pytoulbar2`` module
(``pip install pytoulbar2``, in-process), then the ``toulbar2`` program on the
``PATH`` (Debian's ``toulbar2`` package), then MaxWalkSAT
(:mod:`hmlv.infer.maxwalksat`) with a note in the message.  MaxWalkSAT also
takes over when toulbar2 finds no state at all: the hard clauses cannot all
hold (MaxWalkSAT then breaks as few as it can) or the limit came first.

Atoms that no clause constrains are left false by toulbar2's value order, and
blocks keep one true member; atoms outside the network follow Alchemy's rules
in :func:`hmlv.infer.api.query_map_state`, as with MaxWalkSAT.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer.result import InferenceResult

__all__ = ["Options", "run", "SOLVERS"]

SOLVERS = ("auto", "pytoulbar2", "toulbar2", "maxwalksat")


@dataclass(frozen=True)
class Options:
    """Settings of the exact MAP solver.

    Attributes
    ----------
    max_seconds : float
        CPU-time limit of toulbar2's search, in seconds (rounded up to whole
        seconds) [``-maxSeconds``, 60].
    solver : str
        ``"auto"`` (pytoulbar2, else the toulbar2 program, else MaxWalkSAT),
        ``"pytoulbar2"``, ``"toulbar2"`` or ``"maxwalksat"``.
    mws_max_steps : int
        Flips of the MaxWalkSAT fallback [``-mwsMaxSteps``, 1000000].
    tries : int
        Tries of the MaxWalkSAT fallback [``-tries``, 1].
    """

    max_seconds: float = 60.0
    solver: str = "auto"
    mws_max_steps: int = 1_000_000
    tries: int = 1

    def __post_init__(self) -> None:
        if not self.max_seconds > 0:
            raise ConfigError(f"max_seconds must be > 0, got {self.max_seconds}")
        if self.solver not in SOLVERS:
            raise ConfigError(f"solver must be one of {', '.join(SOLVERS)}, got "
                              f"'{self.solver}'")


def _toulbar(network: GroundNetwork, options: Options, seed: int):
    """(answer, cost network, note): toulbar2's answer, or None with why not."""
    from hmlv.infer import _toulbar_solvers as S
    from hmlv.infer._cost_network import cost_network

    want = options.solver
    use_module = want in ("auto", "pytoulbar2") and S.have_module()
    program = S.binary_path() if want in ("auto", "toulbar2") and not use_module else None
    if not use_module and program is None:
        if want == "maxwalksat":
            return None, None, "MaxWalkSAT chosen"
        return None, None, ("toulbar2 not found (pip install pytoulbar2, or install the "
                            "toulbar2 program); MaxWalkSAT used instead, optimality unproven")
    cn = cost_network(network)
    if use_module:
        answer = S.solve_module(cn, options.max_seconds, seed)
    else:
        answer = S.solve_binary(cn, options.max_seconds, seed, program)
    if answer.state is None:
        why = ("the hard clauses cannot all hold" if answer.optimal or answer.lower_bound >= cn.top
               else f"no state within {options.max_seconds:g} s")
        return None, cn, f"{answer.solver} found no state ({why}); MaxWalkSAT used instead"
    return answer, cn, ""


def _fallback(network, options, rng, progress, note, t0) -> InferenceResult:
    from hmlv.infer import maxwalksat

    mws = maxwalksat.Options(max_steps=options.mws_max_steps, tries=options.tries)
    result = maxwalksat.run(network, None, mws, rng, progress=progress)
    extra = dict(result.extra)
    extra.update({"optimal": False, "solver": "maxwalksat", "note": note})
    return InferenceResult(
        method="toulbar2", marginals=None, state=result.state, converged=False,
        n_iter=result.n_iter, message=f"{note}: {result.message}",
        timings={"infer": time.perf_counter() - t0}, unsat_weight=result.unsat_weight,
        hard_violated=result.hard_violated, extra=extra)


def run(network: GroundNetwork, queries: np.ndarray | None, options: Options | None = None,
        rng: np.random.Generator | None = None, *,
        progress: Callable[[int, int], None] | None = None) -> InferenceResult:
    """MAP state of ``network`` by toulbar2 (MaxWalkSAT where toulbar2 is missing).

    Parameters
    ----------
    network : GroundNetwork
        The ground network.
    queries : int array or None
        Network variables of interest (checked; the whole state is returned).
    options : Options, optional
        Time limit and solver choice.
    rng : numpy.random.Generator
        Seeds toulbar2 (and the MaxWalkSAT fallback).
    progress : callable, optional
        Passed to the MaxWalkSAT fallback.

    Returns
    -------
    InferenceResult
        ``state``, ``unsat_weight``, ``hard_violated``; ``converged`` = the
        optimum is proven; ``extra``: ``optimal``, ``lower_bound`` (weight units,
        on the network's unsatisfied weight), ``gap`` (relative, 0 when proven),
        ``solver``, ``scale``, ``rounding_bound``.
    """
    from hmlv.infer._sat_common import check_queries, score_state

    options = options or Options()
    if rng is None:
        raise ConfigError("toulbar.run needs a numpy.random.Generator")
    check_queries(network, queries)
    t0 = time.perf_counter()
    seed = int(rng.integers(1, 2**31 - 1))
    answer, cn, note = _toulbar(network, options, seed)
    if answer is None:
        return _fallback(network, options, rng, progress, note, t0)
    state = answer.state
    unsat, hard_bad = score_state(network, state)
    lower = answer.lower_bound / cn.scale - cn.rounding_bound
    lower = min(lower, unsat)
    gap = 0.0 if answer.optimal or unsat <= 0 else (unsat - max(lower, 0.0)) / unsat
    if answer.optimal:
        message = f"{answer.solver}: proven optimum, unsatisfied weight {unsat:g}"
        if cn.rounding_bound > 0:
            message += f" (within {cn.rounding_bound:.2g} of rounding)"
    else:
        message = (f"{answer.solver}: time limit {options.max_seconds:g} s reached; "
                   f"unsatisfied weight {unsat:g}, lower bound {lower:g} "
                   f"(gap {100 * gap:.3g} %)")
    return InferenceResult(
        method="toulbar2", marginals=None, state=state, converged=answer.optimal,
        n_iter=0, message=message, timings={"infer": time.perf_counter() - t0},
        unsat_weight=unsat, hard_violated=hard_bad,
        extra={"optimal": answer.optimal, "lower_bound": lower, "gap": gap,
               "solver": answer.solver, "scale": cn.scale,
               "rounding_bound": cn.rounding_bound})
