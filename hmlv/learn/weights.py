"""Which weights are learned: the map from first-order clauses to learning parameters.

As in Alchemy, the parameters are the weights of the *clauses* of the model
(after CNF conversion, weight division and merging), one per clause, except
that the clauses of an existentially quantified formula share one weight
(Alchemy ties them, ``learnwts.cpp``).  Hard clauses and static weights
(``w. F``) stay fixed.  A clause's written weight, split as in c.8, is the
mean of its Gaussian prior; learning starts from 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmlv.ground.model import CompiledModel

__all__ = ["WeightMap", "weight_map_of"]


@dataclass(frozen=True)
class WeightMap:
    """Clause -> parameter map.

    Attributes
    ----------
    index : int64[n_clauses]
        Parameter of each model clause, or -1 for a fixed (hard or static) clause.
    coef : float64[n_clauses]
        The clause's weight is ``coef * w[index]`` (1, or 1/n for the n tied
        clauses of an existential formula).
    fixed : float64[n_clauses]
        Weight of the fixed clauses (0 for learned ones).
    hard : bool[n_clauses]
    prior_mean : float64[n_weights]
    n_weights : int
    """

    index: np.ndarray
    coef: np.ndarray
    fixed: np.ndarray
    hard: np.ndarray
    prior_mean: np.ndarray
    n_weights: int

    def clause_weights(self, w: np.ndarray) -> np.ndarray:
        """Weight of every model clause for parameters ``w`` (fixed ones as stored)."""
        out = self.fixed.copy()
        learned = self.index >= 0
        out[learned] = self.coef[learned] * np.asarray(w, dtype=np.float64)[self.index[learned]]
        return out

    def features(self, clause_counts: np.ndarray) -> np.ndarray:
        """Sum per-clause values (counts, ...) into per-parameter values (last axis)."""
        counts = np.asarray(clause_counts, dtype=np.float64)
        learned = np.flatnonzero(self.index >= 0)
        out = np.zeros(counts.shape[:-1] + (self.n_weights,), dtype=np.float64)
        np.add.at(out, (..., self.index[learned]), counts[..., learned] * self.coef[learned])
        return out


def weight_map_of(model: CompiledModel, *, tie_existential: bool = True) -> WeightMap:
    """Build the :class:`WeightMap` of a model compiled in ``"learn"`` mode."""
    n = len(model.clauses)
    index = np.full(n, -1, dtype=np.int64)
    coef = np.ones(n, dtype=np.float64)
    fixed = np.zeros(n, dtype=np.float64)
    hard = np.zeros(n, dtype=bool)
    keys: dict[tuple, int] = {}
    means: list[float] = []
    exist_sizes: dict[int, int] = {}
    for clause in model.clauses:
        f = _exist_formula(model, clause.formulas) if tie_existential else None
        if f is not None:
            exist_sizes[f] = exist_sizes.get(f, 0) + 1
    for c, clause in enumerate(model.clauses):
        if clause.hard or not clause.learnable:
            fixed[c] = clause.weight
            hard[c] = clause.hard
            continue
        f = _exist_formula(model, clause.formulas) if tie_existential else None
        key = ("formula", f) if f is not None else ("clause", c)
        if key not in keys:
            keys[key] = len(means)
            means.append(0.0)
        k = keys[key]
        index[c] = k
        if f is not None:
            coef[c] = 1.0 / exist_sizes[f]
        means[k] += clause.prior_mean
    return WeightMap(index, coef, fixed, hard, np.array(means, dtype=np.float64), len(means))


def _exist_formula(model: CompiledModel, formulas: tuple[int, ...]) -> int | None:
    if len(formulas) == 1 and 0 <= formulas[0] < len(model.formulas):
        if model.formulas[formulas[0]].has_exist:
            return formulas[0]
    return None
