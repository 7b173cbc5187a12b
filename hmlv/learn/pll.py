"""Pseudo-log-likelihood (generative learning, ``-g``).

For every ground atom ``a`` of the predicates learned over, the training world
fixes how the count of true groundings of each clause changes when ``a`` alone
is flipped: ``D[a, k] = n_k(x with a flipped) - n_k(x)``.  ``D`` is computed
once, vectorised over the groundings; then

``log P(x_a | MB(x_a)) = -softplus(D[a] . w + offset[a])``

and the loss is ``sum_a u_a softplus(s_a) + prior``, with ``u_a = 1/N_p`` (each
predicate weighted equally, Alchemy's default) or 1 (``-gNoEqualPredWt``).
Every predicate is closed world, as in Alchemy's ``-g``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.special import expit

from hmlv.learn.objective import Evaluation, GaussianPrior
from hmlv.learn.templates import TrainingWorld
from hmlv.learn.weights import WeightMap

__all__ = ["PseudoLikelihood", "flip_deltas"]


def flip_deltas(world: TrainingWorld, atoms: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                    np.ndarray, np.ndarray]:
    """Change of every clause's true count when one atom of ``atoms`` is flipped.

    Parameters
    ----------
    world : TrainingWorld
    atoms : int64[n]
        Global ids of the atoms whose flips are wanted (row ``i`` is ``atoms[i]``).

    Returns
    -------
    rows, clauses, deltas : int64, int64, float64 arrays
        Triplets (row into ``atoms``, clause index, count change) with
        nonzero change; a (row, clause) pair may repeat (sum them).
    row_of_atom : int64[n_atoms]
        Row of each global atom, -1 when not in ``atoms``.
    """
    row_of_atom = np.full(world.n_atoms, -1, dtype=np.int64)
    row_of_atom[atoms] = np.arange(len(atoms), dtype=np.int64)
    out_rows, out_clauses, out_deltas = [], [], []
    for g in world.groundings:
        ids = g.atoms
        if ids.shape[0] == 0 or ids.shape[1] == 0:
            continue
        true_lit = world.truth[ids] != g.negated
        n_true = true_lit.sum(axis=1)
        for j in range(ids.shape[1]):
            rows = row_of_atom[ids[:, j]]
            mask = rows >= 0
            if not mask.any():
                continue
            same = ids == ids[:, j:j + 1]
            if j:
                mask &= ~same[:, :j].any(axis=1)  # count each atom once per grounding
            n_lit_a = same.sum(axis=1)
            n_true_a = (same & true_lit).sum(axis=1)
            before = n_true > 0
            after = (n_true - 2 * n_true_a + n_lit_a) > 0
            delta = after.astype(np.int64) - before.astype(np.int64)
            mask &= delta != 0
            if mask.any():
                out_rows.append(rows[mask])
                out_clauses.append(np.full(int(mask.sum()), g.clause, dtype=np.int64))
                out_deltas.append(delta[mask].astype(np.float64))
    if not out_rows:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, np.zeros(0), row_of_atom
    return (np.concatenate(out_rows), np.concatenate(out_clauses), np.concatenate(out_deltas),
            row_of_atom)


class PseudoLikelihood:
    """Weighted pseudo-log-likelihood loss over one or more training worlds.

    Parameters
    ----------
    worlds : sequence of TrainingWorld
        One per database (``-multipleDatabases``) or a single merged one.
    weight_maps : sequence of WeightMap
        The clause -> parameter map of each world (same parameters).
    prior : GaussianPrior
    predicates : set of str, optional
        Predicates whose atoms enter the PLL (``-ne`` under ``-g``); default all
        predicates except computed ones.
    equal_pred_weight : bool
        Weight each predicate's term by ``1 / (number of its ground atoms)``.
    """

    def __init__(self, worlds: Sequence[TrainingWorld], weight_maps: Sequence[WeightMap],
                 prior: GaussianPrior, predicates: set[str] | None = None,
                 equal_pred_weight: bool = True) -> None:
        self.prior = prior
        self.n_weights = weight_maps[0].n_weights
        self._parts = [self._build(w, m, predicates, equal_pred_weight)
                       for w, m in zip(worlds, weight_maps, strict=True)]

    def _build(self, world: TrainingWorld, wmap: WeightMap, predicates: set[str] | None,
               equal_pred_weight: bool):
        model = world.model
        chosen = [p for p, pred in enumerate(model.predicates)
                  if not world.computed[p] and (predicates is None or pred.name in predicates)]
        offsets = world.atoms.offsets
        atom_blocks = [np.arange(offsets[p], offsets[p + 1], dtype=np.int64) for p in chosen]
        atoms = np.concatenate(atom_blocks) if atom_blocks else np.zeros(0, np.int64)
        sizes = np.array([offsets[p + 1] - offsets[p] for p in chosen], dtype=np.float64)
        if equal_pred_weight:
            u = np.repeat(1.0 / np.maximum(sizes, 1.0), sizes.astype(np.int64))
        else:
            u = np.ones(len(atoms))
        rows, clauses, deltas, _ = flip_deltas(world, atoms)
        learned = wmap.index[clauses] >= 0
        matrix = sp.csr_matrix(
            (deltas[learned] * wmap.coef[clauses[learned]],
             (rows[learned], wmap.index[clauses[learned]])),
            shape=(len(atoms), wmap.n_weights))
        offset = np.zeros(len(atoms))
        np.add.at(offset, rows[~learned], deltas[~learned] * wmap.fixed[clauses[~learned]])
        return matrix, matrix.multiply(matrix).tocsr(), offset, u

    def evaluate(self, w: np.ndarray, hessian: bool = False) -> Evaluation:
        """Loss ``-PLL(w) + prior``, its gradient and optionally its diagonal Hessian."""
        w = np.asarray(w, dtype=np.float64)
        value = self.prior.loss(w)
        grad = self.prior.gradient(w)
        hess = self.prior.precision().copy() if hessian else None
        for matrix, squared, offset, u in self._parts:
            s = matrix @ w + offset
            value += float(np.sum(u * np.logaddexp(0.0, s)))
            p = expit(s)
            grad = grad + matrix.T @ (u * p)
            if hessian:
                hess = hess + squared.T @ (u * p * (1.0 - p))
        return Evaluation(value, grad, hess)

    def pll(self, w: np.ndarray) -> float:
        """The weighted pseudo-log-likelihood itself (no prior), higher is better."""
        return -(self.evaluate(w).value - self.prior.loss(np.asarray(w, dtype=np.float64)))
