"""Line segments from polygon approximation of edge chains.

On clean, thin edges (rendered scenes) each connected edge chain is approximated by a
polygon (Douglas-Peucker, ``cv2.approxPolyDP``); every polygon side that is long
enough becomes a segment, refitted by least squares to the chain points it spans.
Unlike the probabilistic Hough transform this splits an outline exactly at its
corners, so one straight edge gives one segment ending at the corner.  A chain traced
by ``cv2.findContours`` runs out and back along a thin edge, so each side appears
twice; :func:`hmlv.vision.operators.lines.merge_segments` joins the duplicates, and
:func:`drop_contained` removes short pieces lying along a longer side (the two
traversals of an acute corner can differ by a spur).
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = ["polygon_segments", "drop_contained", "joined_segments"]


def polygon_segments(
    edges: np.ndarray,
    *,
    epsilon_px: float = 2.0,
    min_length: float = 10.0,
    max_rms_px: float = 1.0,
    max_sagitta_px: float = 1.0,
) -> np.ndarray:
    """Straight sides of the polygonal approximations of the edge chains.

    Parameters
    ----------
    edges : ndarray
        ``uint8[h, w]`` thin edge map (Canny output), non-zero = edge.
    epsilon_px : float
        Douglas-Peucker tolerance: largest distance of a chain point from its side.
    min_length : float
        Shortest side kept.
    max_rms_px : float
        Sides whose points lie farther (RMS) from the fitted line are dropped.
    max_sagitta_px : float
        Sides whose points bow away from the fitted line by more than this (the sagitta
        of the parabola fitted across the side) are chords of a curve and dropped.

    Returns
    -------
    ndarray
        ``float64[n, 4]`` rows ``x1, y1, x2, y2``.
    """
    contours, _ = cv2.findContours(edges, mode=cv2.RETR_LIST, method=cv2.CHAIN_APPROX_NONE)
    out: list[tuple[float, float, float, float]] = []
    for contour in contours:
        chain = contour.reshape(-1, 2)
        n = len(chain)
        if n < 2 * min_length:
            continue  # out-and-back traversal: a side of length L has about 2 L points
        poly = cv2.approxPolyDP(contour, epsilon=epsilon_px, closed=True).reshape(-1, 2)
        if len(poly) < 2:
            continue
        index = _vertex_indices(chain, poly)
        points = chain.astype(np.float64)
        for k in range(len(index)):
            i, j = index[k], index[(k + 1) % len(index)]
            pts = points[i : j + 1] if j >= i else np.vstack([points[i:], points[: j + 1]])
            if len(pts) < min_length:
                continue
            seg = _fit(pts, max_rms_px, max_sagitta_px)
            if seg is not None and np.hypot(seg[2] - seg[0], seg[3] - seg[1]) >= min_length:
                out.append(seg)
    if not out:
        return np.zeros((0, 4))
    return np.asarray(out, dtype=np.float64)


def _vertex_indices(chain: np.ndarray, poly: np.ndarray) -> list[int]:
    """Index in ``chain`` of each polygon vertex, searched forwards in order."""
    # each point as one integer key; sorted (stably) once, the chain indices of a
    # vertex are one ascending run found by binary search
    low = min(int(chain[:, 1].min()), int(poly[:, 1].min()))
    span = max(int(chain[:, 1].max()), int(poly[:, 1].max())) - low + 1
    keys = chain[:, 0].astype(np.int64) * span + chain[:, 1]
    order = np.argsort(keys, kind="stable")
    ranked = keys[order]
    wanted = poly[:, 0].astype(np.int64) * span + poly[:, 1]
    firsts = np.searchsorted(ranked, wanted, side="left").tolist()
    lasts = np.searchsorted(ranked, wanted, side="right").tolist()
    index: list[int] = []
    start = 0
    for lo, hi in zip(firsts, lasts, strict=True):
        if lo == hi:
            continue
        hits = order[lo:hi]
        at = int(np.searchsorted(hits, start, side="left"))
        hit = int(hits[at] if at < len(hits) else hits[0])
        index.append(hit)
        start = hit
    return index


def _fit(
    pts: np.ndarray, max_rms_px: float, max_sagitta_px: float
) -> tuple[float, float, float, float] | None:
    """Least-squares line through ``pts``, clipped to their extent along it (None when
    the points are not straight enough)."""
    n = len(pts)
    centre = np.add.reduce(pts, axis=0) / n  # pts.mean(axis=0), without its overhead
    centred = pts - centre
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    u = vt[0]
    normal = np.array([-u[1], u[0]])
    t = centred @ u
    offset = centred @ normal
    if math.sqrt(float(np.add.reduce(offset * offset)) / n) > max_rms_px:
        return None
    lo, hi = float(t.min()), float(t.max())
    half = 0.5 * (hi - lo)
    if half > 0 and n >= 5:
        s = (t - 0.5 * (hi + lo)) / half  # -1 .. 1 across the side
        curvature = _quadratic_coefficient(s, offset)
        if abs(float(curvature)) > max_sagitta_px:  # offset at the ends minus the middle
            return None
    a, b = centre + lo * u, centre + hi * u
    return (float(a[0]), float(a[1]), float(b[0]), float(b[1]))


def _quadratic_coefficient(s: np.ndarray, y: np.ndarray) -> float:
    """Leading coefficient of the least-squares parabola ``y ~ c2 s^2 + c1 s + c0``
    (``np.polyfit(s, y, 2)[0]``; by its normal equations, well conditioned for ``s``
    in [-1, 1], at a fraction of the cost on a few dozen points)."""
    basis = np.vstack([s * s, s, np.ones_like(s)])
    return float(np.linalg.solve(basis @ basis.T, basis @ y)[0])


def drop_contained(segments: np.ndarray, *, distance_px: float = 2.0) -> np.ndarray:
    """Drop each segment whose both ends lie within ``distance_px`` of a longer one.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    distance_px : float
        Largest distance of an end from the longer segment (clipped to its extent).

    Returns
    -------
    ndarray
        The kept rows, longest first.
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    lengths = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    segs = segs[np.argsort(-lengths, kind="stable")]
    lengths = np.sort(lengths)[::-1]
    keep = np.zeros(len(segs), dtype=bool)
    for i in range(len(segs)):
        longer = np.flatnonzero(keep[:i] & (lengths[:i] > lengths[i]))
        if len(longer) == 0:
            keep[i] = True
            continue
        others = segs[longer]
        d0 = _point_distances(segs[i, :2], others)
        d1 = _point_distances(segs[i, 2:], others)
        keep[i] = not np.any((d0 <= distance_px) & (d1 <= distance_px))
    return segs[keep]


