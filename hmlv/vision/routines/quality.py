"""Graded quality of object parts: how well a part is supported by the image's segments.

The spatial routines answer true or false within tolerances, so every candidate that
passes them gets the same marginal (all corner pairs of an image are equally
probable).  The runner still has to choose which of them to propagate when there are
more than a layer's part cap (``interface.max_parts``); these scores, in ``[0, 1]``,
say which candidates the layer-0 segments support best (or, ``squareShape``, which
faces are square).  They never enter the MLN: they only order equally probable parts
and, with a model's decision ``min_quality``, drop poorly graded candidates (see
``mln_files/README.md``, Part quality).

Each score is a vectorised function ``score(args, context, tol) -> float[n]``: ``args``
holds one row array (:func:`hmlv.vision.routines.as_array`) per argument of the graded
atoms, ``context`` the rows of the layer-0 primitives it reads; :data:`QUALITIES` maps
a manifest name to it with the argument kinds and the context kind.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from hmlv.errors import ConfigError, did_you_mean
from hmlv.vision.routines.composites_vec import translations
from hmlv.vision.routines.tolerances import Tolerances

__all__ = ["Quality", "QUALITIES", "get_quality", "junction_score", "edge_support",
           "corner_pair_quality", "box_edges", "hidden_corner_depth", "face_side_ratio",
           "face_angle_deviation", "box_aspect",
           "box_quality", "face_corners", "square_shape"]


@dataclass(frozen=True)
class Quality:
    """A part-quality score.

    Attributes
    ----------
    name : str
        The name a manifest output's ``quality`` entry gives.
    arg_kinds : tuple of str
        Geometry kinds of the graded atom's arguments (``("corner", "corner")``).
    context : str
        Geometry kind of the layer-0 primitives it reads (``line``).
    func : callable
        ``func(args, context, tol) -> float[n]`` on row arrays.
    """

    name: str
    arg_kinds: tuple[str, ...]
    context: str
    func: Callable[[list[np.ndarray], np.ndarray, Tolerances], np.ndarray]


def junction_score(points: np.ndarray, lines: np.ndarray, radius: float) -> np.ndarray:
    """``max(0, 1 - d / radius)``, ``d`` the distance of each point to the nearest line end.

    A corner of an object's outline is where its edge segments end; a corner that the
    detector fires on halfway along an edge is far from every segment end.

    Examples
    --------
    >>> junction_score(np.array([[0.0, 0.0], [5.0, 0.0], [50.0, 0.0]]),
    ...                np.array([[0.0, 1.0, 0.0, 40.0]]), 10.0).round(2).tolist()
    [0.9, 0.49, 0.0]
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    ln = np.asarray(lines, dtype=np.float64).reshape(-1, 4)
    if not len(p) or not len(ln) or radius <= 0:
        return np.zeros(len(p))
    ends = np.concatenate([ln[:, 0:2], ln[:, 2:4]])
    d = np.hypot(p[:, None, 0] - ends[None, :, 0], p[:, None, 1] - ends[None, :, 1]).min(axis=1)
    return np.clip(1.0 - d / radius, 0.0, 1.0)


def _project(points: np.ndarray, origins: np.ndarray, axes: np.ndarray) -> np.ndarray:
    """``out[i, j] = (points[j] - origins[i]) . axes[i]``."""
    return ((points[None, :, 0] - origins[:, None, 0]) * axes[:, None, 0]
            + (points[None, :, 1] - origins[:, None, 1]) * axes[:, None, 1])


