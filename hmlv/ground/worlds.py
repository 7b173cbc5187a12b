"""Truth of every ground atom under the evidence and the world assumptions (language reference §6).

Each predicate gets a :class:`PredicateTruth` that answers, vectorised, the
state of any of its ground atoms given by *local id* (the mixed-radix number
of its constant indices):

* ``FALSE`` (0) and ``TRUE`` (1): evidence, or closed world;
* ``UNKNOWN`` (2): to be inferred;
* ``BLOCKED`` (3): false because another atom of its ``!`` block is true in the
  evidence.  It counts as false for grounding, but it is not an evidence atom,
  so a query atom in that state is still reported (with probability 0).

World rules, in order: a predicate with at least one evidence line is closed
world, the others open; ``-ow`` opens, ``-cw`` closes; query predicates are
always open (naming one in ``-cw`` is an error).  ``?P(A)`` makes an atom
unknown in either world (Alchemy's reading as *true* is bug Q2).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from hmlv.errors import ConfigError, SemanticError, UnknownPredicateError, did_you_mean
from hmlv.ground.model import CompiledModel, Evidence, Literal
from hmlv.ground.network import AtomIndex

__all__ = ["FALSE", "TRUE", "UNKNOWN", "BLOCKED", "PredicateTruth", "World", "build_atom_index",
           "build_world", "DENSE_LIMIT"]

FALSE, TRUE, UNKNOWN, BLOCKED = 0, 1, 2, 3

#: predicates with at most this many ground atoms keep a dense state array
DENSE_LIMIT = 1 << 24


def _local_ids(tuples: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    tuples = np.asarray(tuples, dtype=np.int64)
    if not shape:
        return np.zeros(len(tuples), dtype=np.int64)
    if len(tuples) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.ravel_multi_index(tuple(tuples.T), shape).astype(np.int64, copy=False)


@dataclass
class PredicateTruth:
    """Vectorised truth lookup for one predicate (see the module docstring)."""

    name: str
    shape: tuple[int, ...]
    closed: bool
    dense: np.ndarray | None = None
    true_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    false_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    unknown_ids: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))

    @property
    def size(self) -> int:
        return int(np.prod(self.shape)) if self.shape else 1

    def values(self, local: np.ndarray) -> np.ndarray:
        """State codes (int8) of the atoms with the given local ids."""
        if self.dense is not None:
            return self.dense[local]
        out = np.full(local.shape, FALSE if self.closed else UNKNOWN, dtype=np.int8)
        for ids, code in ((self.true_ids, TRUE), (self.false_ids, FALSE),
                          (self.unknown_ids, UNKNOWN)):
            if len(ids):
                pos = np.searchsorted(ids, local)
                pos[pos == len(ids)] = 0
                out[ids[pos] == local] = code
        return out

    def possible_tuples(self) -> np.ndarray:
        """Local ids of the atoms that are not false (true, unknown); for closed predicates."""
        if self.dense is not None:
            found = np.flatnonzero((self.dense == TRUE) | (self.dense == UNKNOWN))
            return found.astype(np.int64, copy=False)
        return np.union1d(self.true_ids, self.unknown_ids)

    def n_possible(self) -> int:
        if self.dense is not None:
            return int(np.count_nonzero((self.dense == TRUE) | (self.dense == UNKNOWN)))
        return int(len(self.true_ids) + len(self.unknown_ids))


@dataclass
class World:
    """Truth of all atoms, plus the ``!`` blocks with unknown members."""

    model: CompiledModel
    atoms: AtomIndex
    by_name: dict[str, PredicateTruth]
    #: per block predicate index: (block member local ids, shape (n_blocks, block_size))
    block_members: dict[int, np.ndarray]

    def truth(self, literal: Literal) -> PredicateTruth:
        """Truth object of a literal's predicate (computed tables are built on first use)."""
        found = self.by_name.get(literal.predicate)
        if found is not None:
            return found
        table = self.model.computed.get(literal.predicate)
        if table is None:
            raise UnknownPredicateError(f"clause uses undeclared predicate '{literal.predicate}'")
        shape = tuple(self.model.types[t].size for t in literal.arg_types)
        made = _make_truth(literal.predicate, shape, True, np.asarray(table, np.int64),
                           np.zeros((0, len(shape)), np.int64), np.zeros((0, len(shape)), np.int64))
        self.by_name[literal.predicate] = made
        return made


def build_atom_index(model: CompiledModel) -> AtomIndex:
    """Global atom ids of every declared predicate (declaration order)."""
    shapes = tuple(tuple(model.types[t].size for t in p.arg_types) for p in model.predicates)
    sizes = [int(np.prod(s)) if s else 1 for s in shapes]
    offsets = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offsets[1:])
    return AtomIndex(tuple(p.name for p in model.predicates), shapes, offsets)


