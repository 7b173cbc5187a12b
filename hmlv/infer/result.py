"""The one result type of every inference algorithm."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["InferenceResult"]


@dataclass(frozen=True)
class InferenceResult:
    """What every ``run(network, queries, options, rng)`` returns.

    Attributes
    ----------
    method : str
        Registry name of the algorithm (``"bp"``, ``"mcsat"``, ``"maxwalksat"``,
        ``"gibbs"``, ``"exact"``).
    marginals : float64[n_vars] or None
        P(variable is true) for every network variable (raw, not smoothed);
        ``None`` for MAP-only methods.
    state : int8[n_vars] or None
        A MAP / most probable state (0/1 per variable) when the method gives one.
    converged : bool
        Whether the algorithm's own convergence rule was met.
    n_iter : int
        Iterations (BP), samples (MC-SAT, Gibbs) or flips (MaxWalkSAT) done.
    message : str
        A short human-readable account of how the run ended.
    timings : dict
        Seconds per stage (``"ground"``, ``"infer"``, ...).
    unsat_weight : float or None
        For MAP: total weight of the soft ground clauses the state leaves
        unsatisfied (for negative weights: satisfied), hard clauses excluded.
    hard_violated : int or None
        For MAP: number of hard clauses the state breaks.
    formula_probabilities : tuple of float
        Probability of each query formula of the network (conjunctions).
    extra : dict
        Algorithm-specific figures (e.g. BP's final max message change).
    query_atoms : tuple of str
        Filled by the high-level API (``hmlv.infer``): Alchemy text of each
        query atom, in output order.
    query_marginals : float64[n_queries] or None
        Filled by the high-level API: marginal of each query atom (0.5 for a
        free atom), aligned with ``query_atoms``.
    """

    method: str
    marginals: np.ndarray | None
    state: np.ndarray | None
    converged: bool
    n_iter: int
    message: str = ""
    timings: dict = field(default_factory=dict)
    unsat_weight: float | None = None
    hard_violated: int | None = None
    formula_probabilities: tuple = ()
    extra: dict = field(default_factory=dict)
    query_atoms: tuple = ()
    query_marginals: np.ndarray | None = None

    def marginal_map(self) -> dict[str, float]:
        """``{atom text: marginal}`` of the query atoms (filled by the high-level API)."""
        if self.query_marginals is None:
            return {}
        return dict(zip(self.query_atoms, self.query_marginals.tolist(), strict=True))
