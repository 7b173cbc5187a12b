"""Clauses and weights of each language feature, against hand-worked rules (spec c.6-c.10, b.6)."""

from __future__ import annotations

import numpy as np
import pytest
from lang_helpers import clause_lines, compiled

from hmlv.errors import InputError, SemanticError
from hmlv.ground.compile import compile_program
from hmlv.lang.api import parse_db, parse_mln

ABCD = "thing = {K1}\nA(thing)\nB(thing)\nC(thing)\nD(thing)\n"
PEOPLE = "person = {Anna, Bob}\nSmokes(person)\nFriends(person, person)\nHates(person, person)\n"


@pytest.mark.parametrize(
    ("formula", "expected"),
    [
        # c.8: several unit conjuncts become one flipped clause with the negated weight
        ("2 A(x) ^ B(x) ^ C(x)", {"-2 !A(a1) v !B(a1) v !C(a1)"}),
        ("2 A(x) ^ B(x) ^ (C(x) v D(x))", {"1 C(a1) v D(a1)", "-1 !A(a1) v !B(a1)"}),
        ("1.2 A(x) <=> C(x)", {"0.6 A(a1) v !C(a1)", "0.6 !A(a1) v C(a1)"}),
        # left associativity of =>
        ("1 A(x) => B(x) => C(x)", {"0.5 !B(a1) v C(a1)", "0.5 A(a1) v C(a1)"}),
        # ^ binds tighter than v, ! tightest
        ("1 A(x) v B(x) ^ C(x)", {"0.5 A(a1) v B(a1)", "0.5 A(a1) v C(a1)"}),
        ("1 !A(x) ^ B(x) => C(x)", {"1 A(a1) v !B(a1) v C(a1)"}),
        ("1 !(A(x) v B(x))", {"-1 A(a1) v B(a1)"}),
        # repeated literals are dropped, tautologies kept (two identical ones merge)
        ("1 A(x) v A(x) v B(x)", {"1 A(a1) v B(a1)"}),
        ("1 A(x) <=> A(x)", {"1 A(a1) v !A(a1)"}),
        # * sign expansion: 2^k formulas with the full weight each
        ("1 *A(x) => B(x)", {"1 A(a1) v B(a1)", "1 !A(a1) v B(a1)"}),
        ("0.7 *A(x) ^ C(x)", {"-0.7 A(a1) v !C(a1)", "-0.7 !A(a1) v !C(a1)"}),
        (
            "1 *A(x) v *B(x)",
            {"1 A(a1) v B(a1)", "1 !A(a1) v B(a1)", "1 A(a1) v !B(a1)", "1 !A(a1) v !B(a1)"},
        ),
        # [ ] is read like parentheses; weights in scientific notation
        ("1.5e-1 [A(x) v B(x)]", {"0.15 A(a1) v B(a1)"}),
        ("-2 A(x)", {"-2 A(a1)"}),
    ],
)
def test_cnf_and_weight_division(formula, expected):
    assert set(clause_lines(ABCD + formula + "\n")) == expected


def test_flipped_clause_keeps_its_sign_in_learn_mode():
    result = compiled(ABCD + "2 A(x) ^ B(x)\n", mode="learn")
    (clause,) = result.model.clauses
    assert clause.weight == 2 and clause.flipped
    assert result.model.formulas[0].conjunction
    infer = compiled(ABCD + "2 A(x) ^ B(x)\n")
    assert infer.model.clauses[0].weight == -2 and not infer.model.formulas[0].conjunction


def test_hard_conjunction_keeps_separate_hard_units():
    # hmlv fixes quirk Q1: no merged, flipped `!A v !B`
    result = compiled(ABCD + "A(x) ^ (B(x) v C(x)) ^ D(x).\n")
    lines = {(c.weight, c.hard, c.flipped, len(c.literals)) for c in result.model.clauses}
    assert lines == {(10.0, True, False, 1), (10.0, True, False, 2)}
    assert len(result.model.clauses) == 3
    assert all(lit.positive for c in result.model.clauses for lit in c.literals)


