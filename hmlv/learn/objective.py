"""What every learning objective returns, and Alchemy's Gaussian prior.

Objectives are *losses* to minimise, as in Alchemy: the negative (pseudo-)log-
likelihood plus the negative log of the Gaussian prior (dropping constants).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Evaluation", "GaussianPrior"]


@dataclass(frozen=True)
class Evaluation:
    """Value, gradient and (when asked) diagonal Hessian of a loss at one point.

    ``value`` is ``nan`` when the objective cannot be computed (the conditional
    log-likelihood under sampling: only its gradient is estimated).
    """

    value: float
    gradient: np.ndarray
    hess_diag: np.ndarray | None = None


@dataclass(frozen=True)
class GaussianPrior:
    """Independent Gaussian prior ``N(mean[k], std[k]^2)`` per weight, or none.

    Parameters
    ----------
    mean : float64[n_weights]
    std : float64[n_weights]
    enabled : bool
        ``False`` for ``-noPrior``: every term is zero.
    """

    mean: np.ndarray
    std: np.ndarray
    enabled: bool = True

    @classmethod
    def of(cls, mean: np.ndarray, std: float, enabled: bool = True) -> GaussianPrior:
        """A prior with the same standard deviation for every weight."""
        mean = np.asarray(mean, dtype=np.float64)
        return cls(mean, np.full(mean.shape, float(std)), enabled)

    def loss(self, w: np.ndarray) -> float:
        """``sum (w - mean)^2 / (2 std^2)``."""
        if not self.enabled:
            return 0.0
        return float(np.sum((w - self.mean) ** 2 / (2.0 * self.std ** 2)))

    def gradient(self, w: np.ndarray) -> np.ndarray:
        """``(w - mean) / std^2``."""
        if not self.enabled:
            return np.zeros_like(w, dtype=np.float64)
        return (w - self.mean) / self.std ** 2

    def precision(self) -> np.ndarray:
        """Diagonal Hessian of :meth:`loss`: ``1 / std^2``."""
        if not self.enabled:
            return np.zeros_like(self.mean)
        return 1.0 / self.std ** 2
