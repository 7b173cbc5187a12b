"""Parse ``.db`` evidence files (Alchemy section d) into a compact :class:`Database`.

A big ``.db`` must not build a parse tree, nor one Python object per line beyond a
tuple: each line goes through a strict compiled regex first; a line that does not
match it (quoted strings, real values, function values, errors) is parsed by the
lark grammar ``db.lark`` alone, so every error still comes from the grammar with
its exact line and column.  A file containing a block comment is parsed by lark
whole.
"""

from __future__ import annotations

import re
import threading
from dataclasses import dataclass, field
from importlib import resources

import lark
from lark import Token, Transformer

from hmlv.errors import DBSyntaxError, SourceSpan
from hmlv.lang.parser import _Context, lark_cache, normalize_newlines, syntax_error

__all__ = [
    "TRUE",
    "FALSE",
    "UNKNOWN",
    "GroundAtomLine",
    "FunctionValueLine",
    "Database",
    "parse_db",
]

#: truth codes of :attr:`Database.atoms` entries
FALSE, TRUE, UNKNOWN = 0, 1, 2


@dataclass(frozen=True)
class GroundAtomLine:
    """One evidence line ``[!|?]P(C1, ..)`` (AST view of an entry of :attr:`Database.atoms`)."""

    predicate: str
    args: tuple[str, ...]
    truth: int
    span: SourceSpan | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class FunctionValueLine:
    """One function-value line ``C0 = f(C1, ..)``."""

    function: str
    value: str
    args: tuple[str, ...]
    span: SourceSpan | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class Database:
    """A parsed ``.db`` file.

    ``atoms`` holds ``(predicate, args, truth, line, column)`` tuples in file order
    (``truth`` is :data:`TRUE`, :data:`FALSE` or :data:`UNKNOWN`; constants are
    names as written, integers as their decimal text); ``functions`` holds
    ``(function, value, args, line, column)``.  :meth:`span` rebuilds a
    :class:`~hmlv.errors.SourceSpan` for a line when an error needs one.
    """

    path: str
    atoms: tuple[tuple, ...]
    functions: tuple[tuple, ...] = ()
    lines: tuple[str, ...] = field(default=(), compare=False, repr=False)

    def span(self, line: int, column: int, end_column: int | None = None) -> SourceSpan:
        """The location ``line:column`` of this file, with its source line."""
        source = self.lines[line - 1] if 0 < line <= len(self.lines) else None
        return SourceSpan(self.path, line, column, end_column, source)

    def entries(self) -> list[GroundAtomLine | FunctionValueLine]:
        """All lines as AST objects, in file order."""
        out: list[tuple[int, object]] = []
        for pred, args, truth, line, col in self.atoms:
            out.append((line, GroundAtomLine(pred, args, truth, span=self.span(line, col))))
        for func, value, args, line, col in self.functions:
            out.append((line, FunctionValueLine(func, value, args, span=self.span(line, col))))
        out.sort(key=lambda item: item[0])
        return [item for _, item in out]


_NAME = r"[A-Za-z_\-][A-Za-z0-9_'\-]*"
_CONST = r"(?:[A-Z][A-Za-z0-9_'\-]*|-?[0-9]+)"
# a whole evidence line of the common form: [!|?]Name[(Const, ..)] [// comment]
_FAST_LINE = re.compile(
    r"[ \t]*([!?]?)[ \t]*(" + _NAME + r")[ \t]*"
    r"(?:\(([ \t]*" + _CONST + r"[ \t]*(?:,[ \t]*" + _CONST + r"[ \t]*)*)\))?"
    r"[ \t]*(?://.*)?"
)
# the strictest common form, one atom per line, nothing else: matched over a whole file at once
_NAMES_ONLY = r"[A-Z][A-Za-z0-9_'\-]*"
_STRICT_LINES = re.compile(
    r"^([!?]?)(" + _NAME + r")(?:\((" + _NAMES_ONLY + r"(?:, ?" + _NAMES_ONLY + r")*)\))?$",
    re.MULTILINE,
)
_HAS_INT = re.compile(r"(?:^|,)[ \t]*-?[0-9]").search
_SKIP = re.compile(r"[ \t]*(?://.*)?")
_TRUTH = {"": TRUE, "!": FALSE, "?": UNKNOWN}


