"""Grounding to arrays: joins against a naive cross-product grounder, hand-computed clause sets,
world rules, blocks, built-ins, pruning and the memory guard."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from helpers import Const, Var, clause, evidence, lit, model

from hmlv.errors import ConfigError, MemoryLimitError, SemanticError, UnknownPredicateError
from hmlv.ground.grounder import ground
from hmlv.ground.query_items import QueryAtom, QueryItem

P = ["Anna", "Bob", "Chris"]


def q(*names):
    return [QueryItem((QueryAtom(n, None),)) for n in names]


def clause_set(net):
    """{frozenset of signed atom names: (weight, hard)} of a network."""
    out = {}
    for c in range(net.n_clauses):
        key = frozenset(("!" if l & 1 else "") + net.atom_name(net.var_atom[l >> 1])
                        for l in net.clause_lits(c).tolist())
        assert key not in out, "identical ground clauses must be merged"
        out[key] = (round(float(net.weight[c]), 9), bool(net.hard[c]))
    return out


def smokers_model():
    person = ["person"]
    return model(
        {"person": P},
        [("Friends", ("person", "person")), ("Smokes", ("person",)), ("Cancer", ("person",))],
        [clause([lit("Smokes", False, [Var(0)], person), lit("Cancer", True, [Var(0)], person)],
                person, 1.5),
         clause([lit("Friends", False, [Var(0), Var(1)], person * 2),
                 lit("Smokes", False, [Var(0)], person), lit("Smokes", True, [Var(1)], person)],
                person * 2, 0.55),
         clause([lit("Friends", False, [Var(0), Var(1)], person * 2),
                 lit("Smokes", True, [Var(0)], person), lit("Smokes", False, [Var(1)], person)],
                person * 2, 0.55)])


def test_smokers_hand_computed_clause_set():
    m = smokers_model()
    ev = evidence(m, true=[("Friends", ("Anna", "Bob")), ("Friends", ("Bob", "Anna")),
                           ("Smokes", ("Anna",))])
    net = ground(m, ev, queries=q("Smokes", "Cancer"))
    # Smokes(Anna) true: Smokes(Anna) => Cancer(Anna) leaves the unit Cancer(Anna);
    # both friendship clauses leave Smokes(Bob) (0.55 each, merged to 1.1)
    assert clause_set(net) == {
        frozenset({"Cancer(Anna)"}): (1.5, False),
        frozenset({"!Smokes(Bob)", "Cancer(Bob)"}): (1.5, False),
        frozenset({"!Smokes(Chris)", "Cancer(Chris)"}): (1.5, False),
        frozenset({"Smokes(Bob)"}): (1.1, False),
    }
    names = [net.atom_name(a) for a in net.query_atoms]
    assert names == ["Smokes(Bob)", "Smokes(Chris)", "Cancer(Anna)", "Cancer(Bob)",
                     "Cancer(Chris)"]
    # variable numbering: order of first appearance in the clause sequence
    assert [net.atom_name(a) for a in net.var_atom] == [
        "Cancer(Anna)", "Smokes(Bob)", "Cancer(Bob)", "Smokes(Chris)", "Cancer(Chris)"]
    assert net.is_query.all()


def test_negative_soft_unit_becomes_positive_with_negated_weight_and_merges():
    t = ["person"]
    m = model({"person": P}, [("Smokes", t), ("Cancer", t)],
              [clause([lit("Smokes", False, [Var(0)], t), lit("Cancer", False, [Var(0)], t)],
                      t, 2.0),
               clause([lit("Cancer", True, [Var(0)], t)], t, 0.5)])
    ev = evidence(m, true=[("Smokes", ("Anna",))], false=[("Smokes", ("Bob",))],
                  unknown=[("Smokes", ("Chris",))])
    net = ground(m, ev, queries=q("Cancer"), prune=False)
    # Anna: !Cancer(Anna) at 2 -> Cancer(Anna) at -2, merged with +0.5 -> -1.5
    assert clause_set(net) == {
        frozenset({"Cancer(Anna)"}): (-1.5, False),
        frozenset({"Cancer(Bob)"}): (0.5, False),
        frozenset({"Cancer(Chris)"}): (0.5, False),
        frozenset({"!Smokes(Chris)", "!Cancer(Chris)"}): (2.0, False),
    }
    assert [net.atom_name(a) for a in net.query_atoms] == ["Cancer(Anna)", "Cancer(Bob)",
                                                           "Cancer(Chris)"]


def test_tautologies_dropped_and_repeated_literals_merged():
    t = ["person"]
    # Friends(x,y) v Friends(y,x) v !Friends(x,x): x = y gives a tautology;
    # Smokes(x) v Smokes(y): x = y gives the unit Smokes(x)
    m = model({"person": P[:2]}, [("Friends", ("person", "person")), ("Smokes", t)],
              [clause([lit("Friends", True, [Var(0), Var(1)], t * 2),
                       lit("Friends", False, [Var(0), Var(0)], t * 2)], t * 2, 1.0),
               clause([lit("Smokes", True, [Var(0)], t), lit("Smokes", True, [Var(1)], t)],
                      t * 2, 0.25)])
    net = ground(m, evidence(m), queries=q("Friends", "Smokes"))
    got = clause_set(net)
    assert got == {
        frozenset({"Friends(Anna,Bob)", "!Friends(Anna,Anna)"}): (1.0, False),
        frozenset({"Friends(Bob,Anna)", "!Friends(Bob,Bob)"}): (1.0, False),
        frozenset({"Smokes(Anna)"}): (0.25, False),
        frozenset({"Smokes(Anna)", "Smokes(Bob)"}): (0.5, False),
        frozenset({"Smokes(Bob)"}): (0.25, False),
    }


def test_hard_clauses_stay_hard_and_zero_weight_skipped():
    t = ["person"]
    m = model({"person": P}, [("Smokes", t), ("Cancer", t)],
              [clause([lit("Smokes", False, [Var(0)], t), lit("Cancer", True, [Var(0)], t)],
                      t, 10.0, hard=True),
               clause([lit("Cancer", True, [Var(0)], t)], t, 0.0)])
    ev = evidence(m, true=[("Smokes", ("Anna",))])
    net = ground(m, ev, queries=q("Cancer"), prune=False)
    assert clause_set(net) == {frozenset({"Cancer(Anna)"}): (10.0, True)}


def test_world_rules():
    m = smokers_model()
    ev = evidence(m, true=[("Friends", ("Anna", "Bob"))])
    # Smokes has no evidence: open world (hidden); Friends closed
    net = ground(m, ev, queries=q("Cancer"))
    hidden = {net.atom_name(a) for a, isq in zip(net.var_atom, net.is_query, strict=True)
              if not isq}
    assert hidden == {"Smokes(Anna)", "Smokes(Bob)", "Smokes(Chris)"}
    # -cw Smokes: all its atoms false, so every Smokes => Cancer clause is satisfied
    net = ground(m, ev, queries=q("Cancer"), closed_world=["Smokes"])
    assert net.n_clauses == 0 and net.n_vars == 0
    assert np.all(net.query_value == 0.5)
    with pytest.raises(ConfigError, match="cannot be specified as closed world"):
        ground(m, ev, queries=q("Cancer"), closed_world=["Cancer"])
    with pytest.raises(UnknownPredicateError, match="did you mean 'Smokes'"):
        ground(m, ev, queries=q("Cancer"), open_world=["Smoke"])
    # -ow Friends: unlisted friendships become hidden atoms
    net = ground(m, ev, queries=q("Cancer"), open_world=["Friends"], prune=False)
    assert any(net.atom_name(a).startswith("Friends(Bob") for a in net.var_atom)


def test_unknown_line_on_closed_predicate_is_unknown_not_true():
    t = ["person"]
    m = model({"person": P}, [("Smokes", t), ("Cancer", t)],
              [clause([lit("Smokes", False, [Var(0)], t), lit("Cancer", True, [Var(0)], t)],
                      t, 2.0)])
    ev = evidence(m, true=[("Smokes", ("Anna",))], unknown=[("Smokes", ("Chris",))])
    net = ground(m, ev, queries=q("Cancer"))
    assert clause_set(net) == {frozenset({"Cancer(Anna)"}): (2.0, False),
                               frozenset({"!Smokes(Chris)", "Cancer(Chris)"}): (2.0, False)}


def test_query_atoms_with_evidence_left_out_and_query_evidence():
    t = ["person"]
    m = model({"person": P}, [("Smokes", t), ("Cancer", t)],
              [clause([lit("Smokes", False, [Var(0)], t), lit("Cancer", True, [Var(0)], t)],
                      t, 1.0)])
    ev = evidence(m, true=[("Smokes", ("Anna",))], false=[("Smokes", ("Bob",))])
    net = ground(m, ev, queries=q("Smokes", "Cancer"))
    assert [net.atom_name(a) for a in net.query_atoms] == [
        "Smokes(Chris)", "Cancer(Anna)", "Cancer(Bob)", "Cancer(Chris)"]
    # Cancer(Bob) is in no clause: a free atom, marginal 1/2
    i = [net.atom_name(a) for a in net.query_atoms].index("Cancer(Bob)")
    assert net.query_var[i] == -1 and net.query_value[i] == 0.5
    net = ground(m, ev, queries=q("Smokes"), query_evidence=True)
    assert [net.atom_name(a) for a in net.query_atoms] == ["Smokes(Anna)", "Smokes(Bob)"]


def test_blocks_with_evidence_and_free_blocks():
    m = model({"person": ["Anna", "Bob"], "color": ["Red", "Green", "Blue"]},
              [("Wears", ("person", "color")), ("Bright", ("person",))],
              [clause([lit("Wears", False, [Var(0), Const(0)], ["person", "color"]),
                       lit("Bright", True, [Var(0)], ["person"])], ["person"], 1.0),
               clause([lit("Wears", True, [Var(0), Const(1)], ["person", "color"])],
                      ["person"], 0.3)],
              unique={"Wears": (False, True)})
    ev = evidence(m, true=[("Wears", ("Anna", "Green"))])
    net = ground(m, ev, queries=q("Wears", "Bright"))
    names = [net.atom_name(a) for a in net.query_atoms]
    assert names == ["Wears(Anna,Red)", "Wears(Anna,Blue)", "Wears(Bob,Red)", "Wears(Bob,Green)",
                     "Wears(Bob,Blue)", "Bright(Anna)", "Bright(Bob)"]
    value = dict(zip(names, net.query_value.tolist(), strict=True))
    # Anna's block is settled by evidence: her other colours are held false (not evidence)
    assert value["Wears(Anna,Red)"] == 0.0 and value["Wears(Anna,Blue)"] == 0.0
    assert value["Bright(Anna)"] == 0.5
    assert net.n_blocks == 1
    block = {net.atom_name(net.var_atom[v]) for v in net.block_vars.tolist()}
    assert block == {"Wears(Bob,Red)", "Wears(Bob,Green)", "Wears(Bob,Blue)"}
    assert clause_set(net) == {
        frozenset({"!Wears(Bob,Red)", "Bright(Bob)"}): (1.0, False),
        frozenset({"Wears(Bob,Green)"}): (0.3, False),
    }
    two = evidence(m, true=[("Wears", ("Anna", "Green")), ("Wears", ("Anna", "Red"))])
    with pytest.raises(SemanticError, match="more than one true evidence atom"):
        ground(m, two, queries=q("Bright"))
    # a block no clause touches: each member's exact marginal is 1/3
    m2 = model({"person": ["Anna"], "color": ["Red", "Green", "Blue"]},
               [("Wears", ("person", "color"))], [], unique={"Wears": (False, True)})
    net = ground(m2, evidence(m2), queries=q("Wears"))
    assert net.n_vars == 0
    assert np.allclose(net.query_value, 1 / 3)


def test_builtins_vectorised():
    num = ["num"]
    vals = ["1", "2", "3"]
    m = model({"num": vals}, [("Bigger", ("num", "num"))],
              [clause([lit("Bigger", True, [Var(0), Var(1)], num * 2),
                       lit("<=", True, [Var(0), Var(1)], num * 2)], num * 2, 1.0)],
              values={"num": [1, 2, 3]})
    net = ground(m, evidence(m), queries=q("Bigger"))
    # the clause is satisfied wherever x <= y (true <=, not Alchemy's strict Q5)
    assert clause_set(net) == {frozenset({"Bigger(2,1)"}): (1.0, False),
                               frozenset({"Bigger(3,1)"}): (1.0, False),
                               frozenset({"Bigger(3,2)"}): (1.0, False)}
    s = ["str"]
    names = ['"ab"', '"abc"', "Ab", "Abc"]
    m = model({"str": names}, [("Part", ("str", "str"))],
              [clause([lit("Part", True, [Var(0), Var(1)], s * 2),
                       lit("substr", False, [Var(0), Var(1)], s * 2)], s * 2, 1.0)])
    net = ground(m, evidence(m), queries=q("Part"))
    got = {next(iter(k)) for k in clause_set(net)}
    # !substr(a,b) v Part(a,b): unsettled exactly where a is a real substring of b
    expected = {f"Part({a},{b})" for a in names for b in names
                if a.strip('"') in b.strip('"')}
    assert got == expected
    assert 'Part("ab","abc")' in got and "Part(Ab,Abc)" in got and 'Part("ab",Abc)' not in got


def test_memory_guard_names_the_formula():
    t = ["t"]
    consts = [f"C{i}" for i in range(200)]
    m = model({"t": consts}, [("R", ("t", "t", "t"))],
              [clause([lit("R", True, [Var(0), Var(1), Var(2)], t * 3)], t * 3, 1.0)])
    with pytest.raises(MemoryLimitError) as info:
        ground(m, evidence(m), queries=q("R"), mem_limit_kb=1024)
    assert "f0" in str(info.value) and "8e+06" in str(info.value)
    assert info.value.exit_status == 2


# --- joins against a naive cross-product grounder --------------------------------------

def naive_clause_set(m, ev_true, ev_false, ev_unknown, query_preds):
    """Ground every clause over the full cross product (reference for the join grounder)."""
    closed = {p.name for p in m.predicates
              if (p.name in ev_true or p.name in ev_false or p.name in ev_unknown)
              and p.name not in query_preds}

    def state(pred, args):
        if args in ev_true.get(pred, set()):
            return 1
        if args in ev_false.get(pred, set()):
            return 0
        if args in ev_unknown.get(pred, set()):
            return 2
        return 0 if pred in closed else 2

    merged: dict[frozenset, list] = {}
    for c in m.clauses:
        if c.weight == 0 and not c.hard:
            continue
        doms = [range(m.types[t].size) for t in c.var_types]
        for combo in itertools.product(*doms):
            lits, satisfied = set(), False
            for L in c.literals:
                args = tuple(combo[a.index] if isinstance(a, Var) else a.index for a in L.args)
                if L.predicate == "=":
                    truth = args[0] == args[1]
                    satisfied |= truth == L.positive
                    continue
                s = state(L.predicate, args)
                if s == 2:
                    names = [m.types[t].constants[i]
                             for t, i in zip(L.arg_types, args, strict=True)]
                    lits.add((f"{L.predicate}({','.join(names)})", L.positive))
                elif (s == 1) == L.positive:
                    satisfied = True
            if satisfied or not lits:
                continue
            if any((a, not s) in lits for a, s in lits):
                continue
            w = c.weight
            if len(lits) == 1 and not c.hard and not next(iter(lits))[1]:
                lits = {(next(iter(lits))[0], True)}
                w = -w
            key = frozenset(("" if s else "!") + a for a, s in lits)
            entry = merged.setdefault(key, [0.0, False])
            entry[0] += w
            entry[1] |= c.hard
    return {k: (round(v[0], 9), v[1]) for k, v in merged.items() if v[1] or v[0] != 0}


def random_case(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    consts = [f"K{i}" for i in range(n)]
    preds = [("A", ("t",)), ("B", ("t",)), ("R", ("t", "t")), ("S", ("t", "t"))]
    arity = dict(preds)
    clauses = []
    for _ in range(int(rng.integers(2, 5))):
        n_vars = int(rng.integers(1, 4))
        lits = []
        for _ in range(int(rng.integers(1, 4))):
            name = preds[int(rng.integers(len(preds)))][0]
            args = []
            for _ in arity[name]:
                if rng.random() < 0.15:
                    args.append(Const(int(rng.integers(n))))
                else:
                    args.append(Var(int(rng.integers(n_vars))))
            lits.append(lit(name, bool(rng.random() < 0.5), args, arity[name]))
        if rng.random() < 0.3 and n_vars >= 2:
            lits.append(lit("=", bool(rng.random() < 0.5), [Var(0), Var(1)], ("t", "t")))
        used = sorted({a.index for L in lits for a in L.args if isinstance(a, Var)})
        remap = {v: i for i, v in enumerate(used)}
        lits = [lit(L.predicate, L.positive,
                    [Var(remap[a.index]) if isinstance(a, Var) else a for a in L.args],
                    L.arg_types) for L in lits]
        w = float(np.round(rng.normal(), 2))
        clauses.append(clause(lits, ["t"] * len(used), w, hard=bool(rng.random() < 0.15)))
    m = model({"t": consts}, preds, clauses)
    ev_true, ev_false, ev_unknown = {}, {}, {}
    for name, types in preds:
        if rng.random() < 0.6:
            for args in itertools.product(range(n), repeat=len(types)):
                r = rng.random()
                target = ev_true if r < 0.35 else ev_false if r < 0.45 else \
                    ev_unknown if r < 0.5 else None
                if target is not None:
                    target.setdefault(name, set()).add(args)
    return m, ev_true, ev_false, ev_unknown


@pytest.mark.parametrize("seed", range(40))
def test_join_grounder_matches_naive_cross_product(seed):
    m, ev_true, ev_false, ev_unknown = random_case(seed)
    name = lambda p, a: (p, tuple(m.types["t"].constants[i] for i in a))  # noqa: E731
    ev = evidence(m, true=[name(p, a) for p, s in ev_true.items() for a in s],
                  false=[name(p, a) for p, s in ev_false.items() for a in s],
                  unknown=[name(p, a) for p, s in ev_unknown.items() for a in s])
    query_preds = {"A"}
    net = ground(m, ev, queries=q("A"), prune=False)
    assert clause_set(net) == naive_clause_set(m, ev_true, ev_false, ev_unknown, query_preds)


@pytest.mark.parametrize("seed", range(12))
def test_pruning_keeps_exactly_the_query_components(seed):
    m, ev_true, ev_false, ev_unknown = random_case(seed)
    name = lambda p, a: (p, tuple(m.types["t"].constants[i] for i in a))  # noqa: E731
    ev = evidence(m, true=[name(p, a) for p, s in ev_true.items() for a in s],
                  false=[name(p, a) for p, s in ev_false.items() for a in s],
                  unknown=[name(p, a) for p, s in ev_unknown.items() for a in s])
    full = clause_set(ground(m, ev, queries=q("A"), prune=False))
    pruned_net = ground(m, ev, queries=q("A"), prune=True)
    pruned = clause_set(pruned_net)
    # reference: grow the query atoms' component over the full clause set
    queries = {pruned_net.atom_name(a) for a in pruned_net.query_atoms}
    reach = set(queries)
    changed = True
    while changed:
        changed = False
        for key in full:
            atoms = {s.lstrip("!") for s in key}
            if atoms & reach and not atoms <= reach:
                reach |= atoms
                changed = True
    expected = {k: v for k, v in full.items() if {s.lstrip("!") for s in k} & reach}
    assert pruned == expected


# --- ground network against first-order brute force ------------------------------------

def brute_force_marginals(m, ev_true, query_names, unknown_atoms):
    """P(atom) by enumerating worlds of the unknown atoms and scoring the first-order clauses."""
    index = {a: i for i, a in enumerate(unknown_atoms)}
    consts = m.types["t"].constants

    def truth(world, pred, args):
        key = f"{pred}({','.join(consts[i] for i in args)})"
        if key in index:
            return bool(world[index[key]])
        return args in ev_true.get(pred, set())

    total = 0.0
    acc = np.zeros(len(unknown_atoms))
    for world in itertools.product((0, 1), repeat=len(unknown_atoms)):
        score, ok = 0.0, True
        for c in m.clauses:
            for combo in itertools.product(*[range(m.types[t].size) for t in c.var_types]):
                sat = False
                for L in c.literals:
                    args = tuple(combo[a.index] if isinstance(a, Var) else a.index
                                 for a in L.args)
                    sat |= truth(world, L.predicate, args) == L.positive
                if sat:
                    score += c.weight if not c.hard else 0.0
                elif c.hard:
                    ok = False
        if not ok:
            continue
        p = math.exp(score)
        total += p
        acc += p * np.array(world)
    return {a: acc[index[a]] / total for a in query_names}


def test_ground_network_marginals_equal_first_order_brute_force():
    exact = pytest.importorskip("hmlv.infer.exact")
    t = ("t",)
    m = model({"t": ["K0", "K1", "K2"]}, [("A", t), ("B", t), ("R", t * 2)],
              [clause([lit("R", False, [Var(0), Var(1)], t * 2), lit("A", False, [Var(0)], t),
                       lit("A", True, [Var(1)], t)], t * 2, 0.8),
               clause([lit("A", False, [Var(0)], t), lit("B", True, [Var(0)], t)], t, 1.3),
               clause([lit("A", True, [Var(0)], t)], t, -0.4),
               clause([lit("B", False, [Var(0)], t), lit("A", True, [Var(0)], t)], t, 10.0,
                      hard=True)])
    ev_true = {"R": {(0, 1), (1, 2), (2, 2)}}
    ev = evidence(m, true=[("R", ("K0", "K1")), ("R", ("K1", "K2")), ("R", ("K2", "K2"))])
    net = ground(m, ev, queries=q("A", "B"))
    res = exact.run(net, None, exact.Options(), np.random.default_rng(0))
    unknown = [f"{p}(K{i})" for p in ("A", "B") for i in range(3)]
    ref = brute_force_marginals(m, ev_true, unknown, unknown)
    for atom, v in zip(net.query_atoms, net.query_var, strict=True):
        assert res.marginals[v] == pytest.approx(ref[net.atom_name(atom)], abs=1e-9)


@pytest.mark.parametrize("seed", range(40, 52))
def test_sorted_lookups_match_naive_cross_product(seed, monkeypatch):
    """The sort-based paths (used for huge atom spaces) give the same clause sets."""
    import hmlv.ground.grounder as grounder_mod
    import hmlv.ground.worlds as worlds_mod

    monkeypatch.setattr(worlds_mod, "DENSE_LIMIT", 0)
    monkeypatch.setattr(grounder_mod, "_DENSE_IDS", 0)
    m, ev_true, ev_false, ev_unknown = random_case(seed)
    name = lambda p, a: (p, tuple(m.types["t"].constants[i] for i in a))  # noqa: E731
    ev = evidence(m, true=[name(p, a) for p, s in ev_true.items() for a in s],
                  false=[name(p, a) for p, s in ev_false.items() for a in s],
                  unknown=[name(p, a) for p, s in ev_unknown.items() for a in s])
    net = ground(m, ev, queries=q("A"), prune=False)
    assert clause_set(net) == naive_clause_set(m, ev_true, ev_false, ev_unknown, {"A"})
    pruned = ground(m, ev, queries=q("A"))
    monkeypatch.undo()
    reference = ground(m, ev, queries=q("A"))
    assert clause_set(pruned) == clause_set(reference)
    assert pruned.query_var.tolist() == reference.query_var.tolist()
