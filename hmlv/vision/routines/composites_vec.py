"""Vectorised forms of the composite routines that meet many pairs (cube layers).

Each kernel takes row arrays (see :func:`hmlv.vision.routines.as_array`): L-shapes as
``[e1x, e1y, vx, vy, e2x, e2y]`` (the shape's ``points()``), quadrilaterals as their
four ordered corners ``[x0, y0, ..., x3, y3]``, and returns ``bool[na, nb]`` with the
same answers as the scalar routines in :mod:`~hmlv.vision.routines.composites`.
"""

from __future__ import annotations

import numpy as np

from hmlv.vision.routines.tolerances import Tolerances

__all__ = ["k_two_l_square", "k_is_translated"]


def _d(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Distances between every row of ``p`` ``[na, 2]`` and of ``q`` ``[nb, 2]``."""
    return np.hypot(p[:, None, 0] - q[None, :, 0], p[:, None, 1] - q[None, :, 1])


def _arm(rows: np.ndarray) -> np.ndarray:
    e1, v, e2 = rows[:, 0:2], rows[:, 2:4], rows[:, 4:6]
    return (np.linalg.norm(e1 - v, axis=1) + np.linalg.norm(e2 - v, axis=1)) / 2


def k_two_l_square(A: np.ndarray, B: np.ndarray, tol: Tolerances) -> np.ndarray:
    """Two L-shapes at opposite corners of one quadrilateral (``intersects``,
    ``cpairL-intersects``): arm ends coincide (either matching) within
    ``r = meet_px + meet_rel * shorter mean arm`` and the vertices are farther than ``r``."""
    A = np.asarray(A, dtype=np.float64).reshape(-1, 6)
    B = np.asarray(B, dtype=np.float64).reshape(-1, 6)
    r = tol.meet_px + tol.meet_rel * np.minimum(_arm(A)[:, None], _arm(B)[None, :])
    a1, va, a2 = A[:, 0:2], A[:, 2:4], A[:, 4:6]
    b1, vb, b2 = B[:, 0:2], B[:, 2:4], B[:, 4:6]
    straight = (_d(a1, b1) <= r) & (_d(a2, b2) <= r)
    swapped = (_d(a1, b2) <= r) & (_d(a2, b1) <= r)
    return (straight | swapped) & (_d(va, vb) > r)


def k_is_translated(S: np.ndarray, L: np.ndarray, tol: Tolerances) -> np.ndarray:
    """The L-face ``L`` is a shifted copy of three adjacent corners of the square ``S``
    (see :func:`~hmlv.vision.routines.composites.is_translated`)."""
    S = np.asarray(S, dtype=np.float64).reshape(-1, 4, 2)
    L = np.asarray(L, dtype=np.float64).reshape(-1, 3, 2)
    side = np.linalg.norm(np.roll(S, -1, axis=1) - S, axis=2).mean(axis=1)[:, None]
    r = tol.meet_px + tol.meet_rel * side
    out = np.zeros((len(S), len(L)), dtype=bool)
    for k in range(4):
        for step in (1, -1):
            q = S[:, [(k - step) % 4, k, (k + step) % 4], :]          # [ns, 3, 2]
            shifts = L[None, :, :, :] - q[:, None, :, :]               # [ns, nl, 3, 2]
            t = shifts.mean(axis=2)                                    # [ns, nl, 2]
            dev = np.linalg.norm(shifts - t[:, :, None, :], axis=3).max(axis=2)
            size = np.linalg.norm(t, axis=2)
            out |= ((dev <= r) & (size >= tol.translate_min_rel * side)
                    & (size <= tol.translate_max_rel * side))
    return out
