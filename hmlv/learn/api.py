"""Public entry points of weight learning: :func:`learn` and the ``learnwts`` command.

>>> import hmlv
>>> result = hmlv.learn("smokers.mln", ["train.db"], method="cg",
...                     non_evidence=["Smokes", "Cancer"])          # doctest: +SKIP
>>> result.weights, result.n_iter, result.success                    # doctest: +SKIP
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from hmlv.errors import ConfigError, InputError, UnknownPredicateError, did_you_mean
from hmlv.learn.learner import learn_compiled
from hmlv.learn.options import DEFAULT_SEED, LearnOptions, options_from_flags
from hmlv.learn.result import IterationRecord, LearnResult
from hmlv.learn.writer import write_learned_mln

__all__ = ["learn", "write_learned_mln", "training_files", "options_from_flags",
           "LearnOptions"]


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


def learn(mln, databases, method: str = "cg", options: LearnOptions | None = None, *,
          non_evidence: Sequence[str] = (), seed: int | None = None,
          rng: np.random.Generator | None = None,
          callback: Callable[[IterationRecord], None] | None = None,
          **keywords: Any) -> LearnResult:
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
        With ``options`` given, its ``method`` wins.
    options : LearnOptions, optional
        Every setting of learning in one object (see
        :class:`~hmlv.learn.options.LearnOptions`).
    non_evidence : sequence of str
        Query predicates (``-ne``): required for the discriminative methods
        (overrides ``options.non_evidence`` when given).
    seed, rng :
        Randomness: an explicit Generator, or a seed (default Alchemy's 2350877).
    callback : callable, optional
        Receives an :class:`~hmlv.learn.result.IterationRecord` per iteration.
    **keywords :
        Shortcuts for fields of :class:`~hmlv.learn.options.LearnOptions`
        (``n_iter``, ``prior_std``, ``learning_rate``, ...) over ``options``; a
        misspelt name is a ConfigError.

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
    if options is None:
        opts = LearnOptions.from_kwargs(method=method, non_evidence=tuple(non_evidence),
                                        **keywords)
    else:
        if non_evidence:
            keywords = {**keywords, "non_evidence": tuple(non_evidence)}
        LearnOptions.from_kwargs(**keywords)  # a misspelt keyword is an error
        opts = replace(options, **keywords) if keywords else options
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


# --- training files -----------------------------------------------------------------


def training_files(databases: Sequence[str], list_file: str | None = None) -> list[str]:
    """The training ``.db`` paths of ``-t`` and of a ``-l`` file (one path per line).

    Blank lines and ``//`` comments of the list file are skipped; a relative path
    in it is read from the list file's folder.
    """
    out = list(databases)
    if list_file:
        try:
            text = Path(list_file).read_text(encoding="utf-8")
        except OSError as error:
            raise InputError(f"cannot read database list '{list_file}': "
                             f"{error.strerror}") from None
        folder = Path(list_file).parent
        for line in text.splitlines():
            entry = line.split("//", 1)[0].strip()
            if entry:
                out.append(str(entry if Path(entry).is_absolute() else folder / entry))
    return out
