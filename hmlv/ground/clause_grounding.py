"""Ground one first-order clause against the evidence, by joins (never the blind cross product).

A grounding can only leave a clause unsatisfied where each negative literal on
a closed-world predicate is *true* (or unknown) in the evidence.  So the
groundings are built by joining the possible-tuple tables of those literals
(smallest first, preferring tables that share variables), then expanding the
remaining variables over their domains; after every step the literals whose
variables are all bound are evaluated and the groundings they satisfy are
dropped.  What survives is returned as a matrix of literal codes
(``2*global_atom + negated``), ``-1`` where the literal is false under the
evidence.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hmlv.ground.builtins import builtin_truth
from hmlv.ground.joins import Bindings, expand, join, select
from hmlv.ground.memory import MemoryGuard
from hmlv.ground.model import BUILTIN_PREDICATES, Clause, CompiledModel, Const, Literal, Var
from hmlv.ground.worlds import BLOCKED, FALSE, TRUE, UNKNOWN, World

__all__ = ["ClauseGroundings", "ground_clause", "is_ground_unit", "ground_unit_code"]


@dataclass
class ClauseGroundings:
    """The unsettled groundings of one clause.

    ``codes`` is int64 ``(n, m)`` (one column per non-built-in literal, in the
    clause's literal order; ``-1`` for a literal made false by the evidence).
    ``violated`` counts groundings that the evidence makes false outright.
    ``candidates`` counts the groundings looked at (after joins and expansions).
    """

    codes: np.ndarray
    violated: int
    candidates: int


def _vars_of(literal: Literal) -> set[int]:
    return {a.index for a in literal.args if isinstance(a, Var)}


def _local_ids(literal: Literal, shape: tuple[int, ...], bound: Bindings, n: int) -> np.ndarray:
    """Local (row-major) atom ids of ``literal`` on the bound rows.

    The same ids as ``np.ravel_multi_index`` (the arguments are in range), by
    Horner's rule on one int64 array with the constants folded into a scalar.
    """
    if not shape:
        return np.zeros(n, dtype=np.int64)
    if math.prod(shape) >= 2 ** 62:
        cols = [bound[arg.index] if isinstance(arg, Var) else np.full(n, arg.index, dtype=np.int64)
                for arg in literal.args]
        return np.ravel_multi_index(tuple(cols), shape).astype(np.int64, copy=False)
    ids = None
    const = 0
    for arg, size in zip(literal.args, shape, strict=True):
        const *= size
        if ids is not None:
            ids *= size
        if not isinstance(arg, Var):
            const += arg.index
        elif ids is None:
            ids = bound[arg.index].astype(np.int64, copy=True)
        else:
            ids += bound[arg.index]
    if ids is None:
        return np.full(n, const, dtype=np.int64)
    if const:
        ids += const
    return ids


def _satisfied(model: CompiledModel, world: World, literal: Literal, bound: Bindings,
               n: int) -> np.ndarray:
    """Rows where the evidence (or the built-in) makes this literal true."""
    if literal.predicate in BUILTIN_PREDICATES:
        truth = builtin_truth(model, literal, bound, n)
        return truth if literal.positive else ~truth
    pt = world.truth(literal)
    codes = pt.values(_local_ids(literal, pt.shape, bound, n))
    if literal.positive:
        return codes == TRUE
    return (codes == FALSE) | (codes == BLOCKED)


def _possible_ids(pt) -> np.ndarray:
    """``pt.possible_tuples()``: sorted local ids of the true and unknown atoms.

    For sparse truth the two id lists are each sorted and distinct already, so
    one sort of both replaces ``np.union1d``'s hashing (seconds at millions of
    evidence atoms).
    """
    if pt.dense is not None:
        return pt.possible_tuples()
    if not len(pt.unknown_ids):
        return np.asarray(pt.true_ids, dtype=np.int64)
    if not len(pt.true_ids):
        return np.asarray(pt.unknown_ids, dtype=np.int64)
    ids = np.concatenate([pt.true_ids, pt.unknown_ids]).astype(np.int64, copy=False)
    ids.sort()
    keep = np.ones(len(ids), dtype=bool)
    keep[1:] = ids[1:] != ids[:-1]
    return ids[keep]


def _driver_table(world: World, literal: Literal) -> Bindings | None:
    """Possible tuples of a negative closed-world literal, keyed by variable.

    Returns ``None`` when the table constrains nothing (no variables);
    an empty table means the clause has no unsettled grounding.
    """
    pt = world.truth(literal)
    local = _possible_ids(pt)
    if not pt.shape:
        cols: list[np.ndarray] = []
    else:
        cols = list(np.unravel_index(local, pt.shape))
    keep = np.ones(len(local), dtype=bool)
    first: dict[int, int] = {}
    for pos, arg in enumerate(literal.args):
        if isinstance(arg, Const):
            keep &= cols[pos] == arg.index
        elif arg.index in first:
            keep &= cols[pos] == cols[first[arg.index]]
        else:
            first[arg.index] = pos
    if not first:
        return {} if not keep.any() else None
    return {v: np.ascontiguousarray(cols[pos][keep]).astype(np.int64, copy=False)
            for v, pos in first.items()}


def is_ground_unit(clause: Clause) -> bool:
    """Whether ``clause`` is one predicate literal on constants (a soft-evidence unit)."""
    return (not clause.var_types and len(clause.literals) == 1
            and clause.literals[0].predicate not in BUILTIN_PREDICATES)


def ground_unit_code(model: CompiledModel, world: World, clause: Clause) -> int | None:
    """:func:`ground_clause` of a clause for which :func:`is_ground_unit` holds, without arrays.

    ``None``: the evidence satisfies it (no candidate); ``-1``: the evidence
    makes it false (one violated candidate); otherwise the literal code of its
    one unsettled grounding.
    """
    lit = clause.literals[0]
    pt = world.truth(lit)
    local = 0
    for arg, size in zip(lit.args, pt.shape, strict=True):
        local = local * size + arg.index
    state = int(pt.values(np.array([local], dtype=np.int64))[0])
    satisfied = state == TRUE if lit.positive else state in (FALSE, BLOCKED)
    if satisfied:
        return None
    if state != UNKNOWN:
        return -1
    p = _pred_index(model, lit.predicate)
    return 2 * (local + int(world.atoms.offsets[p])) + (0 if lit.positive else 1)


def ground_clause(model: CompiledModel, world: World, clause: Clause, guard: MemoryGuard,
                  formula_text: str, formula_span) -> ClauseGroundings:
    """Ground ``clause``: see the module docstring."""
    literals = clause.literals
    sizes = {i: model.types[t].size for i, t in enumerate(clause.var_types)}
    all_vars = set(range(len(clause.var_types)))
    n_cols = len(all_vars) + len(literals)

    drivers: list[tuple[int, Bindings]] = []
    for j, lit in enumerate(literals):
        if lit.predicate in BUILTIN_PREDICATES or lit.positive:
            continue
        if not world.truth(lit).closed:
            continue
        table = _driver_table(world, lit)
        if table is None:
            continue
        if not table:
            return ClauseGroundings(np.zeros((0, 0), np.int64), 0, 0)
        drivers.append((j, table))

    bound: Bindings = {}
    n = 1
    applied: set[int] = set()
    lit_vars = [_vars_of(lit) for lit in literals]

    def check_for(after_vars: set[int]):
        rest = [sizes[v] for v in all_vars - after_vars]

        def check(total: int) -> None:
            guard.check(total, n_cols, formula=formula_text, span=formula_span,
                        estimate=float(total) * float(np.prod(rest)) if rest else None,
                        literals=len(literals))
            guard.step(total, n_cols)
        return check

    def apply_filters():
        nonlocal bound, n
        for j, lit in enumerate(literals):
            if j in applied or not lit_vars[j] <= bound.keys():
                continue
            applied.add(j)
            if n == 0:
                continue
            sat = _satisfied(model, world, lit, bound, n)
            if sat.any():
                keep = ~sat
                bound = select(bound, keep)
                n = int(keep.sum())

    apply_filters()
    remaining_drivers = sorted(drivers, key=lambda d: len(next(iter(d[1].values()))))
    while remaining_drivers and n > 0:
        pick = 0
        if bound:
            for k, (_, table) in enumerate(remaining_drivers):
                if table.keys() & bound.keys():
                    pick = k
                    break
        _, table = remaining_drivers.pop(pick)
        after = set(bound) | set(table)
        bound, n = join(bound, n, table, sizes, check_for(after))
        apply_filters()
    for v in sorted(all_vars - bound.keys()):
        if n == 0:
            break
        if v in bound:
            continue
        alias = _equality_alias(literals, applied, v, bound, clause)
        if alias is not None:
            bound[v] = bound[alias].copy()
        else:
            bound, n = expand(bound, n, v, sizes[v], check_for(set(bound) | {v}))
        apply_filters()
    candidates = n
    pred_cols = [j for j, lit in enumerate(literals) if lit.predicate not in BUILTIN_PREDICATES]
    if n == 0 or not pred_cols:
        # a clause of built-ins only is either satisfied or settled false
        return ClauseGroundings(np.zeros((0, len(pred_cols)), np.int64), n if not pred_cols else 0,
                                candidates)
    if len(all_vars) > 1:
        order = _lexicographic_order(bound, sorted(all_vars), sizes)
        if order is not None:
            bound = select(bound, order)
    codes = np.full((n, len(pred_cols)), -1, dtype=np.int64)
    has_unknown = np.zeros(n, dtype=bool)
    for c, j in enumerate(pred_cols):
        lit = literals[j]
        pt = world.truth(lit)
        local = _local_ids(lit, pt.shape, bound, n)
        unknown = pt.values(local) == UNKNOWN
        if not unknown.any():
            continue
        p = _pred_index(model, lit.predicate)
        # literal code 2 * global id + negated, only where the atom is unknown
        code = local * 2
        code += 2 * int(world.atoms.offsets[p]) + (0 if lit.positive else 1)
        codes[:, c] = np.where(unknown, code, -1)
        has_unknown |= unknown
    violated = int(n - np.count_nonzero(has_unknown))
    if violated == 0:
        return ClauseGroundings(codes, 0, candidates)
    return ClauseGroundings(codes[has_unknown], violated, candidates)


def _lexicographic_order(bound, variables: list[int], sizes: dict[int, int]
                         ) -> np.ndarray | None:
    """The stable order sorting the rows by ``variables`` (first one first);
    ``None`` when they are sorted already (as expansions leave them)."""
    total = 1.0
    for v in variables:
        total *= max(sizes[v], 1)
    if total >= 2.0 ** 62:
        return np.lexsort([bound[v] for v in reversed(variables)])
    key = bound[variables[0]].astype(np.int64, copy=True)
    for v in variables[1:]:
        key *= sizes[v]
        key += bound[v]
    if len(key) < 2 or bool((key[1:] >= key[:-1]).all()):
        return None
    return np.argsort(key, kind="stable")


def _pred_index(model: CompiledModel, name: str) -> int:
    return model.predicate_index(name)


def _equality_alias(literals, applied, v, bound, clause) -> int | None:
    """A bound variable that ``v`` must equal for the clause to stay unsatisfied.

    A negative equality literal ``!(v = u)`` is satisfied wherever ``v != u``,
    so only the groundings with ``v = u`` matter.
    """
    for j, lit in enumerate(literals):
        if j in applied or lit.predicate != "=" or lit.positive:
            continue
        a, b = lit.args
        if not (isinstance(a, Var) and isinstance(b, Var)):
            continue
        if clause.var_types[a.index] != clause.var_types[b.index]:
            continue
        if a.index == v and b.index in bound:
            return b.index
        if b.index == v and a.index in bound:
            return a.index
    return None
