"""The memory guard: stop a grounding that would not fit before it is built.

Alchemy's ``-memLimit`` is in KB; hmlv's default limit is 4 GiB.  The guard is
asked before every join and every expansion of a clause's groundings; it
raises :class:`~hmlv.errors.MemoryLimitError` naming the formula and its
estimated number of ground clauses.
"""

from __future__ import annotations

from dataclasses import dataclass

from hmlv.errors import MemoryLimitError, SourceSpan

__all__ = ["DEFAULT_MEM_LIMIT_KB", "BYTES_PER_CELL", "MemoryGuard"]

#: 4 GiB, in KB
DEFAULT_MEM_LIMIT_KB = 4 * 1024 * 1024

#: bytes held per grounding and per variable or literal column while grounding
#: (int64 columns, plus about as much again for temporaries)
BYTES_PER_CELL = 16


@dataclass(frozen=True)
class MemoryGuard:
    """Checks estimated grounding sizes against a limit.

    Parameters
    ----------
    limit_kb : int or None
        The limit in KB (Alchemy's ``-memLimit`` unit); ``None`` or a value <= 0
        means the 4 GiB default.
    """

    limit_kb: int | None = None

    @property
    def limit_bytes(self) -> int:
        kb = self.limit_kb if self.limit_kb is not None and self.limit_kb > 0 \
            else DEFAULT_MEM_LIMIT_KB
        return int(kb) * 1024

    def check(self, rows: float, columns: int, *, formula: str, span: SourceSpan | None,
              estimate: float | None = None) -> None:
        """Raise when ``rows`` groundings of ``columns`` int64 columns exceed the limit.

        Parameters
        ----------
        rows : float
            Estimated number of groundings (an upper bound on the ground clauses).
        columns : int
            Columns held per grounding (variables plus literals).
        formula : str
            The source formula's text, for the message.
        span : SourceSpan or None
            Where the formula is written.
        estimate : float, optional
            The whole clause's estimated grounding count, for the message
            (default ``rows``).
        """
        need = float(rows) * max(columns, 1) * BYTES_PER_CELL
        if need > self.limit_bytes:
            count = rows if estimate is None else estimate
            raise MemoryLimitError(
                f"grounding formula '{formula}' needs about {_human(need)} for an estimated "
                f"{count:.4g} ground clauses, over the memory limit of "
                f"{self.limit_bytes // 1024} KB (raise it with -memLimit, in KB)", span)


def _human(nbytes: float) -> str:
    for unit in ("B", "KB", "MB", "GB", "TB"):
        if nbytes < 1024 or unit == "TB":
            return f"{nbytes:.1f} {unit}"
        nbytes /= 1024
    return f"{nbytes:.1f} TB"  # pragma: no cover
