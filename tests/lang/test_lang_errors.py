"""Malformed inputs: each gives `file:line:col: error: ...`, a caret line, and exit status 2."""

from __future__ import annotations

import pytest
from lang_helpers import run_cli

from hmlv.errors import HmlvError, IncludeError, SemanticError
from hmlv.lang.api import load_mln, parse_mln

HEAD = "person = {Anna, Bob}\ncolor = {Red}\nP(person)\nQ(color)\nW(person, color!)\n"

# (name, .mln text, line, column, words of the message)
MLN_CASES = [
    ("dot-weight", HEAD + ".5 P(x)\n", 6, 1, "unexpected '.'"),
    ("plus-weight", HEAD + "+1 P(x)\n", 6, 2, "unexpected '1'"),
    ("v-glued", HEAD + "1 P(x)v P(y)\n", 6, 7, "unexpected 'v'"),
    ("v-after-tab", HEAD + "1 P(x)\tv P(y)\n", 6, 8, "unexpected 'v'"),
    ("weight-and-period", HEAD + "1 P(x) v P(y).\n", 6, 1, "must not be specified"),
    ("two-newlines-after-implies", HEAD + "1 P(x) =>\n\n P(y)\n", 7, 1, "unexpected end of line"),
    ("empty-arguments", HEAD + "1 P()\n", 6, 5, "unexpected ')'"),
    ("EXISTS-is-no-keyword", HEAD + "1 EXISTS y P(y)\n", 6, 10, "unexpected 'y'"),
    ("upper-case-quantified", HEAD + "1 FORALL X P(X)\n", 6, 10, "lower-case letter"),
    ("not-and-star", HEAD + "1 !*P(x)\n", 6, 3, "'!' and '*'"),
    (
        "unknown-predicate",
        HEAD + "1 Pp(x) v P(x)\n",
        6,
        3,
        "unknown predicate 'Pp' (did you mean 'P'?)",
    ),
    ("arity", HEAD + "1 P(x, y)\n", 6, 3, "takes 1 argument(s), 2 given"),
    ("type-name-as-variable", HEAD + "1 P(person)\n", 6, 5, "is a type name"),
    ("lower-case-constant", "people = {Anna, bob}\n", 1, 17, "constant 'bob' must begin"),
    ("mixed-constant-list", "num = {1, A}\n", 1, 11, "cannot mix numbers and names"),
    ("empty-range", "num = {5, ..., 1}\n", 1, 8, "empty integer range"),
    (
        "missing-include",
        HEAD + '#include "missing.mln"\n',
        6,
        1,
        'failed to open file "missing.mln"',
    ),
    ("plus-on-constant", HEAD + "1 P(+Anna)\n", 6, 5, "'+' must be followed by a variable"),
    ("type-clash", HEAD + "1 P(x) ^ Q(x)\n", 6, 12, "type 'color' here but type 'person'"),
    ("untyped-equality", HEAD + "1 x = y\n", 6, 3, "cannot infer the type of variable 'x'"),
    ("integer-in-named-type", HEAD + "1 P(3)\n", 6, 5, "integer constant 3 does not fit"),
    ("unknown-function", HEAD + "1 P(mother(x))\n", 6, 5, "unknown function 'mother'"),
    ("dangling-and", HEAD + "1 P(x) ^\n", 6, 9, "unexpected end of file"),
    ("type-without-constant", "P(t)\n1 P(x)\n", 1, 1, "type 't' has no constant"),
    ("pipe-for-or", HEAD + "1 P(x) | P(y)\n", 6, 8, "unexpected character '|'"),
    ("unterminated-string", HEAD + '1 P("Ann)\n', 6, 5, "unexpected character '\"'"),
    ("unique-mark-in-formula", HEAD + "1 P(x!)\n", 6, 5, "only allowed in a predicate declaration"),
    ("missing-weight", HEAD + "P(x) v P(y)\n", 6, 1, "a weight or full stop must be specified"),
    ("declared-twice", HEAD + "Q(color!)\n", 6, 1, "already declared"),
    ("reserved-name", "greaterThan(person)\n", 1, 1, "built-in name"),
]

# (name, .db text, line, column, words of the message), read with HEAD as the model
DB_CASES = [
    ("db-lower-case-constant", "P(Anna)\nP(bob)\n", 2, 3, "constant 'bob' must begin"),
    (
        "db-unknown-predicate",
        "P(Anna)\nPx(Bob)\n",
        2,
        1,
        "unknown predicate 'Px' (did you mean 'P'?)",
    ),
    ("db-arity", "P(Anna)\n!P(Anna, Bob)\n", 2, 1, "takes 1 argument(s), 2 given"),
    ("db-two-atoms-on-a-line", "P(Anna) P(Bob)\n", 1, 9, "unexpected 'P'"),
    (
        "db-two-true-in-a-block",
        "W(Anna, Red)\nW(Bob, Red)\n//x\nW(Anna, Blue)\n",
        4,
        1,
        "more than one true atom",
    ),
    ("db-unclosed", "P(Anna\n", 1, 7, "unexpected end of line"),
    ("db-in-block-comment-file", "/* c */\nP(Anna)\nP(anna)\n", 3, 3, "constant 'anna' must begin"),
]


def _check(result, path, line, column, words, source_line):
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"{path}:{line}:{column}: error: "), lines[0]
    assert words in lines[0]
    assert "Traceback" not in result.stderr
    # the offending line, then a caret under the column
    assert lines[1] == "    " + source_line.expandtabs(1)
    assert lines[2].index("^") == 4 + column - 1


@pytest.mark.parametrize(("name", "text", "line", "column", "words"), MLN_CASES)
def test_mln_error(name, text, line, column, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.mln").write_text(text)
    result = run_cli(["check", "bad.mln"])
    _check(result, "bad.mln", line, column, words, text.split("\n")[line - 1])


@pytest.mark.parametrize(("name", "text", "line", "column", "words"), DB_CASES)
def test_db_error(name, text, line, column, words, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "model.mln").write_text(HEAD + "1 P(x)\n")
    (tmp_path / "ev.db").write_text(text)
    result = run_cli(["check", "model.mln", "-e", "ev.db"])
    _check(result, "ev.db", line, column, words, text.split("\n")[line - 1])


def test_at_least_twenty_distinct_malformed_inputs():
    assert len({c[1] for c in MLN_CASES + DB_CASES}) >= 20


def test_include_cycle_is_an_error(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "a.mln").write_text('person = {Anna}\n#include "b.mln"\n')
    (tmp_path / "b.mln").write_text('P(person)\n#include "a.mln"\n')
    with pytest.raises(IncludeError) as info:
        load_mln("a.mln")
    assert info.value.span.path.endswith("b.mln") and info.value.span.line == 2
    assert "include cycle" in info.value.message
    result = run_cli(["check", "a.mln"])
    assert result.exit_code == 2 and "include cycle" in result.stderr


def test_all_semantic_errors_are_gathered():
    text = HEAD + "1 Pp(x)\n1 P(x, y)\n1 Q(Anna) ^ P(x)\n"
    program = parse_mln(text)
    from hmlv.ground.compile import compile_model

    with pytest.raises(SemanticError) as info:
        compile_model(program)
    found = [(e.span.line, type(e).__name__) for e in info.value.errors]
    assert found[:2] == [(6, "UnknownPredicateError"), (7, "ArityError")]
    assert len(found) == 2  # Anna joins color (a constant may belong to several types)


def test_errors_are_hmlv_errors():
    with pytest.raises(HmlvError):
        parse_mln("1 P(x\n")
