"""The memory guard predicts the run's peak and refuses a blow-up before building it."""

from __future__ import annotations

import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.errors import MemoryLimitError
from hmlv.ground.compile import compile_program
from hmlv.ground.grounder import ground
from hmlv.ground.memory import BYTES_PER_CELL, BYTES_PER_LITERAL, MemoryGuard
from hmlv.infer.queries import parse_queries
from hmlv.lang.api import parse_mln


def closure(n: int) -> str:
    names = ", ".join(f"C{i}" for i in range(n))
    return f"p = {{{names}}}\nR(p, p)\n1 R(a, b) ^ R(b, c) => R(a, c)\n"


def _ground(n: int, **kwargs):
    compiled = compile_program(parse_mln(closure(n), "tc.mln"), [])
    return ground(compiled.model, compiled.evidence, queries=parse_queries("R"), **kwargs)


def test_prediction_counts_literals_and_the_largest_join():
    n = 12
    network = _ground(n)
    stats = network.stats
    # the expansion over a, b, c: n**3 rows of 3 variables and 3 literals
    assert stats["memory_largest_step"] == n ** 3 * 6
    # every grounding but those with a repeated atom keeps its 3 literals (R(a,a) ^ R(a,a)
    # => R(a,a) is a tautology, a = b or b = c repeats an atom): counted before merging
    assert len(network.lits) <= stats["memory_literals"] <= 3 * n ** 3
    assert stats["memory_estimate"] == (stats["memory_resident"]
                                        + BYTES_PER_LITERAL * stats["memory_literals"]
                                        + BYTES_PER_CELL * stats["memory_largest_step"])


def test_limit_below_the_prediction_refuses_above_lets_through():
    n = 20
    predicted = _ground(n).stats["memory_estimate"]
    with pytest.raises(MemoryLimitError, match="R\\(a,b\\) \\^ R\\(b,c\\) => R\\(a,c\\)"):
        _ground(n, mem_limit_kb=int(0.9 * predicted) // 1024)
    assert _ground(n, mem_limit_kb=int(1.5 * predicted) // 1024).n_clauses > 0


def test_guard_check_counts_the_step_as_kept():
    guard = MemoryGuard(limit_kb=1024, resident=0)
    guard.check(1000, 4, formula="f", span=None, literals=2)  # 1000*2*120 + 1000*4*16 < 1 MiB
    with pytest.raises(MemoryLimitError, match="formula 'f'"):
        guard.check(10_000, 4, formula="f", span=None, literals=2)


def test_transitive_closure_of_300_is_refused_before_it_is_built(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tc.mln").write_text(closure(300))
    (tmp_path / "empty.db").write_text("")
    result = CliRunner().invoke(main, ["infer", "-i", "tc.mln", "-e", "empty.db",
                                       "-r", "out.result", "-q", "R", "--quiet"])
    assert result.exit_code == 2, result.output
    assert "tc.mln:3:1: error: grounding formula 'R(a,b) ^ R(b,c) => R(a,c)'" in result.output
    assert "2.7e+07 ground clauses" in result.output
    assert not (tmp_path / "out.result").exists()
