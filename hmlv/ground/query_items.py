"""Query items (Alchemy's ``-q`` / ``-f`` entries) and their resolution to ground atoms.

A query item is one atom pattern (``Smokes``, ``Friends(Anna,x)``,
``Cancer(Anna)``) or a conjunction of ground atoms (``Smokes(A)^!Cancer(A)``).
Text parsing lives in :mod:`hmlv.infer.queries`; this module only holds the
parsed form and turns it into global atom ids against a compiled model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmlv.errors import (
    ArityError,
    SemanticError,
    SourceSpan,
    UnknownConstantError,
    UnknownPredicateError,
    did_you_mean,
)
from hmlv.ground.model import BUILTIN_PREDICATES, CompiledModel
from hmlv.ground.network import AtomIndex

__all__ = ["QueryAtom", "QueryItem", "is_constant_name", "resolve_items"]


def is_constant_name(text: str) -> bool:
    """Alchemy's rule for a query argument: upper-case first letter, quote or digit."""
    return bool(text) and (text[0].isupper() or text[0] == '"' or text[0].isdigit()
                           or (text[0] == "-" and text[1:2].isdigit()))


@dataclass(frozen=True)
class QueryAtom:
    """One atom pattern of a query item.

    ``args`` is ``None`` for a bare predicate name (every grounding); otherwise
    one string per argument, a constant (see :func:`is_constant_name`) or a
    variable.  ``positive`` is False for a ``!`` inside a conjunction item.
    """

    predicate: str
    args: tuple[str, ...] | None
    positive: bool = True
    span: SourceSpan | None = None

    @property
    def is_ground(self) -> bool:
        if self.args is None:
            return False
        return all(is_constant_name(a) for a in self.args)


@dataclass(frozen=True)
class QueryItem:
    """One comma-separated ``-q`` entry: one atom pattern, or a ground conjunction."""

    atoms: tuple[QueryAtom, ...]
    span: SourceSpan | None = None

    @property
    def is_formula(self) -> bool:
        """Whether Alchemy reports it as a query formula (a ground atom or conjunction)."""
        return all(a.is_ground for a in self.atoms)


def _constant_index(model: CompiledModel, type_name: str, name: str,
                    span: SourceSpan | None) -> int:
    domain = model.types[type_name]
    try:
        return domain.index(name)
    except KeyError:
        pass
    # integer constants may be named by their value (Alchemy's Q11 is a bug)
    try:
        value = int(name)
    except ValueError:
        value = None
    if value is not None:
        for i, v in enumerate(domain.values):
            if v == value:
                return i
    raise UnknownConstantError(
        f"unknown constant '{name}' of type '{type_name}' in query"
        f"{did_you_mean(name, domain.constants)}", span)


def _pattern_ids(model: CompiledModel, atoms: AtomIndex, qa: QueryAtom) -> tuple[int, np.ndarray]:
    """Predicate index and local ids (grounding order, last argument fastest) of a pattern."""
    if qa.predicate in BUILTIN_PREDICATES:
        raise SemanticError(f"built-in predicate '{qa.predicate}' cannot be a query", qa.span)
    try:
        p = model.predicate_index(qa.predicate)
    except KeyError:
        raise UnknownPredicateError(
            f"unknown predicate '{qa.predicate}' in query"
            f"{did_you_mean(qa.predicate, [q.name for q in model.predicates])}",
            qa.span) from None
    pred = model.predicates[p]
    shape = atoms.shapes[p]
    if qa.args is None or (not qa.args and not pred.arg_types):
        n = int(np.prod(shape)) if shape else 1
        return p, np.arange(n, dtype=np.int64)
    if len(qa.args) != pred.arity:
        raise ArityError(
            f"predicate '{pred.name}' takes {pred.arity} argument(s), the query gives "
            f"{len(qa.args)}", qa.span)
    axes: list[np.ndarray] = []
    var_axis: dict[str, int] = {}
    same: list[tuple[int, int]] = []
    for i, (arg, t) in enumerate(zip(qa.args, pred.arg_types, strict=True)):
        if is_constant_name(arg):
            axes.append(np.array([_constant_index(model, t, arg, qa.span)], dtype=np.int64))
        else:
            if arg in var_axis:
                same.append((var_axis[arg], i))
            else:
                var_axis[arg] = i
            axes.append(np.arange(shape[i], dtype=np.int64))
    grids = np.meshgrid(*axes, indexing="ij")
    cols = [g.ravel() for g in grids]
    keep = np.ones(cols[0].shape[0], dtype=bool)
    for a, b in same:
        keep &= cols[a] == cols[b]
    cols = [c[keep] for c in cols]
    return p, np.ravel_multi_index(tuple(cols), shape).astype(np.int64)


def resolve_items(model: CompiledModel, atoms: AtomIndex,
                  items: tuple[QueryItem, ...] | list[QueryItem]
                  ) -> tuple[np.ndarray, list[tuple[tuple[int, bool], ...]], set[int]]:
    """Turn query items into global atom ids.

    Returns
    -------
    candidates : int64 array
        Global ids of every grounding, item by item, repeats dropped (first kept);
        evidence is not yet filtered out.
    formulas : list
        One tuple of ``(global id, positive)`` per ground item (Alchemy's query formulas).
    predicates : set of int
        Predicates named in the query (they are open world).
    """
    chunks: list[np.ndarray] = []
    formulas: list[tuple[tuple[int, bool], ...]] = []
    preds: set[int] = set()
    for item in items:
        if len(item.atoms) > 1 and not item.is_formula:
            raise SemanticError("a conjunction in a query must be made of ground atoms",
                                item.span)
        members = []
        for qa in item.atoms:
            p, local = _pattern_ids(model, atoms, qa)
            preds.add(p)
            ids = local + int(atoms.offsets[p])
            chunks.append(ids)
            members.append((ids, qa.positive))
        if item.is_formula:
            formulas.append(tuple((int(ids[0]), pos) for ids, pos in members))
    if not chunks:
        return np.zeros(0, dtype=np.int64), formulas, preds
    if len(chunks) == 1:  # one pattern names each of its groundings once
        return chunks[0], formulas, preds
    allids = np.concatenate(chunks)
    _, first = np.unique(allids, return_index=True)
    return allids[np.sort(first)], formulas, preds
