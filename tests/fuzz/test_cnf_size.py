"""The CNF size counted before conversion is the size the conversion produces."""

from __future__ import annotations

from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hmlv.ground.cnf import cnf_size, distribute, expand_quantifiers, to_nnf

DOMAINS = {"t": ("A", "B", "C"), "u": ("D", "E")}
VAR_TYPES = {"x": "t", "y": "u", "z": "t"}


def _lit(draw_pred, var):
    return ("lit", draw_pred, True, (("v", var),), (VAR_TYPES[var],), -1)


literals = st.builds(_lit, st.sampled_from(["P", "Q", "R"]), st.sampled_from(["x", "y", "z"]))


def _extend(children):
    return st.one_of(
        st.tuples(st.just("not"), children),
        st.tuples(st.sampled_from(["and", "or"]), st.lists(children, min_size=2, max_size=3)),
        st.tuples(st.sampled_from(["imp", "eqv"]), children, children),
        st.tuples(st.sampled_from(["exist", "forall"]),
                  st.sampled_from([("x",), ("y",), ("x", "y")]), children),
    )


formulas = st.recursive(literals, _extend, max_leaves=7)


def _nodes(t) -> int:
    if t[0] == "lit":
        return 1
    return 1 + sum(_nodes(c) for c in t[1])


def _rebinds(t, bound=frozenset()) -> bool:
    """True when a quantifier binds a variable an enclosing one already binds: the count
    then treats the inner binding as a fresh expansion, an over-estimate (safe for a limit)."""
    if t[0] == "lit":
        return False
    if t[0] in ("exist", "forall"):
        if bound & set(t[1]):
            return True
        return _rebinds(t[2], bound | set(t[1]))
    children = t[1] if t[0] in ("and", "or") else t[1:]
    return any(_rebinds(c, bound) for c in children)


def _converted(t):
    expanded = expand_quantifiers(to_nnf(t), VAR_TYPES, DOMAINS.__getitem__, None)
    return distribute(expanded), _nodes(expanded)


@settings(max_examples=200, deadline=None)
@given(formulas)
def test_counted_size_is_the_converted_size(formula):
    clauses, negated, nodes, negated_nodes = cnf_size(formula, VAR_TYPES, DOMAINS.__getitem__)
    assume(max(clauses, negated) <= 5000)  # small enough to convert quickly
    assume(not _rebinds(formula))
    made, made_nodes = _converted(formula)
    made_negated, made_negated_nodes = _converted(("not", formula))
    assert clauses == len(made)
    assert negated == len(made_negated)
    # quantifier nodes are counted, FORALL is dropped by the expansion: an upper bound
    assert made_nodes <= nodes <= 2 * made_nodes + 1
    assert made_negated_nodes <= negated_nodes <= 2 * made_negated_nodes + 1
