"""Vectorised pairwise kernels of the primitive routines (numpy broadcasting).

Each kernel takes two arrays of primitives and returns ``bool[na, nb]``.  Lines (and
corner pairs read as segments) are ``float[n, 4]`` rows ``x1, y1, x2, y2``; sectors
are ``float[n, 7]`` rows ``cx, cy, a, b, angle, start, end``; corners ``float[n, 2]``.
The scalar routines in :mod:`hmlv.vision.routines.primitives` call these kernels on
one-row arrays, so the two can never disagree.
"""

from __future__ import annotations

import numpy as np

from hmlv.vision.routines.tolerances import Tolerances

__all__ = [
    "line_pair_geometry",
    "split_wheel",
    "k_is_perpendicular",
    "k_is_parallel_lines",
    "k_angle_gt_than_five",
    "k_intersects_ordered",
    "k_positive_intersection",
    "k_is_diff",
    "k_suitable_size_lines",
    "k_suitable_length",
    "k_similar_length",
    "k_suitable_dist_bw_lines",
    "k_is_parallel_sectors",
    "k_is_different_sectors",
    "k_suitable_as_cylinder_sectors",
    "k_suitable_dist_bw_sectors",
    "k_sufficient_gap",
]


#: rounding slack so that a value exactly at a tolerance counts as within it
_EPS = 1e-12


class _Lines:
    """Per-segment quantities of an ``[n, 4]`` array: endpoints, lengths, unit directions."""

    def __init__(self, A) -> None:
        A = np.asarray(A, dtype=np.float64).reshape(-1, 4)
        self.p = A[:, :2]
        self.q = A[:, 2:]
        d = self.q - self.p
        self.length = np.hypot(d[:, 0], d[:, 1])
        self.u = d / np.maximum(self.length, 1e-12)[:, None]


def _abs_cos(a: _Lines, b: _Lines) -> np.ndarray:
    """``|cos|`` of the angle between every pair, ``[na, nb]``."""
    return np.abs(a.u @ b.u.T)


def line_pair_geometry(A, B) -> dict[str, np.ndarray]:
    """Intersection quantities of all line pairs, each ``[na, nb]``.

    ``len_a, len_b`` lengths; ``theta`` acute angle between the lines (degrees,
    ``[0, 90]``); ``ta, tb`` the parameters of the intersection of the infinite lines
    along each segment (0 at ``p1``, 1 at ``p2``; NaN when parallel); ``x, y`` the
    intersection point.
    """
    a, b = _Lines(A), _Lines(B)
    la, lb = a.length[:, None], b.length[None, :]
    # cross and dot of the direction vectors (not unit) for every pair
    dax, day = (a.q - a.p).T
    dbx, dby = (b.q - b.p).T
    den = dax[:, None] * dby[None, :] - day[:, None] * dbx[None, :]
    parallel = np.abs(den) < 1e-9 * np.maximum(la * lb, 1e-12)
    safe = np.where(parallel, 1.0, den)
    wx = b.p[None, :, 0] - a.p[:, None, 0]
    wy = b.p[None, :, 1] - a.p[:, None, 1]
    ta = (wx * dby[None, :] - wy * dbx[None, :]) / safe
    tb = (wx * day[:, None] - wy * dax[:, None]) / safe
    ta[parallel] = np.nan
    tb[parallel] = np.nan
    theta = np.degrees(np.arccos(np.clip(_abs_cos(a, b), 0.0, 1.0)))
    shape = ta.shape
    return {
        "len_a": np.broadcast_to(la, shape),
        "len_b": np.broadcast_to(lb, shape),
        "theta": theta,
        "ta": ta,
        "tb": tb,
        "x": a.p[:, None, 0] + ta * dax[:, None],
        "y": a.p[:, None, 1] + ta * day[:, None],
        "a": a,
        "b": b,
    }


def _radius(la, lb, tol: Tolerances) -> np.ndarray:
    return tol.meet_px + tol.meet_rel * np.minimum(la, lb)


def k_is_perpendicular(A, B, tol: Tolerances) -> np.ndarray:
    """``|90 - theta| <= perpendicular_deg`` (``theta`` the acute angle between the lines)."""
    return _abs_cos(_Lines(A), _Lines(B)) <= np.sin(np.radians(tol.perpendicular_deg)) + _EPS