def test_exist_expands_over_every_constant_including_evidence_ones():
    text = "person = {Anna, Bob}\nA(person)\nB(person)\n1 EXIST y (A(y) ^ B(y))\n"
    assert set(clause_lines(text)) == {
        "0.25 A(Anna) v A(Bob)",
        "0.25 A(Anna) v B(Bob)",
        "0.25 A(Bob) v B(Anna)",
        "0.25 B(Anna) v B(Bob)",
    }
    text = PEOPLE + "1.5 Smokes(x) => EXIST y Friends(x,y)\n"
    assert clause_lines(text, "Friends(Anna, Carl)\n") == [
        "1.5 !Smokes(a1) v Friends(a1,Anna) v Friends(a1,Bob) v Friends(a1,Carl)"
    ]
    result = compiled(text)
    assert result.model.formulas[0].has_exist


def test_negated_exist_and_forall_duality():
    assert clause_lines(PEOPLE + "0.8 !(EXIST y Hates(x,y))\n") == ["0.8 !Hates(a1,a2)"]
    assert clause_lines(PEOPLE + "1 !(FORALL y Hates(x,y))\n") == [
        "1 !Hates(a1,Anna) v !Hates(a1,Bob)"
    ]
    # FORALL only renames and its scope reaches to the end of the formula
    assert clause_lines(PEOPLE + "1 FORALL y Friends(x,y) => Smokes(x)\n") == [
        "1 Smokes(a1) v !Friends(a1,a2)"
    ]


def test_quantified_variable_is_distinct_from_a_free_one_of_the_same_name():
    lines = clause_lines(PEOPLE + "1 Smokes(x) v EXIST x Friends(x,x)\n")
    assert lines == ["1 Smokes(a1) v Friends(Anna,Anna) v Friends(Bob,Bob)"]


def test_plus_makes_one_formula_per_constant_with_the_full_weight():
    text = "person = {Anna, Bob}\ncolor = {Red, Blue}\nLikes(person, color)\n1 Likes(+x, +c)\n"
    result = compiled(text)
    lines = clause_lines(text)
    assert lines == [
        "1 Likes(Anna,Red)",
        "1 Likes(Anna,Blue)",
        "1 Likes(Bob,Red)",
        "1 Likes(Bob,Blue)",
    ]
    assert [f.per_constant for f in result.model.formulas] == [True] * 4
    assert result.model.formulas[1].text == "Likes(Anna,Blue)"
    # evidence constants take part in the expansion
    assert len(clause_lines(text, "Likes(Carl, Red)\n")) == 6


def test_duplicate_clauses_merge_across_formulas_and_hard_wins():
    result = compiled(ABCD + "A(x) v B(x).\n1 B(y) v A(y)\n0.5 A(x) => B(x)\n0.25 !A(z) v B(z)\n")
    clauses = result.model.clauses
    assert [(c.weight, c.hard, c.formulas) for c in clauses] == [
        (10.0, True, (0, 1)),
        (0.75, False, (2, 3)),
    ]


def test_learn_mode_prior_mean_and_added_unit_clauses():
    text = ABCD + "A(x) => B(x)\nA(x) ^ B(x)\n0.5 C(x)\n"
    result = compiled(text, mode="learn", prior_mean=0.6, add_unit_clauses=True)
    lines = clause_lines(text, mode="learn", prior_mean=0.6, add_unit_clauses=True)
    # unweighted formulas get prior_mean / n; the flipped clause keeps +w in learn mode
    assert lines[:3] == ["0.6 !A(a1) v B(a1)", "0.6 !A(a1) v !B(a1)", "0.5 C(a1)"]
    texts = [f.text for f in result.model.formulas]
    assert texts[-3:] == ["A(a1)", "B(a1)", "D(a1)"]  # C has a unit clause already
    units = [c for c in result.model.clauses if len(c.literals) == 1]
    assert [(c.literals[0].predicate, c.weight) for c in units] == [
        ("C", 0.5),
        ("A", 0.6),
        ("B", 0.6),
        ("D", 0.6),
    ]


def test_static_weight_is_not_learnable():
    result = compiled(ABCD + "1.5. A(x)\n2 B(x)\n", mode="learn")
    assert [c.learnable for c in result.model.clauses] == [False, True]


def test_equality_and_comparisons_are_typed_at_the_end_of_the_formula():
    text = "num = {1, 2, 3}\nBigger(num, num)\n1 x > y => Bigger(x,y)\n2 x != y v Bigger(x, y)\n"
    result = compiled(text)
    gt = result.model.clauses[0].literals[1]
    assert (gt.predicate, gt.positive, gt.arg_types) == (">", False, ("num", "num"))
    assert clause_lines(text)[1] == "2 Bigger(a1,a2) v !(a1 = a2)"
    assert result.model.types["num"].values == (1, 2, 3)
    # prefix forms, with exact names only (Q7)
    pre = clause_lines(text.replace("x > y", "greaterThanEq(x, y)"))[0]
    assert pre == "1 Bigger(a1,a2) v !(a1 >= a2)"


