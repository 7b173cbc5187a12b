"""The high-level inference call: ``hmlv.infer(mln, evidence, queries, method=...)``.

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
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hmlv.errors import ConfigError
from hmlv.ground.grounder import ground
from hmlv.ground.model import CompiledModel, Evidence
from hmlv.ground.network import GroundNetwork
from hmlv.ground.query_items import QueryItem
from hmlv.infer import get_method
from hmlv.infer.options import build_options, canonical_method
from hmlv.infer.output import atom_names
from hmlv.infer.queries import parse_queries
from hmlv.infer.result import InferenceResult

__all__ = ["infer", "infer_network", "load_model", "query_items", "query_map_state",
           "ALCHEMY_DEFAULT_SEED"]

#: Alchemy's fixed default seed (U9)
ALCHEMY_DEFAULT_SEED = 2350877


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


def infer_network(model: CompiledModel, evidence: Evidence, queries, method: str = "bp", *,
                  seed: int | None = None, rng: np.random.Generator | None = None,
                  closed_world: Sequence[str] = (), open_world: Sequence[str] = (),
                  soft_evidence=(), prune: bool = True, query_evidence: bool = False,
                  mem_limit_kb: int | None = None, progress=None, options=None,
                  **option_values: Any) -> tuple[GroundNetwork, InferenceResult]:
    """Ground and run one method; return the network and the filled result.

    ``options`` may be a ready ``Options`` instance of the method; otherwise
    ``option_values`` are its field names.
    """
    t_start = time.perf_counter()
    name = canonical_method(method)
    module = get_method(name)
    # importing a method's module may load numba: timed apart from the grounding
    t0 = time.perf_counter()
    if options is None:
        options = build_options(module, name, option_values)
    elif option_values:
        raise ConfigError("give either options=Options(...) or option keywords, not both")
    if rng is None and name != "bp":  # BP is deterministic: spare it loading numpy.random
        rng = np.random.default_rng(ALCHEMY_DEFAULT_SEED if seed is None else seed)
    items = query_items(queries)
    network = ground(model, evidence, queries=items, closed_world=closed_world,
                     open_world=open_world, prune=prune, mem_limit_kb=mem_limit_kb,
                     query_evidence=query_evidence, soft_evidence=soft_evidence,
                     merge=name != "bp")
    t1 = time.perf_counter()
    qvars = network.query_var[network.query_var >= 0].astype(np.int64)
    result = module.run(network, qvars, options, rng, progress=progress)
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


def infer(mln, evidence=(), queries=None, method: str = "bp", *, seed: int | None = None,
          rng: np.random.Generator | None = None, closed_world: Sequence[str] = (),
          open_world: Sequence[str] = (), soft_evidence=(), prune: bool = True,
          query_evidence: bool = False, mem_limit_kb: int | None = None, progress=None,
          **options: Any) -> InferenceResult:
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
        ``"bp"``, ``"mcsat"`` (``"ms"``), ``"maxwalksat"`` (``"map"``),
        ``"gibbs"`` or ``"exact"``.
    seed, rng :
        Randomness: an explicit Generator, or a seed (default Alchemy's 2350877).
    closed_world, open_world : sequence of str
        Alchemy's ``-cw`` / ``-ow`` predicate names.
    soft_evidence : iterable of (predicate, args, weight)
        Weighted ground atoms, added as unit clauses.
    prune : bool
        Query-relevant pruning (default on).
    **options :
        Fields of the method's ``Options`` (e.g. ``max_steps=500``); an unknown
        name raises :class:`~hmlv.errors.ConfigError` with a suggestion.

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
    if isinstance(mln, CompiledModel) and isinstance(evidence, Evidence):
        model, ev = mln, evidence
        soft = soft_evidence
    else:
        model, ev = load_model(mln, evidence, soft_evidence=soft_evidence)
        soft = ()
    _, result = infer_network(model, ev, queries, method, seed=seed, rng=rng,
                              closed_world=closed_world, open_world=open_world,
                              soft_evidence=soft, prune=prune, query_evidence=query_evidence,
                              mem_limit_kb=mem_limit_kb, progress=progress, **options)
    return result


@dataclasses.dataclass(frozen=True)
class CommandRun:
    """What ``hmlv infer`` did: the network, the result, the lines written, a summary."""

    network: GroundNetwork
    result: InferenceResult
    lines: tuple[str, ...]
    style: str

    def summary(self) -> str:
        """One line for stderr: ground atoms, ground clauses, seconds (and MAP cost)."""
        net, res = self.network, self.result
        text = (f"{net.n_vars} ground atoms, {net.n_clauses} ground clauses, "
                f"{res.timings.get('total', 0.0):.3g} s ({res.method}: {res.message})")
        if self.style in ("map", "map-all") and res.unsat_weight is not None:
            text += f"; total weight of unsatisfied clauses {res.unsat_weight:.6g}"
            if res.hard_violated:
                text += f", {res.hard_violated} hard clause(s) broken"
        return text


def _split(value: str | None) -> list[str]:
    if not value:
        return []
    return [v for v in value.split(",") if v]


def run_infer_command(flags: dict, *, progress=None, hmlv_flags: dict | None = None
                      ) -> CommandRun:
    """Run ``hmlv infer`` from parsed Alchemy flags (see ``options.parse_alchemy_args``).

    Writes the result file (``-r``) atomically and returns a :class:`CommandRun`.
    """
    from hmlv.infer.options import choose_method, options_from_flags
    from hmlv.infer.output import (
        bp_lines,
        map_all_lines,
        map_true_lines,
        marginal_lines,
        write_atomically,
    )
    from hmlv.infer.queries import parse_query_file

    for required in ("i", "r"):
        if not flags.get(required):
            raise ConfigError(f"flag -{required} is required")
    if not flags.get("q") and not flags.get("f"):
        raise ConfigError("empty query: give -q and/or -f")
    items: list[QueryItem] = []
    if flags.get("q"):
        items.extend(parse_queries(flags["q"]))
    if flags.get("f"):
        items.extend(parse_query_file(flags["f"]))
    method, style = choose_method(flags)
    module = get_method(method)
    alchemy_values = {k: flags.get(k) for k in
                      ("maxSteps", "mwsMaxSteps", "tries", "targetWt", "breakHardClauses",
                       "heuristic", "tabuLength", "burnMinSteps", "burnMaxSteps", "maxSeconds",
                       "numSolutions", "saRatio", "saTemperature", "lateSa", "numChains",
                       "convThresh", "convIterations")}
    alchemy_values["damping"] = flags.get("-damping")
    options = options_from_flags(module, method, alchemy_values)
    for path in _split(flags.get("e")):
        if not path.endswith(".db"):
            raise ConfigError(f"evidence file '{path}' must end in .db (Alchemy reads any "
                              "other -e file as .mln text)")
    model, evidence = load_model(_split(flags["i"]), _split(flags.get("e")))
    seed = flags.get("seed")
    if seed is None or seed < 0:
        seed = ALCHEMY_DEFAULT_SEED
    # Alchemy's BP prints the hidden atoms of the whole network, so BP is not pruned
    prune = not flags.get("-no-prune") and style != "bp"
    mem = flags.get("memLimit")
    network, result = infer_network(
        model, evidence, items, method, seed=seed, closed_world=_split(flags.get("cw")),
        open_world=_split(flags.get("ow")), prune=prune,
        query_evidence=bool(flags.get("queryEvidence")),
        mem_limit_kb=mem if mem is not None and mem > 0 else None,
        progress=progress, options=options)
    if style == "bp":
        lines = bp_lines(network, result.marginals, result.query_marginals,
                         query_names=result.query_atoms)
    elif style in ("marginal", "exact"):
        lines = marginal_lines(network, result.query_marginals, smoothed=style == "marginal",
                               formula_probabilities=result.formula_probabilities)
    elif style == "map":
        lines = map_true_lines(network, result.state, query_map_state(network, result.state))
    else:
        lines = map_all_lines(network, query_map_state(network, result.state))
    write_atomically(flags["r"], lines)
    return CommandRun(network, result, tuple(lines), style)


def run_ground_command(program: str, flags: dict) -> GroundNetwork:
    """Run ``hmlv ground``: ground ``program`` with ``-e``/``-q``/``-cw``/``-ow`` flags and,
    when ``uai`` is given, write the network in UAI format."""
    from hmlv.ground.uai import write_uai
    from hmlv.infer.queries import parse_query_file

    items: list[QueryItem] = []
    if flags.get("q"):
        items.extend(parse_queries(flags["q"]))
    if flags.get("f"):
        items.extend(parse_query_file(flags["f"]))
    if not items:
        raise ConfigError("empty query: give -q and/or -f")
    model, evidence = load_model([program] + _split(flags.get("i")), _split(flags.get("e")))
    mem = flags.get("memLimit")
    network = ground(model, evidence, queries=items, closed_world=_split(flags.get("cw")),
                     open_world=_split(flags.get("ow")), prune=not flags.get("-no-prune"),
                     query_evidence=bool(flags.get("queryEvidence")),
                     mem_limit_kb=mem if mem is not None and mem > 0 else None)
    if flags.get("-uai"):
        write_uai(network, flags["-uai"], evidence=bool(_split(flags.get("e"))))
    return network
