"""The one error hierarchy of hmlv.

Every error raised by the library derives from :class:`HmlvError`.  Errors
about an input file carry a :class:`SourceSpan` and render GCC-style::

    smokers.mln:6:5: error: unknown predicate 'Smoke' (did you mean 'Smokes'?)
        1.5 Smoke(x) => Cancer(x)
            ^~~~~

The library never prints or exits; ``hmlv.cli`` catches :class:`HmlvError`,
writes ``str(error)`` to stderr and exits with ``error.exit_status``.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass

__all__ = [
    "SourceSpan",
    "HmlvError",
    "InputError",
    "MLNSyntaxError",
    "DBSyntaxError",
    "SemanticError",
    "UnknownPredicateError",
    "UnknownConstantError",
    "ArityError",
    "ArgumentTypeError",
    "IncludeError",
    "ConfigError",
    "GroundingError",
    "MemoryLimitError",
    "FormulaSizeError",
    "InferenceError",
    "LearningError",
    "VisionError",
    "ImageReadError",
    "ModelError",
    "ConvergenceWarning",
    "did_you_mean",
]


@dataclass(frozen=True)
class SourceSpan:
    """A place in an input file.

    Parameters
    ----------
    path : str
        The file name as the user gave it (or ``"<string>"``).
    line : int
        1-based line number.
    column : int
        1-based column of the first offending character.
    end_column : int, optional
        1-based column one past the last offending character on the same line.
    source_line : str, optional
        The text of the offending line, without its newline, for the caret display.
    """

    path: str
    line: int
    column: int
    end_column: int | None = None
    source_line: str | None = None

    @classmethod
    def at_offset(cls, path: str, text: str, pos: int, length: int = 1) -> SourceSpan:
        r"""The span of ``length`` characters at character offset ``pos`` of ``text``.

        Examples
        --------
        >>> SourceSpan.at_offset("f.json", 'a\n  "x"', 4, 3)
        SourceSpan(path='f.json', line=2, column=3, end_column=6, source_line='  "x"')
        """
        pos = max(0, min(pos, len(text)))
        start = text.rfind("\n", 0, pos) + 1
        end = text.find("\n", pos)
        column = pos - start + 1
        return cls(path, text.count("\n", 0, pos) + 1, column, column + max(1, length),
                   text[start: end if end >= 0 else len(text)])

    def location(self) -> str:
        """Return ``path:line:column``."""
        return f"{self.path}:{self.line}:{self.column}"

    def caret(self) -> str:
        """Return the offending line and a caret line under the span (may be empty)."""
        if self.source_line is None:
            return ""
        text = self.source_line.expandtabs(1)
        width = 1
        if self.end_column is not None and self.end_column > self.column:
            width = self.end_column - self.column
        pointer = " " * (self.column - 1) + "^" + "~" * (width - 1)
        return f"    {text}\n    {pointer}"


class HmlvError(Exception):
    """Root of every error hmlv raises.

    Parameters
    ----------
    message : str
        What went wrong, in one sentence, without the location.
    span : SourceSpan, optional
        Where in an input file it went wrong.
    """

    #: exit status the command line uses for this error
    exit_status: int = 1

    def __init__(self, message: str, span: SourceSpan | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.span = span

    def __str__(self) -> str:
        if self.span is None:
            return f"error: {self.message}"
        head = f"{self.span.location()}: error: {self.message}"
        caret = self.span.caret()
        return f"{head}\n{caret}" if caret else head

    def __reduce__(self):  # keep pickling (multiprocessing) working with the span argument
        return (self.__class__, (self.message, self.span))


class InputError(HmlvError):
    """Bad input from the user: a file, a flag, a name.  Exit status 2."""

    exit_status = 2


class MLNSyntaxError(InputError, SyntaxError):
    """A ``.mln`` file does not follow Alchemy's grammar."""


class DBSyntaxError(InputError, SyntaxError):
    """A ``.db`` evidence file does not follow Alchemy's grammar."""


class SemanticError(InputError):
    """A well-formed file that means nothing valid (undeclared names, type clashes)."""


class UnknownPredicateError(SemanticError):
    """A predicate name that was never declared."""


class UnknownConstantError(SemanticError):
    """A constant that belongs to no type where one is required."""


class ArityError(SemanticError):
    """An atom with the wrong number of arguments."""


class ArgumentTypeError(SemanticError):
    """A term whose type does not fit the argument it stands in."""


class IncludeError(InputError):
    """A missing or cyclic ``#include``."""


class ConfigError(InputError, ValueError):
    """A bad option value, flag combination or unknown name in configuration."""


class GroundingError(HmlvError):
    """The model cannot be grounded."""


class MemoryLimitError(GroundingError):
    """The estimated grounding exceeds the memory limit.  Exit status 2."""

    exit_status = 2


class FormulaSizeError(GroundingError, InputError):
    """A formula whose clauses would be too many to build.  Exit status 2."""

    exit_status = 2


class InferenceError(HmlvError):
    """An inference algorithm failed (for example, hard clauses that cannot be satisfied)."""


class LearningError(HmlvError):
    """Weight learning failed."""


class VisionError(HmlvError):
    """An image-processing step failed."""


class ImageReadError(InputError, VisionError):
    """An image file is missing, empty, a directory, or not an image."""


class ModelError(InputError):
    """A vision model directory (manifest, layer files) is malformed."""


class ConvergenceWarning(UserWarning):
    """An iterative algorithm stopped before meeting its convergence rule."""


def did_you_mean(name: str, candidates: Iterable[str]) -> str:
    """Return ``" (did you mean 'X'?)"`` for the closest candidate, or ``""``.

    Examples
    --------
    >>> did_you_mean("Smoke", ["Smokes", "Cancer"])
    " (did you mean 'Smokes'?)"
    >>> did_you_mean("Zzz", ["Smokes"])
    ''
    """
    close = difflib.get_close_matches(name, list(candidates), n=1, cutoff=0.6)
    return f" (did you mean '{close[0]}'?)" if close else ""
