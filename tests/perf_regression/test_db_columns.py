"""The numpy scan of strict ``.db`` files gives the per-line parser's atoms, spans and model."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest
from compile_compare import assert_same_compilation
from hypothesis import given, settings
from hypothesis import strategies as st

from hmlv.errors import HmlvError
from hmlv.ground import compile as compiling
from hmlv.lang import database
from hmlv.lang.api import parse_db, parse_mln


def _scanned(monkeypatch, text):
    with monkeypatch.context() as m:
        m.setattr(database, "_SCAN_MIN_CHARS", 0)
        db = parse_db(text, "ev.db")
    return db


def _per_line(monkeypatch, text):
    with monkeypatch.context() as m:
        m.setattr(database, "_strict_columns", lambda *args: None)
        m.setattr(database, "_strict_atoms", lambda *args: None)
        return parse_db(text, "ev.db")


# names that share their first 8 or 16 bytes, quotes and dashes, one-letter names
LONG = ["isPerpendicular", "isPerpendicularTo", "isPerpendicularTwo", "suitableSize"]
CASES = [
    "Smokes(Ann)\n!Smokes(Cid)\nFriends(Ann, Bob)\nFriends(Bob,Cid)\n?Cancer(Dan)\nRain\n",
    "Smokes(Ann)\nRain",
    "".join(f"{p}(L{i},L{j})\n" for i in range(4) for j in range(3) for p in LONG),
    "A(Region_0000000001)\nA(Region_0000000002)\n!A(Region_00000000010)\nB\n?B\nA(R)\n",
    "p(X'1, Y-2)\nq_x(X'1)\n-r(Y-2,X'1,  Z)\n",
    "P(A)\nP(A,B)\n",  # arity varies: not scanned
    "P(A)\n\nP(B)\n",  # blank line: not scanned
    "P(A) // c\n",
    "P(1)\n",
]


@pytest.mark.parametrize("text", CASES)
def test_scan_equals_per_line_parse(monkeypatch, text):
    scanned, slow = _scanned(monkeypatch, text), _per_line(monkeypatch, text)
    assert scanned == slow
    assert scanned.atoms == slow.atoms
    assert scanned.lines == slow.lines
    for line in range(len(slow.lines) + 2):
        assert _scanned(monkeypatch, text).span(line, 1) == slow.span(line, 1)


def test_scan_builds_columns_without_atoms(monkeypatch):
    text = "Friends(Ann, Bob)\n!Smokes(Bob)\nFriends(Bob,Ann)\n?Smokes(Ann)\n"
    db = _scanned(monkeypatch, text)
    assert db._atoms is None and db._lines is None
    cols = db.columns
    assert list(cols.predicates) == ["Friends", "Smokes"]
    friends = cols.predicates["Friends"]
    names = np.array(cols.constants, dtype=object)[friends.args].tolist()
    assert names == [["Ann", "Bob"], ["Bob", "Ann"]]
    assert friends.index.tolist() == [0, 2] and friends.line.tolist() == [1, 3]
    smokes = cols.predicates["Smokes"]
    assert smokes.truth.tolist() == [database.FALSE, database.UNKNOWN]
    assert smokes.index.tolist() == [1, 3]


def test_mixed_arity_file_is_not_columnar(monkeypatch):
    db = _scanned(monkeypatch, "P(A)\nP(A,B)\n")
    assert db.columns is None
    assert [a[1] for a in db.atoms] == [("A",), ("A", "B")]


_UPPER = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
_TAIL = _UPPER + "abcxyz0123456789_'-"
const_st = st.builds(lambda a, b: a + b, st.sampled_from(_UPPER),
                     st.text(alphabet=_TAIL, max_size=19))
pred_st = st.sampled_from(["p", "isLine", "isPerpendicular", "isPerpendicularX", "Q", "r_-'"])


@st.composite
def strict_files(draw):
    arity = {p: draw(st.integers(0, 3)) for p in
             ["p", "isLine", "isPerpendicular", "isPerpendicularX", "Q", "r_-'"]}
    consts = draw(st.lists(const_st, min_size=1, max_size=8, unique=True))
    lines = []
    for _ in range(draw(st.integers(1, 40))):
        p = draw(pred_st)
        sign = draw(st.sampled_from(["", "", "!", "?"]))
        args = [draw(st.sampled_from(consts)) for _ in range(arity[p])]
        sep = draw(st.sampled_from([",", ", "]))
        lines.append(sign + p + (f"({sep.join(args)})" if args else ""))
    return "\n".join(lines) + draw(st.sampled_from(["", "\n"]))


@settings(max_examples=150, deadline=None)
@given(strict_files())
def test_scan_equals_per_line_parse_on_random_files(text):
    with pytest.MonkeyPatch.context() as m:
        m.setattr(database, "_SCAN_MIN_CHARS", 0)
        scanned = parse_db(text, "ev.db")
        assert scanned.columns is not None
        m.setattr(database, "_strict_columns", lambda *args: None)
        m.setattr(database, "_strict_atoms", lambda *args: None)
        slow = parse_db(text, "ev.db")
    assert scanned.atoms == slow.atoms
    # the columns say the same as the atoms
    names = np.array(scanned.columns.constants, dtype=object)
    for pred, pc in scanned.columns.predicates.items():
        for k, i in enumerate(pc.index.tolist()):
            atom = slow.atoms[i]
            assert atom[0] == pred and atom[2] == pc.truth[k] and atom[3] == pc.line[k]
            assert tuple(names[pc.args[k]].tolist()) == atom[1]


MLN = textwrap.dedent("""\
    line = {L0}
    isLine(line)
    isPerpendicular(line, line)
    isPerpendicularX(line, line)
    lstructure(line, line)
    Rain
    1.5 isLine(a) ^ isPerpendicular(a, b) => lstructure(a, b)
    0.5 isPerpendicularX(a, b) => lstructure(b, a)
    0.3 Rain => isLine(a)
    """)


def _compile(monkeypatch, text, general):
    with monkeypatch.context() as m:
        m.setattr(database, "_SCAN_MIN_CHARS", 0)
        program = parse_mln(MLN, "prog.mln")
        db = parse_db(text, "ev.db")
        if general:
            m.setattr(compiling, "_evidence_fast", lambda *args: None)
            m.setattr(compiling, "_add_db_constants_fast", lambda *args: False)
        return compiling.compile_program(program, [db, parse_db("isLine(L9)\n", "b.db")])


@pytest.mark.parametrize("text", [
    "isLine(L3)\nisPerpendicular(L3, L1)\n!isPerpendicularX(L2,L3)\n?isLine(L0)\nRain\n",
    "isPerpendicularX(L5,L4)\nisLine(L4)\nisLine(L6)\nisPerpendicular(L7,L5)\n",
    "".join(f"isPerpendicular(L{i},L{(3 * i) % 7})\n" for i in range(7)) + "isLine(L2)\n",
])
def test_scanned_compile_equals_atom_by_atom(monkeypatch, text):
    fast = _compile(monkeypatch, text, general=False)
    slow = _compile(monkeypatch, text, general=True)
    assert_same_compilation(fast, slow)


@pytest.mark.parametrize("text", ["isLine(L1)\nisLine(L1)\n", "isLine(L1)\nisLine(L1, L2)\n",
                                  "isLin(L1)\n", "Rain\n!Rain\n"])
def test_scanned_bad_or_repeated_lines_take_the_general_path(monkeypatch, text):
    outcomes = []
    for general in (False, True):
        try:
            out = _compile(monkeypatch, text, general)
            outcomes.append(("ok", out.warnings,
                             {k: (v.true.tolist(), v.false.tolist())
                              for k, v in out.evidence.by_predicate.items()}))
        except HmlvError as exc:
            outcomes.append(("error", str(exc)))
    assert outcomes[0] == outcomes[1]
    assert "ev.db:1" in str(outcomes[0]) or "ev.db:2" in str(outcomes[0])


# --- the numpy check of the form accepts exactly what the whole-text pattern does -------

_SIGNS = ["", "!", "?", "!!", " ", "?!", "\t"]
_NAMES = ["P", "p", "_x", "-q", "Pa'b-c_", "9a", "'a", "", "P Q", "é"]
_ARGS = ["", "(A)", "(A,B)", "(A, B)", "(A-b'c)", "(A, B, C)", "()", "(A,  B)", "( A)",
         "(A )", "(a)", "(A,)", "(,A)", "(A))", "((A)", "(1)", "(A,\tB)", "(A)(B)", "(A!)",
         "(?A)", "(A,B", "A)", "(A,b)", "(A,_B)", "(A,,B)", "(A, ,B)"]
_TAILS = ["", " ", "//c", "\t", "!", ",", "B", "(B)", ")", "?"]
_LINES = [a + b + c + d for a in _SIGNS for b in _NAMES for c in _ARGS for d in _TAILS]


def _uniform_arity(text: str) -> bool:
    arities: dict[str, set[int]] = {}
    for line in text.split("\n"):
        if line:
            name, _, rest = line.lstrip("!?").partition("(")
            arities.setdefault(name, set()).add(rest.count(",") + 1 if rest else 0)
    return all(len(a) == 1 for a in arities.values())


def _check_form(text: str) -> None:
    body = text if text.endswith("\n") else text + "\n"
    by_pattern = body != "\n" and database._STRICT_TEXT.fullmatch(body) is not None
    scanned = database._strict_columns(text)
    assert (scanned is not None) == (by_pattern and _uniform_arity(body)), text
    if scanned is not None:
        with pytest.MonkeyPatch.context() as m:
            m.setattr(database, "_strict_columns", lambda *args: None)
            m.setattr(database, "_strict_atoms", lambda *args: None)
            slow = parse_db(text, "ev.db")
        assert database._atoms_of_columns(scanned) == slow.atoms


def test_numpy_form_check_equals_the_pattern_on_every_line_shape():
    # every combination of sign, name, arguments and tail, valid or a near miss
    lines = _LINES
    assert len(lines) > 15000
    valid = [line for line in lines if database._STRICT_TEXT.fullmatch(line + "\n")]
    assert 0 < len(valid) < len(lines) // 4
    for line in lines:
        _check_form(line)


def test_numpy_form_check_equals_the_pattern_on_files():
    rng = np.random.default_rng(7)
    valid = [line for line in _LINES if database._STRICT_TEXT.fullmatch(line + "\n")]
    for _ in range(400):
        lines = [valid[i] for i in rng.integers(0, len(valid), rng.integers(1, 6))]
        if rng.random() < 0.5:  # one near miss somewhere
            lines[rng.integers(0, len(lines))] = _LINES[rng.integers(0, len(_LINES))]
        _check_form("\n".join(lines) + ["", "\n", "\n\n"][rng.integers(0, 3)])


@settings(max_examples=300, deadline=None)
@given(st.text(alphabet="PQab9_'-!?(), \n", max_size=40))
def test_numpy_form_check_equals_the_pattern_on_random_text(text):
    _check_form(text)


def test_scanned_database_pickles_and_stays_frozen(monkeypatch):
    import dataclasses
    import pickle

    text = "".join(f"Friends(P{i}, P{(5 * i) % 11})\n" for i in range(11)) + "!Smokes(P3)\n"
    db = _scanned(monkeypatch, text)
    again = pickle.loads(pickle.dumps(db))
    assert again == db and hash(again) == hash(db)
    assert again.atoms == _per_line(monkeypatch, text).atoms
    assert again.span(12, 1).source_line == "!Smokes(P3)"
    with pytest.raises(dataclasses.FrozenInstanceError):
        db.path = "other.db"
