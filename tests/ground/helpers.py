"""Hand-built compiled models for the grounding tests (no parser needed)."""

from __future__ import annotations

import numpy as np

from hmlv.ground.model import (
    Clause,
    CompiledModel,
    Const,
    Evidence,
    FormulaInfo,
    Literal,
    Predicate,
    PredicateEvidence,
    TypeDomain,
    Var,
)

__all__ = ["lit", "clause", "model", "evidence", "Var", "Const"]


def lit(pred: str, positive: bool, args, types) -> Literal:
    return Literal(pred, positive, tuple(args), tuple(types))


def clause(literals, var_types, weight, hard=False, formula=0) -> Clause:
    return Clause(tuple(literals), tuple(var_types), float(weight), hard, (formula,))


def model(types: dict[str, list[str]], preds: list[tuple[str, tuple[str, ...]]], clauses,
          unique: dict[str, tuple[bool, ...]] | None = None, values=None) -> CompiledModel:
    unique = unique or {}
    values = values or {}
    doms = {t: TypeDomain(t, tuple(c), tuple(values.get(t, [None] * len(c))))
            for t, c in types.items()}
    predicates = tuple(Predicate(n, a, unique.get(n, (False,) * len(a))) for n, a in preds)
    formulas = tuple(FormulaInfo(f"f{i}", 1.0, False, None) for i in range(len(clauses)))
    return CompiledModel(doms, predicates, tuple(clauses), formulas)


def evidence(m: CompiledModel, true=(), false=(), unknown=()) -> Evidence:
    """Evidence from atoms given as (pred, (const names...))."""
    by: dict[str, dict[str, list]] = {}
    for kind, atoms in (("true", true), ("false", false), ("unknown", unknown)):
        for pred, args in atoms:
            p = m.predicates[m.predicate_index(pred)]
            idx = [m.types[t].index(a) for t, a in zip(p.arg_types, args, strict=True)]
            by.setdefault(pred, {"true": [], "false": [], "unknown": []})[kind].append(idx)
    out = {}
    for pred, kinds in by.items():
        arity = m.predicates[m.predicate_index(pred)].arity
        out[pred] = PredicateEvidence(
            *(np.array(kinds[k], dtype=np.int64).reshape(-1, arity)
              for k in ("true", "false", "unknown")))
    return Evidence(out)
