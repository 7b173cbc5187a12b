"""Public entry points of weight learning: :func:`learn` and the ``learnwts`` command.

>>> import hmlv
>>> result = hmlv.learn("smokers.mln", ["train.db"], method="cg",
...                     non_evidence=["Smokes", "Cancer"])          # doctest: +SKIP
>>> result.weights, result.n_iter, result.success                    # doctest: +SKIP
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hmlv.errors import ConfigError, UnknownPredicateError, did_you_mean
from hmlv.learn.learner import learn_compiled
from hmlv.learn.options import DEFAULT_SEED, LearnOptions
from hmlv.learn.result import IterationRecord, LearnResult
from hmlv.learn.writer import write_learned_mln

__all__ = ["learn", "write_learned_mln", "LEARNWTS_FLAGS", "LearnwtsRun",
           "run_learnwts_command", "options_from_flags"]


def _program(mln):
    from hmlv.lang.api import load_mln
    from hmlv.lang.program import Program

    if isinstance(mln, Program):
        return mln
    if isinstance(mln, (str, os.PathLike)):
        return load_mln(mln)
    raise ConfigError(f"learn() needs an .mln path or a Program, got {type(mln).__name__}")


def _databases(databases, program) -> list:
    from hmlv.lang.api import load_db
    from hmlv.lang.database import Database

    if isinstance(databases, (str, os.PathLike, Database)):
        databases = [databases]
    out = []
    for db in databases:
        out.append(db if isinstance(db, Database) else load_db(db, program))
    return out


def _check_non_evidence(model, names: Sequence[str]) -> None:
    declared = [p.name for p in model.predicates if p.function is None]
    for name in names:
        if name not in declared:
            raise UnknownPredicateError(
                f"unknown predicate '{name}' in -ne{did_you_mean(name, declared)}")


def learn(mln, databases, method: str = "cg", *, non_evidence: Sequence[str] = (),
          seed: int | None = None, rng: np.random.Generator | None = None,
          callback: Callable[[IterationRecord], None] | None = None,
          **options: Any) -> LearnResult:
    """Learn the weights of a Markov logic network from training databases.

    Parameters
    ----------
    mln : str, path or Program
        The ``.mln`` file (formulas without a weight are learned, hard formulas
        stay hard, ``+x`` gives a weight per constant).
    databases : path, Database, or a sequence of them
        Training databases (merged into one domain unless ``multiple_databases=True``).
    method : str
        ``"pll"`` (generative, Alchemy's ``-g``), ``"vp"``, ``"dn"`` or ``"cg"``
        (discriminative ``-dVP``, ``-dNewton``, ``-dCG``; ``cg`` is Alchemy's default).
    non_evidence : sequence of str
        Query predicates (``-ne``): required for the discriminative methods.
    seed, rng :
        Randomness: an explicit Generator, or a seed (default Alchemy's 2350877).
    callback : callable, optional
        Receives an :class:`~hmlv.learn.result.IterationRecord` per iteration.
    **options :
        Fields of :class:`~hmlv.learn.options.LearnOptions` (``n_iter``,
        ``prior_std``, ``learning_rate``, ...); a misspelt name is a ConfigError.

    Returns
    -------
    LearnResult
        ``weights`` (one per learned clause), ``clause_weights`` (per model
        clause), ``success``, ``n_iter``, ``message``, ``history``, ``models``.

    Raises
    ------
    ConfigError
        No training database, a discriminative method without ``non_evidence``,
        an unknown option.
    UnknownPredicateError
        A ``non_evidence`` name that is not declared; an undeclared predicate in
        a training database (located at its line and column).
    """
    opts = LearnOptions.from_kwargs(method=method, non_evidence=tuple(non_evidence), **options)
    program = _program(mln)
    dbs = _databases(databases, program)
    if not dbs:
        raise ConfigError("no training database given (-t)")
    if opts.discriminative and not opts.non_evidence:
        raise ConfigError("discriminative learning needs the non-evidence predicates (-ne)")
    domains = _compile(program, dbs, opts)
    _check_non_evidence(domains[0][0], opts.non_evidence)
    if rng is None:
        rng = np.random.default_rng(DEFAULT_SEED if seed is None else seed)
    return learn_compiled(domains, opts, rng, callback)


def _compile(program, dbs: list, opts: LearnOptions) -> list:
    from hmlv.ground.compile import compile_program

    groups = [[db] for db in dbs] if opts.multiple_databases else [dbs]
    out = []
    for group in groups:
        compiled = compile_program(program, group, mode="learn", prior_mean=opts.prior_mean,
                                   add_unit_clauses=opts.add_unit_clauses)
        out.append((compiled.model, compiled.evidence))
    return out


# --- the learnwts command ------------------------------------------------------

#: learnwts flag -> kind (see :func:`hmlv.infer.options.parse_alchemy_args`)
LEARNWTS_FLAGS: dict[str, str] = {
    "i": "str", "o": "str", "t": "str", "ne": "str", "g": "tog", "d": "tog", "dVP": "tog",
    "dNewton": "tog", "dCG": "tog", "dNumIter": "int", "dLearningRate": "float",
    "dMomentum": "float", "dNoPW": "tog", "cgLambda": "float", "cgMaxLambda": "float",
    "cgMinLLChange": "float", "cgNoPrecond": "tog", "priorMean": "float",
    "priorStdDev": "float", "noPrior": "tog", "noAddUnitClauses": "tog",
    "multipleDatabases": "tog", "gMaxIter": "int", "gConvThresh": "float",
    "gNoEqualPredWt": "tog", "seed": "int", "maxSteps": "int", "mwsMaxSteps": "int",
    "dMaxSec": "float", "dMaxMin": "float", "dMaxHour": "float",
    "-quiet": "flag", "-exact": "flag", "-vp-mcsat": "flag", "-samplesat": "flag",
    "-last-iterate": "flag",
}


def _split(value: str | None) -> list[str]:
    return [part.strip() for part in (value or "").split(",") if part.strip()]


def options_from_flags(flags: dict) -> LearnOptions:
    """The :class:`LearnOptions` of parsed ``learnwts`` flags (Alchemy's rules, spec f.1)."""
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
    table = {"dNumIter": "n_iter", "dLearningRate": "learning_rate", "dMomentum": "momentum",
             "cgLambda": "cg_lambda", "cgMaxLambda": "cg_max_lambda",
             "cgMinLLChange": "cg_min_ll_change", "priorMean": "prior_mean",
             "gMaxIter": "g_max_iter", "gConvThresh": "g_conv_thresh",
             "maxSteps": "max_steps", "mwsMaxSteps": "mws_max_steps"}
    for flag, field in table.items():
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
    if flags.get("-exact"):
        values["inference"] = "exact"
    if flags.get("-vp-mcsat"):
        values["vp_inference"] = "mcsat"
    if flags.get("-samplesat"):
        values["sampler"] = "samplesat"
    if flags.get("-last-iterate"):
        values["average_iterates"] = False
    seconds = (flags.get("dMaxSec", 0.0) + 60.0 * flags.get("dMaxMin", 0.0)
               + 3600.0 * flags.get("dMaxHour", 0.0))
    if seconds > 0:
        values["max_seconds"] = seconds
    return LearnOptions(**values)


@dataclass(frozen=True)
class LearnwtsRun:
    """What one ``learnwts`` run did (for the command's closing line)."""

    output: str
    result: LearnResult

    def summary(self) -> str:
        r = self.result
        seconds = sum(r.timings.values())
        return (f"{r.method}: {len(r.weights)} weights, {r.n_iter} iterations, {r.message}; "
                f"wrote {self.output} in {seconds:.3g} s")


def run_learnwts_command(flags: dict,
                         progress: Callable[[IterationRecord], None] | None = None
                         ) -> LearnwtsRun:
    """Run ``learnwts`` from parsed flags: learn, then write ``-o`` (temp file + rename)."""
    if not flags.get("i"):
        raise ConfigError("learnwts needs an input .mln (-i)")
    if not flags.get("o"):
        raise ConfigError("learnwts needs an output .mln (-o)")
    trains = _split(flags.get("t"))
    if not trains:
        raise ConfigError("no training database given (-t)")
    opts = options_from_flags(flags)
    inputs = _split(flags.get("i"))
    if opts.discriminative and not opts.non_evidence:
        raise ConfigError("discriminative learning (-d) needs the non-evidence predicates (-ne)")
    from hmlv.lang.api import load_mln

    program = load_mln(inputs[0])
    result = learn(program, trains, method=opts.method, seed=flags.get("seed"),
                   callback=progress,
                   **{k: v for k, v in opts.__dict__.items() if k not in ("method",)})
    write_learned_mln(flags["o"], result.models[0], result)
    return LearnwtsRun(flags["o"], result)
