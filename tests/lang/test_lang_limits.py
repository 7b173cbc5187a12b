"""Hostile inputs of issue 14: each is a located error (or a correct reading), never a crash."""

from __future__ import annotations

import pytest

from hmlv.errors import DBSyntaxError, FormulaSizeError, HmlvError, MLNSyntaxError, SemanticError
from hmlv.ground.compile import compile_program
from hmlv.lang import ast
from hmlv.lang.api import parse_db, parse_mln
from hmlv.lang.limits import MAX_NESTING, MAX_TYPE_CONSTANTS, integer_text

HEAD = "p = {A, B}\nP(p)\n"


def located(error: HmlvError, line: int, column: int) -> None:
    assert error.span is not None, str(error)
    assert (error.span.line, error.span.column) == (line, column), str(error)
    assert error.exit_status == 2


@pytest.mark.parametrize("text,line,column", [
    ("n = {1, 1e400}\nP(n)\n", 1, 9),
    ("n = {1,...,1e400}\nP(n)\n", 1, 12),
    ("n = {1, 99999999999999999999}\nP(n)\n", 1, 9),
    ("n = {1, 2}\nP(n)\n1 P(1e400)\n", 3, 5),
    ("n = {1, 2}\nP(n)\n1 P(-1e19)\n", 3, 5),
])
def test_integer_out_of_range_is_located(text, line, column):
    with pytest.raises(MLNSyntaxError, match="out of range") as info:
        parse_mln(text, "t.mln")
    located(info.value, line, column)


@pytest.mark.parametrize("text,line,column", [
    ("P(1)\nP(1e400)\n", 2, 3),
    ("P(1)\n  P(2, 123456789012345678901234567890)\n", 2, 8),
    ("/* c */\nP(1e400)\n", 2, 3),
])
def test_db_integer_out_of_range_is_located(text, line, column):
    with pytest.raises(DBSyntaxError, match="out of range") as info:
        parse_db(text, "t.db")
    located(info.value, line, column)


def test_integer_text_keeps_the_64_bit_range():
    assert integer_text(str(2**63 - 1)) == str(2**63 - 1)
    assert integer_text(str(-(2**63))) == str(-(2**63))
    assert integer_text(str(2**63)) is None
    assert integer_text("2.9") == "2" and integer_text("-0") == "0"
    assert integer_text("1" * 5000) is None  # no int() of 5000 digits


def test_infinite_weight_is_located():
    with pytest.raises(MLNSyntaxError, match="finite") as info:
        parse_mln(HEAD + "1e400 P(x)\n", "t.mln")
    located(info.value, 3, 1)


def test_merged_weights_that_overflow_are_located():
    program = parse_mln(HEAD + "1e308 P(x)\n1e308 P(y)\n", "t.mln")
    with pytest.raises(SemanticError, match="largest finite") as info:
        compile_program(program, [])
    located(info.value, 4, 1)
    # a finite sum is merged as before
    merged = compile_program(parse_mln(HEAD + "1e307 P(x)\n1e307 P(y)\n"), []).model
    assert [c.weight for c in merged.clauses] == [2e307]


@pytest.mark.parametrize("prefix,suffix", [
    ("!" * 600, ""),
    ("EXIST x " * 600, ""),
    ("P(x) => " * 300, ""),
    ("[" * 600, "]" * 600),
    ("!(P(x) v " * 300, ")" * 300),
])
def test_deep_nesting_is_refused_with_its_place(prefix, suffix):
    with pytest.raises(MLNSyntaxError, match=f"more than {MAX_NESTING} levels") as info:
        parse_mln(HEAD + "Q(p)\n\n1 " + prefix + "P(x)" + suffix + "\n", "t.mln")
    located(info.value, 5, 1)


def test_redundant_parentheses_are_no_nesting():
    formula = parse_mln(HEAD + "1 " + "(" * 600 + "P(x)" + ")" * 600 + "\n").statements[-1]
    assert formula.sentence == ast.Atom("P", (ast.Variable("x"),))


