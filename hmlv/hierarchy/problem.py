"""One layer's ground problem: constants, hard evidence, soft evidence, query atoms.

:func:`build_problem` turns the parts propagated so far into the evidence of one
layer (thesis eqs. 3.1-3.3): the layer's input kinds become typed constants with
their unary predicate (hard for layer-0 primitives, soft for composites, weight by
min-max normalisation), the layer's spatial predicates are computed by the visual
routines, and the query atoms are pruned to the *candidates*: tuples for which
some rule concluding the query has all its hard evidence literals true.  Every
other grounding of a query predicate is false evidence (Alchemy's
``-queryEvidence``: the listed query atoms are the queries, the unlisted ones
false); its forward rules are satisfied by false evidence anyway, so its marginal
would stay below 1/2.  Its clauses vanish from the ground network, which keeps
layers small, and only the spatial facts that some candidate's clauses mention
are written.

Everything is computed on dense boolean arrays over the argument types (layers
combine at most two parts per atom, thesis §3.3.2).  The problem is pure data:
:mod:`hmlv.hierarchy.engine` runs it in-process and
:mod:`hmlv.hierarchy.layerfiles` writes it as ``.mln`` + ``.db`` files.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hmlv.hierarchy.interface import probability_to_weight
from hmlv.hierarchy.manifest import LayerSpec, Manifest
from hmlv.hierarchy.parts import Part

__all__ = ["LayerProblem", "LayerModelInfo", "EvidenceArrays", "build_problem",
           "placeholder_constant"]

#: truth codes of :class:`EvidenceArrays` blocks (those of :mod:`hmlv.lang.database`)
FALSE, TRUE, UNKNOWN = 0, 1, 2


@dataclass(frozen=True)
class LayerModelInfo:
    """What the runner needs to know about a parsed layer file.

    ``declarations`` maps every declared predicate to its argument types;
    ``bodies`` maps a query predicate to the hard-evidence requirements of each
    rule concluding it: a list (one entry per rule) of ``(predicate, positions)``
    pairs, ``positions`` being the query-argument index each argument of the body
    atom is bound to (``None``: a rule the runner cannot read, no pruning).
    ``projections[P]`` lists ``(Q, positions)`` for every occurrence of ``P`` in a
    formula whose one query atom ``Q`` supplies all of ``P``'s arguments;
    ``uncovered`` holds predicates that also occur otherwise (all their facts are
    written).
    """

    declarations: dict[str, tuple[str, ...]]
    bodies: dict[str, list[list[tuple[str, tuple[int, ...]]]] | None]
    projections: dict[str, list[tuple[str, tuple[int, ...]]]] = field(default_factory=dict)
    uncovered: frozenset = frozenset()


@dataclass(frozen=True)
class EvidenceArrays:
    """A layer's evidence as arrays, in the order of its ``.db`` text.

    Attributes
    ----------
    constants : tuple of str
        Constant names; ``blocks`` refer to them by position.
    blocks : tuple
        ``(predicate, codes, truth)`` per group of lines: ``codes`` an int64 array with
        one row per atom and one column per argument (positions in ``constants``),
        ``truth`` one of ``TRUE``, ``FALSE``, ``UNKNOWN``; true facts first, then the
        closing false lines, then the candidate query atoms
        (:func:`hmlv.hierarchy.layerfiles.db_text` writes the same atoms in the same
        order).
    """

    constants: tuple[str, ...]
    blocks: tuple[tuple[str, np.ndarray, int], ...]


@dataclass(frozen=True)
class LayerProblem:
    """The ground problem of one layer (all names are Alchemy constant names).

    Attributes
    ----------
    layer : LayerSpec
    constants : dict
        Type name -> constant names, in order.
    soft : list
        ``(predicate, args, weight)`` weighted ground unit clauses.
    candidates : dict
        Query predicate -> candidate argument tuples: the query atoms, listed in the
        ``.db`` (read with ``-queryEvidence``).
    parts : dict
        Constant name -> :class:`Part` of the layer's inputs.
    evidence : EvidenceArrays
        The hard evidence and the query atoms as arrays (what the grounder reads
        unless the layers are kept as text); :attr:`true_facts` and
        :attr:`false_facts` are its atoms by name.
    """

    layer: LayerSpec
    constants: dict[str, tuple[str, ...]]
    soft: list[tuple[str, tuple[str, ...], float]]
    candidates: dict[str, list[tuple[str, ...]]]
    evidence: EvidenceArrays
    parts: dict[str, Part] = field(default_factory=dict)

    def _facts(self, truth: int) -> dict[str, list[tuple[str, ...]]]:
        names = self.evidence.constants
        return {pred: [tuple(names[c] for c in row) for row in codes.tolist()]
                for pred, codes, t in self.evidence.blocks if t == truth}

    @property
    def true_facts(self) -> dict[str, list[tuple[str, ...]]]:
        """Predicate -> argument tuples that are true (hard evidence), by name."""
        return self._facts(TRUE)

    @property
    def false_facts(self) -> dict[str, list[tuple[str, ...]]]:
        """Predicate -> argument tuples that are false: one closing line for each hard
        predicate without a true fact (so that it stays closed world)."""
        return self._facts(FALSE)

    @property
    def n_candidates(self) -> int:
        return sum(len(v) for v in self.candidates.values())

    def query_atoms(self) -> list[str]:
        """Alchemy text of every candidate query atom, in order."""
        return [f"{pred}({','.join(args)})" for pred, tuples in self.candidates.items()
                for args in tuples]


def placeholder_constant(type_name: str) -> str:
    """The constant that stands in an otherwise empty type (Alchemy needs one per type)."""
    return "NONE_" + "".join(c if c.isalnum() else "_" for c in type_name).upper()


def _project(dense: np.ndarray, positions: tuple[int, ...], shape: tuple[int, ...]) -> np.ndarray:
    """``out[t] = dense[t[positions]]`` over the index tuples ``t`` of ``shape``."""
    if not positions:
        return np.broadcast_to(bool(dense.reshape(-1)[0]) if dense.size else False, shape)
    idx = np.indices(shape, sparse=True)
    return dense[tuple(idx[p] for p in positions)]


def build_problem(manifest: Manifest, layer: LayerSpec, info: LayerModelInfo,
                  parts_by_kind: dict[str, list[Part]], evaluate) -> LayerProblem:
    """Build a layer's ground problem from the parts propagated so far.

    Parameters
    ----------
    manifest, layer : the model and the layer.
    info : LayerModelInfo
        Declarations and rule bodies of the parsed layer file.
    parts_by_kind : dict
        Kind name -> parts of that kind available to this layer.
    evaluate : callable
        ``evaluate(routine, arg_parts) -> bool array`` with one axis per argument
        (``arg_parts`` is one list of parts per argument), true where the routine holds.
    """
    decl = info.declarations
    by_type: dict[str, list[Part]] = {}
    soft: list[tuple[str, tuple[str, ...], float]] = []
    for kind_name in layer.inputs:
        kind = manifest.kinds[kind_name]
        parts = parts_by_kind.get(kind_name, [])
        by_type.setdefault(kind.type, []).extend(parts)
        if parts and not kind.primitive:
            weights = probability_to_weight([p.probability for p in parts], manifest.weight_bound)
            soft.extend((kind.predicate, (p.name,), float(w))
                        for p, w in zip(parts, weights, strict=True))
    all_types = {t for types in decl.values() for t in types}
    constants = {t: [p.name for p in by_type.get(t, [])] for t in all_types}
    for t in all_types:
        if not constants[t]:
            constants[t] = [placeholder_constant(t)]
    sizes = {t: len(by_type.get(t, [])) for t in all_types}
    offsets: dict[str, int] = {}
    table: list[str] = []
    for t in sorted(all_types):
        offsets[t] = len(table)
        table.extend(constants[t])

    def codes_of(pred: str, rows: np.ndarray) -> np.ndarray:
        base = np.array([offsets[t] for t in decl[pred]], dtype=np.int64)
        return rows.reshape(len(rows), len(base)).astype(np.int64) + base

    def shape_of(pred: str) -> tuple[int, ...]:
        return tuple(sizes[t] for t in decl[pred])

    # dense truth of every hard predicate over the real (non-placeholder) constants
    holds: dict[str, np.ndarray] = {}
    for spec in layer.evidence:
        shape = shape_of(spec.predicate)
        dense = np.zeros(shape, dtype=bool)
        if dense.size:
            dense = np.asarray(evaluate(spec.routine, [by_type[t] for t in decl[spec.predicate]]),
                               dtype=bool).reshape(shape)
        holds[spec.predicate] = dense
    primitive_preds = []
    for kind_name in layer.inputs:
        kind = manifest.kinds[kind_name]
        if kind.primitive:
            holds[kind.predicate] = np.ones(shape_of(kind.predicate), dtype=bool)
            primitive_preds.append(kind.predicate)

    candidates: dict[str, list[tuple[str, ...]]] = {}
    cand_index: dict[str, np.ndarray] = {}
    for out in layer.outputs:
        shape = shape_of(out.predicate)
        bodies = info.bodies.get(out.predicate)
        if bodies is None:
            mask = np.ones(shape, dtype=bool)
        else:
            mask = np.zeros(shape, dtype=bool)
            for body in bodies:
                rule = np.ones(shape, dtype=bool)
                for pred, positions in body:
                    if pred in holds:
                        rule &= _project(holds[pred], positions, shape)
                mask |= rule
        idx = np.argwhere(mask)
        cand_index[out.predicate] = idx
        columns = [np.array([p.name for p in by_type[t]], dtype=object)[idx[:, k]].tolist()
                   for k, t in enumerate(decl[out.predicate])]
        candidates[out.predicate] = (list(zip(*columns, strict=True)) if columns
                                     else [()] * len(idx))

    # the facts the candidates' clauses can mention (all of them for uncovered predicates)
    true_blocks: list[tuple[str, np.ndarray, int]] = []
    false_blocks: list[tuple[str, np.ndarray, int]] = []
    done: set[str] = set()
    for pred in list(primitive_preds) + [s.predicate for s in layer.evidence]:
        if pred in done:
            continue
        done.add(pred)
        dense = holds[pred]
        if pred not in info.uncovered and pred not in primitive_preds:
            needed = np.zeros(dense.shape, dtype=bool)
            for query, positions in info.projections.get(pred, ()):
                rows = cand_index.get(query)
                if rows is not None and len(rows):
                    needed[tuple(rows[:, p] for p in positions)] = True
            dense = dense & needed
        rows = np.argwhere(dense)
        if len(rows):
            true_blocks.append((pred, codes_of(pred, rows), TRUE))
        else:  # the first constant of each type (a placeholder when the type is empty)
            false_blocks.append((pred, codes_of(pred, np.zeros((1, len(decl[pred])),
                                                                dtype=np.int64)), FALSE))
    # a composite kind without parts: its placeholder joins the type through a 0-weight atom
    for kind_name in layer.inputs:
        kind = manifest.kinds[kind_name]
        if not kind.primitive and not parts_by_kind.get(kind_name):
            soft.append((kind.predicate, (placeholder_constant(kind.type),), 0.0))
    all_parts = {p.name: p for parts in by_type.values() for p in parts}
    query_blocks = [(pred, codes_of(pred, rows), UNKNOWN) for pred, rows in cand_index.items()
                    if len(rows)]
    evidence = EvidenceArrays(tuple(table), tuple(true_blocks + false_blocks + query_blocks))
    return LayerProblem(layer=layer, constants={t: tuple(c) for t, c in constants.items()},
                        soft=soft, candidates=candidates, evidence=evidence, parts=all_parts)
