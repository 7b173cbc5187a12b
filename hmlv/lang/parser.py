"""Parse ``.mln`` text into AST statements with lark (LALR, transformer at construction).

The grammar is ``mln.lark`` beside this module.  :func:`parse_statements` turns
one file's text into a list of statements; ``#include`` lines stay
:class:`~hmlv.lang.ast.Include` statements (the loader in :mod:`hmlv.lang.loader`
resolves them), and a lone ``P(a, b)`` / ``P`` line without weight or period stays
a :class:`DeclOrFormula` until the loader knows whether ``P`` is declared.
"""

from __future__ import annotations

import os
import re
import sys
import threading
from dataclasses import dataclass, field
from importlib import resources

import lark
from lark import Token, Transformer

from hmlv.errors import MLNSyntaxError, SourceSpan
from hmlv.lang import ast
from hmlv.lang.limits import MAX_NESTING, MAX_TYPE_CONSTANTS, finite_weight, integer_text

__all__ = [
    "DeclOrFormula",
    "parse_statements",
    "token_description",
    "syntax_error",
    "normalize_newlines",
]


@dataclass(frozen=True)
class DeclOrFormula:
    """``P(t1, .., tn)`` or ``P`` alone on a line: a declaration unless P is declared."""

    atom: ast.Atom
    unique: tuple[bool, ...]
    span: SourceSpan | None = field(default=None, compare=False, repr=False)


@dataclass(frozen=True)
class _UniqueArg:
    """``name!`` inside an argument list (only legal in a predicate declaration)."""

    name: str
    span: SourceSpan | None = field(default=None, compare=False)


_TOKEN_NAMES = {
    "_NL": "end of line",
    "$END": "end of file",
    "OR": "'v'",
    "AND": "'^'",
    "IMPLIES": "'=>'",
    "EQUIV": "'<=>'",
    "NOT": "'!'",
    "PERIOD": "'.'",
    "NUMBER": "number",
    "NAME": "name",
    "STRING": "string",
    "QUANT": "quantifier",
}


def token_description(token: Token) -> str:
    """Human wording of an unexpected token."""
    if token.type in ("_NL", "$END"):
        return _TOKEN_NAMES[token.type]
    text = str(token).strip()
    return f"'{text}'" if text else _TOKEN_NAMES.get(token.type, token.type)


class _Context:
    """Per-parse state shared by the transformer callbacks (path and source lines)."""

    def __init__(self) -> None:
        self.path = "<string>"
        self.lines: list[str] = []
        self.line_offset = 0

    def span(self, line: int, column: int, end_column: int | None = None) -> SourceSpan:
        line += self.line_offset
        source = self.lines[line - 1] if 0 < line <= len(self.lines) else None
        return SourceSpan(self.path, line, column, end_column, source)

    def token_span(self, token: Token) -> SourceSpan:
        end = token.column + len(token) if token.line == token.end_line else None
        return self.span(token.line, token.column, end)

    def error(self, message: str, span: SourceSpan | None) -> MLNSyntaxError:
        return MLNSyntaxError(message, span)


def syntax_error(
    exc: lark.exceptions.LarkError, ctx: _Context, cls: type = MLNSyntaxError
) -> Exception:
    """Turn a lark exception into a located hmlv syntax error."""
    if isinstance(exc, lark.exceptions.UnexpectedToken):
        token = exc.token
        if token.type == "$END" or token.line is None:
            return _eof_error(ctx, cls)
        weak = _named_error(ctx, token.line, token.column, cls)
        if weak is not None:
            return weak
        span = ctx.token_span(token)
        if token.type == "_NL":
            span = ctx.span(token.line, token.column)
        hint = ""
        if token.type == "NAME" and str(token) == "v":
            hint = " (the connective 'v' needs a blank before it and after it)"
        return cls(f"syntax error: unexpected {token_description(token)}{hint}", span)
    if isinstance(exc, lark.exceptions.UnexpectedCharacters):
        weak = _named_error(ctx, exc.line, exc.column, cls)
        if weak is not None:
            return weak
        line_text = ctx.lines[exc.line - 1 + ctx.line_offset] if ctx.lines else ""
        char = line_text[exc.column - 1] if 0 < exc.column <= len(line_text) else exc.char
        hint = {"|": " (Alchemy writes 'or' as ' v ')", "&": " (Alchemy writes 'and' as '^')"}
        return cls(
            f"syntax error: unexpected character '{char}'{hint.get(char, '')}",
            ctx.span(exc.line, exc.column),
        )
    if isinstance(exc, lark.exceptions.UnexpectedEOF):
        return _eof_error(ctx, cls)
    return cls(f"syntax error: {exc}", None)


