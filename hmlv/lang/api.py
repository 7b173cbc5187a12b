"""Public entry points of the language layer: read ``.mln`` and ``.db`` files.

>>> from hmlv.lang.api import parse_mln
>>> program = parse_mln("person = {Anna, Bob}\\nSmokes(person)\\n1.5 Smokes(x)\\n")
>>> [f.weight for f in program.formulas]
[1.5]
"""

from __future__ import annotations

import os
from pathlib import Path

from hmlv.lang.database import Database
from hmlv.lang.database import parse_db as _parse_db
from hmlv.lang.program import Program, build_program, read_text

__all__ = ["load_mln", "load_db", "parse_mln", "parse_db", "Program", "Database"]


def parse_mln(text: str, path: str = "<string>", *, search_dirs=None) -> Program:
    """Parse ``.mln`` text; ``#include`` paths resolve against the working directory first.

    Raises
    ------
    MLNSyntaxError, IncludeError
        Located at the offending line and column.
    """
    return build_program(text, path, search_dirs=search_dirs)


def load_mln(path: str | os.PathLike, *, search_dirs=None) -> Program:
    """Read an ``.mln`` file and everything it includes.

    ``#include "f"`` is looked up as Alchemy does, relative to the working
    directory, then relative to the including file's folder, then in each of
    ``search_dirs``.  An included ``.db`` file becomes part of the program's
    evidence (:attr:`Program.databases`).

    Raises
    ------
    IncludeError
        A missing file or an include cycle.
    MLNSyntaxError, DBSyntaxError
        Located syntax errors.
    """
    text = read_text(path)
    return build_program(text, str(path), real_path=Path(path), search_dirs=search_dirs)


def parse_db(text: str, path: str = "<string>") -> Database:
    """Parse ``.db`` evidence text (see :mod:`hmlv.lang.database`)."""
    return _parse_db(text, path)


def load_db(path: str | os.PathLike, program: Program | None = None) -> Database:
    """Read a ``.db`` evidence file.

    ``program`` is accepted for symmetry with Alchemy's command line (evidence is
    read against a model); names are checked against it when the model is
    compiled (:func:`hmlv.ground.compile.compile_program`).
    """
    return _parse_db(read_text(path), str(path))