def _make_truth(name: str, shape: tuple[int, ...], closed: bool, true_t: np.ndarray,
                false_t: np.ndarray, unknown_t: np.ndarray, force_dense: bool = False
                ) -> PredicateTruth:
    size = int(np.prod(shape)) if shape else 1
    t_ids = _local_ids(true_t, shape)
    f_ids = _local_ids(false_t, shape)
    u_ids = _local_ids(unknown_t, shape)
    if size <= DENSE_LIMIT or force_dense:
        dense = np.full(size, FALSE if closed else UNKNOWN, dtype=np.int8)
        dense[t_ids] = TRUE
        dense[f_ids] = FALSE
        dense[u_ids] = UNKNOWN
        return PredicateTruth(name, shape, closed, dense=dense)
    t_ids, f_ids, u_ids = (np.unique(x) for x in (t_ids, f_ids, u_ids))
    return PredicateTruth(name, shape, closed, true_ids=t_ids, false_ids=f_ids, unknown_ids=u_ids)


def _resolve_names(model: CompiledModel, names: Iterable[str], flag: str) -> set[int]:
    out = set()
    known = [p.name for p in model.predicates]
    for name in names:
        try:
            out.add(model.predicate_index(name))
        except KeyError:
            raise UnknownPredicateError(
                f"unknown predicate '{name}' in {flag}{did_you_mean(name, known)}") from None
    return out


def _apply_blocks(model: CompiledModel, p: int, truth: PredicateTruth) -> np.ndarray:
    """Mark atoms of blocks with a true evidence atom BLOCKED; return the member table."""
    pred = model.predicates[p]
    shape = truth.shape
    unique_axes = [i for i, u in enumerate(pred.unique) if u]
    other_axes = [i for i, u in enumerate(pred.unique) if not u]
    perm = other_axes + unique_axes
    n_blocks = int(np.prod([shape[i] for i in other_axes])) if other_axes else 1
    block_size = int(np.prod([shape[i] for i in unique_axes]))
    members = np.arange(truth.size, dtype=np.int64).reshape(shape).transpose(perm)
    members = members.reshape(n_blocks, block_size)
    state = truth.dense[members]
    n_true = np.count_nonzero(state == TRUE, axis=1)
    if np.any(n_true > 1):
        b = int(np.flatnonzero(n_true > 1)[0])
        raise SemanticError(
            f"more than one true evidence atom in a block of '{pred.name}' (its '!' arguments "
            f"must have exactly one true value); block {b} has {int(n_true[b])}", pred.span)
    fixed = members[n_true == 1]
    sub = truth.dense[fixed]
    sub[sub == UNKNOWN] = BLOCKED
    truth.dense[fixed] = sub
    return members


def build_world(model: CompiledModel, evidence: Evidence, *, query_predicates: set[int],
                closed_world: Iterable[str] = (), open_world: Iterable[str] = (),
                query_evidence: bool = False) -> World:
    """Apply Alchemy's world rules (d.3) and the evidence to every predicate.

    Raises
    ------
    ConfigError
        When a query predicate is named in ``closed_world``.
    UnknownPredicateError
        When ``closed_world`` / ``open_world`` / the evidence name an undeclared predicate.
    """
    atoms = build_atom_index(model)
    cw = _resolve_names(model, closed_world, "-cw")
    ow = _resolve_names(model, open_world, "-ow")
    clash = sorted(cw & query_predicates)
    if clash:
        raise ConfigError(f"query predicate '{model.predicates[clash[0]].name}' cannot be "
                          "specified as closed world (-cw)")
    known = {p.name for p in model.predicates}
    for name in evidence.by_predicate:
        if name not in known and name not in model.computed:
            raise UnknownPredicateError(
                f"evidence for undeclared predicate '{name}'{did_you_mean(name, known)}")
    by_name: dict[str, PredicateTruth] = {}
    blocks: dict[int, np.ndarray] = {}
    for p, pred in enumerate(model.predicates):
        shape = atoms.shapes[p]
        arity = len(shape)
        empty = np.zeros((0, arity), dtype=np.int64)
        ev = evidence.by_predicate.get(pred.name)
        table = model.computed.get(pred.name)
        if table is not None:
            by_name[pred.name] = _make_truth(pred.name, shape, True,
                                             np.asarray(table, np.int64), empty, empty)
            continue
        closed = ev is not None and ev.has_lines
        if p in ow:
            closed = False
        if p in cw:
            closed = True
        true_t = ev.true if ev is not None else empty
        false_t = ev.false if ev is not None else empty
        unk_t = ev.unknown if ev is not None else empty
        if p in query_predicates:
            closed = False
            if query_evidence:
                listed = np.concatenate([true_t, false_t, unk_t]).reshape(-1, arity)
                closed, true_t, false_t, unk_t = True, empty, empty, listed
        truth = _make_truth(pred.name, shape, closed, true_t, false_t, unk_t,
                            force_dense=pred.has_block)
        if pred.has_block:
            blocks[p] = _apply_blocks(model, p, truth)
        by_name[pred.name] = truth
    return World(model, atoms, by_name, blocks)
