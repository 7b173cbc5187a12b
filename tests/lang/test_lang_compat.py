"""Every compat case: `hmlv check` exit status, and clause sets against Alchemy's logs."""

from __future__ import annotations

import re

import pytest
from lang_helpers import SHARED, run_cli, shared_path

from hmlv.ground._summary import format_clause, format_weight
from hmlv.ground.compile import compile_program
from hmlv.lang.api import load_db, load_mln

CASES = sorted(p.name for p in (SHARED / "compat").glob("[0-9]*")) if SHARED.exists() else []

# hmlv's own answer where EXPECT says Alchemy's is wrong (Q5: `<=` means <=; Q8: functions)
OWN_ANSWERS = {
    "14-internal-compare": {
        "0.75 Bigger(a1,a2) v !(a1 > a2)",
        "0.75 !Bigger(a1,a2) v a1 > a2",
        "1 !Bigger(a1,a2) v !(a1 <= a2)",
    },
    "40-function-db": {"1.5 !isReturnValueOfmotherOf(a1,a2) v Smokes(a2) v !Smokes(a1)"},
    "41-internal-untyped-error": {"1 Bigger(a1,a2) v !(a1 > a2)"},
}


def _alchemy_clauses(case: str) -> set[str]:
    log = shared_path("compat", case, "alchemy.bp.log").read_text()
    return {m.group(1) for m in re.finditer(r"^idx \d+: (.+)$", log, re.M)}


def _expect(case: str) -> str:
    """The verdicts of a case's EXPECT file (comment lines left out)."""
    text = shared_path("compat", case, "EXPECT").read_text()
    return "\n".join(line for line in text.splitlines() if not line.startswith("#"))


@pytest.mark.parametrize("case", CASES)
def test_check_exit_status(case, monkeypatch):
    monkeypatch.chdir(shared_path("compat", case))
    result = run_cli(["check", "prog.mln", "-e", "ev.db"])
    if re.search(r":\s*reject\b", _expect(case)):
        assert result.exit_code == 2
        assert re.match(r"prog\.mln:\d+:\d+: error: ", result.stderr)
    else:
        assert result.exit_code == 0, result.stderr
        assert "formulas (" in result.stdout


@pytest.mark.parametrize("case", CASES)
def test_clauses_match_alchemy_log(case, monkeypatch):
    if re.search(r":\s*reject\b", _expect(case)):
        pytest.skip("Alchemy rejects this case")
    monkeypatch.chdir(shared_path("compat", case))
    program = load_mln("prog.mln")
    model = compile_program(program, [load_db("ev.db")]).model
    ours = {f"{format_weight(c.weight)} {format_clause(model, c)}" for c in model.clauses}
    expected = OWN_ANSWERS.get(case) or _alchemy_clauses(case)
    assert ours == expected


def test_missing_weight_is_located(monkeypatch):
    monkeypatch.chdir(shared_path("compat", "34-missing-weight-error"))
    result = run_cli(["check", "prog.mln", "-e", "ev.db"])
    assert result.exit_code == 2
    first = result.stderr.splitlines()[0]
    assert first == "prog.mln:7:1: error: a weight or full stop must be specified for: Cancer(x)"
    # the CLI accepts it when reading as learnwts does
    learn = run_cli(["check", "prog.mln", "-e", "ev.db", "--learn"])
    assert learn.exit_code == 0
    assert "0  Cancer(a1)" in learn.stdout


def test_function_values_become_evidence(monkeypatch):
    monkeypatch.chdir(shared_path("compat", "40-function-db"))
    program = load_mln("prog.mln")
    result = compile_program(program, [load_db("ev.db")])
    person = result.model.types["person"]
    rv = result.evidence.by_predicate["isReturnValueOfmotherOf"]
    pairs = {(person.constants[a], person.constants[b]) for a, b in rv.true}
    assert pairs == {("Anna", "Bob"), ("Anna", "Carl"), ("Bob", "Anna")}
    assert result.model.predicates[0].function == "motherOf"


def test_domain_order_formula_constant_before_evidence(monkeypatch):
    monkeypatch.chdir(shared_path("compat", "29-types-from-constants"))
    program = load_mln("prog.mln")
    db = load_db("ev.db")
    model = compile_program(program, [db]).model
    constants = model.types["person"].constants
    assert constants[0] == "Gina"
    first_db = [a for atom in db.atoms for a in atom[1]]
    assert list(constants[1:]) == list(dict.fromkeys(c for c in first_db if c != "Gina"))


@pytest.mark.parametrize("case", CASES)
def test_formula_texts_match_alchemys_formula_strings(case, monkeypatch):
    """``FormulaInfo.text`` is printed the way Alchemy prints ``formula i: ...``."""
    if re.search(r":\s*reject\b", _expect(case)) or case.startswith(("17-", "40-", "41-")):
        pytest.skip("rejected, or Alchemy prints the formula before + expansion / rewriting")
    monkeypatch.chdir(shared_path("compat", case))
    log = shared_path("compat", case, "alchemy.bp.log").read_text()
    expected = re.findall(r"^formula \d+: (.+)$", log, re.M)
    model = compile_program(load_mln("prog.mln"), [load_db("ev.db")]).model
    assert [f.text for f in model.formulas] == expected
