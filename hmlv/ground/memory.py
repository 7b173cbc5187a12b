"""The memory guard: stop a grounding that would not fit before it is built.

Alchemy's ``-memLimit`` is in KB; hmlv's default limit is 4 GiB.  The guard
predicts the peak resident memory of the whole run, not only of the step at
hand::

    peak = resident + BYTES_PER_LITERAL * ground literals + BYTES_PER_CELL * largest step

``resident`` is the process's memory when grounding starts (interpreter,
libraries, the parsed model and evidence); every ground literal kept costs
:data:`BYTES_PER_LITERAL` by the time the network is merged, pruned and
inferred on (CSR arrays, the pruning's edge lists, the algorithms' per-literal
state); and the largest join or expansion holds :data:`BYTES_PER_CELL` per row
and column while it is built.  It is asked before every join and expansion
with that step's exact row count, counting the step's rows as literals kept
(an upper bound: evidence may still drop some), and raises
:class:`~hmlv.errors.MemoryLimitError` naming the formula before allocating.
The constants were measured with ``benchmarks/bench_memory.py``.
"""

from __future__ import annotations

import os

from hmlv.errors import MemoryLimitError, SourceSpan

__all__ = ["DEFAULT_MEM_LIMIT_KB", "BYTES_PER_CELL", "BYTES_PER_LITERAL", "MemoryGuard",
           "resident_bytes"]

#: 4 GiB, in KB
DEFAULT_MEM_LIMIT_KB = 4 * 1024 * 1024

#: bytes held per row and per variable or literal column while a join is built
#: (int64 columns, plus about as much again for temporaries)
BYTES_PER_CELL = 16

#: bytes per kept ground literal at the run's peak (network, pruning, inference)
BYTES_PER_LITERAL = 120


def resident_bytes() -> int:
    """This process's resident memory now, in bytes (0 where it cannot be read)."""
    try:
        with open("/proc/self/statm", encoding="ascii") as handle:
            pages = int(handle.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError, AttributeError):
        return 0


class MemoryGuard:
    """Checks the predicted peak memory of a grounding against a limit.

    Parameters
    ----------
    limit_kb : int or None
        The limit in KB (Alchemy's ``-memLimit`` unit); ``None`` or a value <= 0
        means the 4 GiB default.
    resident : int, optional
        Bytes in use before grounding (default: this process's resident memory now).
    """

    __slots__ = ("limit_kb", "resident", "literals", "largest_step")

    def __init__(self, limit_kb: int | None = None, resident: int | None = None) -> None:
        self.limit_kb = limit_kb
        self.resident = resident_bytes() if resident is None else int(resident)
        #: ground literals kept so far
        self.literals = 0
        #: the largest join or expansion so far, in row x column cells
        self.largest_step = 0

    @property
    def limit_bytes(self) -> int:
        """The limit in bytes."""
        kb = self.limit_kb if self.limit_kb is not None and self.limit_kb > 0 \
            else DEFAULT_MEM_LIMIT_KB
        return int(kb) * 1024

    def predicted_peak(self, literals: float = 0, cells: float = 0) -> float:
        """Peak bytes of the run with ``literals`` more kept and a step of ``cells``."""
        return (self.resident + BYTES_PER_LITERAL * (self.literals + float(literals))
                + BYTES_PER_CELL * max(float(self.largest_step), float(cells)))

    @property
    def estimate(self) -> float:
        """The predicted peak of the run so far (what was grounded and kept), in bytes."""
        return self.predicted_peak()

    def check(self, rows: float, columns: int, *, formula: str, span: SourceSpan | None,
              estimate: float | None = None, literals: int | None = None) -> None:
        """Raise when a step of ``rows`` groundings would take the run past the limit.

        Parameters
        ----------
        rows : float
            Rows of the join or expansion about to be built.
        columns : int
            Columns held per row (variables plus literals).
        formula : str
            The source formula's text, for the message.
        span : SourceSpan or None
            Where the formula is written.
        estimate : float, optional
            The whole clause's estimated grounding count, for the message
            (default ``rows``).
        literals : int, optional
            Literals per ground clause (default ``columns``): the step's rows
            are counted as ground clauses kept.
        """
        per_row = columns if literals is None else literals
        need = self.predicted_peak(float(rows) * max(per_row, 1),
                                   float(rows) * max(columns, 1))
        if need > self.limit_bytes:
            count = rows if estimate is None else estimate
            raise MemoryLimitError(
                f"grounding formula '{formula}' needs about {_human(need)} for an estimated "
                f"{count:.4g} ground clauses, over the memory limit of "
                f"{self.limit_bytes // 1024} KB (raise it with -memLimit, in KB)", span)

    def step(self, rows: int, columns: int) -> None:
        """Record a join or expansion of ``rows`` x ``columns`` cells that was built."""
        self.largest_step = max(self.largest_step, int(rows) * max(int(columns), 1))

    def keep(self, literals: int) -> None:
        """Record ``literals`` ground literals kept for the network."""
        self.literals += int(literals)


def _human(nbytes: float) -> str:
    for unit in ("B", "KB", "MB", "GB", "TB"):
        if nbytes < 1024 or unit == "TB":
            return f"{nbytes:.1f} {unit}"
        nbytes /= 1024
    return f"{nbytes:.1f} TB"  # pragma: no cover
