"""Alchemy's query syntax: the ``-q`` list and the ``-f`` file (language reference §7).

``-q`` items are separated by commas outside parentheses.  An item is a
predicate name (every grounding), an atom with constants and/or variables
(``Friends(Anna,x)``), a ground atom, or a conjunction of ground atoms joined
by ``^`` (``Smokes(Anna)^!Cancer(Anna)``), whose probability is reported as a
query formula.  ``-f`` names a file of ground query atoms, one per line
(``//`` comments and blank lines allowed).
"""

from __future__ import annotations

import re
from pathlib import Path

from hmlv.errors import ConfigError, InputError, SourceSpan
from hmlv.ground.query_items import QueryAtom, QueryItem

__all__ = ["parse_queries", "parse_query_file", "split_top_level"]

_ATOM = re.compile(r"\s*(!?)\s*([A-Za-z_][A-Za-z0-9_'\-]*)\s*(?:\((.*)\))?\s*$")


def split_top_level(text: str, sep: str = ",") -> list[tuple[str, int]]:
    """Split ``text`` at ``sep`` outside parentheses and quotes: ``(piece, 0-based column)``."""
    pieces: list[tuple[str, int]] = []
    depth = 0
    quoted = False
    start = 0
    for i, ch in enumerate(text):
        if ch == '"':
            quoted = not quoted
        elif not quoted and ch == "(":
            depth += 1
        elif not quoted and ch == ")":
            depth -= 1
        elif not quoted and depth == 0 and ch == sep:
            pieces.append((text[start:i], start))
            start = i + 1
    pieces.append((text[start:], start))
    return pieces


def _atom(text: str, column: int, path: str, line: int, source: str) -> QueryAtom:
    stripped = text.strip()
    lead = len(text) - len(text.lstrip())
    span = SourceSpan(path, line, column + lead + 1, column + lead + 1 + max(len(stripped), 1),
                      source)
    match = _ATOM.match(text)
    if not stripped or match is None:
        raise InputError(f"bad query item '{stripped}': expected Pred, Pred(args) or "
                         "a conjunction of ground atoms joined by '^'", span)
    neg, name, arg_text = match.groups()
    args = None
    if arg_text is not None:
        parts = [a.strip() for a, _ in split_top_level(arg_text)]
        if any(not a for a in parts):
            raise InputError(f"empty argument in query atom '{stripped}'", span)
        args = tuple(parts)
    return QueryAtom(name, args, positive=not neg, span=span)


def _items_of_line(text: str, path: str, line: int, offset: int = 0) -> list[QueryItem]:
    items = []
    for piece, col in split_top_level(text):
        if not piece.strip():
            span = SourceSpan(path, line, offset + col + 1, None, text)
            raise InputError("empty query item (two commas, or a comma at an end)", span)
        parts = split_top_level(piece, "^")
        atoms = tuple(_atom(p, offset + col + c, path, line, text) for p, c in parts)
        if len(atoms) == 1 and not atoms[0].positive:
            raise InputError("a negated query atom is only allowed inside a conjunction",
                             atoms[0].span)
        lead = len(piece) - len(piece.lstrip())
        items.append(QueryItem(atoms, SourceSpan(path, line, offset + col + lead + 1,
                                                 offset + col + len(piece.rstrip()) + 1, text)))
    return items


def parse_queries(text: str, *, path: str = "-q") -> tuple[QueryItem, ...]:
    """Parse a ``-q`` value (``"Smokes,Cancer(Anna),Friends(x,Bob)"``).

    Raises
    ------
    ConfigError
        When the list is empty.
    InputError
        For a malformed item (located in the ``-q`` text).
    """
    if not text or not text.strip():
        raise ConfigError("empty query: give at least one predicate or atom with -q or -f")
    return tuple(_items_of_line(text, path, 1))


def parse_query_file(path: str | Path) -> tuple[QueryItem, ...]:
    """Parse a ``-f`` file: ground query atoms, one per line (commas also split)."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as error:
        raise InputError(f"cannot read query file '{path}': {error.strerror}") from None
    items: list[QueryItem] = []
    for number, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("//", 1)[0]
        if not line.strip():
            continue
        items.extend(_items_of_line(line, str(path), number))
    return tuple(items)
