"""The one result type of weight learning."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["IterationRecord", "LearnResult"]


@dataclass(frozen=True)
class IterationRecord:
    """One optimiser iteration: the loss (``nan`` when only estimated), the gradient norm,
    and the weights the iteration evaluated (``None`` when not recorded)."""

    iteration: int
    objective: float
    grad_norm: float
    weights: np.ndarray | None = field(default=None, repr=False, compare=False)


@dataclass(frozen=True)
class LearnResult:
    """What every learner returns.

    Attributes
    ----------
    method : str
        ``"pll"``, ``"vp"``, ``"dn"`` or ``"cg"``.
    weights : float64[n_weights]
        Learned parameters (one per learned clause, or per tied existential formula).
    success : bool
        Whether the optimiser's own stopping rule was met (VP: ran its iterations).
    n_iter : int
        Iterations done (backtracks not counted, as in Alchemy).
    message : str
    history : tuple of IterationRecord
    clause_weights : tuple of float64 arrays
        Weight of every model clause per training domain (fixed clauses as stored).
    models : tuple
        The compiled model of each domain (for writing the output ``.mln``).
    timings : dict
        Seconds per stage.
    """

    method: str
    weights: np.ndarray
    success: bool
    n_iter: int
    message: str = ""
    history: tuple[IterationRecord, ...] = ()
    clause_weights: tuple = ()
    models: tuple = ()
    timings: dict = field(default_factory=dict)
