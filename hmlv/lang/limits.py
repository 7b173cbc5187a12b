"""The documented limits of the language layer, and the number checks that enforce them.

An input that passes a limit is refused with a located error before any work is
done for it (docs/user-guide.md, "Errors and limits"):

* :data:`MAX_NESTING`: how deeply connectives, quantifiers and function terms
  may nest inside one formula (later stages walk formulas recursively);
* :data:`MAX_TYPE_CONSTANTS`: how many constants an integer range
  ``{first, ..., last}`` may spell out;
* :data:`INT_LIMIT`: integer constants lie in the signed 64-bit range;
* weights are finite numbers.
"""

from __future__ import annotations

import math
import re

__all__ = [
    "MAX_NESTING",
    "MAX_TYPE_CONSTANTS",
    "INT_LIMIT",
    "integer_text",
    "finite_weight",
]

#: deepest nesting of connectives, quantifiers and function terms in one formula
MAX_NESTING = 100
#: most constants an integer range may declare
MAX_TYPE_CONSTANTS = 100_000
#: integer constants lie in [-INT_LIMIT, INT_LIMIT - 1]
INT_LIMIT = 2**63

_PLAIN_INT = re.compile(r"-?[0-9]+")


def integer_text(text: str) -> str | None:
    """The decimal text of the integer a number token stands for; ``None`` when out of range.

    ``"12"`` -> ``"12"``, ``"1e3"`` -> ``"1000"``, ``"2.7"`` -> ``"2"`` (Alchemy
    truncates); a value outside the signed 64-bit range, or not finite, gives
    ``None``.

    Examples
    --------
    >>> integer_text("-007"), integer_text("1e3"), integer_text("1e400")
    ('-7', '1000', None)
    """
    if _PLAIN_INT.fullmatch(text):
        digits = text.lstrip("-").lstrip("0")
        if len(digits) > 19:  # past 2**63 (and Python's digit limit) without converting
            return None
        value = int(text)
    else:
        number = float(text)
        if not math.isfinite(number) or abs(number) >= INT_LIMIT:
            return None
        value = int(number)
    if not -INT_LIMIT <= value < INT_LIMIT:
        return None
    return str(value)


def finite_weight(text: str) -> float | None:
    """The weight a number token stands for; ``None`` when it is not a finite number.

    Examples
    --------
    >>> finite_weight("1.5"), finite_weight("1e400")
    (1.5, None)
    """
    value = float(text)
    return value if math.isfinite(value) else None
