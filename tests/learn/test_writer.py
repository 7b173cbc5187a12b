"""The learned ``.mln`` as Alchemy's learnwts writes it (spec f.3)."""

from __future__ import annotations

import re

import numpy as np
import pytest

from hmlv.ground.compile import compile_program
from hmlv.lang.api import load_mln, parse_db, parse_mln
from hmlv.learn.api import learn
from hmlv.learn.writer import format_weight, render_learned_mln, write_learned_mln

PROGRAM = """Smokes(person)
Cancer(person)
Friends(person, person)
Smokes(x) => Cancer(x)
Smokes(x) ^ Cancer(x)
Cancer(x) => Smokes(x).
EXIST y Friends(x,y)
1.5 !Smokes(x) v Cancer(x)
"""
DB = "Smokes(A)\nCancer(A)\nCancer(B)\nSmokes(B)\nFriends(A,B)\n!Smokes(C)\n!Cancer(C)\n"


@pytest.fixture(scope="module")
def learned():
    result = learn(parse_mln(PROGRAM, "p.mln"), [parse_db(DB, "t.db")], method="pll")
    return result, render_learned_mln(result.models[0], result.clause_weights[0])


def _weight(line: str) -> float:
    return float(line.lstrip("/ ").split()[0])


def test_number_format():
    assert format_weight(2.880472) == "2.88047"
    assert format_weight(-0.0) == "0"
    assert format_weight(1e-7) == "1e-07"
    assert f"{format_weight(0.0):<6}  Smokes(a1)" == "0       Smokes(a1)"


def test_layout(learned):
    result, text = learned
    lines = text.splitlines()
    assert lines[:5] == ["//predicate declarations", "Smokes(person)", "Cancer(person)",
                         "Friends(person,person)", ""]
    comments = [line for line in lines if line.startswith("// ") and "declarations" not in line]
    # formulas in input order, added unit clauses after them, existential formula last
    assert [re.sub(r"^// (-?[0-9.][^ ]*  +)?", "", c) for c in comments] == [
        "Smokes(x) => Cancer(x)", "Smokes(x) ^ Cancer(x)", "Cancer(x) => Smokes(x).",
        "!Smokes(x) v Cancer(x)", "Smokes(a1)", "Cancer(a1)", "Friends(a1,a2)"]
    assert re.fullmatch(r"\S+  EXIST y Friends\(x,y\)", lines[-2])   # unpadded, no comment
    assert lines[-1] == ""


def test_conjunction_sign_shared_clause_and_hard(learned):
    result, text = learned
    lines = text.splitlines()
    conj = lines.index(next(x for x in lines if x.endswith("  Smokes(x) ^ Cancer(x)")))
    assert lines[conj + 1].endswith("  !Smokes(a1) v !Cancer(a1)")
    assert _weight(lines[conj]) == pytest.approx(-_weight(lines[conj + 1]), rel=1e-5)
    # the clause !Smokes v Cancer comes from two formulas: each comment shows half of it
    first = lines.index(next(x for x in lines if x.endswith("  Smokes(x) => Cancer(x)")))
    assert _weight(lines[first]) == pytest.approx(_weight(lines[first + 1]) / 2, rel=1e-5)
    hard = lines.index("// Cancer(x) => Smokes(x).")
    assert lines[hard + 1] == "Smokes(a1) v !Cancer(a1)."
    assert result.clause_weights[0][2] == 10.0      # hard clauses are never learned


def test_written_file_reads_back_with_the_same_clause_weights(learned, tmp_path):
    result, _ = learned
    path = tmp_path / "out.mln"
    write_learned_mln(path, result.models[0], result)
    assert [p.name for p in tmp_path.iterdir()] == ["out.mln"]     # temp file renamed away
    back = compile_program(load_mln(path), [parse_db(DB, "t.db")], mode="infer").model
    soft = {c.literals: c.weight for c in back.clauses if not c.hard}
    original = result.models[0]
    for c, w in zip(original.clauses, result.clause_weights[0], strict=True):
        if c.hard or any(original.formulas[f].has_exist for f in c.formulas):
            continue
        key = next(k for k in soft if {(lit.predicate, lit.positive) for lit in k}
                   == {(lit.predicate, lit.positive) for lit in c.literals})
        # the shared clause is written once per formula: it is read back twice and summed
        copies = len(set(c.formulas))
        assert soft[key] == pytest.approx(copies * w, rel=1e-5)
    assert any(c.hard for c in back.clauses)
    assert np.isfinite(result.weights).all()
