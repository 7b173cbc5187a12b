"""Alchemy's conversion of a formula to weighted clauses (language reference §5).

Steps, for each formula copy after ``+`` and ``*`` expansion:

1. remove ``=>`` (``A => B`` becomes ``B v !A``) and ``<=>``;
2. push negations inward (De Morgan, quantifier duality);
3. expand ``EXIST`` into the disjunction over all constant tuples; ``FORALL``
   only renames;
4. distribute ``v`` over ``^``; drop repeated literals inside a clause
   (tautologies are kept);
5. divide the weight (c.8): clauses of two or more literals stay; two or more
   unit conjuncts merge into one *flipped* clause of their negations; every
   clause gets w/n (the flipped one -w/n in ``infer`` mode).  Hard clauses get
   weight 10; a hard formula's unit conjuncts stay separate hard units (hmlv
   fixes quirk Q1);
6. canonical form (c.9): literals sorted by predicate id then sign (positive
   first) then arguments, variables renamed in order of first appearance.
"""

from __future__ import annotations

import itertools
import math

from hmlv.errors import FormulaSizeError, GroundingError, SourceSpan
from hmlv.ground.model import BUILTIN_PREDICATES, Const, Literal, Var

__all__ = [
    "HARD_WEIGHT",
    "MAX_CLAUSES",
    "to_nnf",
    "expand_quantifiers",
    "distribute",
    "substitute",
    "expand_stars",
    "split_weight",
    "canonical_clause",
    "formula_clauses",
    "cnf_size",
    "check_cnf_size",
]

#: stored weight of a hard clause (Alchemy HARD_WEIGHT, quirk U3)
HARD_WEIGHT = 10.0
#: refuse CNFs larger than this many clauses (per formula copy)
MAX_CLAUSES = 100_000
#: refuse formulas whose negation normal form would have more nodes than this
MAX_NNF_NODES = 4_000_000
_BUILTIN_ORDER = {name: i for i, name in enumerate(("=", ">", "<", ">=", "<=", "substr"))}


def to_nnf(t, negate: bool = False):
    """Remove ``=>``/``<=>`` and push negations down to the literals."""
    kind = t[0]
    if kind == "lit":
        return t if not negate else ("lit", t[1], not t[2], t[3], t[4], t[5])
    if kind == "not":
        return to_nnf(t[1], not negate)
    if kind in ("and", "or"):
        flip = {"and": "or", "or": "and"}
        out_kind = flip[kind] if negate else kind
        return (out_kind, [to_nnf(c, negate) for c in t[1]])
    if kind == "imp":
        return to_nnf(("or", [t[2], ("not", t[1])]), negate)
    if kind == "eqv":
        a, b = t[1], t[2]
        return to_nnf(("and", [("or", [a, ("not", b)]), ("or", [("not", a), b])]), negate)
    if kind in ("exist", "forall"):
        out_kind = kind if not negate else ("forall" if kind == "exist" else "exist")
        return (out_kind, t[1], to_nnf(t[2], negate))
    raise TypeError(kind)  # pragma: no cover


