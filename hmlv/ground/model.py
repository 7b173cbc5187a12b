"""The compiled first-order model: what the language layer hands to the grounder.

This module is the contract between ``hmlv.lang`` / ``hmlv.ground.cnf`` (which
build these objects from ``.mln`` and ``.db`` text) and ``hmlv.ground.grounder``
(which turns them into flat arrays).  Everything here is frozen; ids are plain
integers so that the grounder can work with numpy arrays.

Conventions
-----------
* A constant is identified, inside one type, by its index in
  ``TypeDomain.constants`` (order of first appearance, as Alchemy orders them).
* A predicate is identified by its index in ``CompiledModel.predicates``
  (declaration order).  Built-in comparison predicates and equality never appear
  there; they appear only as literals whose ``predicate`` is one of
  :data:`BUILTIN_PREDICATES`, and the grounder evaluates them.
* Function terms have already been removed by CNF conversion: ``f(x)`` becomes a
  fresh variable ``v`` plus the literal ``!isReturnValueOf<f>(v, x)``.  User
  functions get their truth table from ``.db`` lines (``C = f(A)``); built-in
  functions (``succ``, ``plus``, ...) get theirs in ``CompiledModel.computed``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal as TypingLiteral

import numpy as np

from hmlv.errors import SourceSpan

__all__ = [
    "BUILTIN_PREDICATES",
    "TypeDomain",
    "Predicate",
    "Var",
    "Const",
    "Literal",
    "Clause",
    "FormulaInfo",
    "CompiledModel",
    "PredicateEvidence",
    "Evidence",
]

#: literal names the grounder evaluates itself (never stored as atoms)
BUILTIN_PREDICATES = frozenset({"=", ">", "<", ">=", "<=", "substr"})


@dataclass(frozen=True)
class TypeDomain:
    """One type and its constants, in Alchemy's order (first appearance).

    ``values[i]`` is the integer value of constant ``i`` when it is an integer
    constant (``C@t@N`` in Alchemy, printed ``N``), else ``None``.
    """

    name: str
    constants: tuple[str, ...]
    values: tuple[int | None, ...]

    @property
    def size(self) -> int:
        return len(self.constants)

    def index(self, constant: str) -> int:
        """Index of ``constant`` in this type; ``KeyError`` if absent."""
        return self._lookup()[constant]

    def _lookup(self) -> dict[str, int]:
        cached = self.__dict__.get("_lookup_cache")
        if cached is None:
            cached = {c: i for i, c in enumerate(self.constants)}
            object.__setattr__(self, "_lookup_cache", cached)
        return cached


@dataclass(frozen=True)
class Predicate:
    """A declared predicate.

    ``arg_types`` is empty for a zero-argument (propositional) predicate, which
    has exactly one ground atom.  ``unique[i]`` is the ``!`` mark of argument i.
    ``function`` names the function when this is the hidden
    ``isReturnValueOf<f>`` predicate (first argument = return value).
    """

    name: str
    arg_types: tuple[str, ...]
    unique: tuple[bool, ...]
    span: SourceSpan | None = None
    function: str | None = None

    @property
    def arity(self) -> int:
        return len(self.arg_types)

    @property
    def has_block(self) -> bool:
        return any(self.unique)


@dataclass(frozen=True)
class Var:
    """A variable of a clause; ``index`` counts from 0 in order of first appearance."""

    index: int


@dataclass(frozen=True)
class Const:
    """A constant, by its index in the type of the argument it stands in."""

    index: int


@dataclass(frozen=True)
class Literal:
    """One literal of a first-order clause.

    ``predicate`` is a predicate name from ``CompiledModel.predicates`` or one of
    :data:`BUILTIN_PREDICATES`.  ``arg_types`` gives the type of every argument
    (for built-ins, the type both sides were inferred to have).
    """

    predicate: str
    positive: bool
    args: tuple[Var | Const, ...]
    arg_types: tuple[str, ...]


@dataclass(frozen=True)
class Clause:
    """A first-order clause after CNF conversion, weight division and merging.

    ``weight`` is the weight the grounder gives every grounding: already
    divided among the formula's clauses (Alchemy U1), summed over merged
    duplicates (U2), and negated for a flipped conjunction clause in ``infer``
    mode.  Hard clauses have ``hard=True`` and ``weight`` 10 (Alchemy's stored
    hard weight, used by BP).  ``formulas`` lists the source formulas (indices
    into ``CompiledModel.formulas``) that contributed; ``flipped`` marks the
    clause made of the negated unit conjuncts of a formula (c.8).
    ``var_types[i]`` is the type of ``Var(i)``.
    """

    literals: tuple[Literal, ...]
    var_types: tuple[str, ...]
    weight: float
    hard: bool
    formulas: tuple[int, ...]
    flipped: bool = False
    learnable: bool = True
    prior_mean: float = 0.0


@dataclass(frozen=True)
class FormulaInfo:
    """A source formula, as written, for summaries, learning and output."""

    text: str
    weight: float | None
    hard: bool
    span: SourceSpan | None
    has_exist: bool = False
    conjunction: bool = False
    per_constant: bool = False


@dataclass(frozen=True)
class CompiledModel:
    """Everything the grounder needs about the first-order model.

    ``computed`` holds, for predicates whose truth table is computed rather than
    read (built-in functions such as ``succ``), the array of true tuples
    (shape ``(k, arity)``, constant indices per argument type); every other
    tuple of such a predicate is false.
    """

    types: dict[str, TypeDomain]
    predicates: tuple[Predicate, ...]
    clauses: tuple[Clause, ...]
    formulas: tuple[FormulaInfo, ...]
    mode: TypingLiteral["infer", "learn"] = "infer"
    computed: dict[str, np.ndarray] = field(default_factory=dict)

    def predicate_index(self, name: str) -> int:
        """Index of the predicate called ``name``; ``KeyError`` if absent."""
        cached = self.__dict__.get("_pred_cache")
        if cached is None:
            cached = {p.name: i for i, p in enumerate(self.predicates)}
            object.__setattr__(self, "_pred_cache", cached)
        return cached[name]


@dataclass(frozen=True)
class PredicateEvidence:
    """Evidence lines of one predicate, as constant-index tuples.

    Each array has shape ``(k, arity)`` and dtype int64 (``(k, 0)`` for a
    zero-argument predicate).  ``unknown`` holds the ``?`` lines.  When a line
    is repeated, only its last truth value is kept (Alchemy d.2).
    """

    true: np.ndarray
    false: np.ndarray
    unknown: np.ndarray

    @property
    def has_lines(self) -> bool:
        return bool(len(self.true) or len(self.false) or len(self.unknown))


@dataclass(frozen=True)
class Evidence:
    """Evidence for every predicate that has at least one evidence line.

    ``by_predicate`` maps predicate names to :class:`PredicateEvidence`.  A
    predicate absent from the mapping has no evidence line (so it is open world
    by Alchemy's default rule U6).
    """

    by_predicate: dict[str, PredicateEvidence]
