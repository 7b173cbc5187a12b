"""#include resolution, included evidence, and the public API."""

from __future__ import annotations

import hmlv
from hmlv.ground.compile import compile_program
from hmlv.lang import ast


def test_include_resolves_against_cwd_first_then_the_including_folder(tmp_path, monkeypatch):
    model = tmp_path / "model"
    model.mkdir()
    (model / "main.mln").write_text('#include "decls.mln"\n#include "ev.db"\n1 Smokes(x)\n')
    (model / "decls.mln").write_text("person = {Anna}\nSmokes(person)\n")
    (model / "ev.db").write_text("Smokes(Bob)\n")
    elsewhere = tmp_path / "run"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    program = hmlv.load_mln(model / "main.mln")
    assert [type(s).__name__ for s in program.statements] == [
        "TypeDecl",
        "PredicateDecl",
        "EvidenceInclude",
        "Formula",
    ]
    result = compile_program(program)
    assert result.model.types["person"].constants == ("Anna", "Bob")
    assert result.evidence.by_predicate["Smokes"].true.tolist() == [[1]]
    # a file of the same name in the working directory wins, as in Alchemy
    (elsewhere / "decls.mln").write_text("person = {Carl}\nSmokes(person)\n")
    program = hmlv.load_mln(model / "main.mln")
    assert compile_program(program).model.types["person"].constants == ("Carl", "Bob")


def test_load_db_and_search_dirs(tmp_path):
    (tmp_path / "lib").mkdir()
    (tmp_path / "lib" / "types.mln").write_text("t = {A1, A2}\n")
    main = tmp_path / "m.mln"
    main.write_text('#include "types.mln"\nP(t)\n1 P(x)\n')
    program = hmlv.load_mln(main, search_dirs=[tmp_path / "lib"])
    (tmp_path / "e.db").write_text("P(A3)\n")
    db = hmlv.load_db(tmp_path / "e.db", program)
    result = compile_program(program, [db])
    assert result.model.types["t"].constants == ("A1", "A2", "A3")
    assert db.entries()[0].predicate == "P"


def test_declaration_or_formula_depends_on_what_is_declared():
    program = hmlv.lang.api.parse_mln("P(t)\nP(t)\nt = {A1}\n")
    assert isinstance(program.statements[0], ast.PredicateDecl)
    assert isinstance(program.statements[1], ast.Formula)  # `P(t)` again: a formula


def test_quoted_strings_keep_their_quotes():
    program = hmlv.lang.api.parse_mln('w = {"ab", "a\\"b", Ab}\nPart(w, w)\n1 Part("ab", x)\n')
    result = compile_program(program)
    assert result.model.types["w"].constants == ('"ab"', '"a\\"b"', "Ab")


def test_database_writer_round_trip():
    from hmlv.lang.api import parse_db
    from hmlv.lang.writer import write_database

    text = 'P(A1, "x y")\n!P(B2, 3)\n?Q\n/* c */ Anna = f(Bob)\nR(A1) 2.5\n'
    first = parse_db(text)
    second = parse_db(write_database(first))
    assert second.entries() == first.entries()
    assert [e.truth for e in first.entries()[:3]] == [1, 0, 2]


def test_check_prints_types_predicates_and_clauses(tmp_path, monkeypatch):
    from lang_helpers import run_cli

    monkeypatch.chdir(tmp_path)
    (tmp_path / "m.mln").write_text(
        "thing = {K1, K2}\nA(thing)\nB(thing!)\n2 A(x) ^ B(x) ^ (A(x) v !B(x))\n"
    )
    (tmp_path / "e.db").write_text("A(K3)\nA(K3)\n")
    result = run_cli(["check", "m.mln", "-e", "e.db"])
    assert result.exit_code == 0
    out = result.stdout.splitlines()
    assert out[:6] == [
        "types:",
        "  thing (3): K1, K2, K3",
        "predicates:",
        "  A(thing)",
        "  B(thing!)",
        "evidence:",
    ]
    assert "  A: 1 true, 0 false, 0 unknown" in out
    assert "  formula 0: 2  A(x) ^ B(x) ^ (A(x) v !B(x))" in out
    assert "    1  A(a1) v !B(a1)" in out
    assert "    -1  !A(a1) v !B(a1)" in out
    assert out[-1].startswith("warning: e.db:2:1: duplicate ground atom A(K3)")


def test_db_fast_path_agrees_with_the_grammar():
    from hmlv.lang.api import parse_db

    text = "P(A, -07 ,B)\n  !Q( X1 )  // c\nR\n\n?S(A,B)\n\tP(Zz'-1,3)\n"
    fast = parse_db(text)
    slow = parse_db("/**/" + text)  # a block comment sends the whole file through lark
    assert [a[:3] for a in fast.atoms] == [a[:3] for a in slow.atoms]
    assert [a[3:] for a in fast.atoms] == [(1, 1), (2, 3), (3, 1), (5, 1), (6, 2)]
    assert [a[3] for a in slow.atoms] == [1, 2, 3, 5, 6]
    assert fast.atoms[0][1] == ("A", "-7", "B")