def cnf_size(t, var_types: dict[str, str], constants_of) -> tuple[int, int, int, int]:
    """Sizes of a formula's conversion, counted without converting it.

    Returns ``(clauses, negated_clauses, nodes, negated_nodes)``: how many
    clauses :func:`distribute` makes of ``t`` and of ``!t`` after
    :func:`to_nnf` and :func:`expand_quantifiers`, and how many nodes those
    negation normal forms (with ``EXIST`` expanded) have.  ``<=>`` doubles its
    operands, so a chain of them is exponential: this count is what refuses it
    before any work.  Counts are capped a little past the limits (they only need
    to say "too big").
    """
    cap = 4 * max(MAX_CLAUSES, MAX_NNF_NODES)
    kind = t[0]
    if kind == "lit":
        return 1, 1, 1, 1
    if kind == "not":
        pos, neg, nodes, neg_nodes = cnf_size(t[1], var_types, constants_of)
        return neg, pos, neg_nodes, nodes
    if kind in ("and", "or"):
        parts = [cnf_size(c, var_types, constants_of) for c in t[1]]
        pos_sum = min(cap, sum(p[0] for p in parts))
        neg_sum = min(cap, sum(p[1] for p in parts))
        pos_product = neg_product = 1
        for p in parts:
            pos_product = min(cap, pos_product * p[0])
            neg_product = min(cap, neg_product * p[1])
        nodes = min(cap, 1 + sum(p[2] for p in parts))
        neg_nodes = min(cap, 1 + sum(p[3] for p in parts))
        if kind == "and":  # !(A ^ B) is !A v !B
            return pos_sum, neg_product, nodes, neg_nodes
        return pos_product, neg_sum, nodes, neg_nodes
    if kind in ("imp", "eqv"):
        pa, na, sa, ma = cnf_size(t[1], var_types, constants_of)
        pb, nb, sb, mb = cnf_size(t[2], var_types, constants_of)
        if kind == "imp":  # B v !A, and its negation A ^ !B
            return (min(cap, pb * na), min(cap, nb + pa), min(cap, 1 + sb + ma),
                    min(cap, 1 + sa + mb))
        # (A v !B) ^ (!A v B), and its negation (!A ^ B) v (A ^ !B)
        both = min(cap, 3 + sa + sb + ma + mb)
        return min(cap, pa * nb + na * pb), min(cap, (na + pb) * (pa + nb)), both, both
    pos, neg, nodes, neg_nodes = cnf_size(t[2], var_types, constants_of)
    count = 1
    for name in t[1]:
        count = min(cap, count * max(1, len(constants_of(var_types[name]))))
    if kind == "exist":  # a disjunction of ``count`` copies; negated, a FORALL (renamed only)
        return (min(cap, pos ** min(count, 64)), neg, min(cap, count * nodes + 1),
                min(cap, neg_nodes + 1))
    return (pos, min(cap, neg ** min(count, 64)), min(cap, nodes + 1),
            min(cap, count * neg_nodes + 1))


def check_cnf_size(t, var_types: dict[str, str], constants_of,
                   span: SourceSpan | None) -> None:
    """Refuse a formula whose conversion to clauses would be too large (before converting).

    Raises
    ------
    FormulaSizeError
        The CNF would have more than :data:`MAX_CLAUSES` clauses, or its
        negation normal form more than :data:`MAX_NNF_NODES` nodes.
    """
    clauses, _, nodes, _ = cnf_size(t, var_types, constants_of)
    if clauses > MAX_CLAUSES:
        cap = 4 * max(MAX_CLAUSES, MAX_NNF_NODES)
        shown = f"{clauses}" if clauses < cap else f"more than {cap}"
        raise FormulaSizeError(
            f"the CNF of this formula would have {shown} clauses "
            f"(at most {MAX_CLAUSES} are allowed); split the formula or avoid chains of '<=>'",
            span)
    if nodes > MAX_NNF_NODES:
        raise FormulaSizeError(
            f"this formula expands to more than {MAX_NNF_NODES} nodes (at most that many "
            "are allowed); split the formula or avoid chains of '<=>'", span)


def has_exist(t) -> bool:
    """Whether an NNF tree contains an existential quantifier."""
    kind = t[0]
    if kind == "exist":
        return True
    if kind in ("and", "or"):
        return any(has_exist(c) for c in t[1])
    if kind == "forall":
        return has_exist(t[2])
    return False


def substitute(t, mapping: dict[str, str]):
    """Replace variables by constants (``mapping``: variable name -> constant name)."""
    kind = t[0]
    if kind == "lit":
        args = tuple(("c", mapping[a[1]]) if a[0] == "v" and a[1] in mapping else a for a in t[3])
        return ("lit", t[1], t[2], args, t[4], t[5])
    if kind == "not":
        return ("not", substitute(t[1], mapping))
    if kind in ("and", "or"):
        return (kind, [substitute(c, mapping) for c in t[1]])
    if kind in ("imp", "eqv"):
        return (kind, substitute(t[1], mapping), substitute(t[2], mapping))
    return (kind, t[1], substitute(t[2], mapping))