def joined_segments(segments: np.ndarray, *, angle_deg: float, distance_px: float,
                    gap_px: float) -> np.ndarray:
    """Segments with, added, the union of every two that continue each other end to end.

    A polygon side breaks where the edge chain kinks by a pixel or two (a face edge
    meeting a shadow, a corner of another object touching it); the two pieces differ in
    direction by more than the duplicate merge allows.  Two segments continue each other
    when an end of one lies within ``gap_px`` of an end of the other, their directions
    differ by at most ``angle_deg`` and each far end lies within ``distance_px`` of the
    line through the other segment.  The pieces are kept; each such pair adds the
    segment between its two far ends.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    angle_deg, distance_px, gap_px : float
        The continuation tolerances.

    Returns
    -------
    ndarray
        ``float64[n + k, 4]``: the input rows, then the ``k`` unions.

    Examples
    --------
    >>> segs = np.array([[0.0, 0, 40, 0], [41.0, 0.5, 80, 3.0], [0.0, 5, 0, 40]])
    >>> joined_segments(segs, angle_deg=6, distance_px=3, gap_px=3)[3:].tolist()
    [[0.0, 0.0, 80.0, 3.0]]
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    n = len(segs)
    if n < 2:
        return segs
    ends = segs.reshape(n, 2, 2)
    d = segs[:, 2:] - segs[:, :2]
    length = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)
    u = d / length[:, None]
    normal = np.stack([-u[:, 1], u[:, 0]], axis=1)
    cos_min = np.cos(np.radians(angle_deg))
    unions = []
    for i in range(n - 1):
        for j in range(i + 1, n):
            if abs(float(u[i] @ u[j])) < cos_min:
                continue
            gaps = np.hypot(*(ends[i][:, None, :] - ends[j][None, :, :]).transpose(2, 0, 1))
            a, b = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
            if gaps[a, b] > gap_px:
                continue
            far_i, far_j = ends[i][1 - a], ends[j][1 - b]
            off_j = abs(float((far_j - ends[i][0]) @ normal[i]))
            off_i = abs(float((far_i - ends[j][0]) @ normal[j]))
            if max(off_i, off_j) <= distance_px:
                unions.append(np.concatenate([far_i, far_j]))
    return np.vstack([segs, *unions]) if unions else segs


def _point_distances(p: np.ndarray, segs: np.ndarray) -> np.ndarray:
    """Distance of point ``p`` to each segment (clipped to its ends)."""
    a, d = segs[:, :2], segs[:, 2:] - segs[:, :2]
    t = np.clip(((p - a) * d).sum(axis=1) / np.maximum((d * d).sum(axis=1), 1e-12), 0.0, 1.0)
    return np.hypot(*(a + t[:, None] * d - p).T)
