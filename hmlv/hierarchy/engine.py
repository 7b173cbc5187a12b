"""Run one layer's problem through the inference core, in-process.

The layer program is parsed once per model (:mod:`hmlv.hierarchy.layermodel`)
and its compiled form is cached on it; per image only the evidence is read,
from the very ``.db`` text that ``--keep-layers`` writes (every constant of the
layer occurs in it or in the soft evidence), so that a kept layer re-run with
``hmlv infer`` gives the same marginals.  Soft evidence goes in as weighted
ground unit clauses, as the ``.mln`` that ``--keep-layers`` writes has them.
"""

from __future__ import annotations

import numpy as np

from hmlv.hierarchy.layerfiles import db_text
from hmlv.hierarchy.problem import LayerProblem

__all__ = ["solve", "constants_text", "METHOD_OPTIONS"]

#: options of each method as the runner uses them (Alchemy's defaults otherwise)
METHOD_OPTIONS: dict[str, dict] = {"bp": {}, "mcsat": {}}


def constants_text(problem: LayerProblem) -> str:
    """Type declarations listing the layer's constants."""
    return "".join(f"{t} = {{{', '.join(names)}}}\n" for t, names in problem.constants.items())


def solve(layer, problem: LayerProblem, method: str, rng: np.random.Generator
          ) -> dict[str, float]:
    """Marginal of every candidate query atom of ``problem``.

    Parameters
    ----------
    layer : LoadedLayer
        The parsed layer (its ``program`` is reused).
    problem : LayerProblem
    method : {"bp", "mcsat"}
    rng : numpy.random.Generator
        The run's random generator (MC-SAT).
    """
    from hmlv.ground.compile import compile_program
    from hmlv.infer.api import infer_network
    from hmlv.lang.database import parse_db

    name = problem.layer.name
    database = parse_db(db_text(problem), f"<{name}.db>")
    compiled = compile_program(layer.program, [database], mode="infer",
                               soft_evidence=tuple(problem.soft))
    model, evidence = compiled.model, compiled.evidence
    _, result = infer_network(model, evidence, ",".join(problem.layer.queries), method, rng=rng,
                              query_evidence=True, **METHOD_OPTIONS.get(method, {}))
    marginals = result.marginal_map()
    return {atom: float(marginals.get(atom, 0.0)) for atom in problem.query_atoms()}
