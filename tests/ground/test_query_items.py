"""Query items: Alchemy's -q syntax and the order of the query atoms (spec e.3)."""

from __future__ import annotations

import pytest
from helpers import clause, lit, model

from hmlv.errors import InputError, SemanticError
from hmlv.ground.grounder import ground
from hmlv.ground.model import Var
from hmlv.infer.queries import parse_queries

P = ["Anna", "Bob", "Chris"]


def friends_model():
    t = ("person",)
    return model({"person": P}, [("Friends", t * 2), ("Smokes", t)],
                 [clause([lit("Friends", True, [Var(0), Var(1)], t * 2)], t * 2, 0.5),
                  clause([lit("Smokes", True, [Var(0)], t)], t, 0.5)])


def names(net):
    return [net.atom_name(a) for a in net.query_atoms]


def test_patterns_order_and_repeats():
    from helpers import evidence

    m = friends_model()
    ev = evidence(m)
    net = ground(m, ev, queries=parse_queries("Friends(x,Bob),Smokes(Chris),Friends(Anna,y)"))
    # item by item; inside an item last argument fastest; repeats dropped (first kept)
    assert names(net) == ["Friends(Anna,Bob)", "Friends(Bob,Bob)", "Friends(Chris,Bob)",
                          "Smokes(Chris)", "Friends(Anna,Anna)", "Friends(Anna,Chris)"]
    net = ground(m, ev, queries=parse_queries("Friends(x,x)"))
    assert names(net) == ["Friends(Anna,Anna)", "Friends(Bob,Bob)", "Friends(Chris,Chris)"]
    items = parse_queries("Smokes(Anna)^!Friends(Anna,Bob),Smokes")
    assert items[0].is_formula and not items[1].is_formula
    net = ground(m, ev, queries=items)
    assert len(net.query_formulas) == 1
    (a, pa), (b, pb) = net.query_formulas[0]
    assert (net.atom_name(a), pa, net.atom_name(b), pb) == ("Smokes(Anna)", True,
                                                            "Friends(Anna,Bob)", False)


def test_bad_items():
    with pytest.raises(InputError, match="negated query atom"):
        parse_queries("!Smokes")
    with pytest.raises(InputError) as info:
        parse_queries("Smokes,Friends(Anna,)")
    assert info.value.span.column == 8
    m = friends_model()
    from helpers import evidence

    with pytest.raises(SemanticError, match="ground atoms"):
        ground(m, evidence(m), queries=parse_queries("Smokes(x)^Smokes(Anna)"))
