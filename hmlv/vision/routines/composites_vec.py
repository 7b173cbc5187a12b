"""Vectorised forms of the composite routines that meet many pairs (cube layers).

Each kernel takes row arrays (see :func:`hmlv.vision.routines.as_array`): L-shapes as
``[e1x, e1y, vx, vy, e2x, e2y]`` (the shape's ``points()``), quadrilaterals as their
four ordered corners ``[x0, y0, ..., x3, y3]``, and returns ``bool[na, nb]`` with the
same answers as the scalar routines in :mod:`~hmlv.vision.routines.composites`.
"""

from __future__ import annotations

import numpy as np

from hmlv.vision.routines.tolerances import Tolerances

__all__ = ["k_two_l_square", "k_is_translated", "translations", "outside_distance",
           "TWO_FACE_ENDS"]

#: the L's ``(moved end, vertex, kept end)`` point indices of the two two-face readings
TWO_FACE_ENDS = ((0, 1, 2), (2, 1, 0))
#: a two-face reading has less evidence (two moved points, not three): it must fit
#: within this share of the meeting radius, so its deviation is reported divided by it
TWO_FACE_FIT = 0.5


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


def outside_distance(sq: np.ndarray, pts: np.ndarray) -> np.ndarray:
    """How far points ``[..., 2]`` lie outside quadrilaterals ``[..., 4, 2]``: the largest
    signed distance beyond a side's line (outward positive; negative inside a convex
    quadrilateral).

    Examples
    --------
    >>> sq = np.array([0.0, 0, 10, 0, 10, 10, 0, 10]).reshape(4, 2)
    >>> outside_distance(sq, np.array([[5.0, -4], [5.0, 5]])).tolist()
    [4.0, -5.0]
    """
    return _beyond(pts, *_outward_normals(sq))


def _outward_normals(sq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The corners of quadrilaterals ``[..., 4, 2]`` and their sides' outward unit normals."""
    a = sq
    d = np.roll(sq, -1, axis=-2) - a
    n = np.stack([d[..., 1], -d[..., 0]], axis=-1)
    n = n / np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
    centre = sq.mean(axis=-2, keepdims=True)
    flip = ((centre - a) * n).sum(axis=-1, keepdims=True) > 0      # make the normals outward
    return a, np.where(flip, -n, n)


def _beyond(pts: np.ndarray, a: np.ndarray, n: np.ndarray) -> np.ndarray:
    """:func:`outside_distance` of ``pts`` from the quadrilaterals' :func:`_outward_normals`."""
    return ((pts[..., None, :] - a) * n).sum(axis=-1).max(axis=-1)


def translations(sq: np.ndarray, lp: np.ndarray):
    """Every way an L can be a cube's back edges read against a square face.

    ``sq`` holds quadrilaterals ``[..., 4, 2]`` and ``lp`` L points ``(e1, v, e2)``
    ``[..., 3, 2]`` (broadcast against each other).  For each corner ``k`` of the
    square and direction ``step`` (adjacent corners ``q = (p[k-step], p[k], p[k+step])``)
    this yields ``(index, ends, deviation, shift, outside)``:

    * ``ends`` ``None``, a **three-face** reading: the L is ``q`` moved by one shift
      ``t`` (the back edges of a box seen with three faces); ``deviation`` is the
      largest distance of the three shifts from their mean ``t``;
    * ``ends`` ``(a, 1, b)`` (:data:`TWO_FACE_ENDS`), a **two-face** reading: the L's
      point ``a`` and vertex are ``p[k-step]`` and ``p[k]`` moved by ``t`` and its
      point ``b`` is ``p[k]`` itself: the back edge and the one depth edge a box seen
      with two faces shows (the third face, and the depth edge at ``p[k+step]``,
      hidden); ``deviation`` the largest of the two shifts' distances from ``t`` and
      of ``b`` from ``p[k]``, divided by :data:`TWO_FACE_FIT`; ``outside`` how far
      the two moved points lie outside the square at least (:func:`outside_distance`;
      the back edge is beyond the face, not one of its own sides), ``inf`` for
      three-face readings.

    ``index`` is ``[p[k-step], p[k], p[k+step], p[k+2]]``'s corner indices, ``shift``
    ``t`` ``[..., 2]``.
    """
    # how far each L point lies outside the square: the same for every corner and
    # direction, so it is computed once, when first needed
    beyond: dict[int, np.ndarray] = {}
    normals: list[tuple[np.ndarray, np.ndarray]] = []

    def outside(point: int) -> np.ndarray:
        if point not in beyond:
            if not normals:
                normals.append(_outward_normals(sq))
            beyond[point] = _beyond(lp[..., point, :], *normals[0])
        return beyond[point]

    for k in range(4):
        for step in (1, -1):
            index = ((k - step) % 4, k, (k + step) % 4, (k + 2) % 4)
            q = sq[..., index[:3], :]
            shifts = lp - q
            t = shifts.mean(axis=-2)
            dev = np.linalg.norm(shifts - t[..., None, :], axis=-1).max(axis=-1)
            yield index, None, dev, t, np.full(dev.shape, np.inf)
            for a, v, b in TWO_FACE_ENDS:
                sa = lp[..., a, :] - q[..., 0, :]
                sv = lp[..., v, :] - q[..., 1, :]
                t = (sa + sv) / 2
                dev = np.maximum(np.linalg.norm(sa - t, axis=-1),
                                 np.linalg.norm(lp[..., b, :] - q[..., 1, :], axis=-1)
                                 ) / TWO_FACE_FIT
                out = np.minimum(outside(a), outside(v))
                yield index, (a, v, b), dev, t, out


def k_is_translated(S: np.ndarray, L: np.ndarray, tol: Tolerances) -> np.ndarray:
    """The L-face ``L`` is a shifted copy of three adjacent corners of the square ``S``,
    or the back edge and depth edge of a box seen with two faces (:func:`translations`;
    see :func:`~hmlv.vision.routines.composites.is_translated`)."""
    S = np.asarray(S, dtype=np.float64).reshape(-1, 4, 2)
    L = np.asarray(L, dtype=np.float64).reshape(-1, 3, 2)
    sides = np.linalg.norm(np.roll(S, -1, axis=1) - S, axis=2)
    side = sides.mean(axis=1)[:, None]
    r = tol.meet_px + tol.meet_rel * side
    out = np.zeros((len(S), len(L)), dtype=bool)
    least = tol.translate_min_rel * side
    # a face seen obliquely is foreshortened across: its longest side is the box's edge
    most = tol.translate_max_rel * sides.max(axis=1)[:, None]
    for _, _, dev, t, beyond in translations(S[:, None], L[None, :]):
        size = np.linalg.norm(t, axis=-1)
        out |= (dev <= r) & (size >= least) & (size <= most) & (beyond >= least)
    return out