def test_builtin_function_gets_a_computed_truth_table():
    text = "num = {0, 1, 2}\nNext(num, num)\n2 Next(x, succ(x))\n"
    result = compiled(text)
    name = "isReturnValueOfsucc_num_num"
    assert clause_lines(text) == [f"2 Next(a1,a2) v !{name}(a2,a1)"]
    # succ(0) = 1 and succ(1) = 2; succ(2) = 3 is no constant of num
    np.testing.assert_array_equal(result.model.computed[name], [[1, 0], [2, 1]])
    assert result.model.predicates[-1].function == "succ"
    div = compiled("num = {-3, 2, -1, 1}\nR(num, num, num)\n1 R(x, y, dividedBy(x, y))\n")
    table = div.model.computed["isReturnValueOfdividedBy_num_num_num"]
    values = div.model.types["num"].values
    triples = {(values[a], values[b]) for _, a, b in table}
    # -3/2 truncates to -1 (C++), -3/-1 = 3 is absent, x/x = 1
    assert (-3, 2) in triples and (-3, -1) not in triples and (2, 2) in triples


def test_function_in_a_negative_context_keeps_its_meaning():
    text = "person = {Anna, Bob}\nperson motherOf(person)\nSmokes(person)\n1 !Smokes(motherOf(x))\n"
    assert clause_lines(text) == ["1 !isReturnValueOfmotherOf(a1,a2) v !Smokes(a1)"]


def test_evidence_last_value_wins_and_warns():
    text = PEOPLE + "Alarm\n1 Smokes(x)\n1 Alarm\n"
    db = "Smokes(Anna)\n!Smokes(Bob)\n?Friends(Anna, Bob)\nSmokes(Anna)\n!Smokes(Anna)\nAlarm\n"
    result = compiled(text, db)
    smokes = result.evidence.by_predicate["Smokes"]
    assert smokes.true.shape == (0, 1)
    assert sorted(smokes.false[:, 0].tolist()) == [0, 1]
    np.testing.assert_array_equal(result.evidence.by_predicate["Friends"].unknown, [[0, 1]])
    assert result.evidence.by_predicate["Alarm"].true.shape == (1, 0)
    assert "Hates" not in result.evidence.by_predicate
    assert len(result.warnings) == 2
    assert "ev.db:5:1: duplicate ground atom Smokes(Anna)" in result.warnings[1]
    assert "from TRUE to FALSE" in result.warnings[1]


def test_soft_evidence_adds_weighted_ground_units_and_constants():
    text = (
        "line = {L1, L2}\nisLine(line)\nlstructure(line, line)\n"
        "1 isLine(x) ^ isLine(y) => lstructure(x, y)\n"
    )
    program = parse_mln(text)
    first = compile_program(
        program, [parse_db("isLine(L1)\n")], soft_evidence=[("isLine", ("L3",), 2.5)]
    )
    assert first.model.types["line"].constants == ("L1", "L2", "L3")
    unit = first.model.clauses[-1]
    assert (unit.weight, unit.literals[0].args[0].index, unit.var_types) == (2.5, 2, ())
    second = compile_program(program, [], soft_evidence=[("isLine", ("L1",), -1.0)])
    assert second.model.types["line"].constants == ("L1", "L2")
    assert second.model.clauses[-1].weight == -1.0
    assert first.model.clauses[0].literals == second.model.clauses[0].literals


def test_integer_type_from_evidence_alone_and_ranges():
    text = "Val(num)\nr = {1, ..., 4}\nS(r)\n1 Val(x)\n1 S(x)\n"
    result = compiled(text, "Val(2)\nVal(-7)\n")
    assert result.model.types["num"].values == (2, -7)
    assert result.model.types["r"].constants == ("1", "2", "3", "4")


def test_zero_argument_predicates():
    text = "Burglary\nAlarm\n-2 Burglary\nBurglary => Alarm.\n"
    assert clause_lines(text) == ["-2 Burglary", "10 !Burglary v Alarm"]
    result = compiled(text)
    assert [p.arity for p in result.model.predicates] == [0, 0]


