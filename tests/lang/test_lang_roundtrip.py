"""Writer round trip: parse(write(parse(x))) == parse(x), on hypothesis-generated formulas."""

from __future__ import annotations

from hypothesis import given, settings
from hypothesis import strategies as st
from lang_helpers import shared_path

from hmlv.lang.api import load_mln, parse_mln
from hmlv.lang.writer import write_program

DECLS = 't = {A1, B2, "s", C3}\nn = {1, ..., 3}\nP(t)\nQ(t, t)\nR\nperson f(t)\nN(n, n)\n'

variables = st.sampled_from(["x", "y", "z", "-w", "_v"])
constants = st.sampled_from(["A1", "B2", '"s"'])
terms = st.one_of(variables, constants)


@st.composite
def atoms(draw):
    kind = draw(st.integers(0, 6))
    star = ""  # `*` under `!` is an error; stars are round-tripped at top level below
    if kind == 0:
        return f"{star}P({draw(terms)})"
    if kind == 1:
        return f"{star}Q({draw(terms)}, {draw(terms)})"
    if kind == 2:
        return f"{star}R"
    if kind == 3:
        op = draw(st.sampled_from(["=", "!=", ">", "<", ">=", "<="]))
        return f"{draw(terms)} {op} {draw(terms)}"
    if kind == 4:
        return f"P(f({draw(terms)}))"
    if kind == 5:
        return f"N({draw(st.sampled_from(['1', '2', 'x']))}, +y)"
    return f"N(x {draw(st.sampled_from(['+', '-', '*', '/', '%']))} {draw(terms)}, x * 2 + y)"


def sentences():
    def extend(children):
        binary = st.tuples(
            children, st.sampled_from([" v ", " ^ ", " => ", " <=> ", " ^\n  ", " v\n"]), children
        ).map(lambda t: t[0] + t[1] + t[2])
        return st.one_of(
            binary,
            children.map(lambda s: f"({s})"),
            children.map(lambda s: f"[{s}]"),
            children.map(lambda s: f"!({s})"),
            st.tuples(st.sampled_from(["EXIST", "forall", "Exist"]), variables, children).map(
                lambda t: f"{t[0]} {t[1]} {t[2]}"
            ),
        )

    return st.recursive(atoms(), extend, max_leaves=6)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.tuples(st.sampled_from(["1.5 ", "-2 ", "3e-2 ", "", "0.5. "]), sentences()),
        min_size=1,
        max_size=4,
    )
)
def test_round_trip(formulas):
    lines = []
    for weight, sentence in formulas:
        lines.append(f"{weight}{sentence}" if weight else f"{sentence}.")
    first = parse_mln(DECLS + "\n".join(lines) + "\n")
    second = parse_mln(write_program(first))
    assert second.statements == first.statements


def test_round_trip_of_the_shared_files(monkeypatch):
    folder = shared_path("compat")
    for case in sorted(folder.glob("[0-9]*")):
        monkeypatch.chdir(case)
        first = load_mln("prog.mln")
        assert parse_mln(write_program(first)).statements == first.statements


def test_precedence_is_kept_by_the_writer():
    program = parse_mln(DECLS + "1 (P(x) v P(y)) ^ R => (R <=> P(z))\n1 !(EXIST x P(x)) ^ R\n")
    text = write_program(program)
    assert "(P(x) v P(y)) ^ R => (R <=> P(z))" in text
    assert "!(EXIST x P(x)) ^ R" in text


def test_round_trip_of_stars_plus_and_functions():
    text = DECLS + "1 *P(x) v *Q(x, +y)\nperson g(t, t)\n2 P(g(f(x), A1)) => R\n"
    first = parse_mln(text)
    assert parse_mln(write_program(first)).statements == first.statements
