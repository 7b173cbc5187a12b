"""Optimisers, kept apart from the objectives.

* :func:`lbfgs`: L-BFGS-B from scipy on any loss with value and gradient (PLL).
* :func:`voted_perceptron`, :func:`diagonal_newton`, :func:`scaled_conjugate_gradient`:
  the discriminative methods of Lowd & Domingos (2007), with Alchemy's rules:
  per-weight learning rates for VP (the gradient of weight k divided by its
  true count in the training data), Polak-Ribiere directions preconditioned by
  the inverse diagonal Hessian for CG, a step length from the trust-region
  quadratic model ``alpha = -g.d / (d.H.d + lambda d.d)``, lambda adjusted from
  the ratio of the real to the predicted change (halved when the ratio is above
  0.75, multiplied by 4 when negative, which also backtracks), and a stop when
  the predicted improvement ``-g.dw`` falls below ``min_ll_change``.  As in
  Alchemy, ``H`` in these products is the covariance of the counts (the prior's
  curvature enters only the diagonal preconditioner).

With sampled counts the iterates of CG and Newton end up wandering around the
optimum by the noise of the gradient (and Alchemy's stop test fires on a
noisy estimate); ``average=True`` returns the mean of the second half of the
iterates instead of the last one (Polyak-Ruppert averaging), which cancels
most of that noise at no extra sampling cost.  Alchemy returns the last
iterate (``discriminativelearner.h``, end of ``learnWeights``: the average
only under MaxWalkSAT).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from hmlv.learn.expect import CountStats
from hmlv.learn.objective import Evaluation, GaussianPrior
from hmlv.learn.result import IterationRecord

__all__ = ["OptimOutcome", "lbfgs", "voted_perceptron", "diagonal_newton",
           "scaled_conjugate_gradient"]

Callback = Callable[[IterationRecord], None]


@dataclass(frozen=True)
class OptimOutcome:
    """Parameters, convergence and history of one optimiser run."""

    weights: np.ndarray
    success: bool
    n_iter: int
    message: str
    history: tuple[IterationRecord, ...]


def _emit(history: list, callback: Callback | None, record: IterationRecord) -> None:
    history.append(record)
    if callback is not None:
        callback(record)


def lbfgs(evaluate: Callable[[np.ndarray], Evaluation], w0: np.ndarray, *,
          max_iter: int = 10000, conv_thresh: float = 1e-5,
          callback: Callback | None = None) -> OptimOutcome:
    """Minimise a loss with L-BFGS-B (``-gMaxIter``, ``-gConvThresh`` = relative change)."""
    history: list[IterationRecord] = []
    last: dict = {}

    def fun(w):
        ev = evaluate(w)
        last["w"], last["ev"] = np.array(w, copy=True), ev
        return ev.value, ev.gradient

    def on_iter(wk):
        ev = last["ev"] if np.array_equal(wk, last.get("w")) else evaluate(wk)
        record = IterationRecord(len(history) + 1, float(ev.value),
                                 float(np.linalg.norm(ev.gradient)), np.array(wk, copy=True))
        _emit(history, callback, record)

    if len(w0) == 0:
        return OptimOutcome(np.zeros(0), True, 0, "no weights to learn", ())
    res = minimize(fun, np.asarray(w0, dtype=np.float64), jac=True, method="L-BFGS-B",
                   callback=on_iter,
                   options={"maxiter": int(max_iter), "ftol": float(conv_thresh), "gtol": 1e-10})
    message = res.message if isinstance(res.message, str) else str(res.message)
    return OptimOutcome(np.asarray(res.x), bool(res.success), int(res.nit), message,
                        tuple(history))


def _loss_gradient(stats: CountStats, train: np.ndarray, prior: GaussianPrior,
                   w: np.ndarray) -> np.ndarray:
    return stats.mean - train + prior.gradient(w)


def voted_perceptron(map_counts: Callable[[np.ndarray], np.ndarray], train: np.ndarray,
                     prior: GaussianPrior, *, n_iter: int = 100, learning_rate: float = 0.001,
                     per_weight: bool = True, rescale_counts: np.ndarray | None = None,
                     momentum: float = 0.0, average: bool = True,
                     callback: Callback | None = None, max_seconds: float = 0.0,
                     trace: list | None = None, w0: np.ndarray | None = None) -> OptimOutcome:
    """Voted perceptron (Collins 2002; Singla & Domingos 2005) on MAP counts.

    Each iteration moves ``w`` by ``learning_rate`` times the training counts
    minus the MAP state's counts (minus the prior's gradient), divided per
    weight by the weight's training count when ``per_weight``; the result is
    the average of the iterates (the last iterate when ``average`` is false,
    as Alchemy does under MC-SAT).  ``trace``, when given, receives each
    iteration's MAP counts; ``w0`` is the start (zeros by default).
    """
    k = len(train)
    w = np.zeros(k) if w0 is None else np.array(w0, dtype=np.float64)
    mean_w = np.zeros(k)
    change = np.zeros(k)
    scale = np.ones(k)
    if per_weight:
        counts = train if rescale_counts is None else rescale_counts
        scale = np.where(counts > 0, 1.0 / np.where(counts > 0, counts, 1.0), 1.0)
    history: list[IterationRecord] = []
    start = time.perf_counter()
    done = 0
    message = f"ran {n_iter} iterations"
    for it in range(1, n_iter + 1):
        if max_seconds > 0 and time.perf_counter() - start > max_seconds:
            message = f"time limit of {max_seconds:g} s reached after {done} iterations"
            break
        done = it
        counts_map = map_counts(w)
        if trace is not None:
            trace.append(counts_map)
        grad = (counts_map - train) * scale + prior.gradient(w)
        _emit(history, callback,
              IterationRecord(it, float("nan"), float(np.linalg.norm(grad)), w.copy()))
        change = -learning_rate * grad + momentum * change
        w = w + change
        mean_w = ((it - 1) * mean_w + w) / it
    return OptimOutcome(mean_w if average else w, True, done, message, tuple(history))


def diagonal_newton(stats_fn: Callable[[np.ndarray], CountStats], train: np.ndarray,
                    prior: GaussianPrior, **kwargs) -> OptimOutcome:
    """Diagonal Newton: direction ``-g / diag(H)``, trust-region step length.

    Keyword arguments: ``n_iter``, ``cg_lambda``, ``max_lambda``, ``min_ll_change``,
    ``precondition``, ``max_backtracks``, ``callback``, ``max_seconds``, ``trace``,
    ``average`` (return the mean of the second half of the iterates) and ``w0``
    (the start; zeros by default).
    """
    return _second_order("dn", stats_fn, train, prior, **kwargs)


def scaled_conjugate_gradient(stats_fn: Callable[[np.ndarray], CountStats], train: np.ndarray,
                              prior: GaussianPrior, **kwargs) -> OptimOutcome:
    """Scaled conjugate gradient (Polak-Ribiere, optionally preconditioned).

    Keyword arguments as :func:`diagonal_newton`.
    """
    return _second_order("cg", stats_fn, train, prior, **kwargs)


def _second_order(method: str, stats_fn, train: np.ndarray, prior: GaussianPrior, *,
                  n_iter: int = 100, cg_lambda: float = 100.0, max_lambda: float = np.inf,
                  min_ll_change: float = 1e-5, precondition: bool = True,
                  max_backtracks: int = 1000, callback: Callback | None = None,
                  max_seconds: float = 0.0, trace: list | None = None,
                  average: bool = False, w0: np.ndarray | None = None) -> OptimOutcome:
    k = len(train)
    iterates: list[np.ndarray] = []
    w = np.zeros(k) if w0 is None else np.array(w0, dtype=np.float64)
    old_w = np.zeros(k)
    old_g = np.zeros(k)
    old_d = np.zeros(k)
    delta_pred: np.ndarray | None = None
    lam = float(cg_lambda)
    backtracked = False
    n_backtracks = 0
    history: list[IterationRecord] = []
    it = 0
    passes = 0
    message = f"reached {n_iter} iterations"
    success = False
    start = time.perf_counter()
    while it < n_iter and passes < n_iter + max_backtracks:
        if max_seconds > 0 and time.perf_counter() - start > max_seconds:
            message = f"time limit of {max_seconds:g} s reached"
            break
        passes += 1
        it += 1
        stats = stats_fn(w)
        g = _loss_gradient(stats, train, prior, w)
        real, pred = 1.0, 1.0
        if it > 1 and delta_pred is not None and not backtracked:
            dist = w - old_w
            pred = float((old_g + delta_pred / 2.0) @ dist)
            real = float(g @ dist)
        if it > 1:
            ratio = real / pred if pred != 0 else (np.inf if real <= 0 else -np.inf)
            if not backtracked and pred == 0:
                lam /= 4.0
            if not backtracked and pred != 0 and ratio > 0.75:
                lam /= 2.0
            if ratio < 0.0:
                lam = min(lam * 4.0, max_lambda)
            if ratio < 0.0 and n_backtracks < max_backtracks:
                it -= 1
                w = old_w.copy()
                backtracked = True
                n_backtracks += 1
                continue
            backtracked = False
            n_backtracks = 0
        value = -stats.log_likelihood + prior.loss(w)
        _emit(history, callback,
              IterationRecord(it, float(value), float(np.linalg.norm(g)), w.copy()))
        iterates.append(w.copy())
        variance = stats.var + prior.precision()
        variance = np.where(variance > 0, variance, 1.0)

        def hess(v, stats=stats):
            # as Alchemy: the Hessian-vector product is the count covariance alone (the
            # prior enters the gradient and the diagonal preconditioner, not d.H.d)
            return stats.hvp(v)

        if method == "cg":
            precond = 1.0 / variance if precondition else np.ones(k)
            beta = 0.0
            if it > 1:
                denom = float(old_g @ (precond * old_g))
                beta = float(g @ (precond * (g - old_g))) / denom if denom != 0 else 0.0
            d = -precond * g + beta * old_d
            hd = hess(d)
            alpha = _step_length(g, d, hd, lam)
            if alpha < 0.0:
                d = -precond * g
                hd = hess(d)
                alpha = _step_length(g, d, hd, lam)
        else:
            g = np.where(np.abs(g) < 1e-8, 0.0, g)
            d = -g / variance
            hd = hess(d)
            alpha = _step_length(g, d, hd, lam)
        if not np.any(d):
            message, success = "gradient is zero", True
            break
        if not alpha > 0.0:
            backtracked = True
            it -= 1
            continue
        change = alpha * d
        max_gain = -float(g @ change)
        if trace is not None:
            trace.append({"iteration": it, "lambda": lam, "alpha": alpha, "max_gain": max_gain,
                          "backtracks": n_backtracks})
        if max_gain < min_ll_change:
            message = f"upper bound on the improvement is less than {min_ll_change:g}"
            success = True
            break
        old_w, old_d, old_g = w.copy(), d, g
        w = w + change
        delta_pred = hess(change)
    if average and len(iterates) > 1:
        if not np.array_equal(iterates[-1], w):
            iterates.append(w)
        tail = iterates[len(iterates) // 2:]
        w = np.mean(tail, axis=0)
        message += f"; returned the mean of the last {len(tail)} iterates"
    return OptimOutcome(w, success, it, message, tuple(history))


def _step_length(g: np.ndarray, d: np.ndarray, hd: np.ndarray, lam: float) -> float:
    denom = float(d @ hd + lam * (d @ d))
    if denom == 0.0:
        return 0.0
    return -float(g @ d) / denom
