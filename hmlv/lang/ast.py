"""The abstract syntax of Alchemy ``.mln`` and ``.db`` files.

Every node is a frozen dataclass.  Its ``span`` (where it was written) is
excluded from equality, so two parses of equivalent text compare equal.

Formulas keep Alchemy's structure: chains of ``v`` and ``^`` are flattened into
one n-ary :class:`Or` / :class:`And` node (``A v (B v C)`` is the same node as
``A v B v C``); ``=>`` and ``<=>`` stay binary.  Prefix built-ins
(``greaterThan(x, y)``) are kept as written in :class:`Atom`; the semantic layer
maps them to comparisons.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hmlv.errors import SourceSpan

__all__ = [
    "Variable",
    "Constant",
    "FunctionTerm",
    "Term",
    "Atom",
    "Comparison",
    "Not",
    "And",
    "Or",
    "Implies",
    "Equiv",
    "Quantified",
    "Indivisible",
    "Sentence",
    "Include",
    "TypeDecl",
    "PredicateDecl",
    "FunctionDecl",
    "Formula",
    "Statement",
]


def _span() -> SourceSpan | None:
    return field(default=None, compare=False, repr=False, kw_only=True)


# --- terms -------------------------------------------------------------------


@dataclass(frozen=True)
class Variable:
    """A variable (lower-case first letter, ``_`` or ``-``); ``plus`` for ``+x``."""

    name: str
    plus: bool = False
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Constant:
    """A constant: ``Anna``, ``"a string"`` (quotes kept) or an integer ``7``.

    ``is_int`` marks a number token; its name is the integer's decimal text
    (a non-integer number is cut to an integer, as Alchemy does).
    """

    name: str
    is_int: bool = False
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class FunctionTerm:
    """A function applied to terms: ``motherOf(x)``, ``succ(n)``."""

    name: str
    args: tuple[Term, ...]
    span: SourceSpan | None = _span()


Term = Variable | Constant | FunctionTerm


# --- sentences ---------------------------------------------------------------


@dataclass(frozen=True)
class Atom:
    """``P(t1, ..., tn)`` or a zero-argument ``P``; ``star`` for ``*P(..)``."""

    predicate: str
    args: tuple[Term, ...]
    star: bool = False
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Comparison:
    """Infix comparison ``t1 op t2`` with ``op`` in ``= != > < >= <=``."""

    op: str
    left: Term
    right: Term
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Not:
    """``!F``."""

    body: Sentence
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class And:
    """``F1 ^ F2 ^ ...`` (flattened, at least two items)."""

    items: tuple[Sentence, ...]
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Or:
    """``F1 v F2 v ...`` (flattened, at least two items)."""

    items: tuple[Sentence, ...]
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Implies:
    """``F1 => F2``."""

    left: Sentence
    right: Sentence
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Equiv:
    """``F1 <=> F2``."""

    left: Sentence
    right: Sentence
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Quantified:
    """``EXIST x,y F`` (``kind="EXIST"``) or ``FORALL x F`` (``kind="FORALL"``)."""

    kind: str
    variables: tuple[str, ...]
    body: Sentence
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Indivisible:
    """``[ F ]``: Alchemy's indivisible formula (treated like parentheses here)."""

    body: Sentence
    span: SourceSpan | None = _span()


Sentence = Atom | Comparison | Not | And | Or | Implies | Equiv | Quantified | Indivisible


# --- statements --------------------------------------------------------------


@dataclass(frozen=True)
class Include:
    """``#include "path"`` (resolved by the loader)."""

    path: str
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class TypeDecl:
    """``t = {A, B}`` or ``t = {1, ..., 9}`` (then ``constants`` holds the expansion)."""

    name: str
    constants: tuple[Constant, ...]
    range: tuple[int, int] | None = None
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class PredicateDecl:
    """``P(t1, t2!)``; a bare ``P`` declares a zero-argument predicate."""

    name: str
    arg_types: tuple[str, ...]
    unique: tuple[bool, ...]
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class FunctionDecl:
    """``rettype f(t1, ...)``."""

    return_type: str
    name: str
    arg_types: tuple[str, ...]
    span: SourceSpan | None = _span()


@dataclass(frozen=True)
class Formula:
    """A formula statement.

    ``weight`` is the written weight (``None`` when there is none), ``weight_text``
    its spelling; ``hard`` for a trailing period; ``static`` for ``w. F``.
    """

    sentence: Sentence
    weight: float | None = None
    hard: bool = False
    static: bool = False
    weight_text: str | None = field(default=None, compare=False, repr=False)
    span: SourceSpan | None = _span()


Statement = Include | TypeDecl | PredicateDecl | FunctionDecl | Formula
