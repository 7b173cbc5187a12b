"""Eigenvalue corners with the thesis's contour scoring (§3.3.1).

Corners come from ``cv2.goodFeaturesToTrack`` (minimum-eigenvalue, or Harris).  Each
contour of the edge map selects the corners within a radius of its centre and gets
the score ``S = variance / n_selected``; corners selected by a contour with a low
enough score are kept.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

__all__ = ["eigen_corners", "ContourScore", "score_contours", "select_corners", "line_junctions",
           "add_junctions"]


def eigen_corners(
    grey: np.ndarray,
    *,
    max_corners: int = 200,
    quality: float = 0.01,
    min_distance: float = 7.0,
    block_size: int = 3,
    use_harris: bool = False,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """Strong corners of a grey image (``cv2.goodFeaturesToTrack``).

    Parameters
    ----------
    grey : ndarray
        ``uint8[h, w]``.
    max_corners : int
        Most corners returned (strongest first).
    quality : float
        Fraction of the best corner's eigenvalue a corner must reach.
    min_distance : float
        Smallest distance between returned corners.
    block_size : int
        Neighbourhood size of the covariance matrix.
    use_harris : bool
        Harris measure instead of the minimum eigenvalue.
    mask : ndarray, optional
        Only look where ``mask`` is non-zero.

    Returns
    -------
    ndarray
        ``float64[n, 2]`` rows ``x, y``.
    """
    found = cv2.goodFeaturesToTrack(
        grey,
        maxCorners=int(max_corners),
        qualityLevel=quality,
        minDistance=min_distance,
        mask=mask,
        blockSize=int(block_size),
        useHarrisDetector=use_harris,
    )
    if found is None:
        return np.zeros((0, 2))
    return found.reshape(-1, 2).astype(np.float64)


@dataclass(frozen=True)
class ContourScore:
    """One contour's corner selection.

    Attributes
    ----------
    center : (float, float)
        Centroid of the contour (image moments).
    radius : float
        Selection radius, ``radius_factor * sqrt(area / pi)``.
    selected : tuple of int
        Indices of the corners within ``radius`` of ``center``.
    score : float
        ``(var(x) + var(y)) / len(selected)`` of the selected corners (``inf`` if none).
    """

    center: tuple[float, float]
    radius: float
    selected: tuple[int, ...]
    score: float


def score_contours(
    corners: np.ndarray,
    contours: list[np.ndarray],
    *,
    radius_factor: float = 1.6,
    min_contour_area: float = 100.0,
) -> list[ContourScore]:
    """Score each contour by the spread and number of corners around its centre.

    Parameters
    ----------
    corners : ndarray
        ``float[n, 2]``.
    contours : list of ndarray
        OpenCV contours (``int32[k, 1, 2]``).
    radius_factor : float
        Selection radius in units of the contour's equivalent radius ``sqrt(area / pi)``.
    min_contour_area : float
        Smaller contours are ignored.

    Returns
    -------
    list of ContourScore
    """
    pts = np.asarray(corners, dtype=float).reshape(-1, 2)
    out: list[ContourScore] = []
    for contour in contours:
        m = cv2.moments(contour)
        area = m["m00"]
        if area < min_contour_area or area <= 0:
            continue
        center = (m["m10"] / area, m["m01"] / area)
        radius = radius_factor * math.sqrt(area / math.pi)
        d = np.hypot(pts[:, 0] - center[0], pts[:, 1] - center[1])
        sel = np.flatnonzero(d <= radius)
        if len(sel) == 0:
            score = math.inf
        else:
            chosen = pts[sel]
            score = float((chosen[:, 0].var() + chosen[:, 1].var()) / len(sel))
        out.append(ContourScore(center, radius, tuple(int(i) for i in sel), score))
    return out


def select_corners(
    corners: np.ndarray, scores: list[ContourScore], *, max_score: float
) -> np.ndarray:
    """Corners selected by at least one contour whose score is at most ``max_score``.

    Returns
    -------
    ndarray
        ``float64[m, 2]``, in the order of ``corners``.
    """
    pts = np.asarray(corners, dtype=float).reshape(-1, 2)
    keep = np.zeros(len(pts), dtype=bool)
    for s in scores:
        if s.score <= max_score and s.selected:
            keep[list(s.selected)] = True
    return pts[keep]


def line_junctions(segments: np.ndarray, *, reach_px: float, min_angle_deg: float = 20.0
                   ) -> np.ndarray:
    """Vertices where two segments end together: ``float[m, 2]``.

    Two segments make a junction when an end of one lies within ``reach_px`` of an end
    of the other and their directions differ by at least ``min_angle_deg``; the vertex
    is where their lines cross (when that lies within ``reach_px`` of both ends, else
    the middle of the two ends).  Vertices closer than ``reach_px`` to an earlier one
    are dropped.  A polygon side ends where the outline turns, so an obtuse vertex of a
    silhouette, which the eigenvalue detector scores weakly, is still found.

    Examples
    --------
    >>> segs = np.array([[0.0, 0, 40, 0], [41.0, 1, 41, 40], [100.0, 0, 140, 0]])
    >>> line_junctions(segs, reach_px=4).round(1).tolist()
    [[41.0, 0.0]]
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    n = len(segs)
    if n < 2 or reach_px <= 0:
        return np.zeros((0, 2))
    ends = segs.reshape(n * 2, 2)
    owner = np.repeat(np.arange(n), 2)
    d = segs[:, 2:] - segs[:, :2]
    u = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
    gap = np.hypot(ends[:, None, 0] - ends[None, :, 0], ends[:, None, 1] - ends[None, :, 1])
    sin_min = np.sin(np.radians(min_angle_deg))
    cross = np.abs(u[owner][:, None, 0] * u[owner][None, :, 1]
                   - u[owner][:, None, 1] * u[owner][None, :, 0])
    near = (gap <= reach_px) & (owner[:, None] < owner[None, :]) & (cross >= sin_min)
    out: list[np.ndarray] = []
    for a, b in zip(*np.nonzero(near), strict=True):
        i, j = owner[a], owner[b]
        p, q = segs[i, :2], segs[j, :2]
        det = u[i, 0] * -u[j, 1] - u[i, 1] * -u[j, 0]
        t = ((q[0] - p[0]) * -u[j, 1] - (q[1] - p[1]) * -u[j, 0]) / det
        x = p + t * u[i]
        if max(np.hypot(*(x - ends[a])), np.hypot(*(x - ends[b]))) > reach_px:
            x = (ends[a] + ends[b]) / 2
        if all(np.hypot(*(x - y)) >= reach_px for y in out):
            out.append(x)
    return np.array(out).reshape(-1, 2)


def add_junctions(corners: np.ndarray, junctions: np.ndarray, min_distance: float
                  ) -> np.ndarray:
    """``corners`` farther than ``min_distance`` from every junction, then the junctions.

    A detected corner that near a junction is the same vertex, placed less exactly (the
    eigenvalue response peaks inside the angle); the junction replaces it.

    Examples
    --------
    >>> add_junctions(np.array([[0.0, 0], [30, 0]]), np.array([[3.0, 0], [60.0, 0]]), 7).tolist()
    [[30.0, 0.0], [3.0, 0.0], [60.0, 0.0]]
    """
    c = np.asarray(corners, dtype=np.float64).reshape(-1, 2)
    j = np.asarray(junctions, dtype=np.float64).reshape(-1, 2)
    if not len(j) or not len(c):
        return np.vstack([c, j])
    dist = np.hypot(c[:, None, 0] - j[None, :, 0], c[:, None, 1] - j[None, :, 1]).min(axis=1)
    return np.vstack([c[dist > min_distance], j])
