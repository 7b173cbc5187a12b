"""A whole ``.mln`` program: statements of the main file and its includes, in stream order.

Alchemy reads the model and its includes as one token stream; this
module resolves ``#include`` lines the same way (working directory first, then
the including file's folder, then ``search_dirs``; a path ending ``.db`` is read
as evidence; a cycle is an error) and decides, for each lone ``P(a, b)`` line,
whether it declares ``P`` or is a formula about an already declared ``P``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

from hmlv.errors import IncludeError, MLNSyntaxError, SourceSpan
from hmlv.lang import ast
from hmlv.lang.database import Database, parse_db
from hmlv.lang.parser import DeclOrFormula, parse_statements

__all__ = ["EvidenceInclude", "Program", "build_program", "read_text"]


@dataclass(frozen=True)
class EvidenceInclude:
    """A ``.db`` file pulled in by ``#include`` (its place in the stream fixes constant order)."""

    database: Database
    span: SourceSpan | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Program:
    """A parsed ``.mln`` program.

    ``statements`` holds type, predicate and function declarations, formulas and
    :class:`EvidenceInclude` entries in stream order, with every ``#include``
    already expanded.  ``files`` lists every file read.
    """

    path: str
    statements: tuple
    files: tuple[str, ...] = ()
    _cache: dict = field(default_factory=dict, compare=False, repr=False)

    @property
    def formulas(self) -> tuple[ast.Formula, ...]:
        """The formula statements, in order."""
        return tuple(s for s in self.statements if isinstance(s, ast.Formula))

    @property
    def predicates(self) -> tuple[ast.PredicateDecl, ...]:
        """The predicate declarations, in order."""
        return tuple(s for s in self.statements if isinstance(s, ast.PredicateDecl))

    @property
    def functions(self) -> tuple[ast.FunctionDecl, ...]:
        """The function declarations, in order."""
        return tuple(s for s in self.statements if isinstance(s, ast.FunctionDecl))

    @property
    def type_decls(self) -> tuple[ast.TypeDecl, ...]:
        """The type declarations, in order."""
        return tuple(s for s in self.statements if isinstance(s, ast.TypeDecl))

    @property
    def databases(self) -> tuple[Database, ...]:
        """Evidence files pulled in by ``#include``."""
        return tuple(s.database for s in self.statements if isinstance(s, EvidenceInclude))


def read_text(path: str | os.PathLike, span: SourceSpan | None = None) -> str:
    """Read a file as text; a missing or unreadable file is an :class:`IncludeError`."""
    try:
        with open(path, encoding="utf-8", errors="replace") as handle:
            return handle.read()
    except IsADirectoryError:
        raise IncludeError(f'"{path}" is a directory, not a file', span) from None
    except OSError as exc:
        raise IncludeError(f'failed to open file "{path}": {exc.strerror}', span) from None


def _resolve(include: ast.Include, including: Path | None, search_dirs) -> Path:
    candidates = [Path(include.path)]
    if including is not None and not Path(include.path).is_absolute():
        candidates.append(including.parent / include.path)
    candidates.extend(Path(d) / include.path for d in search_dirs)
    for candidate in candidates:
        try:
            if candidate.is_file():
                return candidate
        except OSError:  # a name too long for the file system, say: not found either
            continue
    raise IncludeError(f'failed to open file "{include.path}"', include.span)


class _Builder:
    def __init__(self, search_dirs) -> None:
        self.search_dirs = tuple(search_dirs or ())
        self.statements: list = []
        self.files: list[str] = []
        self.declared: dict[str, ast.PredicateDecl] = {}
        self.stack: list[str] = []

    def add_text(self, text: str, path: str, real: Path | None) -> None:
        key = str(real.resolve()) if real is not None else path
        self.stack.append(key)
        self.files.append(path)
        for statement in parse_statements(text, path):
            if isinstance(statement, ast.Include):
                self.include(statement, real)
            elif isinstance(statement, DeclOrFormula):
                self.statements.append(self.resolve(statement))
            else:
                if isinstance(statement, ast.PredicateDecl):
                    self.declared[statement.name] = statement
                self.statements.append(statement)
        self.stack.pop()

    def include(self, statement: ast.Include, including: Path | None) -> None:
        target = _resolve(statement, including, self.search_dirs)
        key = str(target.resolve())
        if key in self.stack:
            chain = " -> ".join([*self.stack[self.stack.index(key) :], key])
            raise IncludeError(f"include cycle: {chain}", statement.span)
        text = read_text(target, statement.span)
        if str(target).endswith(".db"):
            self.files.append(str(target))
            self.statements.append(
                EvidenceInclude(parse_db(text, str(target)), span=statement.span)
            )
        else:
            self.add_text(text, str(target), target)

    def resolve(self, item: DeclOrFormula):
        atom = item.atom
        if atom.predicate in self.declared:
            if any(item.unique):
                raise MLNSyntaxError(f"predicate '{atom.predicate}' is already declared", atom.span)
            return ast.Formula(atom, span=item.span)
        decl = ast.PredicateDecl(
            atom.predicate,
            tuple(arg.name for arg in atom.args),
            item.unique,
            span=atom.span,
        )
        self.declared[decl.name] = decl
        return decl


def build_program(
    text: str, path: str = "<string>", *, real_path: Path | None = None, search_dirs=None
) -> Program:
    """Parse ``text`` (the file ``path``) and everything it includes into a :class:`Program`."""
    builder = _Builder(search_dirs)
    builder.add_text(text, path, real_path)
    return Program(path, tuple(builder.statements), tuple(builder.files))