def edge_support(segments: np.ndarray, lines: np.ndarray, dist_px: float, angle_deg: float
                 ) -> np.ndarray:
    """Fraction of each segment ``[x1, y1, x2, y2]`` covered by lines lying along it.

    A line lies along a segment when their directions differ by at most ``angle_deg``
    and both its ends are within ``dist_px`` of the segment's support line; its
    projection onto the segment (clipped to it) covers that stretch.  Overlapping
    stretches of several lines are counted once.

    Examples
    --------
    >>> seg = np.array([[0.0, 0.0, 100.0, 0.0]])
    >>> lines = np.array([[10.0, 1.0, 50.0, 1.0], [40.0, -1.0, 70.0, 0.0],
    ...                   [0.0, 0.0, 0.0, 90.0]])
    >>> edge_support(seg, lines, 3.0, 10.0).round(2).tolist()
    [0.6]
    """
    s = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    ln = np.asarray(lines, dtype=np.float64).reshape(-1, 4)
    out = np.zeros(len(s))
    if not len(s) or not len(ln):
        return out
    p, d = s[:, 0:2], s[:, 2:4] - s[:, 0:2]
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / np.maximum(length, 1e-12)[:, None]
    n = np.stack([-u[:, 1], u[:, 0]], axis=1)
    a, b = ln[:, 0:2], ln[:, 2:4]
    ld = b - a
    llen = np.maximum(np.hypot(ld[:, 0], ld[:, 1]), 1e-12)
    cos = np.abs(u @ ld.T) / llen[None, :]
    parallel = cos >= np.cos(np.radians(angle_deg)) - 1e-12
    off_a, off_b = np.abs(_project(a, p, n)), np.abs(_project(b, p, n))
    along = parallel & (off_a <= dist_px) & (off_b <= dist_px)
    ta, tb = _project(a, p, u), _project(b, p, u)
    lo = np.clip(np.minimum(ta, tb), 0.0, length[:, None])
    hi = np.clip(np.maximum(ta, tb), 0.0, length[:, None])
    # the union of each segment's stretches, all segments at once: sorted by start,
    # each stretch adds what reaches beyond the furthest end before it
    use = along & (hi > lo) & (length > 0)[:, None]
    lo, hi = np.where(use, lo, 0.0), np.where(use, hi, 0.0)
    order = np.argsort(lo, axis=1, kind="stable")
    starts, ends = np.take_along_axis(lo, order, 1), np.take_along_axis(hi, order, 1)
    reach = np.empty_like(ends)
    reach[:, 0] = -np.inf
    np.maximum.accumulate(ends[:, :-1], axis=1, out=reach[:, 1:])
    covered = np.maximum(ends - np.maximum(starts, reach), 0.0).sum(axis=1)
    return np.where(length > 0, covered / np.maximum(length, 1e-12), 0.0)


def corner_pair_quality(args: list[np.ndarray], lines: np.ndarray, tol: Tolerances
                        ) -> np.ndarray:
    """How much a corner pair looks like one edge of an outline (``args``: the two
    corners' ``[x, y]`` rows).

    The product of the pair's :func:`edge_support` (lines along it within ``support_px``
    and ``support_deg``) and the :func:`junction_score` of its two corners
    (radius ``meet_px``): a pair of segment-end corners joined by a segment scores
    near 1; corners picked halfway along an edge, or joined by nothing, near 0.
    """
    c1 = np.asarray(args[0], dtype=np.float64).reshape(-1, 2)
    c2 = np.asarray(args[1], dtype=np.float64).reshape(-1, 2)
    support = edge_support(np.hstack([c1, c2]), lines, tol.support_px, tol.support_deg)
    return support * junction_score(c1, lines, tol.meet_px) * junction_score(c2, lines,
                                                                             tol.meet_px)


