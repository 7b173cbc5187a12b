"""Types and their constants, in Alchemy's order of first appearance (language reference §3, §6).

:class:`DomainTable` is a mutable builder: the program's type declarations and
formulas fill it once; a copy is then extended by each set of ``.db`` files and
turned into the frozen :class:`~hmlv.ground.model.TypeDomain` objects of a
:class:`~hmlv.ground.model.CompiledModel`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from hmlv.errors import ArgumentTypeError, SemanticError, SourceSpan
from hmlv.ground.model import TypeDomain

__all__ = ["DomainTable", "int_value"]


def int_value(name: str) -> int | None:
    """The integer a constant name stands for (``"-3"`` -> -3), else ``None``."""
    text = name[1:] if name[:1] == "-" else name
    return int(name) if text.isdigit() else None


@dataclass
class _Type:
    name: str
    constants: list[str] = field(default_factory=list)
    index: dict[str, int] = field(default_factory=dict)
    declared_kind: str | None = None  # "int" / "name" when declared with a {..} list
    span: SourceSpan | None = None  # where the type was first named

    def copy(self) -> _Type:
        return _Type(
            self.name, list(self.constants), dict(self.index), self.declared_kind, self.span
        )


class DomainTable:
    """Types in creation order, each with its constants in order of first appearance."""

    def __init__(self) -> None:
        self._types: dict[str, _Type] = {}

    def copy(self) -> DomainTable:
        """An independent copy (extending it leaves this table unchanged)."""
        other = DomainTable()
        other._types = {name: t.copy() for name, t in self._types.items()}
        return other

    def __contains__(self, name: str) -> bool:
        return name in self._types

    def names(self) -> list[str]:
        """Type names in creation order."""
        return list(self._types)

    def ensure(self, name: str, span: SourceSpan | None = None) -> None:
        """Create the type ``name`` (empty) if it does not exist yet."""
        if name not in self._types:
            self._types[name] = _Type(name, span=span)

    def declare(self, name: str, constants, kind: str, span: SourceSpan | None) -> None:
        """Record a ``t = {..}`` declaration (adding its constants in order)."""
        self.ensure(name, span)
        entry = self._types[name]
        if entry.declared_kind is None:
            entry.declared_kind = kind
        elif entry.declared_kind != kind:
            raise ArgumentTypeError(
                f"type '{name}' was declared with {entry.declared_kind} constants before", span
            )
        for constant in constants:
            self._append(entry, constant)

    def add(self, type_name: str, constant: str, span: SourceSpan | None = None) -> int:
        """Add ``constant`` to ``type_name`` if new; return its index in that type."""
        entry = self._types.get(type_name)
        if entry is None:
            self.ensure(type_name, span)
            entry = self._types[type_name]
        found = entry.index.get(constant)
        if found is not None:
            return found
        kind = entry.declared_kind
        if kind is not None:
            is_int = int_value(constant) is not None
            if kind == "int" and not is_int:
                raise ArgumentTypeError(
                    f"constant '{constant}' does not fit type '{type_name}', "
                    "which was declared with integer constants",
                    span,
                )
            if kind == "name" and is_int:
                raise ArgumentTypeError(
                    f"integer constant {constant} does not fit type '{type_name}', "
                    "which was declared with named constants",
                    span,
                )
        return self._append(entry, constant)

    @staticmethod
    def _append(entry: _Type, constant: str) -> int:
        found = entry.index.get(constant)
        if found is None:
            found = len(entry.constants)
            entry.index[constant] = found
            entry.constants.append(constant)
        return found

    def index(self, type_name: str, constant: str) -> int | None:
        """Index of ``constant`` in ``type_name``, or ``None``."""
        entry = self._types.get(type_name)
        return None if entry is None else entry.index.get(constant)

    def declared_kind(self, type_name: str) -> str | None:
        """``"int"``/``"name"`` for a type declared with a ``{..}`` list, else ``None``
        (then :meth:`add` never fails, and needs no span)."""
        entry = self._types.get(type_name)
        return None if entry is None else entry.declared_kind

    def lookup(self, type_name: str) -> dict[str, int]:
        """The live constant -> index mapping of a type (do not modify)."""
        return self._types[type_name].index

    def constants(self, type_name: str) -> list[str]:
        """The constants of a type, in order (the live list: do not modify)."""
        return self._types[type_name].constants

    def size(self, type_name: str) -> int:
        """Number of constants of a type."""
        return len(self._types[type_name].constants)

    def check_nonempty(self) -> None:
        """Every type needs a constant once all files are read."""
        for entry in self._types.values():
            if not entry.constants:
                raise SemanticError(
                    f"type '{entry.name}' has no constant; a type must have at least one constant",
                    entry.span,
                )

    def freeze(self) -> dict[str, TypeDomain]:
        """The frozen :class:`TypeDomain` objects, by type name."""
        out = {}
        for name, entry in self._types.items():
            constants = tuple(entry.constants)
            out[name] = TypeDomain(name, constants, tuple(int_value(c) for c in constants))
        return out
