"""Run one layer's problem through the inference core, in-process.

The layer program is parsed once per model (:mod:`hmlv.hierarchy.layermodel`).
Per image only the evidence changes: it goes to the grounder as arrays
(:class:`~hmlv.hierarchy.problem.EvidenceArrays`, read as the columns of a
:class:`~hmlv.lang.database.Database`, with no ``.db`` text written or parsed).
With ``text=True`` (``--keep-layers``) it is read instead from the very ``.db``
text that is kept, so that a kept layer re-run with ``hmlv infer`` gives the
same marginals; both hold the same atoms in the same order, hence the same
ground network.  Soft evidence goes in as weighted ground unit clauses, as the
``.mln`` that ``--keep-layers`` writes has them.
"""

from __future__ import annotations

import numpy as np

from hmlv.hierarchy.layerfiles import db_text
from hmlv.hierarchy.problem import LayerProblem

__all__ = ["solve", "constants_text", "evidence_database", "METHOD_OPTIONS"]

#: options of each method as the runner uses them (Alchemy's defaults otherwise)
METHOD_OPTIONS: dict[str, dict] = {"bp": {}, "mcsat": {}}


def constants_text(problem: LayerProblem) -> str:
    """Type declarations listing the layer's constants."""
    return "".join(f"{t} = {{{', '.join(names)}}}\n" for t, names in problem.constants.items())


def evidence_database(problem: LayerProblem):
    """The layer's evidence as a :class:`~hmlv.lang.database.Database` built from its
    arrays (atom ``k`` stands on "line" ``k + 1``, as in :func:`db_text`)."""
    from hmlv.lang.database import AtomColumns, Database, PredicateColumns

    evidence = problem.evidence
    grouped: dict[str, list] = {}
    position = 0
    for pred, codes, truth in evidence.blocks:
        n = len(codes)
        index = np.arange(position, position + n, dtype=np.int64)
        grouped.setdefault(pred, []).append((index, codes, np.full(n, truth, dtype=np.int8)))
        position += n
    predicates = {}
    for pred, pieces in grouped.items():
        index = np.concatenate([p[0] for p in pieces])
        predicates[pred] = PredicateColumns(
            index=index, args=np.concatenate([p[1] for p in pieces]),
            truth=np.concatenate([p[2] for p in pieces]), line=index + 1,
            column=np.ones(len(index), dtype=np.int64))
    columns = AtomColumns(evidence.constants, predicates, position)
    return Database(f"<{problem.layer.name}.db>", None, (), (), columns=columns)


def solve(layer, problem: LayerProblem, method: str, rng: np.random.Generator,
          text: bool = False) -> dict[str, float]:
    """Marginal of every candidate query atom of ``problem``.

    Parameters
    ----------
    layer : LoadedLayer
        The parsed layer (its ``program`` is reused).
    problem : LayerProblem
    method : {"bp", "mcsat"}
    rng : numpy.random.Generator
        The run's random generator (MC-SAT).
    text : bool
        Read the evidence from its ``.db`` text (``--keep-layers``) instead of its arrays.
    """
    from hmlv.ground.compile import compile_program
    from hmlv.infer.api import infer_network

    if text:
        from hmlv.lang.database import parse_db

        database = parse_db(db_text(problem), f"<{problem.layer.name}.db>")
    else:
        database = evidence_database(problem)
    compiled = compile_program(layer.program, [database], mode="infer",
                               soft_evidence=tuple(problem.soft))
    model, evidence = compiled.model, compiled.evidence
    _, result = infer_network(model, evidence, ",".join(problem.layer.queries), method, rng=rng,
                              query_evidence=True, **METHOD_OPTIONS.get(method, {}))
    marginals = result.marginal_map()
    return {atom: float(marginals.get(atom, 0.0)) for atom in problem.query_atoms()}