def k_is_parallel_lines(A, B, tol: Tolerances) -> np.ndarray:
    """``theta <= parallel_deg``."""
    return _abs_cos(_Lines(A), _Lines(B)) >= np.cos(np.radians(tol.parallel_deg)) - _EPS


def k_angle_gt_than_five(A, B, tol: Tolerances) -> np.ndarray:
    """``theta > min_angle_deg`` (5 degrees in the thesis)."""
    return _abs_cos(_Lines(A), _Lines(B)) < np.cos(np.radians(tol.min_angle_deg)) - _EPS


def k_intersects_ordered(A, B, tol: Tolerances) -> np.ndarray:
    """The segments meet end to end, and the second turns clockwise (on screen) from the first.

    With ``X`` the intersection of the infinite lines and ``r = meet_px + meet_rel *
    shorter length``: ``X`` is within ``r`` of an endpoint of each segment; and with
    ``E_a, E_b`` each segment's endpoint farther from ``X``, ``cross(E_a - X, E_b - X) > 0``
    (image coordinates, y down).  So of ``(l1, l2)`` and ``(l2, l1)`` exactly one holds
    for two meeting segments.  Parallel segments never intersect.
    """
    g = line_pair_geometry(A, B)
    r = _radius(g["len_a"], g["len_b"], tol)
    ta, tb = g["ta"], g["tb"]
    a, b = g["a"], g["b"]
    with np.errstate(invalid="ignore"):
        near_a = np.minimum(np.abs(ta), np.abs(1.0 - ta)) * g["len_a"] <= r
        near_b = np.minimum(np.abs(tb), np.abs(1.0 - tb)) * g["len_b"] <= r
        # far end: p1 when X is nearer p2 (|t| > |1 - t|), else p2
        pick_a = np.abs(ta) > np.abs(1.0 - ta)
        pick_b = np.abs(tb) > np.abs(1.0 - tb)
    ax = np.where(pick_a, a.p[:, None, 0], a.q[:, None, 0]) - g["x"]
    ay = np.where(pick_a, a.p[:, None, 1], a.q[:, None, 1]) - g["y"]
    bx = np.where(pick_b, b.p[None, :, 0], b.q[None, :, 0]) - g["x"]
    by = np.where(pick_b, b.p[None, :, 1], b.q[None, :, 1]) - g["y"]
    with np.errstate(invalid="ignore"):
        ordered = ax * by - ay * bx > 0
    return near_a & near_b & ordered & np.isfinite(ta)


def k_positive_intersection(A, B, tol: Tolerances) -> np.ndarray:
    """The intersection lies on both segments, not only on their extensions.

    ``ta`` in ``[-r / len_a, 1 + r / len_a]`` and likewise ``tb``, with ``r`` the meeting
    radius of :func:`k_intersects_ordered`.  Parallel segments: false.
    """
    g = line_pair_geometry(A, B)
    r = _radius(g["len_a"], g["len_b"], tol)
    ea = r / np.maximum(g["len_a"], 1e-12)
    eb = r / np.maximum(g["len_b"], 1e-12)
    with np.errstate(invalid="ignore"):
        ok_a = (g["ta"] >= -ea) & (g["ta"] <= 1.0 + ea)
        ok_b = (g["tb"] >= -eb) & (g["tb"] <= 1.0 + eb)
    return ok_a & ok_b


