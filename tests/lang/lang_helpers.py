"""Shared helpers of the language tests."""

from __future__ import annotations

from pathlib import Path

import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.ground._summary import format_clause, format_weight
from hmlv.ground.compile import compile_program
from hmlv.lang.api import parse_db, parse_mln

SHARED = (Path(__file__).resolve().parents[2].parent / "shared").resolve()


def shared_path(*parts: str) -> Path:
    """Path inside ``../shared``; skips the calling test when it is absent."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is absent (../shared is only in the developers' and CI's checkout)")
    return path


def clause_lines(text: str, db: str = "", **options) -> list[str]:
    """``"w clause"`` lines (Alchemy's log format) of a model given as text."""
    program = parse_mln(text)
    databases = [parse_db(db)] if db else []
    model = compile_program(program, databases, **options).model
    return [f"{format_weight(c.weight)} {format_clause(model, c)}" for c in model.clauses]


def compiled(text: str, db: str = "", **options):
    """The :class:`Compiled` result of a model given as text."""
    databases = [parse_db(db, "ev.db")] if db else []
    return compile_program(parse_mln(text, "prog.mln"), databases, **options)


def run_cli(args: list[str]):
    """Run the hmlv command line in-process; return the click result."""
    return CliRunner().invoke(main, args, catch_exceptions=False)
