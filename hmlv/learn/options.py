"""Settings of weight learning, with Alchemy's ``learnwts`` defaults."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields
from typing import Any

from hmlv.errors import ConfigError, did_you_mean
from hmlv.infer.options import INFER_TABLE, Flag, flag_table

__all__ = ["METHODS", "SAMPLERS", "LearnOptions", "DEFAULT_SEED", "LEARNWTS_TABLE",
           "options_from_flags", "infer_notes", "learning_seed"]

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
    init_log_odds : bool
        ``-dInitWithLogOdds``: discriminative learning starts each weight at the
        log odds of its clauses' true groundings in the training data,
        ``log((true + 1) / (false + 1))``, instead of 0.
    mws_subsequent_steps : int or None
        ``-dMwsMaxSubsequentSteps``: MaxWalkSAT flips of the voted perceptron's
        MAP counts from its second iteration on (``None``: ``mws_max_steps``).
    periodic_output : str or None
        ``-periodic``: write the model learned so far to ``PATH.<iteration>``
        after iterations 1, 2, 5, 10, 20, 50, 100, ...
    em : bool
        ``-withEM``: the atoms of the ``non_evidence`` and ``open_world``
        predicates (less the ``closed_world`` ones) that a training database
        lists neither true nor false, and its ``?`` atoms, are missing; hard EM
        fills them with a MAP state under the learned weights and learns
        again, until the filled values repeat (at most 10 rounds).  Without
        it, missing atoms are false.
    open_world, closed_world : tuple of str
        ``-ow`` / ``-cw`` predicates: added to / taken from the predicates
        whose unlisted atoms ``em`` fills in.
    query_evidence : bool
        ``-queryEvidence``: with ``em``, the unlisted atoms of the
        ``non_evidence`` predicates are false evidence, not missing (only the
        ``open_world`` predicates' and the ``?`` atoms are filled in).
    mws_tries : int
        ``-tries``: MaxWalkSAT runs per MAP count of the voted perceptron (the
        best state is kept).
    mem_limit_kb : int or None
        ``-memLimit``: refuse a model whose full groundings are estimated larger
        (KB; ``None``: hmlv's default limit of 4 GiB).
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
    init_log_odds: bool = False
    mws_subsequent_steps: int | None = None
    periodic_output: str | None = None
    em: bool = False
    open_world: tuple[str, ...] = ()
    closed_world: tuple[str, ...] = ()
    mws_tries: int = 1
    mem_limit_kb: int | None = None
    query_evidence: bool = False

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
        if self.mws_tries < 1:
            raise ConfigError("tries must be at least 1")
        if self.mws_subsequent_steps is not None and self.mws_subsequent_steps < 1:
            raise ConfigError("dMwsMaxSubsequentSteps must be at least 1")
        if not self.pair_moves >= 0:
            raise ConfigError("pair_moves must be >= 0")
        for name in ("non_evidence", "open_world", "closed_world"):
            object.__setattr__(self, name, tuple(getattr(self, name)))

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


# --- the learnwts command's flags ----------------------------------------------

_INNER_MWS = "the MAP counts of -dVP come from hmlv's MaxWalkSAT with its defaults"
_INNER_MCSAT = ("hmlv's learning estimates counts with its own MC-SAT chains (persistent, or "
                "--samplesat); these SampleSAT settings are inference's")
_CHAINS = "the learner's chains continue from one iteration to the next (no burn-in to set)"


def _from_infer(name: str, unused: str) -> Flag:
    """An infer flag that learnwts accepts (Alchemy embeds it in -infer), with a note."""
    row = INFER_TABLE[name]
    return Flag(name, row.kind, row.help, unused)


#: ``hmlv learnwts``'s flags: Alchemy's (its usage text) and hmlv's own (two dashes)
LEARNWTS_TABLE: dict[str, Flag] = flag_table(
    Flag("i", "str", "input .mln file (formulas without a weight are learned)"),
    Flag("o", "str", "output .mln file with the learned weights"),
    Flag("t", "str", "comma-separated training .db files"),
    Flag("l", "str", "a file listing training .db files, one per line (added to -t)"),
    Flag("ne", "str", "non-evidence (query) predicates, comma-separated"),
    Flag("g", "tog", "generative learning (pseudo-likelihood, L-BFGS-B)"),
    Flag("d", "tog", "discriminative learning (the default)"),
    Flag("dVP", "tog", "discriminative: voted perceptron"),
    Flag("dNewton", "tog", "discriminative: diagonal Newton"),
    Flag("dCG", "tog", "discriminative: scaled conjugate gradient (the default)"),
    Flag("infer", "str", "inference settings of -d, in infer's syntax (\"-ms -maxSteps 200\"); "
         "hmlv reads -maxSteps, -mwsMaxSteps, -seed, -m/-a (MAP counts) and -ms (MC-SAT)"),
    Flag("cw", "str", "with -withEM: predicates whose unlisted atoms stay false"),
    Flag("ow", "str", "with -withEM: predicates (besides -ne's) whose unlisted atoms EM fills"),
    Flag("queryEvidence", "tog", "with -withEM: unlisted atoms of the -ne predicates are false, "
         "not filled in"),
    Flag("withEM", "tog", "hard EM: fill the unlisted atoms of -ne/-ow predicates with their "
         "MAP values, learn again, repeat"),
    Flag("noAddUnitClauses", "tog", "no unit clause per predicate"),
    Flag("multipleDatabases", "tog", "each .db file is its own domain"),
    Flag("periodic", "tog", "write OUT.<n> after iterations 1, 2, 5, 10, 20, 50, ..."),
    Flag("dNumIter", "int", "discriminative iterations (100)"),
    Flag("dMaxSec", "float", "time limit of learning in seconds"),
    Flag("dMaxMin", "float", "time limit of learning in minutes"),
    Flag("dMaxHour", "float", "time limit of learning in hours"),
    Flag("dLearningRate", "float", "voted perceptron's learning rate (0.001)"),
    Flag("dMomentum", "float", "voted perceptron's momentum (0)"),
    Flag("dNoPW", "tog", "voted perceptron without per-weight learning rates"),
    Flag("dInitWithLogOdds", "tog", "discriminative: start weights at their clauses' log odds"),
    Flag("dMwsMaxSubsequentSteps", "int", "voted perceptron: MaxWalkSAT flips from the second "
         "iteration on"),
    Flag("cgLambda", "float", "CG: starting step-size limit (100)"),
    Flag("cgMaxLambda", "float", "CG: largest step-size limit"),
    Flag("cgMinLLChange", "float", "CG: smallest likelihood change to go on (1e-5)"),
    Flag("cgNoPrecond", "tog", "CG without the diagonal preconditioner"),
    Flag("gMaxIter", "int", "generative: L-BFGS-B iterations (10000)"),
    Flag("gConvThresh", "float", "generative: relative change that stops L-BFGS-B (1e-5)"),
    Flag("gNoEqualPredWt", "tog", "generative: predicates not weighted equally"),
    Flag("noPrior", "tog", "no Gaussian prior on the weights"),
    Flag("priorMean", "float", "prior mean of formulas without a weight (0)"),
    Flag("priorStdDev", "float", "prior standard deviation (2 discriminative, 100 generative)"),
    Flag("seed", "int", "random seed (2350877)"),
    Flag("maxSteps", "int", "MC-SAT samples per discriminative iteration"),
    Flag("mwsMaxSteps", "int", "MaxWalkSAT flips of the voted perceptron's MAP counts"),
    Flag("m", "tog", "(with -dVP) MAP counts, hmlv's default for -dVP"),
    Flag("a", "tog", "(with -dVP) MAP counts, as -m"),
    Flag("ms", "tog", "(with -dVP) MC-SAT expected counts, as --vp-mcsat"),
    _from_infer("p", "hmlv's learning estimates counts by MC-SAT or MAP, not Gibbs"),
    _from_infer("simtp", "hmlv's learning estimates counts by MC-SAT or MAP"),
    _from_infer("lazy", "hmlv grounds the training world whole (flat arrays)"),
    _from_infer("lazyNoApprox", "hmlv grounds the training world whole (flat arrays)"),
    Flag("memLimit", "int", "refuse a model whose full groundings need more KB than this"),
    Flag("tries", "int", "-dVP: MaxWalkSAT runs per MAP count, the best kept"),
    _from_infer("targetWt", _INNER_MWS),
    Flag("hard", "tog", "MaxWalkSAT never breaks a hard clause", "hmlv's MaxWalkSAT never "
         "breaks hard clauses in learning already"),
    _from_infer("breakHardClauses", _INNER_MWS),
    _from_infer("heuristic", _INNER_MWS),
    _from_infer("tabuLength", _INNER_MWS),
    _from_infer("lazyLowState", _INNER_MWS),
    _from_infer("burnMinSteps", _CHAINS),
    _from_infer("burnMaxSteps", _CHAINS),
    _from_infer("minSteps", _CHAINS),
    _from_infer("maxSeconds", "learning's time limit is -dMaxSec / -dMaxMin / -dMaxHour"),
    _from_infer("subInterval", "for simulated tempering, which hmlv does not run"),
    _from_infer("numRuns", "for simulated tempering, which hmlv does not run"),
    _from_infer("numSwap", "for simulated tempering, which hmlv does not run"),
    _from_infer("numSolutions", _INNER_MCSAT),
    _from_infer("saRatio", _INNER_MCSAT),
    _from_infer("saTemperature", _INNER_MCSAT),
    _from_infer("lateSa", _INNER_MCSAT),
    _from_infer("numChains", "for Gibbs sampling, which learning does not use"),
    _from_infer("delta", "for Gibbs sampling, which learning does not use"),
    _from_infer("epsilonError", "for Gibbs sampling, which learning does not use"),
    _from_infer("fracConverged", "for Gibbs sampling, which learning does not use"),
    _from_infer("walksatType", "for Gibbs sampling, which learning does not use"),
    _from_infer("samplesPerTest", "for Gibbs sampling, which learning does not use"),
    Flag("lvg", "tog", "lifted blocked Gibbs sampling", "hmlv's learning estimates counts by "
         "MC-SAT or MAP"),
    Flag("ic", "str", "cluster file of -lvg", "only lifted blocked Gibbs (-lvg) reads it"),
    Flag("-exact", "flag", "hmlv: exact expectations instead of MC-SAT (small networks)"),
    Flag("-vp-mcsat", "flag", "hmlv: -dVP on MC-SAT counts (as Alchemy's -dVP) not MAP counts"),
    Flag("-samplesat", "flag", "hmlv: -dCG/-dNewton with Alchemy's per-iteration SampleSAT "
         "MC-SAT instead of persistent chains"),
    Flag("-last-iterate", "flag", "hmlv: -dCG/-dNewton return their last iterate, as Alchemy"),
    Flag("-quiet", "flag", "hmlv: no progress"),
)


def _split(value: str | None) -> list[str]:
    return [part.strip() for part in (value or "").split(",") if part.strip()]


#: learnwts flag -> LearnOptions field (numbers copied as given)
_VALUE_FIELDS = {"dNumIter": "n_iter", "dLearningRate": "learning_rate",
                 "dMomentum": "momentum", "cgLambda": "cg_lambda",
                 "cgMaxLambda": "cg_max_lambda", "cgMinLLChange": "cg_min_ll_change",
                 "priorMean": "prior_mean", "gMaxIter": "g_max_iter",
                 "gConvThresh": "g_conv_thresh", "maxSteps": "max_steps",
                 "mwsMaxSteps": "mws_max_steps",
                 "dMwsMaxSubsequentSteps": "mws_subsequent_steps", "tries": "mws_tries"}


def _embedded_infer(text: str) -> tuple[dict[str, Any], list[str]]:
    """The learning settings in ``-infer "..."`` (infer's flag syntax), and notes."""
    from hmlv.infer.options import parse_alchemy_args

    inner = parse_alchemy_args(text.split(), INFER_TABLE)
    values: dict[str, Any] = {}
    for flag in ("maxSteps", "mwsMaxSteps", "seed"):
        if flag in inner:
            values[flag] = inner[flag]
    for flag in ("m", "a", "ms"):
        if inner.get(flag):
            values[flag] = True
    ignored = sorted(set(inner) - set(values) - {"m", "a", "ms"})
    notes = [f"-infer: {' '.join('-' + f for f in ignored)}: not used by hmlv's learning"] \
        if ignored else []
    return values, notes


def infer_notes(flags: dict[str, Any]) -> list[str]:
    """Notes on the flags inside ``-infer "..."`` that hmlv's learning does not use."""
    return _embedded_infer(flags["infer"])[1] if flags.get("infer") else []


def learning_seed(flags: dict[str, Any]) -> int | None:
    """``-seed``, or the ``-seed`` inside ``-infer "..."``, or None (the default seed)."""
    if flags.get("seed") is not None:
        return flags["seed"]
    return _embedded_infer(flags["infer"])[0].get("seed") if flags.get("infer") else None


def options_from_flags(flags: dict[str, Any]) -> LearnOptions:
    """The :class:`LearnOptions` of parsed ``learnwts`` flags (Alchemy's rules).

    ``flags`` maps flag names (without the dash) to values; ``-infer``'s text is
    read with infer's syntax and its ``-maxSteps``/``-mwsMaxSteps``/``-m``/
    ``-a``/``-ms`` apply unless given directly.  The seed is not a learning
    option (:func:`learning_seed`).
    """
    flags = {k: v for k, v in flags.items() if v is not None}
    if flags.get("infer"):
        flags = {**_embedded_infer(flags["infer"])[0], **flags}
    if flags.get("g") and flags.get("d"):
        raise ConfigError("give either -g or -d, not both")
    if flags.get("g"):
        method = "pll"
    elif flags.get("dVP"):
        method = "vp"
    elif flags.get("dNewton"):
        method = "dn"
    else:
        method = "cg"       # -d is the default, CG its default method
    values: dict[str, Any] = {"method": method, "non_evidence": tuple(_split(flags.get("ne")))}
    for flag, field in _VALUE_FIELDS.items():
        if flag in flags:
            values[field] = flags[flag]
    if "priorStdDev" in flags and flags["priorStdDev"] > 0:
        values["prior_std"] = flags["priorStdDev"]
    values["per_weight"] = not flags.get("dNoPW", False)
    values["cg_precondition"] = not flags.get("cgNoPrecond", False)
    values["use_prior"] = not flags.get("noPrior", False)
    values["add_unit_clauses"] = not flags.get("noAddUnitClauses", False)
    values["multiple_databases"] = bool(flags.get("multipleDatabases", False))
    values["g_equal_pred_weight"] = not flags.get("gNoEqualPredWt", False)
    values["init_log_odds"] = bool(flags.get("dInitWithLogOdds", False))
    values["em"] = bool(flags.get("withEM", False))
    values["query_evidence"] = bool(flags.get("queryEvidence", False))
    if flags.get("memLimit") is not None and flags["memLimit"] > 0:
        values["mem_limit_kb"] = flags["memLimit"]
    values["open_world"] = tuple(_split(flags.get("ow")))
    values["closed_world"] = tuple(_split(flags.get("cw")))
    if flags.get("periodic") and flags.get("o"):
        values["periodic_output"] = flags["o"]
    if flags.get("-exact"):
        values["inference"] = "exact"
    if flags.get("-vp-mcsat") or (flags.get("ms") and not (flags.get("m") or flags.get("a"))):
        values["vp_inference"] = "mcsat"
    if flags.get("-samplesat"):
        values["sampler"] = "samplesat"
    if flags.get("-last-iterate"):
        values["average_iterates"] = False
    seconds = (max(flags.get("dMaxSec", 0.0), 0.0) + 60.0 * max(flags.get("dMaxMin", 0.0), 0.0)
               + 3600.0 * max(flags.get("dMaxHour", 0.0), 0.0))
    if seconds > 0:
        values["max_seconds"] = seconds
    return LearnOptions(**values)
