"""Full grounding of first-order clauses against a training world.

Learning needs, for every first-order clause, *all* its groundings (not only
the ones evidence leaves open), because the number of true groundings of a
clause in the training data is the statistic a weight is fitted to.  This
module grounds each clause into a rectangular array of global atom ids
(one row per grounding, one column per non-built-in literal), evaluates the
built-in literals (``=``, ``<``, ``>``, ``<=``, ``>=``, ``substr``) once, and
keeps the training world as a boolean vector over all ground atoms.

Counting the true groundings of a clause in any world is then one vectorised
expression: ``(world[atoms] != negated).any(axis=1).sum()``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hmlv.errors import GroundingError, MemoryLimitError
from hmlv.ground.model import (
    BUILTIN_PREDICATES,
    Clause,
    CompiledModel,
    Const,
    Evidence,
    Literal,
    TypeDomain,
    Var,
)
from hmlv.ground.network import AtomIndex

__all__ = ["ClauseGroundings", "TrainingWorld", "atom_index_of", "ground_templates"]

#: refuse to ground a single clause into more groundings than this
MAX_GROUNDINGS = 5_000_000


@dataclass(frozen=True)
class ClauseGroundings:
    """All groundings of one first-order clause.

    Attributes
    ----------
    clause : int
        Index into ``CompiledModel.clauses``.
    atoms : int64[n_groundings, n_literals]
        Global atom id of every non-built-in literal of every grounding that
        no built-in literal satisfies.
    negated : bool[n_literals]
        Whether literal column ``j`` is negative.
    n_builtin_true : int
        Groundings satisfied by a built-in literal (always true, left out of ``atoms``).
    """

    clause: int
    atoms: np.ndarray
    negated: np.ndarray
    n_builtin_true: int

    @property
    def n_groundings(self) -> int:
        """Total number of groundings, including those a built-in satisfies."""
        return int(self.atoms.shape[0]) + self.n_builtin_true

    def true_count(self, world: np.ndarray) -> int:
        """Number of true groundings in ``world`` (bool over global atom ids)."""
        if self.atoms.shape[1] == 0:
            return self.n_builtin_true
        sat = (world[self.atoms] != self.negated).any(axis=1)
        return int(sat.sum()) + self.n_builtin_true


@dataclass(frozen=True)
class TrainingWorld:
    """A training database as a world over every ground atom of the model.

    Attributes
    ----------
    model : CompiledModel
    atoms : AtomIndex
    truth : bool[n_atoms]
        Training value of every atom (evidence lines; absent atoms false).
    has_lines : bool[n_predicates]
        Predicates with at least one evidence line in the database.
    computed : bool[n_predicates]
        Predicates whose truth table is computed (built-in functions); never learned over.
    groundings : tuple of ClauseGroundings
        One entry per clause of ``model.clauses``, same order.
    """

    model: CompiledModel
    atoms: AtomIndex
    truth: np.ndarray
    has_lines: np.ndarray
    computed: np.ndarray
    groundings: tuple[ClauseGroundings, ...]

    @property
    def n_atoms(self) -> int:
        return int(self.atoms.offsets[-1])

    def predicate_of_atoms(self) -> np.ndarray:
        """Predicate index of every global atom id."""
        sizes = np.diff(self.atoms.offsets)
        return np.repeat(np.arange(len(sizes), dtype=np.int64), sizes)

    def clause_true_counts(self, world: np.ndarray | None = None) -> np.ndarray:
        """True groundings of every clause in ``world`` (default: the training world)."""
        world = self.truth if world is None else world
        return np.array([g.true_count(world) for g in self.groundings], dtype=np.float64)


def atom_index_of(model: CompiledModel) -> AtomIndex:
    """The :class:`AtomIndex` of a model (declaration order, last argument fastest)."""
    shapes = tuple(tuple(model.types[t].size for t in p.arg_types) for p in model.predicates)
    sizes = [int(np.prod(s, dtype=np.int64)) if s else 1 for s in shapes]
    offsets = np.zeros(len(sizes) + 1, dtype=np.int64)
    np.cumsum(sizes, out=offsets[1:])
    return AtomIndex(tuple(p.name for p in model.predicates), shapes, offsets)


def ground_templates(model: CompiledModel, evidence: Evidence) -> TrainingWorld:
    """Ground every clause of ``model`` fully and read ``evidence`` as the training world.

    Parameters
    ----------
    model : CompiledModel
        A model compiled in ``"learn"`` mode.
    evidence : Evidence
        The training database (true lines set atoms true; everything else is false).

    Returns
    -------
    TrainingWorld

    Raises
    ------
    MemoryLimitError
        If one clause has more than :data:`MAX_GROUNDINGS` groundings.
    """
    atoms = atom_index_of(model)
    n_atoms = int(atoms.offsets[-1])
    truth = np.zeros(n_atoms, dtype=bool)
    has_lines = np.zeros(len(model.predicates), dtype=bool)
    computed = np.zeros(len(model.predicates), dtype=bool)
    for p, pred in enumerate(model.predicates):
        table = model.computed.get(pred.name)
        if table is not None:
            computed[p] = True
            table = np.asarray(table, dtype=np.int64).reshape(-1, pred.arity)
            if len(table):
                truth[np.atleast_1d(atoms.encode(p, table))] = True
            continue
        ev = evidence.by_predicate.get(pred.name)
        if ev is None:
            continue
        has_lines[p] = ev.has_lines
        if len(ev.true):
            truth[np.atleast_1d(atoms.encode(p, ev.true))] = True
    groundings = tuple(_ground_clause(model, atoms, i, c) for i, c in enumerate(model.clauses))
    return TrainingWorld(model, atoms, truth, has_lines, computed, groundings)


def _ground_clause(model: CompiledModel, atoms: AtomIndex, index: int,
                   clause: Clause) -> ClauseGroundings:
    sizes = [model.types[t].size for t in clause.var_types]
    total = math.prod(sizes)  # exact: an int64 product overflows on many variables
    if total > MAX_GROUNDINGS:
        shown = total if total < 10**18 else f"about 10^{int(math.log10(total))}"
        raise MemoryLimitError(
            f"clause {index} has {shown} groundings (more than {MAX_GROUNDINGS}); "
            "learning grounds every clause fully")
    if total and sizes:
        binding = np.unravel_index(np.arange(total, dtype=np.int64), sizes)
    else:
        binding = ()
    keep = np.ones(total, dtype=bool)
    columns: list[np.ndarray] = []
    negated: list[bool] = []
    for lit in clause.literals:
        args = [_arg_values(a, binding, total) for a in lit.args]
        if lit.predicate in BUILTIN_PREDICATES:
            value = _builtin(model, lit, args)
            keep &= ~(value == lit.positive)  # a true built-in literal satisfies the grounding
            continue
        try:
            p = model.predicate_index(lit.predicate)
        except KeyError:
            raise GroundingError(f"clause {index} uses undeclared predicate "
                                 f"'{lit.predicate}'") from None
        if args:
            ids = atoms.encode(p, np.stack(args, axis=-1))
        else:
            ids = np.full(total, atoms.offsets[p], dtype=np.int64)
        columns.append(np.asarray(ids, dtype=np.int64).reshape(total))
        negated.append(not lit.positive)
    n_true = int((~keep).sum())
    if columns:
        matrix = np.stack(columns, axis=1)[keep]
    else:
        matrix = np.zeros((total - n_true, 0), dtype=np.int64)
    return ClauseGroundings(index, np.ascontiguousarray(matrix),
                            np.array(negated, dtype=bool), n_true)


def _arg_values(arg: Var | Const, binding: tuple, total: int) -> np.ndarray:
    if isinstance(arg, Var):
        return binding[arg.index]
    return np.full(total, arg.index, dtype=np.int64)


def _builtin(model: CompiledModel, lit: Literal, args: list[np.ndarray]) -> np.ndarray:
    name = lit.predicate
    domains = [model.types[t] for t in lit.arg_types]
    if name == "=":
        if domains[0].name == domains[1].name:
            return args[0] == args[1]
        left = np.array(domains[0].constants, dtype=object)[args[0]]
        right = np.array(domains[1].constants, dtype=object)[args[1]]
        return left == right
    if name == "substr":
        left = [_unquote(domains[0].constants[i]) for i in args[0].tolist()]
        right = [_unquote(domains[1].constants[i]) for i in args[1].tolist()]
        return np.array([a in b for a, b in zip(left, right, strict=True)], dtype=bool)
    left, right = _numeric(domains[0], args[0]), _numeric(domains[1], args[1])
    if name == ">":
        return left > right
    if name == "<":
        return left < right
    if name == ">=":
        return left >= right
    if name == "<=":
        return left <= right
    raise GroundingError(f"unknown built-in predicate '{name}'")


def _numeric(domain: TypeDomain, idx: np.ndarray) -> np.ndarray:
    if all(v is not None for v in domain.values):
        return np.array(domain.values, dtype=np.int64)[idx]
    return idx  # non-numeric constants: order of appearance


def _unquote(text: str) -> str:
    if len(text) >= 2 and text[0] == text[-1] == '"':
        return text[1:-1]
    return text