# a number run straight into a letter or a second point: ``1.x``, ``2.5.1``
_MALFORMED_NUMBER = re.compile(
    r"(?<![A-Za-z0-9_'\-.])-?[0-9]+\.(?:[0-9]*\.|[0-9]*(?!e[+\-]?[0-9])[A-Za-z_])")


def _named_error(ctx: _Context, line: int, column: int, cls: type) -> Exception | None:
    """A clearer message for two common mistakes, if the error at ``line:column`` is one.

    An unterminated ``/*`` (the lexer stops at its ``/`` or, after a term, at
    its ``*``: a closed comment would have been skipped) and a malformed
    number (``1.x``) before the error on its line.
    """
    index = line - 1 + ctx.line_offset
    text = ctx.lines[index] if 0 <= index < len(ctx.lines) else ""
    at = column - 1
    for start in (at, at - 1):
        if 0 <= start and text[start:start + 2] == "/*":
            return cls("unterminated comment: this '/*' has no closing '*/'",
                       ctx.span(line, start + 1, start + 3))
    for match in _MALFORMED_NUMBER.finditer(text, 0, at + 1):
        end = match.end()
        while end < len(text) and (text[end].isalnum() or text[end] in "._"):
            end += 1
        return cls(f"malformed number '{text[match.start():end]}'",
                   ctx.span(line, match.start() + 1, end + 1))
    return None


def _eof_error(ctx: _Context, cls: type) -> Exception:
    """ "Unexpected end of file", placed after the last character of the last non-blank line."""
    lines = ctx.lines[ctx.line_offset :] if ctx.line_offset else ctx.lines
    line = len(lines)
    while line > 1 and not lines[line - 1].strip():
        line -= 1
    text = lines[line - 1] if lines else ""
    return cls("unexpected end of file", ctx.span(max(line, 1), len(text.rstrip()) + 1))


def _first_span(*items) -> SourceSpan | None:
    for item in items:
        span = item.span if not isinstance(item, Token) else None
        if span is not None:
            return span
    return None


class _Chain:
    """An ``^`` or ``v`` chain being reduced: items gather in a list (linear time).

    The grammar is left-recursive, so ``A ^ B ^ C ...`` reduces one operand at a
    time; rebuilding a tuple at each step would be quadratic.  Every callback
    that takes a sentence passes it through :func:`_done`, which freezes a chain
    into its :class:`~hmlv.lang.ast.And` / :class:`~hmlv.lang.ast.Or` node.
    """

    __slots__ = ("kind", "items", "span")

    def __init__(self, kind: type, items: list, span: SourceSpan | None) -> None:
        self.kind = kind
        self.items = items
        self.span = span


def _done(item):
    if isinstance(item, _Chain):
        return item.kind(tuple(item.items), span=item.span)
    return item


def _chain(kind: type, left, right) -> _Chain:
    """``left op right`` with both sides' own ``op`` chains or nodes flattened in."""
    if isinstance(left, _Chain) and left.kind is kind:
        chain = left
    else:
        left = _done(left)
        chain = _Chain(kind, list(left.items) if isinstance(left, kind) else [left],
                       _first_span(left, right))
    right = right if isinstance(right, _Chain) and right.kind is kind else _done(right)
    if isinstance(right, (_Chain, kind)):
        chain.items.extend(right.items)
    else:
        chain.items.append(right)
    if chain.span is None:
        chain.span = _first_span(right)
    return chain


def _nesting_depth(sentence) -> int:
    """How deeply sentences and terms nest in ``sentence`` (an explicit stack, no recursion)."""
    deepest = 0
    stack = [(sentence, 1)]
    while stack:
        node, depth = stack.pop()
        if isinstance(node, (ast.Variable, ast.Constant)):
            continue  # a leaf is no level
        deepest = max(deepest, depth)
        if isinstance(node, (ast.And, ast.Or)):
            children = node.items
        elif isinstance(node, (ast.Not, ast.Quantified, ast.Indivisible)):
            children = (node.body,)
        elif isinstance(node, (ast.Implies, ast.Equiv, ast.Comparison)):
            children = (node.left, node.right)
        elif isinstance(node, (ast.Atom, ast.FunctionTerm)):
            children = node.args
        else:
            continue
        stack.extend((child, depth + 1) for child in children)
    return deepest


