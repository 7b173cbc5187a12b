"""Fast paths of start-up, parsing, compiling and writing give the general paths' results."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
from compile_compare import assert_same_compilation

from hmlv.errors import HmlvError
from hmlv.ground import compile as compiling
from hmlv.infer.api import infer_network, load_model
from hmlv.infer.output import atom_names, bp_lines
from hmlv.lang import database
from hmlv.lang.api import parse_db, parse_mln

MLN = textwrap.dedent("""\
    person = {Ann, Bob}
    Smokes(person)
    Friends(person, person)
    Cancer(person)
    Rain
    1.5 Smokes(x) => Cancer(x)
    0.8 Friends(x, y) ^ Smokes(x) => Smokes(y)
    0.3 Rain => Smokes(x)
    """)

DB_STRICT = "Smokes(Ann)\n!Smokes(Cid)\nFriends(Ann, Bob)\nFriends(Bob,Cid)\n?Cancer(Dan)\nRain\n"
DB_LOOSE = ("Smokes(Ann)\n\n// a comment\n  !Smokes(Cid)  \nFriends( Ann , Bob )\n"
            "?Cancer(Dan) // unknown\nRain\n")


def _general_db(monkeypatch, text):
    with monkeypatch.context() as m:
        m.setattr(database, "_strict_atoms", lambda *args: None)
        return parse_db(text, "ev.db")


@pytest.mark.parametrize("text", [DB_STRICT, DB_STRICT.rstrip("\n"), DB_LOOSE,
                                  "Smokes(Ann)\nSmokes(Ann)\n", "Friends(Ann,  Bob)\n", "\n"])
def test_strict_db_scan_equals_line_by_line(monkeypatch, text):
    fast = parse_db(text, "ev.db")
    assert fast == _general_db(monkeypatch, text)
    assert fast.atoms == _general_db(monkeypatch, text).atoms


def test_strict_db_scan_positions():
    db = parse_db(DB_STRICT, "ev.db")
    assert [(a[0], a[1], a[2], a[3], a[4]) for a in db.atoms][:3] == [
        ("Smokes", ("Ann",), database.TRUE, 1, 1),
        ("Smokes", ("Cid",), database.FALSE, 2, 1),
        ("Friends", ("Ann", "Bob"), database.TRUE, 3, 1)]
    assert db.atoms[4][2] == database.UNKNOWN and db.atoms[5][1] == ()


def _compile(monkeypatch, text, general):
    program = parse_mln(MLN, "prog.mln")
    db = parse_db(text, "ev.db")
    with monkeypatch.context() as m:
        if general:
            m.setattr(compiling, "_evidence_fast", lambda *args: None)
            m.setattr(compiling, "_add_db_constants_fast", lambda *args: False)
        return compiling.compile_program(program, [db])


@pytest.mark.parametrize("text", [DB_STRICT, DB_LOOSE, "Smokes(Bob)\n!Smokes(Bob)\n",
                                  "Friends(Eve, Ann)\nSmokes(Fay)\nFriends(Fay, Gus)\n"])
def test_column_compile_equals_atom_by_atom(monkeypatch, text):
    fast = _compile(monkeypatch, text, general=False)
    slow = _compile(monkeypatch, text, general=True)
    assert_same_compilation(fast, slow)


def test_new_constants_in_order_of_first_appearance(monkeypatch):
    out = _compile(monkeypatch, "Friends(Eve, Ann)\nSmokes(Fay)\nFriends(Fay, Gus)\n", False)
    assert out.model.types["person"].constants == ("Ann", "Bob", "Eve", "Fay", "Gus")


@pytest.mark.parametrize("text", ["Smoke(Ann)\n", "Friends(Ann)\n",
                                  "Smokes(Ann)\nSmokes(Ann, Bob)\n"])
def test_bad_lines_report_the_same_location(monkeypatch, text):
    messages = []
    for general in (False, True):
        with pytest.raises(HmlvError) as info:
            _compile(monkeypatch, text, general)
        messages.append(str(info.value))
    assert messages[0] == messages[1]
    assert "ev.db:" in messages[0]


def test_atom_names_and_bp_lines(tmp_path):
    (tmp_path / "p.mln").write_text(MLN)
    (tmp_path / "e.db").write_text("Smokes(Ann)\nFriends(Ann, Bob)\n")
    model, evidence = load_model([str(tmp_path / "p.mln")], [str(tmp_path / "e.db")])
    network, result = infer_network(model, evidence, "Smokes,Cancer,Rain", "bp", prune=False)
    ids = network.var_atom
    # reference: one atom at a time through the arithmetic index
    want = []
    for atom in ids.tolist():
        p, args = network.atoms.decode_one(atom)
        pred = model.predicates[p]
        names = [model.types[t].constants[i] for t, i in zip(pred.arg_types, args, strict=True)]
        want.append(f"{pred.name}({','.join(names)})" if names else pred.name)
    assert atom_names(network, ids) == want
    # fewer atoms than constants takes the other branch: the same text
    for i in range(len(ids)):
        assert atom_names(network, ids[i:i + 1]) == want[i:i + 1]
    assert atom_names(network, ids[::-1]) == want[::-1]
    lines = bp_lines(network, result.marginals, result.query_marginals,
                     query_names=result.query_atoms)
    assert lines == bp_lines(network, result.marginals, result.query_marginals)
    assert "Rain" in [line.split()[0] for line in lines]
    assert {line.split()[0] for line in lines} >= {"Cancer(Ann)", "Cancer(Bob)", "Smokes(Bob)"}


def test_bp_command_imports_no_heavy_modules(tmp_path):
    (tmp_path / "p.mln").write_text(MLN)
    (tmp_path / "e.db").write_text("Smokes(Ann)\nFriends(Ann, Bob)\n")
    code = ("import sys\n"
            "from hmlv.cli import main\n"
            "try:\n"
            "    main(['infer', '-i', 'p.mln', '-e', 'e.db', '-r', 'out.result', '-q',\n"
            "          'Cancer', '-bp', '--quiet'])\n"
            "except SystemExit:\n"
            "    pass\n"
            "print(sorted(m for m in ('numba', 'scipy', 'cv2', 'matplotlib', 'tqdm') "
            "if m in sys.modules))\n")
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, check=True)
    assert done.stdout.strip().splitlines()[-1] == "[]"
    lines = (tmp_path / "out.result").read_text().splitlines()
    # BP prints every network atom, the hidden Rain too (Smokes is closed world here)
    assert sorted(line.split()[0] for line in lines) == ["Cancer(Ann)", "Cancer(Bob)", "Rain"]
    assert lines[0] == "Cancer(Ann) 0.817574"


def test_name_value_lines_format_like_cpp_streams():
    from hmlv.infer.output import name_value_lines

    values = [0.5, 1e-06, 0.817574123, float("nan"), 0.5, -0.0, 0.0, 1 / 3, 12345678.0,
              float("inf"), 0.9999996]
    names = [f"A{i}" for i in range(len(values))]
    assert name_value_lines(names, values) == [
        "A0 0.5", "A1 1e-06", "A2 0.817574", "A3 nan", "A4 0.5", "A5 -0", "A6 0",
        "A7 0.333333", "A8 1.23457e+07", "A9 inf", "A10 1"]
    assert name_value_lines([], []) == []
