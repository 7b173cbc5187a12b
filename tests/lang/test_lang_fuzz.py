"""Mutated valid files: only HmlvError ever escapes from parsing and compiling."""

from __future__ import annotations

import re

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hmlv.errors import HmlvError
from hmlv.ground.compile import compile_program
from hmlv.lang.api import parse_db, parse_mln

MLN = """/* a model */
person = {Anna, Bob, "c d"}
num = {1, ..., 3}
Smokes(person)
Friends(person, person)
Wears(person, num!)
person motherOf(person)
Alarm
1.5 Smokes(x) => Cancer(x) v EXIST y Friends(x, y)
-0.5 Friends(x,y) ^ Smokes(x) =>
  Smokes(y)
Smokes(x) ^ !Friends(x, Anna).
2 x = y v x != y => Friends(x, y)
1 Wears(x, +n) v *Smokes(x) v Alarm
0.3 Smokes(motherOf(x)) <=> FORALL z Friends(z, x)
1 Wears(x, n) ^ n > 1 ^ greaterThanEq(n, 2) v Wears(x, succ(n)) v Wears(x, n * 2 % 3)
""".replace("Cancer(x) v ", "")

DB = """Smokes(Anna)
!Friends(Anna, Bob)  // comment
?Smokes(Bob)
Wears(Anna, 2)
Anna = motherOf(Bob)
Alarm
"""

TOKENS = re.compile(r"\w+|[^\w\s]|\s+")
ALPHABET = "()!?,.v^=<>+*-\"{}[]#/ \n\tAaxZ019e_'@|"


@st.composite
def mutated(draw, base: str):
    text = base
    for _ in range(draw(st.integers(1, 3))):
        kind = draw(st.integers(0, 4))
        if not text:
            break
        i = draw(st.integers(0, len(text) - 1))
        if kind == 0:  # delete characters
            j = draw(st.integers(i, min(len(text), i + 3)))
            text = text[:i] + text[j + 1 :]
        elif kind == 1:  # insert a character
            text = text[:i] + draw(st.sampled_from(ALPHABET)) + text[i:]
        elif kind == 2:  # swap two characters
            j = draw(st.integers(0, len(text) - 1))
            chars = list(text)
            chars[i], chars[j] = chars[j], chars[i]
            text = "".join(chars)
        else:  # delete, duplicate or swap tokens
            tokens = TOKENS.findall(text)
            a = draw(st.integers(0, len(tokens) - 1))
            b = draw(st.integers(0, len(tokens) - 1))
            if kind == 3:
                tokens[a], tokens[b] = tokens[b], tokens[a]
            elif draw(st.booleans()):
                del tokens[a]
            else:
                tokens.insert(a, tokens[b])
            text = "".join(tokens)
    return text


def _compile(mln: str, db: str) -> None:
    for mode in ("infer", "learn"):
        compile_program(
            parse_mln(mln, "f.mln"), [parse_db(db, "f.db")], mode=mode, add_unit_clauses=True
        )


def test_the_unmutated_files_compile():
    _compile(MLN, DB)


@settings(max_examples=1500, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated(MLN))
def test_mutated_mln_raises_only_hmlv_errors(text):
    try:
        _compile(text, DB)
    except HmlvError as error:
        assert error.span is None or error.span.line >= 1


@settings(max_examples=600, deadline=None, suppress_health_check=list(HealthCheck))
@given(mutated(DB))
def test_mutated_db_raises_only_hmlv_errors(text):
    try:
        _compile(MLN, text)
    except HmlvError as error:
        assert error.span is None or error.span.line >= 1