class _MLNTransformer(Transformer):
    """Builds AST nodes as the LALR parser reduces (no parse tree is kept)."""

    def __init__(self, ctx: _Context) -> None:
        super().__init__(visit_tokens=False)
        self.ctx = ctx

    # -- terms
    def name_term(self, children):
        (tok,) = children
        span = self.ctx.token_span(tok)
        name = str(tok)
        if name[0].isupper():
            return ast.Constant(name, span=span)
        return ast.Variable(name, span=span)

    def string_term(self, children):
        (tok,) = children
        return ast.Constant(str(tok), span=self.ctx.token_span(tok))

    def number_term(self, children):
        (tok,) = children
        return ast.Constant(self._integer(tok), is_int=True, span=self.ctx.token_span(tok))

    def _integer(self, tok: Token) -> str:
        text = integer_text(str(tok))
        if text is None:
            raise self.ctx.error(
                f"integer '{tok}' is out of range (integers are 64-bit)", self.ctx.token_span(tok)
            )
        return text

    def plus_term(self, children):
        plus, tok = children
        span = self.ctx.span(plus.line, plus.column, tok.column + len(tok))
        if str(tok)[0].isupper():
            raise self.ctx.error(f"'+' must be followed by a variable, not '{tok}'", span)
        return ast.Variable(str(tok), plus=True, span=span)

    _ARITH = {"+": "plus", "-": "minus", "*": "times", "/": "dividedBy", "%": "mod"}

    def arith(self, children):
        left, op, right = children
        self._no_unique((left, right))
        return ast.FunctionTerm(
            self._ARITH[str(op).strip()], (left, right), span=self.ctx.token_span(op)
        )

    def func_term(self, children):
        tok, *args = children
        self._no_unique(args)
        return ast.FunctionTerm(str(tok), tuple(args), span=self.ctx.token_span(tok))

    def unique_term(self, children):
        tok, _bang = children
        return _UniqueArg(str(tok), span=self.ctx.token_span(tok))

    def _no_unique(self, args) -> None:
        for arg in args:
            if isinstance(arg, _UniqueArg):
                raise self.ctx.error(
                    "'!' after an argument is only allowed in a predicate declaration", arg.span
                )

    # -- atoms and comparisons
    def atom(self, children):
        star = None
        if isinstance(children[0], Token) and children[0].type == "STAR":
            star = children[0]
            children = children[1:]
        tok, *args = children
        start = star if star is not None else tok
        span = self.ctx.span(start.line, start.column, tok.column + len(tok))
        if any(isinstance(a, _UniqueArg) for a in args):
            if star is not None:
                self._no_unique(args)
            return _PendingAtom(ast.Atom(str(tok), tuple(args), span=span))
        return ast.Atom(str(tok), tuple(args), star=star is not None, span=span)

    atom0 = atom

    def comparison(self, children):
        left, op, right = children
        self._no_unique((left, right))
        return ast.Comparison(str(op), left, right, span=self.ctx.token_span(op))

    def equality(self, children):
        left, right = children
        self._no_unique((left, right))
        return ast.Comparison("=", left, right, span=_first_span(left, right))

    # -- connectives
    def _check(self, *items) -> list:
        """The sentences ``items`` with chains frozen; ``name!`` arguments refused."""
        out = []
        for item in items:
            if isinstance(item, _PendingAtom):
                self._no_unique(item.atom.args)
            out.append(_done(item))
        return out

    def not_op(self, children):
        bang, body = children
        (body,) = self._check(body)
        span = self.ctx.token_span(bang)
        if isinstance(body, ast.Atom) and body.star:
            raise self.ctx.error("'!' and '*' cannot both be applied to an atom", span)
        return ast.Not(body, span=span)

    def and_op(self, children):
        left, _op, right = children
        for item in (left, right):
            if isinstance(item, _PendingAtom):
                self._no_unique(item.atom.args)
        return _chain(ast.And, left, right)

    def or_op(self, children):
        left, _op, right = children
        for item in (left, right):
            if isinstance(item, _PendingAtom):
                self._no_unique(item.atom.args)
        return _chain(ast.Or, left, right)

    def implies_op(self, children):
        left, _op, right = children
        left, right = self._check(left, right)
        return ast.Implies(left, right, span=_first_span(left, right))

    def equiv_op(self, children):
        left, _op, right = children
        left, right = self._check(left, right)
        return ast.Equiv(left, right, span=_first_span(left, right))

    def quantified(self, children):
        quant, *names, body = children
        (body,) = self._check(body)
        for name in names:
            if not (name[0].islower() or name[0] in "_-"):
                raise self.ctx.error(
                    f"quantified variable '{name}' must begin with a lower-case letter",
                    self.ctx.token_span(name),
                )
        kind = "EXIST" if str(quant).upper() == "EXIST" else "FORALL"
        return ast.Quantified(
            kind, tuple(str(n) for n in names), body, span=self.ctx.token_span(quant)
        )

    def indivisible(self, children):
        bracket, body = children
        (body,) = self._check(body)
        return ast.Indivisible(body, span=self.ctx.token_span(bracket))

    # -- statements
    def include(self, children):
        inc, path = children
        return ast.Include(_unquote(str(path)), span=self.ctx.token_span(inc))

    def typeitem(self, children):
        return children[0]

    def typedecl(self, children):
        head, *items = children
        if (
            not isinstance(head, (ast.Variable, ast.Constant))
            or (isinstance(head, ast.Constant) and (head.is_int or head.name.startswith('"')))
            or getattr(head, "plus", False)
        ):
            raise self.ctx.error("a type declaration needs a type name before '='", head.span)
        kinds = {tok.type for tok in items}
        span = head.span
        if "ELLIPSIS" in kinds:
            if (
                len(items) != 3
                or items[1].type != "ELLIPSIS"
                or items[0].type != "NUMBER"
                or (items[2].type != "NUMBER")
            ):
                raise self.ctx.error(
                    "an integer range must be written {first, ..., last}",
                    self.ctx.token_span(items[0]),
                )
            first, last = int(self._integer(items[0])), int(self._integer(items[2]))
            if first > last:
                raise self.ctx.error(
                    f"empty integer range {{{first}, ..., {last}}}", self.ctx.token_span(items[0])
                )
            if last - first + 1 > MAX_TYPE_CONSTANTS:
                raise self.ctx.error(
                    f"integer range {{{first}, ..., {last}}} has {last - first + 1} constants; "
                    f"at most {MAX_TYPE_CONSTANTS} are allowed", self.ctx.token_span(items[0])
                )
            constants = tuple(ast.Constant(str(i), is_int=True) for i in range(first, last + 1))
            return ast.TypeDecl(head.name, constants, (first, last), span=span)
        if "NUMBER" in kinds and len(kinds) > 1:
            bad = next(t for t in items if t.type != "NUMBER")
            raise self.ctx.error(
                "a type's constant list cannot mix numbers and names", self.ctx.token_span(bad)
            )
        constants = []
        for tok in items:
            tspan = self.ctx.token_span(tok)
            if tok.type == "NUMBER":
                constants.append(ast.Constant(self._integer(tok), is_int=True, span=tspan))
            elif tok.type == "STRING":
                constants.append(ast.Constant(str(tok), span=tspan))
            else:
                if not str(tok)[0].isupper():
                    raise self.ctx.error(
                        f"constant '{tok}' must begin with an upper-case letter or be a \"string\"",
                        tspan,
                    )
                constants.append(ast.Constant(str(tok), span=tspan))
        return ast.TypeDecl(head.name, tuple(constants), span=span)

    def funcdecl(self, children):
        ret, name, *types = children
        return ast.FunctionDecl(
            str(ret), str(name), tuple(str(t) for t in types), span=self.ctx.token_span(ret)
        )

    def weight(self, children):
        (tok,) = children
        return (self._weight(tok), str(tok), False, self.ctx.token_span(tok))

    def static_weight(self, children):
        tok, _period = children
        return (self._weight(tok), str(tok), True, self.ctx.token_span(tok))

    def _weight(self, tok: Token) -> float:
        value = finite_weight(str(tok))
        if value is None:
            raise self.ctx.error(
                f"weight '{tok}' is out of range (a weight must be a finite number)",
                self.ctx.token_span(tok),
            )
        return value

    def formula(self, children):
        weight = None
        if isinstance(children[0], tuple):
            weight, *children = children
        sentence = _done(children[0])
        if _nesting_depth(sentence) > MAX_NESTING:
            raise self.ctx.error(
                f"this formula nests more than {MAX_NESTING} levels deep (connectives, "
                "quantifiers and function terms); split it into smaller formulas",
                weight[3] if weight is not None else _first_span(sentence),
            )
        period = children[1] if len(children) > 1 else None
        if weight is not None and period is not None:
            raise self.ctx.error(
                "a weight must not be specified for a formula that is terminated with a period",
                weight[3],
            )
        span = weight[3] if weight is not None else getattr(sentence, "span", None)
        if isinstance(sentence, _PendingAtom):
            atom = sentence.atom
            if weight is not None or period is not None:
                self._no_unique(atom.args)
            return self._decl_or_formula(atom, span)
        if (
            weight is None
            and period is None
            and isinstance(sentence, ast.Atom)
            and not sentence.star
            and all(_is_plain_name(a) for a in sentence.args)
        ):
            return self._decl_or_formula(sentence, span)
        if weight is None:
            return ast.Formula(sentence, hard=period is not None, span=span)
        return ast.Formula(
            sentence, weight=weight[0], static=weight[2], weight_text=weight[1], span=span
        )

    def _decl_or_formula(self, atom: ast.Atom, span) -> DeclOrFormula:
        unique = tuple(isinstance(a, _UniqueArg) for a in atom.args)
        for arg in atom.args:
            if not _is_plain_name(arg):
                raise self.ctx.error(
                    "a predicate declaration takes type names as arguments",
                    getattr(arg, "span", span),
                )
        return DeclOrFormula(atom, unique, span=span)

    def start(self, children):
        return children