@pytest.mark.parametrize("make", [
    lambda d: "!" * (d - 1) + "P(x)",
    lambda d: "FORALL x (P(x) ^ " * ((d - 1) // 2) + "P(x)" + ")" * ((d - 1) // 2),
    lambda d: "P(x) => " * (d - 1) + "P(x)",
    lambda d: "!(P(x) v " * ((d - 1) // 2) + "P(x)" + ")" * ((d - 1) // 2),
])
def test_nesting_at_the_limit_compiles(make):
    """The documented depth is safe for every later stage (typing, CNF, summary)."""
    text = HEAD + "1 " + make(MAX_NESTING) + "\n"
    program = parse_mln(text, "t.mln")
    with pytest.raises(MLNSyntaxError, match="levels"):
        parse_mln(HEAD + "1 " + make(MAX_NESTING + 2) + "\n")
    result = compile_program(program, [])
    assert result.model.clauses


def test_huge_range_is_refused_before_it_is_built():
    with pytest.raises(MLNSyntaxError, match=f"at most {MAX_TYPE_CONSTANTS}") as info:
        parse_mln("n = {1,...,300000000}\nP(n)\n", "t.mln")
    located(info.value, 1, 6)
    decl = parse_mln(f"n = {{1,...,{MAX_TYPE_CONSTANTS}}}\n").statements[0]
    assert len(decl.constants) == MAX_TYPE_CONSTANTS


def test_equivalence_chain_is_refused_before_it_is_converted():
    text = HEAD + "1 " + "P(x) <=> " * 17 + "P(x)\n"
    with pytest.raises(FormulaSizeError, match="would have more than") as info:
        compile_program(parse_mln(text, "t.mln"), [])
    located(info.value, 3, 1)
    # a short chain is converted (2 links: 6 clauses before merging)
    short = compile_program(parse_mln(HEAD + "1 P(x) <=> P(x) <=> P(x)\n"), [])
    assert short.model.clauses


def test_long_conjunction_is_one_flat_node():
    n = 5000
    text = HEAD + "1 " + " ^ ".join(f"P(x{i})" for i in range(n)) + "\n"
    formula = parse_mln(text).statements[-1]
    assert isinstance(formula.sentence, ast.And) and len(formula.sentence.items) == n
    nested = parse_mln(HEAD + "1 (P(a) ^ P(b)) ^ (P(c) v P(d)) ^ !(P(e) ^ P(f))\n")
    items = nested.statements[-1].sentence.items
    assert [type(i).__name__ for i in items] == ["Atom", "Atom", "Or", "Not"]
    assert isinstance(items[3].body, ast.And) and len(items[3].body.items) == 2


def test_byte_order_mark_is_accepted():
    program = parse_mln("\ufeff" + HEAD + "1 P(x)\n")
    assert [type(s).__name__ for s in program.statements] == ["TypeDecl", "PredicateDecl",
                                                               "Formula"]
    assert parse_db("\ufeffP(A)\n!P(B)\n").atoms[0][:3] == ("P", ("A",), 1)


@pytest.mark.parametrize("weight", ["1.x", "2.5.1", "3._"])
def test_malformed_number_is_named(weight):
    with pytest.raises(MLNSyntaxError, match=f"malformed number '{weight}") as info:
        parse_mln(HEAD + f"{weight} P(x)\n", "t.mln")
    located(info.value, 3, 1)


@pytest.mark.parametrize("text,line,column", [
    (HEAD + "/* a comment\n1 P(x)\n", 3, 1),
    (HEAD + "1 P(x) /* note\n", 3, 8),
    (HEAD + "1 P(x) ^ P(x /* no end\n", 3, 14),
])
def test_unterminated_comment_names_where_it_opens(text, line, column):
    with pytest.raises(MLNSyntaxError, match="unterminated comment") as info:
        parse_mln(text, "t.mln")
    located(info.value, line, column)


def test_unterminated_comment_in_evidence():
    with pytest.raises(DBSyntaxError, match="unterminated comment") as info:
        parse_db("P(A)\n/* open\nP(B)\n", "t.db")
    located(info.value, 2, 1)
