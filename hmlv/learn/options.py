"""Settings of weight learning, with Alchemy's ``learnwts`` defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from hmlv.errors import ConfigError, did_you_mean

__all__ = ["METHODS", "SAMPLERS", "LearnOptions", "DEFAULT_SEED"]

#: hmlv method name -> Alchemy flag
METHODS = {"pll": "-g", "vp": "-dVP", "dn": "-dNewton", "cg": "-dCG"}

#: Alchemy's fixed default seed (``inference.h:74``)
DEFAULT_SEED = 2350877

#: MC-SAT samplers inside ``-dCG`` / ``-dNewton`` (see ``LearnOptions.sampler``)
SAMPLERS = ("persistent", "samplesat")

DISC_DEFAULT_STD = 2.0
GEN_DEFAULT_STD = 100.0


@dataclass(frozen=True)
class LearnOptions:
    """Every setting of ``learn`` (Alchemy flag in brackets).

    Attributes
    ----------
    method : str
        ``"pll"`` (``-g``), ``"vp"`` (``-dVP``), ``"dn"`` (``-dNewton``), ``"cg"`` (``-dCG``).
    non_evidence : tuple of str
        ``-ne`` predicates: the query atoms of discriminative learning (required),
        the atoms of the PLL under ``-g`` (default: all predicates).
    n_iter : int
        ``-dNumIter`` (100).
    max_seconds : float
        ``-dMaxSec`` + 60 ``-dMaxMin`` + 3600 ``-dMaxHour``; 0 for no limit.
    learning_rate : float
        ``-dLearningRate`` (0.001), voted perceptron's step.
    momentum : float
        ``-dMomentum`` (0).
    per_weight : bool
        Per-weight learning rates for VP (off with ``-dNoPW``; CG and Newton never use them).
    cg_lambda, cg_max_lambda, cg_min_ll_change, cg_precondition :
        ``-cgLambda`` (100), ``-cgMaxLambda`` (inf), ``-cgMinLLChange`` (1e-5),
        preconditioning (off with ``-cgNoPrecond``).
    prior_mean : float
        ``-priorMean`` (0): prior mean of formulas written without a weight.
    prior_std : float or None
        ``-priorStdDev``; ``None`` gives 2 for discriminative and 100 for generative learning.
    use_prior : bool
        False for ``-noPrior``.
    add_unit_clauses : bool
        False for ``-noAddUnitClauses``.
    multiple_databases : bool
        ``-multipleDatabases``: every training database is its own domain.
    g_max_iter, g_conv_thresh, g_equal_pred_weight :
        ``-gMaxIter`` (10000), ``-gConvThresh`` (1e-5), off with ``-gNoEqualPredWt``.
    max_steps : int
        ``-maxSteps``: MC-SAT samples per iteration inside ``-d``; left at 1000 it
        becomes ``max(100, 10000 // fewest groundings of any clause)`` (Alchemy's rule).
    mws_max_steps : int
        ``-mwsMaxSteps`` (100000): MaxWalkSAT flips for voted perceptron.
    inference : str
        ``"mcsat"`` (Alchemy's) or ``"exact"`` (enumerate each component; small networks).
    vp_inference : str
        ``"map"`` (MaxWalkSAT / exact MAP counts, averaged weights) or ``"mcsat"``
        (expected counts, last iterate: what Alchemy's ``-dVP`` does without ``-infer``).
    sampler : str
        MC-SAT estimate of the expected counts for ``"cg"``, ``"dn"`` and
        ``vp_inference="mcsat"``: ``"persistent"`` (32 chains that continue
        from one iteration to the next: low gradient noise) or ``"samplesat"``
        (Alchemy's semantics: one chain whose every step jumps to a WalkSAT
        solution of the kept clauses from a random start, so each iteration's
        samples are nearly independent of the last iteration's, and the
        samples of the last accepted weights are kept and extended when the
        optimiser backtracks to them).
    pair_moves : float
        For ``sampler="persistent"``: pair proposals per variable inside each
        MC-SAT step (two variables of one clause flipped together, accepted
        when the kept clauses still hold), besides the single flips.  They
        let the chains cross what single flips cannot (``a v b`` and
        ``!a v !b`` both kept); 0 for single flips only.
    average_iterates : bool or None
        Return the mean of the second half of the CG / Newton iterates instead
        of the last one (cancels the sampling noise the iterates wander
        with).  ``None`` (default): on for ``sampler="persistent"`` under
        MC-SAT, off for ``sampler="samplesat"`` (Alchemy returns the last
        iterate) and for exact inference (no noise to cancel).
    """

    method: str = "cg"
    non_evidence: tuple[str, ...] = ()
    n_iter: int = 100
    max_seconds: float = 0.0
    learning_rate: float = 0.001
    momentum: float = 0.0
    per_weight: bool = True
    cg_lambda: float = 100.0
    cg_max_lambda: float = math.inf
    cg_min_ll_change: float = 1e-5
    cg_precondition: bool = True
    prior_mean: float = 0.0
    prior_std: float | None = None
    use_prior: bool = True
    add_unit_clauses: bool = True
    multiple_databases: bool = False
    g_max_iter: int = 10000
    g_conv_thresh: float = 1e-5
    g_equal_pred_weight: bool = True
    max_steps: int = 1000
    mws_max_steps: int = 100000
    inference: str = "mcsat"
    vp_inference: str = "map"
    sampler: str = "persistent"
    pair_moves: float = 0.25
    average_iterates: bool | None = None

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise ConfigError(f"unknown learning method '{self.method}'"
                              f"{did_you_mean(self.method, METHODS)}; expected one of "
                              f"{', '.join(METHODS)}")
        if self.prior_std is not None and not self.prior_std > 0:
            raise ConfigError("priorStdDev must be > 0")
        if self.n_iter < 1 or self.g_max_iter < 1:
            raise ConfigError("the number of iterations must be at least 1")
        if self.max_steps < 1:
            raise ConfigError("maxSteps must be at least 1")
        if self.inference not in ("mcsat", "exact"):
            raise ConfigError(f"unknown inference '{self.inference}' for learning; "
                              "expected mcsat or exact")
        if self.vp_inference not in ("map", "mcsat"):
            raise ConfigError(f"unknown vp_inference '{self.vp_inference}'; expected map or mcsat")
        if self.sampler not in SAMPLERS:
            raise ConfigError(f"unknown sampler '{self.sampler}'"
                              f"{did_you_mean(self.sampler, SAMPLERS)}; expected one of "
                              f"{', '.join(SAMPLERS)}")
        if not self.pair_moves >= 0:
            raise ConfigError("pair_moves must be >= 0")
        object.__setattr__(self, "non_evidence", tuple(self.non_evidence))

    @property
    def discriminative(self) -> bool:
        return self.method != "pll"

    @property
    def averages_iterates(self) -> bool:
        """Whether CG / Newton return the mean of their late iterates (``average_iterates``)."""
        if self.average_iterates is not None:
            return bool(self.average_iterates)
        return self.inference == "mcsat" and self.sampler == "persistent"

    @property
    def effective_prior_std(self) -> float:
        """``prior_std``, or Alchemy's default for the method."""
        if self.prior_std is not None:
            return float(self.prior_std)
        return DISC_DEFAULT_STD if self.discriminative else GEN_DEFAULT_STD

    @classmethod
    def from_kwargs(cls, **kwargs) -> LearnOptions:
        """Build from keyword arguments; a misspelt name is a :class:`ConfigError`."""
        names = {f.name for f in fields(cls)}
        for key in kwargs:
            if key not in names:
                raise ConfigError(f"unknown learning option '{key}'{did_you_mean(key, names)}")
        return cls(**kwargs)