@dataclass(frozen=True)
class _PendingAtom:
    """An atom with ``name!`` arguments: legal only as a whole declaration line."""

    atom: ast.Atom

    @property
    def span(self):
        return self.atom.span


def _is_plain_name(term) -> bool:
    if isinstance(term, _UniqueArg):
        return True
    if isinstance(term, ast.Variable):
        return not term.plus
    return isinstance(term, ast.Constant) and not term.is_int and not term.name.startswith('"')


_ESCAPES = {"n": "\n", "t": "\t", "b": "\b", "r": "\r", "f": "\f", "'": "'", '"': '"'}


def _unquote(text: str) -> str:
    """The content of a quoted string, with Alchemy's escapes resolved."""
    return re.sub(r"\\(.)", lambda m: _ESCAPES.get(m.group(1), m.group(1)), text[1:-1])


def normalize_newlines(text: str) -> str:
    """Alchemy counts a carriage return as a newline; lark counts ``\\n`` only.

    A UTF-8 byte-order mark at the start of the text is dropped.
    """
    if text.startswith("\ufeff"):
        text = text[1:]
    return text.replace("\r\n", "\n").replace("\r", "\n")


def lark_cache(grammar_name: str) -> str | bool:
    """Where lark keeps the built LALR tables of ``grammar_name`` between processes.

    Building the ``.mln`` parser's tables costs about 0.1 s per process; lark
    pickles them once and checks the grammar's hash on every load (a stale or
    unreadable cache is rebuilt, silently).  The file sits in this package's
    ``__pycache__`` beside the ``.pyc`` files; where that is not writable the
    cache is off.
    """
    folder = os.path.join(os.path.dirname(os.path.abspath(__file__)), "__pycache__")
    if not os.access(folder, os.W_OK):
        try:
            os.makedirs(folder, exist_ok=True)
        except OSError:
            return False
        if not os.access(folder, os.W_OK):
            return False
    version = "{}{}".format(*sys.version_info[:2])
    return os.path.join(folder, f"{grammar_name}.lark-{lark.__version__}-py{version}.cache")


_LOCK = threading.Lock()
_PARSER: tuple[lark.Lark, _Context] | None = None


def _parser() -> tuple[lark.Lark, _Context]:
    global _PARSER
    if _PARSER is None:
        grammar = resources.files("hmlv.lang").joinpath("mln.lark").read_text()
        ctx = _Context()
        parser = lark.Lark(
            grammar,
            parser="lalr",
            lexer="contextual",
            transformer=_MLNTransformer(ctx),
            maybe_placeholders=False,
            cache=lark_cache("mln"),
        )
        _PARSER = (parser, ctx)
    return _PARSER


def parse_statements(text: str, path: str = "<string>") -> list:
    """Parse one ``.mln`` file's text into statements (includes unresolved).

    Raises
    ------
    MLNSyntaxError
        With the file, line and column of the first syntax error.
    """
    parser, ctx = _parser()
    with _LOCK:
        ctx.path = path
        text = normalize_newlines(text)
        ctx.lines = text.split("\n")
        ctx.line_offset = 0
        try:
            return parser.parse(text + "\n")
        except lark.exceptions.LarkError as exc:
            raise syntax_error(exc, ctx) from None