def expand_stars(t, negated: tuple[bool, ...]):
    """One ``*`` combination: starred atom k gets a ``!`` when ``negated[k]``."""
    kind = t[0]
    if kind == "lit":
        if t[5] >= 0 and negated[t[5]]:
            return ("not", ("lit", t[1], t[2], t[3], t[4], -1))
        return ("lit", t[1], t[2], t[3], t[4], -1) if t[5] >= 0 else t
    if kind == "not":
        return ("not", expand_stars(t[1], negated))
    if kind in ("and", "or"):
        return (kind, [expand_stars(c, negated) for c in t[1]])
    if kind in ("imp", "eqv"):
        return (kind, expand_stars(t[1], negated), expand_stars(t[2], negated))
    return (kind, t[1], expand_stars(t[2], negated))


def expand_quantifiers(t, var_types: dict[str, str], constants_of, span: SourceSpan | None):
    """Expand every ``EXIST`` of an NNF tree over the current domains; drop ``FORALL``."""
    kind = t[0]
    if kind == "lit":
        return t
    if kind in ("and", "or"):
        return (kind, [expand_quantifiers(c, var_types, constants_of, span) for c in t[1]])
    body = expand_quantifiers(t[2], var_types, constants_of, span)
    if kind == "forall":
        return body
    names = t[1]
    domains = [constants_of(var_types[n]) for n in names]
    count = math.prod(len(d) for d in domains)
    if count == 0:
        empty = next(var_types[n] for n, d in zip(names, domains, strict=False) if not d)
        raise GroundingError(
            f"type '{empty}' has no constant; a type must have at least one constant", span
        )
    if count > MAX_CLAUSES:
        raise FormulaSizeError(f"existential expansion of {count} disjuncts is too large", span)
    return (
        "or",
        [
            substitute(body, dict(zip(names, combo, strict=False)))
            for combo in itertools.product(*domains)
        ],
    )


def distribute(t, span: SourceSpan | None = None) -> list[list[tuple]]:
    """CNF of an expanded NNF tree, as a list of clauses (lists of literal tuples)."""
    kind = t[0]
    if kind == "lit":
        return [[t]]
    parts = [distribute(c, span) for c in t[1]]
    if kind == "and":
        return [clause for part in parts for clause in part]
    size = math.prod(len(p) for p in parts)
    if size > MAX_CLAUSES:
        raise GroundingError(f"the CNF of this formula would have {size} clauses", span)
    out = []
    for combo in itertools.product(*parts):
        out.append([lit for clause in combo for lit in clause])
    return out


def _dedupe(clause: list[tuple]) -> list[tuple]:
    seen = set()
    out = []
    for lit in clause:
        key = lit[1:5]
        if key not in seen:
            seen.add(key)
            out.append(lit)
    return out


def split_weight(
    cnf: list[list[tuple]], weight: float, hard: bool, mode: str
) -> list[tuple[list[tuple], float, bool]]:
    """Alchemy's weight division (c.8): ``(literals, weight, flipped)`` per clause."""
    cnf = [_dedupe(c) for c in cnf]
    if hard:
        return [(c, HARD_WEIGHT, False) for c in cnf]
    multi = [c for c in cnf if len(c) > 1]
    units = [c[0] for c in cnf if len(c) == 1]
    clauses: list[tuple[list[tuple], bool]] = [(c, False) for c in multi]
    if len(units) >= 2:
        negated = [("lit", u[1], not u[2], u[3], u[4], -1) for u in units]
        clauses.append((_dedupe(negated), True))
    elif units:
        clauses.append(([units[0]], False))
    n = len(clauses)
    out = []
    for lits, flipped in clauses:
        w = weight / n
        if flipped and mode == "infer":
            w = -w
        out.append((lits, w, flipped))
    return out


def _arg_key(arg, type_name: str, names: dict[str, int], const_key):
    if arg[0] == "v":
        index = names.get(arg[1])
        return (0, index if index is not None else len(names))
    return (1, const_key(type_name, arg[1]))


def _rename(lits, names: dict[str, int], const_key) -> tuple:
    key = []
    for lit in lits:
        args = []
        for arg, type_name in zip(lit[3], lit[4], strict=False):
            if arg[0] == "v":
                if arg[1] not in names:
                    names[arg[1]] = len(names)
                args.append((0, names[arg[1]]))
            else:
                args.append((1, const_key(type_name, arg[1])))
        key.append(tuple(args))
    return tuple(key)