class _DBTransformer(Transformer):
    def __init__(self, ctx: _Context) -> None:
        super().__init__(visit_tokens=False)
        self.ctx = ctx

    def _const(self, tok: Token) -> str:
        text = str(tok)
        if tok.type == "NUMBER":
            return str(int(float(text)))
        if tok.type == "NAME" and not text[0].isupper():
            raise DBSyntaxError(
                f"constant '{text}' must begin with an upper-case letter or be a \"string\"",
                self.ctx.token_span(tok),
            )
        return text

    def gatom(self, children):
        first = children[0]
        sign = ""
        if first.type == "SIGN":
            sign = str(first)
            children = children[1:]
        if children and isinstance(children[-1], float):
            children = children[:-1]  # hybrid real value: ignored by plain inference
        name, *args = children
        line = first.line + self.ctx.line_offset
        col = first.column
        return (
            "a",
            (str(name), tuple(self._const(a) for a in args), _TRUTH[sign], line, col),
        )

    def value(self, children):
        return float(children[0])

    gatom0 = gatom

    def fvalue(self, children):
        value, func, *args = children
        line = value.line + self.ctx.line_offset
        return (
            "f",
            (
                str(func),
                self._const(value),
                tuple(self._const(a) for a in args),
                line,
                value.column,
            ),
        )

    def start(self, children):
        return children


_LOCK = threading.Lock()
_PARSER: tuple[lark.Lark, _Context] | None = None


def _parser() -> tuple[lark.Lark, _Context]:
    global _PARSER
    if _PARSER is None:
        grammar = resources.files("hmlv.lang").joinpath("db.lark").read_text()
        ctx = _Context()
        parser = lark.Lark(
            grammar, parser="lalr", lexer="contextual", transformer=_DBTransformer(ctx),
            cache=lark_cache("db"),
        )
        _PARSER = (parser, ctx)
    return _PARSER


def _lark_parse(text: str, ctx: _Context, parser: lark.Lark) -> list:
    try:
        return parser.parse(text + "\n")
    except lark.exceptions.LarkError as exc:
        raise syntax_error(exc, ctx, DBSyntaxError) from None


def _int_or_name(text: str) -> str:
    return str(int(text)) if text[0] in "-0123456789" else text


def _strict_atoms(text: str, lines: list[str]) -> tuple[tuple, ...] | None:
    """The atoms of a file whose every line is ``[!|?]Name[(Const, Const..)]`` exactly.

    One regular-expression scan of the whole text (no per-line matching); the
    scan finds one match per line exactly when every line has that form, and
    then each atom's line is its position and its column is 1.  ``None`` when
    some line differs (blank, spaced, commented, integer constants, ...).
    """
    expected = len(lines) - 1 if lines and lines[-1] == "" else len(lines)
    if expected == 0:
        return None
    found = _STRICT_LINES.findall(text)
    if len(found) != expected:
        return None
    truth_of = _TRUTH
    return tuple([(name, tuple(inner.replace(" ", "").split(",")) if inner else (),
                   truth_of[sign], number, 1)
                  for number, (sign, name, inner) in enumerate(found, 1)])


def parse_db(text: str, path: str = "<string>") -> Database:
    """Parse ``.db`` text.

    Raises
    ------
    DBSyntaxError
        With the line and column of the first bad line.
    """
    text = normalize_newlines(text)
    lines = text.split("\n")
    atoms: list[tuple] = []
    functions: list[tuple] = []
    if "/*" not in text:
        strict = _strict_atoms(text, lines)
        if strict is not None:
            return Database(path, strict, (), tuple(lines))
    parser, ctx = _parser()
    with _LOCK:
        ctx.path = path
        ctx.lines = lines
        if "/*" in text:
            ctx.line_offset = 0
            for kind, entry in _lark_parse(text, ctx, parser):
                (atoms if kind == "a" else functions).append(entry)
            return Database(path, tuple(atoms), tuple(functions), tuple(lines))
        fast = _FAST_LINE.fullmatch
        has_int = _HAS_INT
        skip = _SKIP.fullmatch
        append = atoms.append
        truth_of = _TRUTH
        for number, line in enumerate(lines, 1):
            m = fast(line)
            if m is not None:
                sign, name, inner = m.groups()
                if inner is None:
                    args: tuple[str, ...] = ()
                elif has_int(inner):
                    args = tuple(_int_or_name(a.strip()) for a in inner.split(","))
                elif " " in inner or "\t" in inner:
                    args = tuple(a.strip() for a in inner.split(","))
                else:
                    args = tuple(inner.split(","))
                col = m.start(1) + 1 if sign else m.start(2) + 1
                append((name, args, truth_of[sign], number, col))
                continue
            if skip(line):
                continue
            ctx.line_offset = number - 1
            for kind, entry in _lark_parse(line, ctx, parser):
                (atoms if kind == "a" else functions).append(entry)
        ctx.line_offset = 0
    return Database(path, tuple(atoms), tuple(functions), tuple(lines))