def test_two_true_atoms_in_a_block_is_an_error_but_false_ones_are_not():
    text = "person = {Anna}\ncolor = {Red, Blue}\nWears(person, color!)\n1 Wears(x, Red)\n"
    compiled(text, "Wears(Anna, Red)\n!Wears(Anna, Blue)\n")
    with pytest.raises(SemanticError) as info:
        compiled(text, "Wears(Anna, Red)\nWears(Anna, Blue)\n")
    assert info.value.span.line == 2


def test_constant_may_belong_to_several_types():
    text = "a = {X1}\nb = {Y1}\nP(a)\nQ(b)\n1 P(Z1) v Q(Z1)\n"
    result = compiled(text)
    assert result.model.types["a"].constants == ("X1", "Z1")
    assert result.model.types["b"].constants == ("Y1", "Z1")


def test_canonical_form_merges_clauses_equal_up_to_renaming_and_order():
    text = "t = {K1}\nF(t, t)\nG(t)\n1 F(x,y) v F(y,x) v G(y)\n2 G(b) v F(a,b) v F(b,a)\n"
    assert clause_lines(text) == ["3 F(a1,a2) v F(a2,a1) v G(a1)"]


def test_canonical_order_of_constants_follows_the_domain_order():
    text = "t = {Zed, Amy}\nF(t, t)\n1 EXIST y F(x, y)\n"
    assert clause_lines(text) == ["1 F(a1,Zed) v F(a1,Amy)"]


def test_formula_level_function_replacement_under_exist():
    # EXIST x Smokes(motherOf(x)) means EXIST x,v (motherOf(x) = v ^ Smokes(v))
    text = "p = {A1}\np motherOf(p)\nSmokes(p)\n1 EXIST x Smokes(motherOf(x))\n"
    # one constant: the two unit conjuncts merge into one flipped clause (c.8)
    assert clause_lines(text) == ["-1 !isReturnValueOfmotherOf(A1,A1) v !Smokes(A1)"]


@pytest.mark.parametrize(
    ("decl", "constants"),
    [
        ("t = {A B C}", ("A", "B", "C")),  # separators may be left out
        ("t = {A,\nB\n, C\n,\nD}", ("A", "B", "C", "D")),  # newlines next to commas
        ("t = {-2, 0, 3}", ("-2", "0", "3")),
        ("t = {1,...,4}", ("1", "2", "3", "4")),
        ('t = {"a b", C}\nt = {C, D}', ('"a b"', "C", "D")),  # declaring again adds
    ],
)
def test_type_declarations(decl, constants):
    result = compiled(decl + "\nP(t)\n1 P(x)\n")
    assert result.model.types["t"].constants == constants


def test_newline_without_comma_in_a_type_list_is_an_error():
    with pytest.raises(InputError) as info:
        parse_mln("t = {A\nB}\n")
    assert (info.value.span.line, info.value.span.column) == (2, 1)


def test_plus_variable_takes_the_constant_everywhere_it_occurs_free():
    text = "n = {0, 1}\nT(n, n)\n3 T(x, +y) v x = y v EXIST y T(y, y)\n"
    assert clause_lines(text) == [
        "3 T(a1,0) v T(0,0) v T(1,1) v a1 = 0",
        "3 T(a1,1) v T(0,0) v T(1,1) v a1 = 1",
    ]


def test_infix_arithmetic_means_the_builtin_functions():
    text = "n = {0, ..., 3}\nT(n, n, n)\n1 T(x, y, x + y * 2)\n"
    result = compiled(text)
    assert clause_lines(text) == [
        "1 T(a1,a2,a3) v !isReturnValueOftimes_n_n_n(a4,a2,2)"
        " v !isReturnValueOfplus_n_n_n(a3,a1,a4)"
    ]
    table = result.model.computed["isReturnValueOfplus_n_n_n"]
    assert sorted(map(tuple, table.tolist())) == sorted(
        (a + b, a, b) for a in range(4) for b in range(4) if a + b <= 3
    )
    # `-` needs blanks around it, `x-y` is one identifier
    lines = clause_lines("n = {0, 1}\nT(n, n, n)\n1 T(x, y, x - y)\n")
    assert "isReturnValueOfminus_n_n_n" in lines[0]
    assert parse_mln("n = {0}\nT(n, n, n)\n1 T(x, y, x-y)\n").formulas[0].sentence.args[2].name == (
        "x-y"
    )
