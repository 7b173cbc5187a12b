"""The high-level calls: ``hmlv.infer(mln, evidence, queries, method, options)`` and
``ground(mln, evidence, queries, options)``.

It loads and compiles the model when given paths or parsed objects, grounds
it (:func:`hmlv.ground.grounder.ground`), runs one algorithm from the
registry and fills the query fields of the :class:`InferenceResult`.  The
hierarchy runner calls it thousands of times with an already compiled model
and :class:`~hmlv.ground.model.Evidence`; that path does no parsing and costs
a few milliseconds on a network of a few hundred atoms.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from hmlv.errors import ConfigError, did_you_mean
from hmlv.ground.grounder import ground as _ground
from hmlv.ground.model import CompiledModel, Evidence
from hmlv.ground.network import GroundNetwork
from hmlv.ground.query_items import QueryItem
from hmlv.infer import get_method
from hmlv.infer.options import build_options, canonical_method
from hmlv.infer.output import atom_names
from hmlv.infer.queries import parse_queries
from hmlv.infer.result import InferenceResult

__all__ = ["infer", "infer_network", "ground", "load_model", "query_items",
           "query_map_state", "GroundOptions", "InferOptions", "ALCHEMY_DEFAULT_SEED"]

#: Alchemy's fixed default seed (U9)
ALCHEMY_DEFAULT_SEED = 2350877

#: methods without randomness, which (as Alchemy's BP) keep identical ground clauses apart
_DETERMINISTIC = ("bp", "lifted_bp")


def query_items(queries) -> tuple[QueryItem, ...]:
    """Query items from ``"Smokes,Cancer(Anna)"``, a list of such strings, or QueryItems."""
    if queries is None:
        raise ConfigError("empty query: give at least one predicate or atom (queries=...)")
    if isinstance(queries, str):
        return parse_queries(queries)
    items: list[QueryItem] = []
    for q in queries:
        if isinstance(q, QueryItem):
            items.append(q)
        elif isinstance(q, str):
            items.extend(parse_queries(q))
        else:
            raise ConfigError(f"a query must be a string or a QueryItem, got {type(q).__name__}")
    if not items:
        raise ConfigError("empty query: give at least one predicate or atom (queries=...)")
    return tuple(items)


def _as_paths(value) -> list:
    if value is None:
        return []
    if isinstance(value, (str, os.PathLike)) or not isinstance(value, Iterable):
        return [value]
    return list(value)


def load_model(mln, evidence=(), *, soft_evidence=(), mode: str = "infer"
               ) -> tuple[CompiledModel, Evidence]:
    """Compile ``mln`` (path(s), parsed Program, or CompiledModel) with its evidence.

    ``evidence`` may be paths of ``.db`` files, parsed databases, or (with a
    CompiledModel) an :class:`Evidence`.
    """
    if isinstance(mln, CompiledModel):
        if isinstance(evidence, Evidence):
            return mln, evidence
        if not _as_paths(evidence):
            return mln, Evidence({})
        raise ConfigError("with a compiled model, give its evidence as an Evidence object "
                          "(compile the program and the .db files together)")
    from hmlv.ground.compile import compile_program
    from hmlv.lang.api import load_db, load_mln
    from hmlv.lang.database import Database
    from hmlv.lang.program import Program, build_program, read_text

    paths = _as_paths(mln)
    if not paths:
        raise ConfigError("no model given")
    if isinstance(paths[0], Program):
        if len(paths) > 1:
            raise ConfigError("give one parsed Program (or several .mln paths)")
        program = paths[0]
    elif len(paths) == 1:
        program = load_mln(paths[0])
    else:
        # Alchemy: the first -i file, then an #include line per further -i file
        first = str(paths[0])
        text = read_text(first) + "".join(f'\n#include "{p}"\n' for p in paths[1:])
        program = build_program(text, first, real_path=Path(first))
    databases = [item if isinstance(item, Database) else load_db(item)
                 for item in _as_paths(evidence)]
    compiled = compile_program(program, databases, mode=mode, soft_evidence=tuple(soft_evidence))
    return compiled.model, compiled.evidence


def query_map_state(network: GroundNetwork, state: np.ndarray | None) -> np.ndarray:
    """0/1 per query atom from a MAP state; for atoms outside the network: false, except
    that the first member of an untouched ``!`` block is made true."""
    out = np.zeros(len(network.query_atoms), dtype=np.int8)
    inside = network.query_var >= 0
    if state is not None and inside.any():
        out[inside] = np.asarray(state)[network.query_var[inside]] > 0
    if network.query_value is not None:
        # a member of an untouched block of k unknown atoms has value 1/k (k = 1 and 2
        # included, so not told apart by value from a free atom's 0.5): one per block is
        # true, as Alchemy's start state makes one member of every block true
        offsets = network.atoms.offsets
        preds = np.searchsorted(offsets, network.query_atoms, side="right") - 1
        candidate = ~inside & (network.query_value > 0)
        for p in np.unique(preds[candidate]).tolist():
            pred = network.model.predicates[p]
            if not pred.has_block:
                continue
            where = np.flatnonzero(candidate & (preds == p))
            shape = network.atoms.shapes[p]
            args = np.unravel_index(network.query_atoms[where] - offsets[p], shape)
            keep = [k for k, u in enumerate(pred.unique) if not u]
            key = (np.ravel_multi_index(tuple(args[k] for k in keep),
                                        tuple(shape[k] for k in keep))
                   if keep else np.zeros(len(where), dtype=np.int64))
            _, first = np.unique(key, return_index=True)
            out[where[first]] = 1
    return out


@dataclasses.dataclass(frozen=True)
class GroundOptions:
    """How a model is grounded (Alchemy flag in brackets).

    Attributes
    ----------
    closed_world : tuple of str
        Predicates whose unknown atoms are false (``-cw``).
    open_world : tuple of str
        Evidence predicates whose atoms not in the evidence are unknown (``-ow``).
    soft_evidence : tuple of (predicate, args, weight)
        Weighted ground atoms, added as unit clauses.
    prune : bool
        Query-relevant pruning (on by default; ``--no-prune``).
    query_evidence : bool
        Query atoms not in the evidence are false evidence (``-queryEvidence``).
    mem_limit_kb : int or None
        Largest grounding memory in kilobytes (``-memLimit``); ``None``: no limit.
    """

    closed_world: tuple[str, ...] = ()
    open_world: tuple[str, ...] = ()
    soft_evidence: tuple = ()
    prune: bool = True
    query_evidence: bool = False
    mem_limit_kb: int | None = None

    def __post_init__(self) -> None:
        for name in ("closed_world", "open_world", "soft_evidence"):
            value = getattr(self, name)
            object.__setattr__(self, name, (value,) if isinstance(value, str) else tuple(value))


@dataclasses.dataclass(frozen=True)
class InferOptions(GroundOptions):
    """Everything :func:`infer` needs besides the model, the evidence and the queries.

    Attributes
    ----------
    seed : int or None
        Random seed (``-seed``; default Alchemy's 2350877) when no Generator is given.
    method_options : Options instance, mapping, or None
        The method's own settings: its ``Options`` dataclass, or a mapping of
        its field names (``{"max_steps": 500}``); ``None``: its defaults.
    closed_world, open_world, soft_evidence, prune, query_evidence, mem_limit_kb :
        As :class:`GroundOptions`.
    """

    seed: int | None = None
    method_options: Any = None


_GROUND_FIELDS = tuple(f.name for f in dataclasses.fields(GroundOptions))
_INFER_FIELDS = tuple(f.name for f in dataclasses.fields(InferOptions))


def _split_keywords(options: InferOptions | None, keywords: dict[str, Any]
                    ) -> tuple[InferOptions, dict[str, Any]]:
    """``options`` with the keywords that name its fields; the rest are method options."""
    options = options or InferOptions()
    if not isinstance(options, InferOptions):
        raise ConfigError(f"options must be an InferOptions, got {type(options).__name__} "
                          "(a method's Options goes in InferOptions(method_options=...))")
    own = {k: v for k, v in keywords.items() if k in _INFER_FIELDS}
    rest = {k: v for k, v in keywords.items() if k not in _INFER_FIELDS}
    return (dataclasses.replace(options, **own) if own else options), rest


def _method_options(module, name: str, given: Any, keywords: dict[str, Any]):
    if given is None or isinstance(given, Mapping):
        values = dict(given or {})
        values.update(keywords)
        return build_options(module, name, values)
    if keywords:
        raise ConfigError("give the method's settings either as method_options=Options(...) "
                          "or as option keywords, not both")
    return given


def infer_network(model: CompiledModel, evidence: Evidence, queries, method: str = "bp",
                  options: InferOptions | None = None, *,
                  rng: np.random.Generator | None = None, progress=None,
                  **keywords: Any) -> tuple[GroundNetwork, InferenceResult]:
    """Ground and run one method; return the network and the filled result.

    ``options`` is an :class:`InferOptions`; ``keywords`` may name its fields
    (``seed=3``, ``query_evidence=True``) or fields of the method's ``Options``
    (``max_steps=500``), which override it.
    """
    t_start = time.perf_counter()
    settings, rest = _split_keywords(options, keywords)
    name = canonical_method(method)
    module = get_method(name)
    # importing a method's module may load numba: timed apart from the grounding
    t0 = time.perf_counter()
    method_options = _method_options(module, name, settings.method_options, rest)
    if rng is None and name not in _DETERMINISTIC:  # spare BP loading numpy.random
        seed = settings.seed
        rng = np.random.default_rng(ALCHEMY_DEFAULT_SEED if seed is None else seed)
    items = query_items(queries)
    network = _ground_compiled(model, evidence, items, settings, merge=name not in _DETERMINISTIC)
    t1 = time.perf_counter()
    qvars = network.query_var[network.query_var >= 0].astype(np.int64)
    result = module.run(network, qvars, method_options, rng, progress=progress)
    t2 = time.perf_counter()
    if result.marginals is not None:
        qm = np.array(network.query_value, dtype=np.float64, copy=True)
        inside = network.query_var >= 0
        qm[inside] = np.asarray(result.marginals)[network.query_var[inside]]
    else:
        qm = query_map_state(network, result.state).astype(np.float64)
    timings = dict(result.timings)
    timings.update({"load_method": t0 - t_start, "ground": t1 - t0, "infer": t2 - t1,
                    "total": time.perf_counter() - t_start})
    filled = dataclasses.replace(
        result, query_atoms=tuple(atom_names(network, network.query_atoms)),
        query_marginals=qm, timings=timings)
    return network, filled


def _ground_compiled(model: CompiledModel, evidence: Evidence, items, settings: GroundOptions,
                     merge: bool = True) -> GroundNetwork:
    return _ground(model, evidence, queries=items, closed_world=settings.closed_world,
                   open_world=settings.open_world, prune=settings.prune,
                   mem_limit_kb=settings.mem_limit_kb, query_evidence=settings.query_evidence,
                   soft_evidence=settings.soft_evidence, merge=merge)


def _load(mln, evidence, soft_evidence) -> tuple[CompiledModel, Evidence, tuple]:
    """Model, evidence, and the soft evidence still to add at grounding."""
    if isinstance(mln, CompiledModel) and isinstance(evidence, Evidence):
        return mln, evidence, tuple(soft_evidence)
    model, ev = load_model(mln, evidence, soft_evidence=soft_evidence)
    return model, ev, ()


def infer(mln, evidence=(), queries=None, method: str = "bp",
          options: InferOptions | None = None, *, rng: np.random.Generator | None = None,
          progress=None, **keywords: Any) -> InferenceResult:
    """Ground a Markov logic network with evidence and run an inference method.

    Parameters
    ----------
    mln : str, path, Program, or CompiledModel
        The model: ``.mln`` path(s), a parsed program, or a compiled model.
    evidence : paths, Databases, or Evidence
        Evidence ``.db`` files (or parsed databases); with a CompiledModel, an
        :class:`~hmlv.ground.model.Evidence`.
    queries : str or sequence
        Alchemy's ``-q`` syntax (``"Smokes,Cancer(Anna)"``), a list of such
        strings, or :class:`~hmlv.ground.query_items.QueryItem` objects.
    method : str
        ``"bp"``, ``"lifted_bp"``, ``"mcsat"`` (``"ms"``), ``"maxwalksat"``
        (``"map"``), ``"gibbs"`` or ``"exact"``.
    options : InferOptions, optional
        Grounding settings (``-cw``, ``-ow``, soft evidence, pruning,
        ``-queryEvidence``, ``-memLimit``), the seed and the method's options.
    rng : numpy.random.Generator, optional
        The run's randomness (default: a Generator seeded with ``options.seed``,
        else Alchemy's 2350877).
    progress : callable, optional
        ``progress(done, total)`` during the run.
    **keywords :
        Shortcuts: a field of :class:`InferOptions` (``seed=3``,
        ``closed_world=["Cancer"]``) or of the method's ``Options``
        (``max_steps=500``); an unknown name raises
        :class:`~hmlv.errors.ConfigError` with a suggestion.

    Returns
    -------
    InferenceResult
        With ``query_atoms`` and ``query_marginals`` filled (free atoms 0.5; for
        MAP methods, the 0/1 state of each query atom) and ``timings`` with
        ``load_method`` (importing the method's module), ``ground``, ``infer``
        and ``total`` seconds.

    Examples
    --------
    >>> result = hmlv.infer("smokers.mln", ["smokers.db"], "Cancer", method="bp")  # doctest: +SKIP
    >>> result.marginal_map()["Cancer(Anna)"]  # doctest: +SKIP
    0.817574
    """
    settings, rest = _split_keywords(options, keywords)
    model, ev, soft = _load(mln, evidence, settings.soft_evidence)
    settings = dataclasses.replace(settings, soft_evidence=soft)
    _, result = infer_network(model, ev, queries, method, settings, rng=rng, progress=progress,
                              **rest)
    return result


def ground(mln, evidence=(), queries=None, options: GroundOptions | None = None,
           **keywords: Any) -> GroundNetwork:
    """Ground a model with its evidence into the flat network every method reads.

    Parameters
    ----------
    mln : str, path, Program, or CompiledModel
        As for :func:`infer`.
    evidence : paths, Databases, or Evidence
        As for :func:`infer`.
    queries : str or sequence
        As for :func:`infer` (with pruning, the network keeps what they depend on).
    options : GroundOptions, optional
    **keywords :
        Fields of :class:`GroundOptions` (``prune=False``).

    Returns
    -------
    GroundNetwork
    """
    options = options or GroundOptions()
    unknown = [k for k in keywords if k not in _GROUND_FIELDS]
    if unknown:
        raise ConfigError(f"unknown grounding option '{unknown[0]}'"
                          f"{did_you_mean(unknown[0], _GROUND_FIELDS)}")
    options = dataclasses.replace(options, **keywords) if keywords else options
    model, ev, soft = _load(mln, evidence, options.soft_evidence)
    return _ground_compiled(model, ev, query_items(queries),
                            dataclasses.replace(options, soft_evidence=soft))
