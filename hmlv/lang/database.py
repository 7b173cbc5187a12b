"""Parse ``.db`` evidence files (Alchemy section d) into a compact :class:`Database`.

A big ``.db`` must not build a parse tree, nor one Python object per line.  A
file of the common form (every line ``[!|?]Name(Const, ..)``, nothing else) is
checked by one regular expression and scanned with numpy straight into
per-predicate arrays (:class:`AtomColumns`), which is what compiling reads; the
atom tuples are built only if asked for.  Otherwise each line goes through a
strict compiled regex first; a line that does not match it (quoted strings,
real values, function values, errors) is parsed by the lark grammar
``db.lark`` alone, so every error still comes from the grammar with its exact
line and column.  A file containing a block comment is parsed by lark whole.
"""

from __future__ import annotations

import dataclasses
import re
import threading
from dataclasses import dataclass, field
from importlib import resources

import lark
import numpy as np
from lark import Token, Transformer

from hmlv.errors import DBSyntaxError, SourceSpan
from hmlv.lang.limits import integer_text
from hmlv.lang.parser import _Context, lark_cache, normalize_newlines, syntax_error

__all__ = [
    "TRUE",
    "FALSE",
    "UNKNOWN",
    "GroundAtomLine",
    "FunctionValueLine",
    "Database",
    "AtomColumns",
    "PredicateColumns",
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
class PredicateColumns:
    """The atoms of one predicate in one file, column by column.

    ``index`` (int64) is each atom's position in :attr:`Database.atoms` (file
    order), ``args`` (int64, one row per atom, one column per argument) holds
    codes into :attr:`AtomColumns.constants`, ``truth`` (int8) the truth
    codes, ``line`` and ``column`` (int64) where each atom stands.
    """

    index: np.ndarray
    args: np.ndarray
    truth: np.ndarray
    line: np.ndarray
    column: np.ndarray

    @property
    def arity(self) -> int:
        """Number of arguments."""
        return int(self.args.shape[1])


@dataclass(frozen=True)
class AtomColumns:
    """A file's atoms grouped by predicate (first-appearance order), as arrays.

    ``constants`` are the distinct constant names of the file (in no particular
    order); :class:`PredicateColumns` rows refer to them by position.
    """

    constants: tuple[str, ...]
    predicates: dict[str, PredicateColumns]
    n_atoms: int
    #: offsets of the newlines of the (ASCII) text the columns were scanned from, if any
    line_ends: np.ndarray | None = field(default=None, compare=False, repr=False)


class Database:
    """A parsed ``.db`` file.

    ``atoms`` holds ``(predicate, args, truth, line, column)`` tuples in file order
    (``truth`` is :data:`TRUE`, :data:`FALSE` or :data:`UNKNOWN`; constants are
    names as written, integers as their decimal text); ``functions`` holds
    ``(function, value, args, line, column)``.  :meth:`span` rebuilds a
    :class:`~hmlv.errors.SourceSpan` for a line when an error needs one.

    :attr:`columns` is the same atoms grouped by predicate as arrays
    (:class:`AtomColumns`), or ``None`` when some predicate appears with
    different numbers of arguments.  A big file of the common one-atom-per-line
    form is scanned straight into columns; ``atoms`` and ``lines`` are then
    built on first use only.  Instances are immutable; equality compares
    ``path``, ``atoms`` and ``functions``.
    """

    def __init__(self, path: str, atoms: tuple[tuple, ...] | None = None,
                 functions: tuple[tuple, ...] = (), lines: tuple[str, ...] | None = (), *,
                 columns: AtomColumns | None = None, text: str | None = None) -> None:
        if atoms is None and columns is None:
            atoms = ()
        put = object.__setattr__
        put(self, "path", path)
        put(self, "functions", tuple(functions))
        put(self, "_atoms", atoms)
        put(self, "_columns", columns)
        put(self, "_lines", lines if text is None else None)
        put(self, "_text", text)

    def __setattr__(self, name, value):
        raise dataclasses.FrozenInstanceError(f"cannot assign to field '{name}'")

    def __delattr__(self, name):
        raise dataclasses.FrozenInstanceError(f"cannot delete field '{name}'")

    def __eq__(self, other) -> bool:
        if not isinstance(other, Database):
            return NotImplemented
        return (self.path, self.functions, self.atoms) == (other.path, other.functions,
                                                           other.atoms)

    def __hash__(self) -> int:
        return hash((self.path, self.atoms, self.functions))

    def __repr__(self) -> str:
        return f"Database(path={self.path!r}, atoms={self.atoms!r}, functions={self.functions!r})"

    @property
    def atoms(self) -> tuple[tuple, ...]:
        """``(predicate, args, truth, line, column)`` per atom line, in file order."""
        if self._atoms is None:
            object.__setattr__(self, "_atoms", _atoms_of_columns(self._columns))
        return self._atoms

    @property
    def lines(self) -> tuple[str, ...]:
        """The file's lines (for error messages)."""
        if self._lines is None:
            object.__setattr__(self, "_lines", tuple((self._text or "").split("\n")))
        return self._lines

    @property
    def columns(self) -> AtomColumns | None:
        """The atoms by predicate as arrays (built from ``atoms`` on first use)."""
        if self._columns is None and self._atoms is not None:
            object.__setattr__(self, "_columns", _columns_of_atoms(self._atoms) or False)
        return self._columns or None

    def span(self, line: int, column: int, end_column: int | None = None) -> SourceSpan:
        """The location ``line:column`` of this file, with its source line."""
        ends = self._columns.line_ends if self._lines is None and self._columns else None
        if ends is not None and self._text is not None:  # one line of a scanned file
            source = None
            if 0 < line <= len(ends):
                start = int(ends[line - 2]) + 1 if line > 1 else 0
                source = self._text[start:int(ends[line - 1])]
            elif line == len(ends) + 1 and self._text.endswith("\n"):
                source = ""  # after the final newline
            return SourceSpan(self.path, line, column, end_column, source)
        lines = self.lines
        source = lines[line - 1] if 0 < line <= len(lines) else None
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


def _atoms_of_columns(columns: AtomColumns) -> tuple[tuple, ...]:
    out: list = [None] * columns.n_atoms
    names = np.array(columns.constants, dtype=object)
    for pred, pc in columns.predicates.items():
        rows = names[pc.args].tolist() if pc.arity else [()] * len(pc.index)
        for i, args, truth, line, col in zip(pc.index.tolist(), rows, pc.truth.tolist(),
                                             pc.line.tolist(), pc.column.tolist(), strict=True):
            out[i] = (pred, tuple(args), truth, line, col)
    return tuple(out)


def _columns_of_atoms(atoms: tuple[tuple, ...]) -> AtomColumns | None:
    """:class:`AtomColumns` of atom tuples; ``None`` when a predicate's arity varies."""
    groups: dict[str, list[int]] = {}
    for i, atom in enumerate(atoms):
        groups.setdefault(atom[0], []).append(i)
    code_of: dict[str, int] = {}
    predicates = {}
    for pred, members in groups.items():
        rows = [atoms[i] for i in members]
        arity = len(rows[0][1])
        if any(len(r[1]) != arity for r in rows):
            return None
        codes = [code_of.setdefault(c, len(code_of)) for r in rows for c in r[1]]
        predicates[pred] = PredicateColumns(
            index=np.array(members, dtype=np.int64),
            args=np.array(codes, dtype=np.int64).reshape(len(rows), arity),
            truth=np.array([r[2] for r in rows], dtype=np.int8),
            line=np.array([r[3] for r in rows], dtype=np.int64),
            column=np.array([r[4] for r in rows], dtype=np.int64))
    return AtomColumns(tuple(code_of), predicates, len(atoms))


_NAME = r"[A-Za-z_\-][A-Za-z0-9_'\-]*"
_CONST = r"(?:[A-Z][A-Za-z0-9_'\-]*|-?[0-9]+)"
# a whole evidence line of the common form: [!|?]Name[(Const, ..)] [// comment]
# (possessive blanks and no two blank runs side by side: a failing match costs linear time)
_FAST_LINE = re.compile(
    r"[ \t]*+(?:([!?])[ \t]*+)?(" + _NAME + r")[ \t]*+"
    r"(?:\(([ \t]*+" + _CONST + r"[ \t]*+(?:,[ \t]*+" + _CONST + r"[ \t]*+)*+)\)[ \t]*+)?"
    r"(?://.*)?"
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
#: files up to this size take the per-line scan (numpy's set-up costs more there)
_SCAN_MIN_CHARS = 4096


class _DBTransformer(Transformer):
    def __init__(self, ctx: _Context) -> None:
        super().__init__(visit_tokens=False)
        self.ctx = ctx

    def _const(self, tok: Token) -> str:
        text = str(tok)
        if tok.type == "NUMBER":
            value = integer_text(text)
            if value is None:
                raise DBSyntaxError(f"integer '{text}' is out of range (integers are 64-bit)",
                                    self.ctx.token_span(tok))
            return value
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


def _int_or_name(text: str) -> str | None:
    """A constant's canonical text (integers in decimal); ``None`` for an out-of-range one."""
    return integer_text(text) if text[0] in "-0123456789" else text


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


# the same form as one pattern over the whole text (every line ends in a newline): the
# specification that :func:`_well_formed` implements with numpy (the tests hold them equal)
_STRICT_TEXT = re.compile(
    r"(?:[!?]?" + _NAME + r"(?:\((?:" + _NAMES_ONLY + r")(?:, ?" + _NAMES_ONLY + r")*\))?\n)*+"
)
#: masks of the low 0..8 bytes of a little-endian 64-bit word
_BYTE_MASKS = np.array([(1 << (8 * k)) - 1 for k in range(8)] + [(1 << 64) - 1], dtype=np.uint64)


def _token_words(data: np.ndarray, starts: np.ndarray, lengths: np.ndarray,
                 offset: int) -> np.ndarray:
    """Bytes ``offset .. offset+7`` of each token as one uint64 (zero past the token's end)."""
    windows = np.lib.stride_tricks.sliding_window_view(data, 8)
    # a token no longer than ``offset`` is masked to 0: where it reads does not matter
    at = starts + offset if offset == 0 else np.minimum(starts + offset, len(windows) - 1)
    words = windows[at].view("<u8").ravel()
    return words & _BYTE_MASKS[np.clip(lengths - offset, 0, 8)]


def _group_keys(key: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Equal keys get equal codes: ``(code of each key, index of each code's first key)``.

    One unstable sort (much cheaper than ``np.unique``'s stable one); the first
    index of a group is its smallest member.
    """
    n = len(key)
    if n == 0:
        return np.zeros(0, dtype=np.int64), np.zeros(0, dtype=np.int64)
    order = np.argsort(key)
    sorted_key = key[order]
    start = np.empty(n, dtype=bool)
    start[0] = True
    np.not_equal(sorted_key[1:], sorted_key[:-1], out=start[1:])
    codes = np.empty(n, dtype=np.int64)
    codes[order] = np.cumsum(start) - 1
    first = np.minimum.reduceat(order, np.flatnonzero(start)).astype(np.int64)
    return codes, first


def _peel(words: list[np.ndarray], limit: int) -> tuple[np.ndarray, np.ndarray] | None:
    """:func:`_factorize` for few distinct tokens: split off one token's copies at a time.

    ``None`` when there are more than ``limit`` distinct tokens.
    """
    n = len(words[0])
    codes = np.empty(n, dtype=np.int64)
    firsts: list[int] = []
    remaining = np.arange(n, dtype=np.int64)
    while len(remaining):
        if len(firsts) == limit:
            return None
        match = words[0] == words[0][0]
        for w in words[1:]:
            match &= w == w[0]
        codes[remaining[match]] = len(firsts)
        firsts.append(int(remaining[0]))
        keep = ~match
        remaining = remaining[keep]
        words = [w[keep] for w in words]
    return codes, np.array(firsts, dtype=np.int64)


#: tokens up to this many 8-byte words are compared word by word; longer ones by their bytes
_MAX_WORDS = 8


def _factorize_by_bytes(data: np.ndarray, starts: np.ndarray, ends: np.ndarray
                        ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`_factorize` through a dictionary of the tokens' bytes (linear in their length)."""
    raw = data.tobytes()
    code_of: dict[bytes, int] = {}
    first: list[int] = []
    codes = np.empty(len(starts), dtype=np.int64)
    for i, (s, e) in enumerate(zip(starts.tolist(), ends.tolist(), strict=True)):
        code = code_of.setdefault(raw[s:e], len(code_of))
        if code == len(first):
            first.append(i)
        codes[i] = code
    return codes, np.array(first, dtype=np.int64)


def _factorize(data: np.ndarray, starts: np.ndarray, ends: np.ndarray, *, few: bool = False
               ) -> tuple[np.ndarray, np.ndarray]:
    """Equal byte strings get equal codes: ``(code of each token, first token of each code)``.

    Tokens are compared as their zero-padded eight-byte words (names hold no
    zero byte, so the words identify the bytes).  ``few``: expect a handful of
    distinct tokens (predicate names).  ``data`` must extend seven bytes past
    the last token.
    """
    lengths = ends - starts
    n_words = -(-int(lengths.max(initial=0)) // 8)
    if n_words == 0:
        return np.zeros(len(starts), dtype=np.int64), np.zeros(min(len(starts), 1), np.int64)
    if n_words > _MAX_WORDS:  # a long token: word by word would cost tokens x length
        return _factorize_by_bytes(data, starts, ends)
    words = [_token_words(data, starts, lengths, 8 * k) for k in range(n_words)]
    if few:
        found = _peel(words, 8)
        if found is not None:
            return found
    codes, first = _group_keys(words[0])
    for w in words[1:]:
        word_codes, _ = _group_keys(w)
        codes, first = _group_keys(codes * (int(word_codes.max()) + 1) + word_codes)
    return codes, first


#: bytes that cannot occur in a strict file
_FORBIDDEN = np.ones(256, dtype=bool)
_FORBIDDEN[[ord(c) for c in "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz"
            "0123456789_'-!?(), \n"]] = False
_NAME_START = np.zeros(256, dtype=bool)
_NAME_START[[ord(c) for c in "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz_-"]] = True


def _well_formed(before: np.ndarray, chars: np.ndarray, token: np.ndarray,
                 first: np.ndarray) -> bool:
    """Whether the delimiters spell ``[!|?]Name[(Const(, ?Const)*)]`` on every line.

    Delimiter ``i`` is ``chars[i]``, the one before it ``before[i]`` (a newline
    before the first); ``token[i]`` says whether bytes stand between them, and
    ``first[i]`` is the first of those bytes.  The allowed successions (the
    automaton of ``_STRICT_TEXT``): after a newline, a sign (nothing between)
    or a name ending at a newline or ``(``; after a sign, a name; after ``(``,
    a constant ending at ``,`` or ``)``; after ``,``, a space (nothing between)
    or a constant; after a space, a constant; after ``)``, the newline.
    """
    end_name = token & _NAME_START[first] & ((chars == ord("\n")) | (chars == ord("(")))
    end_const = token & (first >= ord("A")) & (first <= ord("Z")) \
        & ((chars == ord(",")) | (chars == ord(")")))
    empty = ~token
    ok = (before == ord("\n")) & ((empty & ((chars == ord("!")) | (chars == ord("?"))))
                                  | end_name)
    ok |= ((before == ord("!")) | (before == ord("?"))) & end_name
    ok |= ((before == ord("(")) | (before == ord(" "))) & end_const
    ok |= (before == ord(",")) & ((empty & (chars == ord(" "))) | end_const)
    ok |= (before == ord(")")) & empty & (chars == ord("\n"))
    return bool(ok.all()) and chars[-1] == ord("\n")


def _strict_columns(text: str) -> AtomColumns | None:
    """The atoms of a file whose every line is ``[!|?]Name[(Const, Const..)]`` exactly.

    numpy on the text's bytes, no Python object per line: the bytes and the
    succession of delimiters are checked against the form (:func:`_well_formed`,
    the automaton of ``_STRICT_TEXT``); tokens are the gaps between delimiters
    (the sign, ``( , )``, a space, newline), a token after a newline or a sign is
    a line's predicate, and predicates and constants are factorized by comparing
    their bytes as 64-bit words; each predicate's argument codes are gathered as
    a matrix.  ``None`` when some line differs (blank, spaced, commented,
    integer constants, ...) or a predicate's arity varies.
    """
    body = text if text.endswith("\n") else text + "\n"
    if body == "\n":
        return None
    try:
        data = np.frombuffer(body.encode("ascii") + bytes(8), dtype=np.uint8)
    except UnicodeEncodeError:
        return None
    raw = data[:-8]
    if np.bincount(raw, minlength=256)[_FORBIDDEN].any():
        return None
    # every byte is allowed now: the delimiters are ! ? ( ) , space newline
    delim = raw < ord("'")
    delim |= (raw >= ord("(")) & (raw <= ord(","))
    delim |= raw == ord("?")
    stops = np.flatnonzero(delim)
    gap_starts = np.empty(len(stops), dtype=np.int64)
    gap_starts[0] = 0
    gap_starts[1:] = stops[:-1] + 1
    token = stops > gap_starts
    chars = data[stops]
    before = np.empty(len(stops), dtype=np.uint8)
    before[0] = ord("\n")
    before[1:] = chars[:-1]
    if not _well_formed(before, chars, token, data[gap_starts]):
        return None
    starts, ends = gap_starts[token], stops[token]
    before = before[token]
    is_head = (before == ord("\n")) | (before == ord("!")) | (before == ord("?"))
    heads = np.flatnonzero(is_head)
    n_atoms = len(heads)
    sign = before[heads]
    truth = np.full(n_atoms, TRUE, dtype=np.int8)
    truth[sign == ord("!")] = FALSE
    truth[sign == ord("?")] = UNKNOWN
    arity = np.diff(np.append(heads, len(starts))) - 1
    head_code, head_first = _factorize(data, starts[heads], ends[heads], few=True)
    names = [data[s:e].tobytes().decode("ascii")
             for s, e in zip(starts[heads[head_first]].tolist(), ends[heads[head_first]].tolist(),
                             strict=True)]
    const_tok = np.flatnonzero(~is_head)
    const_codes, const_first = _factorize(data, starts[const_tok], ends[const_tok])
    first_tok = const_tok[const_first]
    constants = tuple(data[s:e].tobytes().decode("ascii")
                      for s, e in zip(starts[first_tok].tolist(), ends[first_tok].tolist(),
                                      strict=True))
    code_of_token = np.full(len(starts), -1, dtype=np.int64)
    code_of_token[const_tok] = const_codes
    order = np.argsort(head_code, kind="stable")
    bounds = np.searchsorted(head_code[order], np.arange(len(names) + 1))
    predicates = {}
    for p in np.argsort(head_first).tolist():  # first appearance in the file
        index = order[bounds[p]:bounds[p + 1]].astype(np.int64)
        k = arity[index]
        if (k != k[0]).any():
            return None
        args = code_of_token[heads[index][:, None] + 1 + np.arange(int(k[0]))[None, :]]
        predicates[names[p]] = PredicateColumns(
            index=index, args=args, truth=truth[index], line=index + 1,
            column=np.ones(len(index), dtype=np.int64))
    line_ends = stops[data[stops] == ord("\n")]
    return AtomColumns(constants, predicates, n_atoms, line_ends)


def parse_db(text: str, path: str = "<string>") -> Database:
    """Parse ``.db`` text.

    Raises
    ------
    DBSyntaxError
        With the line and column of the first bad line.
    """
    text = normalize_newlines(text)
    if "/*" not in text and len(text) > _SCAN_MIN_CHARS:
        columns = _strict_columns(text)
        if columns is not None:
            return Database(path, None, (), columns=columns, text=text)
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
                sign = sign or ""
                if inner is None:
                    args: tuple[str, ...] = ()
                elif has_int(inner):
                    args = tuple(_int_or_name(a.strip()) for a in inner.split(","))
                    if None in args:  # an integer out of range: the grammar path says where
                        m = None
                elif " " in inner or "\t" in inner:
                    args = tuple(a.strip() for a in inner.split(","))
                else:
                    args = tuple(inner.split(","))
                if m is not None:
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
