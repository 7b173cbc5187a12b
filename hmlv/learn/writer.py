"""Write a learned model as ``learnwts`` writes it.

Layout: ``//predicate declarations`` then one declaration per line (hmlv uses
declaration order, not Alchemy's hash order, Q12), a blank line, function
declarations if any, then per formula ``// <weight>  <formula>`` followed by
its clause lines ``<weight>  <clause>`` and a blank line.  Hard formulas print
``// <formula>`` and their clauses ending in ``.`` without weights;
existential formulas print one unpadded line ``<weight>  <formula>``.
Formulas without existentials come first, in input order, then existential
ones.  Numbers use 6 significant digits, left-justified in 6 columns, then
two blanks.  The file is written to a temporary file and renamed.
"""

from __future__ import annotations

import os

import numpy as np

from hmlv._io import write_text
from hmlv.ground.model import BUILTIN_PREDICATES, Clause, CompiledModel, Const, Literal, Var
from hmlv.learn.result import LearnResult

__all__ = ["format_weight", "render_learned_mln", "write_learned_mln", "clause_text"]


def format_weight(value: float) -> str:
    """Alchemy's ``cout`` rendering: 6 significant digits (``%g``)."""
    text = f"{value:.6g}"
    return "0" if text in ("-0", "0") else text


def _padded(value: float) -> str:
    return f"{format_weight(value):<6}  "


def _term(model: CompiledModel, arg: Var | Const, type_name: str) -> str:
    if isinstance(arg, Var):
        return f"a{arg.index + 1}"
    return model.types[type_name].constants[arg.index]


def _literal_text(model: CompiledModel, lit: Literal) -> str:
    args = [_term(model, a, t) for a, t in zip(lit.args, lit.arg_types, strict=True)]
    if lit.predicate in BUILTIN_PREDICATES and lit.predicate != "substr":
        # hmlv evaluates >= and <= correctly, so it prints them as such (Q5)
        core = f"{args[0]} {lit.predicate} {args[1]}"
        return core if lit.positive else f"!({core})"
    core = f"{lit.predicate}({','.join(args)})" if args else lit.predicate
    return core if lit.positive else f"!{core}"


def clause_text(model: CompiledModel, clause: Clause) -> str:
    """``lit v lit v ...`` with variables ``a1, a2, ...`` and built-in literals last."""
    ordinary = [lit for lit in clause.literals if lit.predicate not in BUILTIN_PREDICATES]
    builtin = [lit for lit in clause.literals if lit.predicate in BUILTIN_PREDICATES]
    return " v ".join(_literal_text(model, lit) for lit in ordinary + builtin)


def _declaration(model: CompiledModel, index: int) -> str:
    pred = model.predicates[index]
    if not pred.arg_types:
        return pred.name
    types = [t + ("!" if u else "") for t, u in zip(pred.arg_types, pred.unique, strict=True)]
    return f"{pred.name}({','.join(types)})"


def render_learned_mln(model: CompiledModel, clause_weights: np.ndarray) -> str:
    """The text of the learned ``.mln`` for ``model`` with one weight per model clause."""
    lines = ["//predicate declarations"]
    functions = []
    for p, pred in enumerate(model.predicates):
        if pred.function is not None:
            ret, *args = pred.arg_types
            functions.append(f"{ret} {pred.function}({','.join(args)})")
            continue
        lines.append(_declaration(model, p))
    lines.append("")
    if functions:
        lines.append("//function declarations")
        lines.extend(functions)
        lines.append("")
    by_formula: dict[int, list[int]] = {}
    for c, clause in enumerate(model.clauses):
        for f in dict.fromkeys(clause.formulas):
            by_formula.setdefault(f, []).append(c)
    order = [f for f, info in enumerate(model.formulas) if not info.has_exist]
    order += [f for f, info in enumerate(model.formulas) if info.has_exist]
    for f in order:
        info = model.formulas[f]
        clauses = by_formula.get(f, [])
        text = info.text
        if info.hard:
            lines.append(f"// {text if text.rstrip().endswith('.') else text + '.'}")
            lines.extend(f"{clause_text(model, model.clauses[c])}." for c in clauses)
            lines.append("")
            continue
        weight = sum(clause_weights[c] / max(1, len(set(model.clauses[c].formulas)))
                     for c in clauses)
        if info.conjunction:
            weight = -weight
        if info.has_exist:
            lines.append(f"{format_weight(weight)}  {text}")
            lines.append("")
            continue
        lines.append(f"// {_padded(weight)}{text}")
        lines.extend(f"{_padded(clause_weights[c])}{clause_text(model, model.clauses[c])}"
                     for c in clauses)
        lines.append("")
    return "\n".join(lines) + "\n"


def write_learned_mln(path: str | os.PathLike, model: CompiledModel | LearnResult,
                      result: LearnResult | None = None) -> None:
    """Write the learned model to ``path`` (temporary file, then rename).

    Parameters
    ----------
    path : path-like
    model : CompiledModel or LearnResult
        The model the result was learned on (the first domain's when several);
        a :class:`LearnResult` alone is accepted too.
    result : LearnResult, optional
    """
    if isinstance(model, LearnResult):
        result, model = model, model.models[0]
    if result is None:
        raise TypeError("write_learned_mln needs a LearnResult")
    text = render_learned_mln(model, np.asarray(result.clause_weights[0]))
    write_text(path, text, what="the output file")