def _dist(p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Distances between every row of ``p`` ``[na, 2]`` and of ``q`` ``[nb, 2]``."""
    return np.hypot(p[:, None, 0] - q[None, :, 0], p[:, None, 1] - q[None, :, 1])


def k_is_diff(A, B, tol: Tolerances) -> np.ndarray:
    """Not two copies of one segment.

    Copies: ``theta <= duplicate_angle_deg`` and, for the better of the two endpoint
    matchings, both matched endpoints within ``duplicate_px``.
    """
    a, b = _Lines(A), _Lines(B)
    straight = np.maximum(_dist(a.p, b.p), _dist(a.q, b.q))
    swapped = np.maximum(_dist(a.p, b.q), _dist(a.q, b.p))
    same = (_abs_cos(a, b) >= np.cos(np.radians(tol.duplicate_angle_deg)) - _EPS) & (
        np.minimum(straight, swapped) <= tol.duplicate_px
    )
    return ~same


def _ratio(A, B) -> tuple[np.ndarray, np.ndarray]:
    la, lb = _Lines(A).length[:, None], _Lines(B).length[None, :]
    short = np.minimum(la, lb)
    return short, short / np.maximum(np.maximum(la, lb), 1e-12)


def k_suitable_size_lines(A, B, tol: Tolerances) -> np.ndarray:
    """Both at least ``min_line_px`` long and shorter/longer at least ``size_ratio_min``."""
    short, ratio = _ratio(A, B)
    return (short >= tol.min_line_px) & (ratio >= tol.size_ratio_min)


def k_suitable_length(A, B, tol: Tolerances) -> np.ndarray:
    """Both at least ``min_line_px`` long and shorter/longer at least ``length_ratio_min``."""
    short, ratio = _ratio(A, B)
    return (short >= tol.min_line_px) & (ratio >= tol.length_ratio_min)


def k_similar_length(A, B, tol: Tolerances) -> np.ndarray:
    """``|len_a - len_b| <= similar_length_rel * max(len_a, len_b)``."""
    la, lb = _Lines(A).length[:, None], _Lines(B).length[None, :]
    return np.abs(la - lb) <= tol.similar_length_rel * np.maximum(la, lb)


def k_suitable_dist_bw_lines(A, B, tol: Tolerances) -> np.ndarray:
    """Side lines of a cylinder: a suitable distance apart, side by side.

    ``d`` = mean of the distance of each segment's midpoint from the other's line; need
    ``line_dist_min_px <= d <= line_dist_max_rel * mean length``, and the projection of
    the second segment onto the first overlaps it by at least ``parallel_overlap_min``
    times the shorter length.
    """
    a, b = _Lines(A), _Lines(B)
    ma = (a.p + a.q) / 2
    mb = (b.p + b.q) / 2

    def off(m, line, rows):
        # distance of each point m (other set) from each line (this set)
        dx = m[None, :, 0] - line.p[:, None, 0]
        dy = m[None, :, 1] - line.p[:, None, 1]
        return np.abs(dx * line.u[:, None, 1] - dy * line.u[:, None, 0])

    d = (off(mb, a, True) + off(ma, b, False).T) / 2
    t1 = (b.p[None, :, 0] - a.p[:, None, 0]) * a.u[:, None, 0] + (
        b.p[None, :, 1] - a.p[:, None, 1]
    ) * a.u[:, None, 1]
    t2 = (b.q[None, :, 0] - a.p[:, None, 0]) * a.u[:, None, 0] + (
        b.q[None, :, 1] - a.p[:, None, 1]
    ) * a.u[:, None, 1]
    la, lb = a.length[:, None], b.length[None, :]
    overlap = np.minimum(la, np.maximum(t1, t2)) - np.maximum(0.0, np.minimum(t1, t2))
    return (
        (d >= tol.line_dist_min_px)
        & (d <= tol.line_dist_max_rel * (la + lb) / 2)
        & (overlap >= tol.parallel_overlap_min * np.minimum(la, lb))
    )


def _sectors(S, T):
    S = np.asarray(S, dtype=np.float64).reshape(-1, 7)[:, None, :]
    T = np.asarray(T, dtype=np.float64).reshape(-1, 7)[None, :, :]
    return S, T


def _round(S, tol: Tolerances):
    return S[..., 3] >= tol.round_ratio * S[..., 2]


def k_is_parallel_sectors(S, T, tol: Tolerances) -> np.ndarray:
    """Major axes within ``sector_parallel_deg`` (mod 180), or both sectors round."""
    S, T = _sectors(S, T)
    diff = np.abs(S[..., 4] - T[..., 4]) % 180.0
    diff = np.minimum(diff, 180.0 - diff)
    return (diff <= tol.sector_parallel_deg) | (_round(S, tol) & _round(T, tol))


def _one_ellipse(S, T, tol: Tolerances):
    """Centres within ``same_center_px`` and semi-axes within ``same_axes_rel`` times
    the larger major semi-axis (broadcast rows)."""
    dc = np.hypot(S[..., 0] - T[..., 0], S[..., 1] - T[..., 1])
    atol = tol.same_axes_rel * np.maximum(S[..., 2], T[..., 2])
    return (
        (dc <= tol.same_center_px)
        & (np.abs(S[..., 2] - T[..., 2]) <= atol)
        & (np.abs(S[..., 3] - T[..., 3]) <= atol)
    )


def _arc_overlap(S, T) -> np.ndarray:
    """Degrees of arc two sectors of one ellipse share (their arcs taken modulo 360)."""
    s0, es = S[..., 5] % 360.0, np.clip(S[..., 6] - S[..., 5], 0.0, 360.0)
    t0, et = T[..., 5] % 360.0, np.clip(T[..., 6] - T[..., 5], 0.0, 360.0)
    total = np.zeros(np.broadcast(s0, t0).shape)
    for shift in (-360.0, 0.0, 360.0):
        lo = np.maximum(s0, t0 + shift)
        hi = np.minimum(s0 + es, t0 + shift + et)
        total = total + np.clip(hi - lo, 0.0, None)
    return total


def _split_wheel(S, T, tol: Tolerances):
    """Two sectors of one round ellipse whose arcs share at most a tenth of the shorter
    and together cover at least ``full_curve_deg``: a circle split by a diameter into
    two sectors (the thesis's ``cylinderSectors`` of a train's wheel)."""
    es = np.clip(S[..., 6] - S[..., 5], 0.0, 360.0)
    et = np.clip(T[..., 6] - T[..., 5], 0.0, 360.0)
    overlap = _arc_overlap(S, T)
    return (
        _one_ellipse(S, T, tol) & _round(S, tol) & _round(T, tol)
        & (overlap <= 0.1 * np.minimum(es, et))
        & (es + et - overlap >= tol.full_curve_deg)
    )


def split_wheel(s, t, tol: Tolerances) -> bool:
    """:func:`_split_wheel` of two :class:`~hmlv.vision.geometry.Sector` objects."""
    row = lambda g: np.array([[*g.center, *g.axes, g.angle, g.start, g.end]])  # noqa: E731
    S, T = _sectors(row(s), row(t))
    return bool(_split_wheel(S, T, tol)[0, 0])


def k_is_different_sectors(S, T, tol: Tolerances) -> np.ndarray:
    """Not one sector twice: centres farther than ``same_center_px``, or a semi-axis
    differing by more than ``same_axes_rel`` times the larger major semi-axis, or the
    two halves of a split wheel (:func:`_split_wheel`: one ellipse, disjoint arcs)."""
    S, T = _sectors(S, T)
    return ~_one_ellipse(S, T, tol) | _split_wheel(S, T, tol)


def k_suitable_as_cylinder_sectors(S, T, tol: Tolerances) -> np.ndarray:
    """Major semi-axes differ by at most ``cyl_axes_rel`` times the larger one."""
    S, T = _sectors(S, T)
    return np.abs(S[..., 2] - T[..., 2]) <= tol.cyl_axes_rel * np.maximum(S[..., 2], T[..., 2])


def k_suitable_dist_bw_sectors(S, T, tol: Tolerances) -> np.ndarray:
    """Cylinder ends: centres displaced along the first sector's minor axis.

    ``D`` = centre distance, ``a`` = mean major semi-axis: need
    ``cyl_sector_dist_min_rel * a <= D <= cyl_sector_dist_max_rel * a`` and the angle
    between the displacement and the first sector's minor axis at most
    ``cyl_sector_offaxis_deg``.  A round first sector (minor semi-axis at least
    ``round_ratio`` times the major, a wheel) has no defined axis: any direction does.
    The two halves of a split wheel (:func:`_split_wheel`) share a centre and are
    suitably placed as they are.
    """
    S, T = _sectors(S, T)
    dx, dy = T[..., 0] - S[..., 0], T[..., 1] - S[..., 1]
    dist = np.hypot(dx, dy)
    a = (S[..., 2] + T[..., 2]) / 2
    ang = np.radians(S[..., 4])
    along = np.abs(dx * np.cos(ang) + dy * np.sin(ang))
    off_axis = np.degrees(np.arcsin(np.clip(along / np.maximum(dist, 1e-12), 0.0, 1.0)))
    return (
        (dist >= tol.cyl_sector_dist_min_rel * a)
        & (dist <= tol.cyl_sector_dist_max_rel * a)
        & ((off_axis <= tol.cyl_sector_offaxis_deg) | _round(S, tol))
    ) | _split_wheel(S, T, tol)


def k_sufficient_gap(P, Q, tol: Tolerances) -> np.ndarray:
    """``gap_min_px <= |p - q| <= gap_max_px``."""
    P = np.asarray(P, dtype=np.float64).reshape(-1, 2)[:, None, :]
    Q = np.asarray(Q, dtype=np.float64).reshape(-1, 2)[None, :, :]
    d = np.hypot(P[..., 0] - Q[..., 0], P[..., 1] - Q[..., 1])
    return (d >= tol.gap_min_px) & (d <= tol.gap_max_px)
