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

__all__ = ["eigen_corners", "ContourScore", "score_contours", "select_corners"]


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
