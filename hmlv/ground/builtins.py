"""Vectorised truth of the built-in literals ``=``, ``>``, ``<``, ``>=``, ``<=``, ``substr``.

Numeric comparisons read ``TypeDomain.values`` (a constant without an integer
value compares false).  ``>=`` and ``<=`` mean what they say (Alchemy's Q5
evaluates them strictly); ``substr(a, b)`` is a real substring test on the
names with their quotes stripped (Alchemy's Q6 tests quoted names for
equality).
"""

from __future__ import annotations

import numpy as np

from hmlv.errors import GroundingError
from hmlv.ground.model import CompiledModel, Const, Literal, Var

__all__ = ["builtin_truth"]


def _numeric(model: CompiledModel, type_name: str) -> np.ndarray:
    domain = model.types[type_name]
    cached = domain.__dict__.get("_numeric_cache")
    if cached is None:
        vals = []
        for c, v in zip(domain.constants, domain.values, strict=True):
            if v is None:
                try:
                    v = int(c)
                except ValueError:
                    v = np.nan
            vals.append(v)
        cached = np.array(vals, dtype=np.float64)
        object.__setattr__(domain, "_numeric_cache", cached)
    return cached


def _stripped(name: str) -> str:
    if len(name) >= 2 and name[0] == '"' and name[-1] == '"':
        return name[1:-1]
    return name


def _substr_table(model: CompiledModel, ta: str, tb: str) -> np.ndarray:
    a = [_stripped(c) for c in model.types[ta].constants]
    b = [_stripped(c) for c in model.types[tb].constants]
    return np.array([[x in y for y in b] for x in a], dtype=bool).reshape(len(a), len(b))


def _column(arg, bound: dict[int, np.ndarray], n: int) -> np.ndarray:
    if isinstance(arg, Var):
        return bound[arg.index]
    if isinstance(arg, Const):
        return np.full(n, arg.index, dtype=np.int64)
    raise GroundingError(f"unexpected term {arg!r} in a built-in literal")


def builtin_truth(model: CompiledModel, literal: Literal, bound: dict[int, np.ndarray],
                  n: int) -> np.ndarray:
    """Truth (bool array of length ``n``) of the built-in *atom* (sign ignored)."""
    if len(literal.args) != 2:
        raise GroundingError(f"built-in '{literal.predicate}' takes two arguments")
    a = _column(literal.args[0], bound, n)
    b = _column(literal.args[1], bound, n)
    ta, tb = literal.arg_types
    name = literal.predicate
    if name == "=":
        if ta == tb:
            return a == b
        na = np.array(model.types[ta].constants, dtype=object)[a]
        nb = np.array(model.types[tb].constants, dtype=object)[b]
        return na == nb
    if name == "substr":
        return _substr_table(model, ta, tb)[a, b]
    va = _numeric(model, ta)[a]
    vb = _numeric(model, tb)[b]
    with np.errstate(invalid="ignore"):
        if name == ">":
            return va > vb
        if name == "<":
            return va < vb
        if name == ">=":
            return va >= vb
        if name == "<=":
            return va <= vb
    raise GroundingError(f"unknown built-in predicate '{name}'")
