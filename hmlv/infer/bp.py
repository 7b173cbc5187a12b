"""Loopy belief propagation (sum-product) on the clause factor graph, as Alchemy's ``-bp``.

Each ground clause is a factor with potential ``e^w`` when satisfied and 1
otherwise (any sign of ``w``); hard clauses use their stored weight, 10
(Alchemy's quirk U3, see :attr:`Options.hard_weight`).  Each ``!`` block is an
exactly-one factor over its members.  This is a deliberate difference from
Alchemy, whose BP ignores blocks (U7): under hmlv's BP a block's marginals sum
to about one.

Messages have closed forms (:mod:`hmlv.infer._bp_kernels`), so one iteration
costs O(number of literals).  Two engines compute them: the numba kernels and
a vectorised numpy twin (:mod:`hmlv.infer._bp_numpy`) that spares short runs
the half second of loading numba; they agree to rounding
(:attr:`Options.engine`).  The schedule is Alchemy's (``infer/bp.h``): all
messages start at 1 (log-odds 0); every iteration, all factors send from the
previous variable messages and all variables send from the previous factor
messages (flooding), and the beliefs are products of the incoming factor
messages.  Without damping, every even iteration repeats the previous odd
one's factor messages (Alchemy's log shows a belief change of exactly 0
there), so only odd iterations are computed: the same numbers at half the
cost.  The reported marginal is Alchemy's reading of a belief: log-odds
clipped to ``±ln 1e6`` and smoothed by ``1e-6`` (``infer/node.h``), unless
``alchemy_beliefs=False``.  The run has converged once the largest change of a
belief stays below ``conv_thresh`` for ``conv_iterations`` iterations in a row;
Alchemy then keeps going to ``max_steps`` (Q13), hmlv stops unless
``stop_on_convergence=False``.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError
from hmlv.ground.network import GroundNetwork
from hmlv.infer import _bp_numpy
from hmlv.infer._common import independent_formula_probabilities
from hmlv.infer.result import InferenceResult

__all__ = ["Options", "run"]


@dataclass(frozen=True)
class Options:
    """Settings of belief propagation (Alchemy's defaults).

    Attributes
    ----------
    max_steps : int
        Largest number of iterations (Alchemy's ``-maxSteps``).
    conv_thresh : float
        A belief change below this counts towards convergence (``-convThresh``).
    conv_iterations : int
        Consecutive iterations below the threshold needed (``-convIterations``).
    damping : float
        In ``[0, 1)``: each new factor message is ``(1-damping)*new + damping*old``
        in log-odds (0, Alchemy's behaviour, means no damping).
    stop_on_convergence : bool
        Stop as soon as the run has converged (Alchemy runs all ``max_steps``).
    hard_weight : float or None
        ``None``: hard clauses keep their stored weight (10, as in Alchemy).  A
        number: hard clauses get this weight (with the stored weight's sign).
    alchemy_beliefs : bool
        Report beliefs as Alchemy prints them (clipped log-odds, 1e-6 smoothing);
        ``False`` gives the plain normalised beliefs.
    engine : str
        ``"numba"`` (compiled kernels), ``"numpy"`` (vectorised, never imports
        numba) or ``"auto"``: numba if its kernels are already loaded in this
        process, else numpy.  The two agree to rounding (about 1e-15).  numpy's
        vectorised ``exp``/``log`` make it as fast per iteration as the scalar
        kernels on large networks, and it spares a cold process the half
        second of loading numba; once loaded, numba has the lower overhead per
        call on small networks.
    """

    max_steps: int = 1000
    conv_thresh: float = 1e-4
    conv_iterations: int = 20
    damping: float = 0.0
    stop_on_convergence: bool = True
    hard_weight: float | None = None
    alchemy_beliefs: bool = True
    engine: str = "auto"


#: engines of :attr:`Options.engine`
ENGINES = ("auto", "numpy", "numba")


def _check(options: Options) -> None:
    if options.max_steps < 0:
        raise ConfigError(f"option max_steps must be non-negative, got {options.max_steps}")
    if options.conv_iterations < 1:
        raise ConfigError(f"option conv_iterations must be at least 1, got "
                          f"{options.conv_iterations}")
    if not 0.0 <= options.damping < 1.0:
        raise ConfigError(f"option damping must be in [0, 1), got {options.damping}")
    if options.engine not in ENGINES:
        raise ConfigError(f"option engine must be one of {', '.join(ENGINES)}, got "
                          f"'{options.engine}'")
    if options.hard_weight is not None and not np.isfinite(options.hard_weight):
        raise ConfigError("option hard_weight must be finite (BP reads hard clauses as weighted)")


def run(network: GroundNetwork, queries: np.ndarray | None, options: Options | None = None,
        rng: np.random.Generator | None = None, *, progress=None) -> InferenceResult:
    """Run loopy BP and return every variable's marginal.

    Parameters
    ----------
    network : GroundNetwork
    queries : int array or None
        Ignored: BP computes every variable's belief (Alchemy prints them all).
    options : Options, optional
        Defaults to ``Options()``.
    rng : numpy.random.Generator
        Unused (BP is deterministic); accepted for the common interface.
    progress : callable, optional
        ``progress(done, total)`` about every 1% of ``max_steps``.

    Returns
    -------
    InferenceResult
        ``marginals``; ``converged`` and ``n_iter`` by Alchemy's rule;
        ``extra["max_belief_change"]`` and ``extra["max_message_change"]`` of
        the last iteration computed (without damping, an even iteration only
        repeats the odd one before it, so the last odd one);
        ``formula_probabilities`` as products of the conjuncts' beliefs.
    """
    options = options or Options()
    _check(options)
    start = time.perf_counter()
    weight = network.weight.astype(np.float64)
    if options.hard_weight is not None:
        weight = np.where(network.hard, np.copysign(float(options.hard_weight), weight), weight)
    lits = network.lits.astype(np.int64)
    lit_ptr = network.lit_ptr.astype(np.int64)
    edge_var = lits >> 1
    edge_neg = (lits & 1).astype(np.int8)
    block_ptr = network.block_ptr.astype(np.int64)
    block_var = network.block_vars.astype(np.int64)
    n_edges, n_bedges = lits.shape[0], block_var.shape[0]
    f2n = np.zeros(n_edges)
    n2f = np.zeros(n_edges)
    bf2n = np.zeros(n_bedges)
    bn2f = np.zeros(n_bedges)
    msgprod = np.zeros(network.n_vars)
    new_f2n = np.empty(n_edges)
    new_bf2n = np.empty(n_bedges)
    logq = np.empty(n_edges)
    prev_belief = np.full(network.n_vars, 0.5)

    total = options.max_steps
    chunk = total if progress is None else max(1, total // 100)
    engine = options.engine
    if engine == "auto":
        engine = "numba" if "hmlv.infer._bp_kernels" in sys.modules else "numpy"
    if engine == "numba":
        from hmlv.infer import _bp_kernels as kernels

        def step(n_steps, conv_count, first_step):
            return kernels.iterate(
                n_steps, lit_ptr, edge_var, edge_neg, weight, block_ptr, block_var, f2n, n2f,
                bf2n, bn2f, msgprod, new_f2n, new_bf2n, logq, prev_belief,
                float(options.damping), float(options.conv_thresh),
                int(options.conv_iterations), bool(options.stop_on_convergence), conv_count,
                first_step)
        final_beliefs = kernels.beliefs
    else:
        # edges renumbered so that every group's messages are contiguous runs (the
        # state arrays, all zero here, are indexed by the plan's edges from now on)
        plan = _bp_numpy.make_plan(lit_ptr, edge_neg, weight, block_ptr, edge_var, block_var,
                                   network.n_vars, contiguous=True)
        plan_var = edge_var[plan.perm]

        def step(n_steps, conv_count, first_step):
            return _bp_numpy.iterate(
                n_steps, plan, plan_var, block_var, f2n, n2f, bf2n, bn2f, msgprod, new_f2n,
                new_bf2n, prev_belief, float(options.damping), float(options.conv_thresh),
                int(options.conv_iterations), bool(options.stop_on_convergence), conv_count,
                first_step)
        final_beliefs = _bp_numpy.beliefs
    done = 0
    conv_count = 0
    converged = False
    max_diff = 0.0
    max_msg = 0.0
    while done < total:
        steps, conv_count, max_diff, max_msg, now_converged = step(
            min(chunk, total - done), conv_count, done + 1)
        done += steps
        converged = converged or now_converged
        if progress is not None:
            progress(done, total)
        if converged and options.stop_on_convergence:
            break
    marginals = final_beliefs(msgprod, bool(options.alchemy_beliefs))
    elapsed = time.perf_counter() - start
    if converged:
        message = f"BP converged after {done} iterations (last max belief change {max_diff:.3g})"
    else:
        message = (f"BP did not converge after {done} iterations (max belief change "
                   f"{max_diff:.3g} at the last iteration computed")
        if options.damping == 0.0 and done > 1:
            # the flooding schedule repeats every odd iteration's messages in the next one
            message += (f", {done if done % 2 else done - 1}; an even iteration repeats "
                        "the odd one before it; try --damping 0.5")
        message += ")"
    return InferenceResult(
        method="bp",
        marginals=marginals,
        state=None,
        converged=converged,
        n_iter=done,
        message=message,
        timings={"infer": elapsed},
        formula_probabilities=independent_formula_probabilities(network, marginals),
        extra={"max_belief_change": float(max_diff), "max_message_change": float(max_msg)},
    )
