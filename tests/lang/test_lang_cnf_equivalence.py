"""CNF conversion checked by brute force: a hard formula's clauses hold exactly in its models.

Random formulas over a two-constant domain (with quantifiers, equality, every
connective) are compiled as hard formulas; in every one of the 32 worlds, "all
ground clauses satisfied" must equal "the formula holds for every assignment of
its free variables".  A pure conjunction of soft unit literals is also checked to
carry its weight the way c.8 says (the flipped clause with -w).
"""

from __future__ import annotations

import itertools

from hypothesis import given, settings
from hypothesis import strategies as st

from hmlv.ground.compile import compile_program
from hmlv.ground.model import Var
from hmlv.lang import ast
from hmlv.lang.api import parse_mln

DECLS = "t = {A1, B2}\nP(t)\nQ(t)\nR\n"
DOMAIN = ("A1", "B2")
ATOMS = [("P", c) for c in DOMAIN] + [("Q", c) for c in DOMAIN] + [("R",)]

terms = st.sampled_from(["x", "y", "A1", "B2"])


@st.composite
def atoms(draw):
    kind = draw(st.integers(0, 3))
    if kind == 0:
        return f"P({draw(terms)})"
    if kind == 1:
        return f"Q({draw(terms)})"
    if kind == 2:
        return "R"
    return f"{draw(st.sampled_from(['x', 'y']))} {draw(st.sampled_from(['=', '!=']))} {draw(terms)}"


def _sentences():
    def extend(children):
        return st.one_of(
            st.tuples(children, st.sampled_from([" v ", " ^ ", " => ", " <=> "]), children).map(
                "".join
            ),
            children.map(lambda s: f"!({s})"),
            st.tuples(
                st.sampled_from(["EXIST", "FORALL"]), st.sampled_from(["x", "y"]), children
            ).map(lambda t: f"({t[0]} {t[1]} {t[2]})"),
        )

    return st.recursive(atoms(), extend, max_leaves=6)


def _value(term, env):
    return env[term.name] if isinstance(term, ast.Variable) else term.name


def _holds(node, world, env) -> bool:
    if isinstance(node, ast.Atom):
        key = (node.predicate, *(_value(a, env) for a in node.args))
        return world[key]
    if isinstance(node, ast.Comparison):
        same = _value(node.left, env) == _value(node.right, env)
        return same if node.op == "=" else not same
    if isinstance(node, ast.Not):
        return not _holds(node.body, world, env)
    if isinstance(node, ast.And):
        return all(_holds(i, world, env) for i in node.items)
    if isinstance(node, ast.Or):
        return any(_holds(i, world, env) for i in node.items)
    if isinstance(node, ast.Implies):
        return not _holds(node.left, world, env) or _holds(node.right, world, env)
    if isinstance(node, ast.Equiv):
        return _holds(node.left, world, env) == _holds(node.right, world, env)
    if isinstance(node, ast.Quantified):
        test = any if node.kind == "EXIST" else all
        (var,) = node.variables
        return test(_holds(node.body, world, {**env, var: c}) for c in DOMAIN)
    raise TypeError(node)


def _free_vars(node, bound=frozenset()) -> set[str]:
    if isinstance(node, ast.Atom):
        return {a.name for a in node.args if isinstance(a, ast.Variable)} - bound
    if isinstance(node, ast.Comparison):
        return {t.name for t in (node.left, node.right) if isinstance(t, ast.Variable)} - bound
    if isinstance(node, ast.Quantified):
        return _free_vars(node.body, bound | set(node.variables))
    children = (
        node.items
        if isinstance(node, (ast.And, ast.Or))
        else ((node.body,) if isinstance(node, ast.Not) else (node.left, node.right))
    )
    return set().union(*(_free_vars(c, bound) for c in children))


def _clause_holds(model, clause, world) -> bool:
    for values in itertools.product(range(2), repeat=len(clause.var_types)):

        def arg(a, values=values):
            return values[a.index] if isinstance(a, Var) else a.index

        satisfied = False
        for lit in clause.literals:
            if lit.predicate == "=":
                truth = arg(lit.args[0]) == arg(lit.args[1])
            else:
                key = (lit.predicate, *(DOMAIN[arg(a)] for a in lit.args))
                truth = world[key]
            if truth == lit.positive:
                satisfied = True
                break
        if not satisfied:
            return False
    return True


@settings(max_examples=250, deadline=None)
@given(_sentences())
def test_hard_clauses_are_equivalent_to_the_formula(sentence):
    program = parse_mln(DECLS + sentence + ".\n")
    try:
        model = compile_program(program).model
    except Exception as error:  # untyped variables (only in `x = y`) are rejected: fine
        assert "cannot infer the type" in str(error)
        return
    formula = program.formulas[0].sentence
    free = sorted(_free_vars(formula))
    for bits in itertools.product((False, True), repeat=len(ATOMS)):
        world = dict(zip(ATOMS, bits, strict=True))
        expected = all(
            _holds(formula, world, dict(zip(free, combo, strict=True)))
            for combo in itertools.product(DOMAIN, repeat=len(free))
        )
        got = all(_clause_holds(model, c, world) for c in model.clauses)
        assert got == expected, (sentence, bits)


def test_soft_conjunction_carries_its_weight_on_the_flipped_clause():
    model = compile_program(parse_mln(DECLS + "1.5 P(x) ^ !Q(x) ^ R\n")).model
    (clause,) = model.clauses
    assert clause.flipped and clause.weight == -1.5
    # -1.5 on "not all three" equals +1.5 on the conjunction, up to a constant
    for bits in itertools.product((False, True), repeat=len(ATOMS)):
        world = dict(zip(ATOMS, bits, strict=True))
        for c in range(2):
            conj = world[("P", DOMAIN[c])] and not world[("Q", DOMAIN[c])] and world[("R",)]
            lits = clause.literals
            sat = any(
                world[(lit.predicate, *(DOMAIN[c] for _ in lit.args))] == lit.positive
                for lit in lits
            )
            assert (-1.5 * sat) - (1.5 * conj) == -1.5
