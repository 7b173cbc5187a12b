"""Hough circles."""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["hough_circles"]


def hough_circles(
    grey: np.ndarray,
    *,
    dp: float = 1.0,
    min_dist: float = 20.0,
    param1: float = 100.0,
    param2: float = 40.0,
    min_radius: int = 5,
    max_radius: int = 0,
) -> np.ndarray:
    """Circles of a grey image by the Hough gradient method (``cv2.HoughCircles``).

    Parameters
    ----------
    grey : ndarray
        ``uint8[h, w]`` (smooth it first).
    dp : float
        Inverse accumulator resolution.
    min_dist : float
        Smallest distance between circle centres.
    param1 : float
        Upper Canny threshold used internally.
    param2 : float
        Accumulator threshold for centres (smaller finds more circles).
    min_radius, max_radius : int
        Radius range (``max_radius <= 0``: no upper bound).

    Returns
    -------
    ndarray
        ``float64[n, 3]`` rows ``cx, cy, r``.
    """
    found = cv2.HoughCircles(
        grey,
        method=cv2.HOUGH_GRADIENT,
        dp=dp,
        minDist=min_dist,
        param1=param1,
        param2=param2,
        minRadius=int(min_radius),
        maxRadius=int(max_radius),
    )
    if found is None:
        return np.zeros((0, 3))
    return found.reshape(-1, 3).astype(np.float64)