def _by_name(_type_name: str, name: str) -> str:
    return name


#: tied groups up to this size are ordered greedily (quadratic), larger ones by one sort
_GREEDY_MAX = 64


def canonical_clause(
    lits: list[tuple], pred_id, const_key=_by_name
) -> tuple[list[tuple], dict[str, int]]:
    """Order literals canonically and number the variables (c.9).

    Literals are sorted by predicate id, then sign (positive first); ties are
    broken by the argument tuples under the variable numbering they induce
    (constants by ``const_key(type, name)``, e.g. their index in the type),
    searching all orders of a tied group when there are few, greedily otherwise.
    Returns the ordered literals and the variable numbering.
    """
    ordered = sorted(lits, key=lambda lit: (pred_id(lit[1]), not lit[2]))
    groups = [list(g) for _, g in itertools.groupby(ordered, key=lambda l: (pred_id(l[1]), l[2]))]
    combos = 1
    for group in groups:  # stop counting once past the exhaustive search's 120 orders
        if combos <= 120:
            combos *= math.factorial(min(len(group), 6))
    if combos <= 120:
        best = None
        for perm in itertools.product(*(itertools.permutations(g) for g in groups)):
            candidate = [lit for group in perm for lit in group]
            key = _rename(candidate, {}, const_key)
            if best is None or key < best[0]:
                best = (key, candidate)
        ordered = best[1]
    else:
        names: dict[str, int] = {}
        result = []
        for group in groups:
            if len(group) > _GREEDY_MAX:  # one sort under the numbering so far (n log n)
                group = sorted(group, key=lambda lit: tuple(
                    _arg_key(a, t, names, const_key) for a, t in zip(lit[3], lit[4], strict=False)
                ))
                _rename(group, names, const_key)
                result.extend(group)
                continue
            remaining = list(group)
            while remaining:
                pick = min(
                    remaining,
                    key=lambda lit: tuple(
                        _arg_key(a, t, names, const_key)
                        for a, t in zip(lit[3], lit[4], strict=False)
                    ),
                )
                remaining.remove(pick)
                _rename([pick], names, const_key)
                result.append(pick)
        ordered = result
    names = {}
    _rename(ordered, names, const_key)
    return ordered, names


def formula_clauses(
    tree,
    var_types: dict[str, str],
    weight: float,
    hard: bool,
    mode: str,
    *,
    constants_of,
    const_index,
    pred_id,
    span: SourceSpan | None = None,
) -> list[tuple[tuple[Literal, ...], tuple[str, ...], float, bool]]:
    """Clauses of one (expanded) formula: ``(literals, var_types, weight, flipped)``.

    ``constants_of(type)`` lists a type's constants (for ``EXIST``);
    ``const_index(type, name)`` gives a constant's index in its type;
    ``pred_id(name)`` orders predicates (declaration order, built-ins last).
    """
    check_cnf_size(tree, var_types, constants_of, span)
    nnf = to_nnf(tree)
    expanded = expand_quantifiers(nnf, var_types, constants_of, span)
    cnf = distribute(expanded, span)
    out = []
    for lits, w, flipped in split_weight(cnf, weight, hard, mode):
        ordered, names = canonical_clause(lits, pred_id, const_index)
        types = [""] * len(names)
        for name, index in names.items():
            types[index] = var_types[name]
        literals = []
        for lit in ordered:
            args = []
            for arg, type_name in zip(lit[3], lit[4], strict=False):
                if arg[0] == "v":
                    args.append(Var(names[arg[1]]))
                else:
                    args.append(Const(const_index(type_name, arg[1])))
            literals.append(Literal(lit[1], lit[2], tuple(args), tuple(lit[4])))
        out.append((tuple(literals), tuple(types), w, flipped))
    return out


def builtin_rank(name: str) -> int:
    """Order of a built-in predicate after all user predicates."""
    return _BUILTIN_ORDER[name] if name in BUILTIN_PREDICATES else len(_BUILTIN_ORDER)
