"""Print AST nodes back as Alchemy text.

The output re-parses to an equal AST (``parse(write(parse(x))) == parse(x)``):
parentheses are added exactly where precedence (language reference §4) needs them, and a
quantified sentence is parenthesised when more text follows it (its scope
reaches as far right as possible).  Spacing
follows Alchemy's own formula strings: one blank around connectives, ``!``
glued to its operand, no blanks inside argument lists.
"""

from __future__ import annotations

from hmlv.lang import ast

__all__ = [
    "write_term",
    "write_sentence",
    "write_statement",
    "write_program",
    "write_weight",
    "write_database",
]

_LEVEL = {
    ast.Equiv: 0,
    ast.Implies: 1,
    ast.Or: 2,
    ast.And: 3,
    ast.Not: 4,
}


def write_weight(weight: float) -> str:
    """A weight as Alchemy reads it back exactly (``1``, ``-0.5``, ``1e-05``)."""
    text = f"{weight:.17g}"
    short = repr(float(weight))
    if float(short) == weight:
        text = short[:-2] if short.endswith(".0") else short
    return text


def write_term(term: ast.Term) -> str:
    """``x``, ``+x``, ``Anna``, ``"str"``, ``3``, ``f(x,y)``."""
    if isinstance(term, ast.Variable):
        return ("+" if term.plus else "") + term.name
    if isinstance(term, ast.Constant):
        return term.name
    return f"{term.name}({','.join(write_term(a) for a in term.args)})"


def _level(node) -> int:
    return _LEVEL.get(type(node), 5)


def _operand(node, minimum: int, last: bool) -> str:
    """An operand, in parentheses when precedence needs them or when it is a quantified
    sentence with more text after it (its scope would swallow that text)."""
    if _level(node) < minimum or (isinstance(node, ast.Quantified) and not last):
        return f"({_write(node, True)})"
    return _write(node, last)


def write_sentence(node: ast.Sentence) -> str:
    """One sentence, as Alchemy prints a formula (without weight or period)."""
    return _write(node, True)


def _write(node, last: bool) -> str:
    if isinstance(node, ast.Atom):
        star = "*" if node.star else ""
        if not node.args:
            return star + node.predicate
        return f"{star}{node.predicate}({','.join(write_term(a) for a in node.args)})"
    if isinstance(node, ast.Comparison):
        return f"{write_term(node.left)} {node.op} {write_term(node.right)}"
    if isinstance(node, ast.Not):
        body = node.body
        if isinstance(body, ast.Comparison):
            return f"!({_write(body, True)})"
        return "!" + _operand(body, 4, last)
    if isinstance(node, (ast.And, ast.Or)):
        joiner, minimum = (" ^ ", 4) if isinstance(node, ast.And) else (" v ", 3)
        items = node.items
        parts = [_operand(item, minimum, False) for item in items[:-1]]
        parts.append(_operand(items[-1], minimum, last))
        return joiner.join(parts)
    if isinstance(node, ast.Implies):
        return f"{_operand(node.left, 1, False)} => {_operand(node.right, 2, last)}"
    if isinstance(node, ast.Equiv):
        return f"{_operand(node.left, 0, False)} <=> {_operand(node.right, 1, last)}"
    if isinstance(node, ast.Quantified):
        return f"{node.kind} {','.join(node.variables)} {_write(node.body, last)}"
    if isinstance(node, ast.Indivisible):
        return f"[{_write(node.body, True)}]"
    raise TypeError(f"not a sentence: {node!r}")


def write_statement(statement) -> str:
    """One declaration or formula line."""
    if isinstance(statement, ast.TypeDecl):
        if statement.range is not None:
            first, last = statement.range
            return f"{statement.name} = {{{first}, ..., {last}}}"
        return f"{statement.name} = {{{', '.join(c.name for c in statement.constants)}}}"
    if isinstance(statement, ast.PredicateDecl):
        if not statement.arg_types:
            return statement.name
        args = ",".join(
            t + ("!" if u else "")
            for t, u in zip(statement.arg_types, statement.unique, strict=False)
        )
        return f"{statement.name}({args})"
    if isinstance(statement, ast.FunctionDecl):
        return f"{statement.return_type} {statement.name}({','.join(statement.arg_types)})"
    if isinstance(statement, ast.Include):
        return f'#include "{statement.path}"'
    if isinstance(statement, ast.Formula):
        text = write_sentence(statement.sentence)
        if statement.hard:
            return text + "."
        if statement.weight is None:
            return text
        weight = write_weight(statement.weight) + ("." if statement.static else "")
        return f"{weight} {text}"
    raise TypeError(f"not a statement: {statement!r}")


def write_program(program) -> str:
    """A whole :class:`~hmlv.lang.program.Program` (included evidence files are left out)."""
    lines = []
    for statement in program.statements:
        if isinstance(statement, (ast.TypeDecl, ast.PredicateDecl, ast.FunctionDecl, ast.Formula)):
            lines.append(write_statement(statement))
    return "\n".join(lines) + "\n"


def write_database(database) -> str:
    """A :class:`~hmlv.lang.database.Database` as ``.db`` text (one line per entry)."""
    from hmlv.lang.database import FALSE, UNKNOWN, GroundAtomLine

    lines = []
    for entry in database.entries():
        if isinstance(entry, GroundAtomLine):
            sign = {FALSE: "!", UNKNOWN: "?"}.get(entry.truth, "")
            args = f"({', '.join(entry.args)})" if entry.args else ""
            lines.append(f"{sign}{entry.predicate}{args}")
        else:
            lines.append(f"{entry.value} = {entry.function}({', '.join(entry.args)})")
    return "\n".join(lines) + "\n"
