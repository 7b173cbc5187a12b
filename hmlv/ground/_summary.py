"""Alchemy-style text of clauses, and the summary ``hmlv check`` prints."""

from __future__ import annotations

from hmlv.ground.model import BUILTIN_PREDICATES, Clause, CompiledModel, Evidence, Var

__all__ = ["format_clause", "format_weight", "summary"]


def format_weight(weight: float) -> str:
    """A weight as Alchemy's logs print it (6 significant digits)."""
    return f"{weight:.6g}"


def format_clause(model: CompiledModel, clause: Clause) -> str:
    """``!Smokes(a1) v Cancer(a1)``: variables ``a1, a2, ..``, equality infix."""
    parts = []
    for literal in clause.literals:
        args = []
        for arg, type_name in zip(literal.args, literal.arg_types, strict=False):
            if isinstance(arg, Var):
                args.append(f"a{arg.index + 1}")
            else:
                args.append(model.types[type_name].constants[arg.index])
        if literal.predicate in BUILTIN_PREDICATES and literal.predicate != "substr":
            text = f"{args[0]} {literal.predicate} {args[1]}"
            parts.append(text if literal.positive else f"!({text})")
        else:
            text = literal.predicate + (f"({','.join(args)})" if args else "")
            parts.append(text if literal.positive else "!" + text)
    return " v ".join(parts)


def summary(model: CompiledModel, warnings=(), evidence: Evidence | None = None) -> str:
    """Types with sizes, predicates, evidence counts, and each formula with its clauses."""
    lines = ["types:"]
    for domain in model.types.values():
        shown = ", ".join(domain.constants[:8]) + (", ..." if domain.size > 8 else "")
        lines.append(f"  {domain.name} ({domain.size}): {shown}")
    lines.append("predicates:")
    for predicate in model.predicates:
        args = ",".join(
            t + ("!" if u else "")
            for t, u in zip(predicate.arg_types, predicate.unique, strict=False)
        )
        lines.append(f"  {predicate.name}({args})" if args else f"  {predicate.name}")
    if evidence is not None:
        lines.append("evidence:" if evidence.by_predicate else "evidence: none")
        for name, ev in evidence.by_predicate.items():
            lines.append(
                f"  {name}: {len(ev.true)} true, {len(ev.false)} false, {len(ev.unknown)} unknown"
            )
    by_formula: dict[int, list[Clause]] = {}
    for clause in model.clauses:
        for index in clause.formulas:
            by_formula.setdefault(index, []).append(clause)
    lines.append(f"formulas ({len(model.formulas)}), clauses ({len(model.clauses)}):")
    for index, info in enumerate(model.formulas):
        weight = (
            "hard" if info.hard else ("-" if info.weight is None else format_weight(info.weight))
        )
        lines.append(f"  formula {index}: {weight}  {info.text}")
        for clause in by_formula.get(index, []):
            shared = ""
            others = [str(f) for f in clause.formulas if f != index]
            if others:
                shared = "  (one clause with formula " + ", ".join(others) + ")"
            mark = "." if clause.hard else ""
            lines.append(
                f"    {format_weight(clause.weight)}  {format_clause(model, clause)}{mark}{shared}"
            )
    lines.extend(f"warning: {w}" for w in warnings)
    return "\n".join(lines)