def _match_l(sq: np.ndarray, lp: np.ndarray
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """For each square ``[n, 4, 2]`` and L ``[n, 3, 2]``: the reading of
    :func:`~hmlv.vision.routines.composites_vec.translations` that fits best (the
    matching of ``isTranslated``).

    Returns the square's corner indices ``(k - s, k, k + s, k + 2)`` ``[n, 4]``, the
    mean shift ``[n, 2]``, whether the reading is a two-face one ``[n]``, and the L's
    points in reading order ``[n, 3, 2]`` (three-face: ``(e1, v, e2)`` as matched to
    ``p[k-s], p[k], p[k+s]``; two-face: moved end, vertex, the end on ``p[k]``).
    """
    n = len(sq)
    best = np.full(n, np.inf)
    index = np.zeros((n, 4), dtype=np.int64)
    shift = np.zeros((n, 2))
    two = np.zeros(n, dtype=bool)
    order = np.tile(np.arange(3), (n, 1))
    for idx, ends, dev, t, _ in translations(sq, lp):
        better = dev < best
        best[better] = dev[better]
        index[better] = idx
        shift[better] = t[better]
        two[better] = ends is not None
        order[better] = ends if ends is not None else (0, 1, 2)
    return index, shift, two, np.take_along_axis(lp, order[:, :, None], axis=1)


def box_edges(squares: np.ndarray, ls: np.ndarray) -> np.ndarray:
    """The nine edges ``[n, 9, 4]`` of a box read as a square plus its translated L.

    ``squares`` holds four ordered corners per row (``[n, 8]``), ``ls`` the L's
    ``(e1, v, e2)`` (``[n, 6]``).  The L is matched to the square's corners as
    ``isTranslated`` does (:func:`_match_l`); the edges are the square's four sides,
    the L's two arms and the three edges from the matched corners ``p[k-s], p[k],
    p[k+s]`` to the L's points: the nine edges of a box seen with three faces, whose
    seven corners these are.  In a two-face reading the depth edge at ``p[k]`` is the
    L's second arm and the one at ``p[k+s]`` is hidden (:func:`_edge_weights`).
    """
    sq, lp = _as_reading(squares, ls)
    index, shift, two, lq = _match_l(sq, lp)
    return _box_edges(sq, lq, index, shift, two)


def _as_reading(squares: np.ndarray, ls: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Square rows as ``[n, 4, 2]`` corners and L rows as ``[n, 3, 2]`` points."""
    return (np.asarray(squares, dtype=np.float64).reshape(-1, 4, 2),
            np.asarray(ls, dtype=np.float64).reshape(-1, 3, 2))


def _box_edges(sq: np.ndarray, lq: np.ndarray, index: np.ndarray, shift: np.ndarray,
               two: np.ndarray) -> np.ndarray:
    """:func:`box_edges` for a matching of :func:`_match_l` (``lq`` in reading order);
    a two-face reading's depth edges run from the corners to the corners moved by
    the shift."""
    corners = np.take_along_axis(sq, index[:, :3, None], axis=1)
    sides = np.concatenate([sq, np.roll(sq, -1, axis=1)], axis=2)            # [n, 4, 4]
    arms = np.concatenate([lq[:, [0, 1]], lq[:, [1, 2]]], axis=2)           # [n, 2, 4]
    ends = np.where(two[:, None, None], corners + shift[:, None, :], lq)
    depth = np.concatenate([corners, ends], axis=2)                         # [n, 3, 4]
    return np.concatenate([sides, arms, depth], axis=1)


def _edge_weights(two: np.ndarray) -> np.ndarray:
    """``[n, 9]`` weights of :func:`box_edges`: all nine count in a three-face reading;
    in a two-face one the depth edge at ``p[k]`` (the L's arm again) and the hidden one
    at ``p[k+s]`` do not."""
    w = np.ones((len(two), 9))
    w[two, 7:] = 0.0
    return w


def hidden_corner_depth(squares: np.ndarray, ls: np.ndarray) -> np.ndarray:
    """How far the box's hidden corner lies inside the hull of its visible ones.

    The eighth corner of a box read as a square plus its translated L is the fourth
    square corner ``p[k+2]`` moved by the L's shift.  Seen with three faces, it is hidden
    behind them, inside the convex hull of the seven corners (positive distance); a
    square and an L that do not make one box put it outside (negative).  In a two-face
    reading the hidden corner is ``p[k+s]`` moved (the third face is out of sight, so
    its far corner must lie inside the six visible ones).

    Examples
    --------
    >>> sq = np.array([[0.0, 10, 10, 10, 10, 20, 0, 20]] * 2)  # front face
    >>> back = np.array([[4.0, 6, 14, 6, 14, 16],              # seen from above right
    ...                  [4.0, 6, 4, 16, 14, 16]])             # the back face turned wrong
    >>> hidden_corner_depth(sq, back).round(1).tolist()
    [4.0, -5.7]
    """
    sq, lp = _as_reading(squares, ls)
    index, shift, two, lq = _match_l(sq, lp)
    return _hidden_depth(sq, lq, index, shift, two)


def _hidden_depth(sq: np.ndarray, lq: np.ndarray, index: np.ndarray, shift: np.ndarray,
                  two: np.ndarray) -> np.ndarray:
    """:func:`hidden_corner_depth` for a matching of :func:`_match_l`."""
    hidden = sq[np.arange(len(sq)), np.where(two, index[:, 2], index[:, 3])] + shift
    out = np.zeros(len(sq))
    for i in range(len(sq)):
        hull = cv2.convexHull(np.vstack([sq[i], lq[i]]).astype(np.float32))
        out[i] = cv2.pointPolygonTest(hull, (float(hidden[i, 0]), float(hidden[i, 1])), True)
    return out


def box_quality(args: list[np.ndarray], lines: np.ndarray, tol: Tolerances) -> np.ndarray:
    """Mean :func:`edge_support` (within ``support_px`` and ``support_deg``) of the nine
    visible edges of a cube reading (``args``: square-of-corners rows ``[n, 8]`` and L
    rows ``[n, 6]``, see :func:`box_edges`); 0 when the reading is no box: its hidden
    corner lies more than ``meet_px`` outside the hull of the visible ones
    (:func:`hidden_corner_depth`), or its face is no parallelogram in perspective
    (opposite sides shorter/longer below ``box_face_ratio_min``, :func:`face_side_ratio`,
    or an interior angle off 90 degrees by more than ``box_face_angle_deg``,
    :func:`face_angle_deviation`),
    or the L best matched to the square's corners is shifted by less than
    ``translate_min_rel`` times the mean side (the L is the face's own corners, a flat
    reading), or the box of its seven corners is more than ``box_aspect_max`` times as
    wide as high or as high as wide (:func:`box_aspect`; no view of a cube is).

    A two-face reading (:func:`~hmlv.vision.routines.composites_vec.translations`) is
    graded on its seven edges, the two hidden ones counting as unsupported (at most
    7/9): it has less evidence than a reading of three faces.

    A real cube shows most of its nine outline and face edges as segments; a reading
    that combines a square and an L of two different objects, or of one object and the
    table, has its depth edges (square corner to L point) where no segment is.
    """
    sq, lp = _as_reading(args[0], args[1])
    n = len(sq)
    if not n:
        return np.zeros(0)
    index, shift, two, lq = _match_l(sq, lp)
    support = edge_support(_box_edges(sq, lq, index, shift, two).reshape(-1, 4), lines,
                           tol.support_px, tol.support_deg).reshape(n, 9)
    weights = _edge_weights(two)
    side = np.linalg.norm(np.roll(sq, -1, axis=1) - sq, axis=2).mean(axis=1)
    consistent = ((_hidden_depth(sq, lq, index, shift, two) >= -tol.meet_px)
                  & (face_side_ratio(args[0]) >= tol.box_face_ratio_min)
                  & (face_angle_deviation(args[0]) <= tol.box_face_angle_deg)
                  & (np.linalg.norm(shift, axis=1) >= tol.translate_min_rel * side)
                  & (box_aspect(args[0], args[1]) <= tol.box_aspect_max))
    # a two-face reading shows seven of the nine edges: the two out of sight count as
    # unsupported, so a reading with all its edges seen ranks first
    return (support * weights).sum(axis=1) / 9.0 * consistent


def box_aspect(squares: np.ndarray, ls: np.ndarray) -> np.ndarray:
    """``max(w / h, h / w)`` of the box around a reading's square corners and L points.

    Examples
    --------
    >>> box_aspect(np.array([[0.0, 0, 10, 0, 10, 10, 0, 10]]),
    ...            np.array([[4.0, -4, 14, -4, 14, 6]])).round(2).tolist()
    [1.0]
    >>> box_aspect(np.array([[0.0, 0, 30, 0, 30, 10, 0, 10]]),
    ...            np.array([[3.0, -3, 33, -3, 33, 7]])).round(2).tolist()
    [2.54]
    """
    pts = np.concatenate(_as_reading(squares, ls), axis=1)
    ext = pts.max(axis=1) - pts.min(axis=1)
    w, h = np.maximum(ext[:, 0], 1e-9), np.maximum(ext[:, 1], 1e-9)
    return np.maximum(w / h, h / w)


def face_angle_deviation(squares: np.ndarray) -> np.ndarray:
    """Largest deviation from 90 degrees of a quadrilateral's four interior angles.

    ``cpairLintersects`` checks the corners of its two L's, i.e. two opposite corners of
    the face; the other two can be as sharp as a dart's.

    Examples
    --------
    >>> face_angle_deviation(np.array([[0.0, 0, 10, 0, 10, 10, 0, 10],
    ...                                [0.0, 0, 10, 0, 20, 10, 10, 10]])).round(1).tolist()
    [0.0, 45.0]
    """
    sq = np.asarray(squares, dtype=np.float64).reshape(-1, 4, 2)
    prev = np.roll(sq, 1, axis=1) - sq
    nxt = np.roll(sq, -1, axis=1) - sq
    cos = (prev * nxt).sum(axis=2) / np.maximum(
        np.linalg.norm(prev, axis=2) * np.linalg.norm(nxt, axis=2), 1e-12)
    angles = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return np.abs(angles - 90.0).max(axis=1)


def face_side_ratio(squares: np.ndarray) -> np.ndarray:
    """Smaller of the two ratios shorter/longer of a quadrilateral's opposite sides.

    A cube face in perspective stays close to a parallelogram (ratios near 1); four
    corners of an arrow or a kite, which ``cpairLintersects`` also accepts, do not.

    Examples
    --------
    >>> face_side_ratio(np.array([[0.0, 0, 10, 0, 10, 10, 0, 10],
    ...                           [0.0, 0, 40, 0, 30, 10, 10, 10]])).round(2).tolist()
    [1.0, 0.5]
    """
    sq = np.asarray(squares, dtype=np.float64).reshape(-1, 4, 2)
    sides = np.linalg.norm(np.roll(sq, -1, axis=1) - sq, axis=2)
    ratio = np.minimum(sides[:, :2], sides[:, 2:]) / np.maximum(
        np.maximum(sides[:, :2], sides[:, 2:]), 1e-12)
    return ratio.min(axis=1)


def face_corners(ls1: np.ndarray, ls2: np.ndarray) -> np.ndarray:
    """The four corners ``[n, 4, 2]`` of the faces of two L-structures at opposite
    corners (rows ``(e1, v, e2)``), in angular order around their centroid: the two
    vertices and the arm ends merged pairwise, as
    :meth:`hmlv.vision.geometry.SquareFace.points` builds them.

    Examples
    --------
    >>> face_corners(np.array([[10.0, 0, 0, 0, 0, 10]]),
    ...              np.array([[0.0, 10, 10, 10, 10, 0]])).tolist()
    [[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0], [0.0, 10.0]]]
    """
    a = np.asarray(ls1, dtype=np.float64).reshape(-1, 3, 2)
    b = np.asarray(ls2, dtype=np.float64).reshape(-1, 3, 2)
    near = (np.linalg.norm(a[:, 0] - b[:, 0], axis=1) + np.linalg.norm(a[:, 2] - b[:, 2], axis=1)
            <= np.linalg.norm(a[:, 0] - b[:, 2], axis=1)
            + np.linalg.norm(a[:, 2] - b[:, 0], axis=1))[:, None]
    m1 = np.where(near, (a[:, 0] + b[:, 0]) / 2, (a[:, 0] + b[:, 2]) / 2)
    m2 = np.where(near, (a[:, 2] + b[:, 2]) / 2, (a[:, 2] + b[:, 0]) / 2)
    p = np.stack([a[:, 1], m1, b[:, 1], m2], axis=1)
    d = p - p.mean(axis=1, keepdims=True)
    order = np.argsort(np.arctan2(d[:, :, 1], d[:, :, 0]), axis=1, kind="stable")
    return np.take_along_axis(p, order[:, :, None], axis=1)


def square_shape(args: list[np.ndarray], lines: np.ndarray, tol: Tolerances) -> np.ndarray:
    """How square the face of a ``square(lstruct, lstruct)`` atom is, in [0, 1].

    ``1 - worst / 2``, ``worst`` the larger of the face's side spread (largest
    ``|side - mean| / mean``) over ``square_side_rel`` and its corner error (largest
    deviation from 90 degrees) over ``square_angle_deg``: at least 0.5 exactly when
    ``isSquare`` accepts the face, as the train's layers require of their faces.  The
    square rule checks only that two L's close a quadrilateral, so a face of two
    neighbouring squares' L's (a train's body and the line across its wheels) passes it
    at any aspect.  ``lines`` is not read.

    Examples
    --------
    >>> from hmlv.vision.routines.tolerances import Tolerances
    >>> square = [np.array([[10.0, 0, 0, 0, 0, 10]]), np.array([[0.0, 10, 10, 10, 10, 0]])]
    >>> oblong = [np.array([[30.0, 0, 0, 0, 0, 10]]), np.array([[0.0, 10, 30, 10, 30, 0]])]
    >>> tol = Tolerances()
    >>> float(square_shape(square, None, tol)[0]), float(square_shape(oblong, None, tol)[0])
    (1.0, 0.0)
    """
    p = face_corners(args[0], args[1])
    sides = np.linalg.norm(np.roll(p, -1, axis=1) - p, axis=2)
    mean = sides.mean(axis=1)
    spread = np.abs(sides - mean[:, None]).max(axis=1) / np.maximum(mean, 1e-12)
    worst = np.maximum(spread / tol.square_side_rel,
                       face_angle_deviation(p.reshape(-1, 8)) / tol.square_angle_deg)
    return np.where(mean > 0, np.clip(1.0 - 0.5 * worst, 0.0, 1.0), 0.0)


#: manifest name -> quality score
QUALITIES: dict[str, Quality] = {
    "edgeSupport": Quality("edgeSupport", ("corner", "corner"), "line", corner_pair_quality),
    "boxEdgeSupport": Quality("boxEdgeSupport", ("squarecorners", "lstruct"), "line",
                              box_quality),
    "squareShape": Quality("squareShape", ("lstruct", "lstruct"), "line", square_shape),
}


def get_quality(name: str) -> Quality:
    """The quality score called ``name``.

    Raises
    ------
    ConfigError
        No score of that name (with a did-you-mean).
    """
    if name not in QUALITIES:
        raise ConfigError(f"unknown part quality '{name}'{did_you_mean(name, QUALITIES)}")
    return QUALITIES[name]
