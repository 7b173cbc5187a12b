"""Canny edge detection."""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["canny", "canny_colour"]


def canny(
    grey: np.ndarray,
    *,
    low: float,
    high: float,
    aperture: int = 3,
    l2_gradient: bool = False,
) -> np.ndarray:
    """Canny edges (``cv2.Canny``) of a grey ``uint8`` image.

    Parameters
    ----------
    grey : ndarray
        ``uint8[h, w]``.
    low, high : float
        Hysteresis thresholds on the gradient magnitude.
    aperture : int
        Sobel aperture, 3, 5 or 7.
    l2_gradient : bool
        Use the L2 norm of the gradient instead of L1.

    Returns
    -------
    ndarray
        ``uint8[h, w]`` with 255 on edge pixels and 0 elsewhere.
    """
    return cv2.Canny(
        grey, threshold1=low, threshold2=high, apertureSize=aperture, L2gradient=l2_gradient
    )


def canny_colour(
    rgb: np.ndarray,
    *,
    low: float,
    high: float,
    aperture: int = 3,
    l2_gradient: bool = False,
) -> np.ndarray:
    """Canny edges of each colour channel, combined: an edge in any channel is an edge.

    Boundaries between colours of similar brightness (a green cube on a tan table)
    have no grey-level edge but a strong one in some channel.

    Parameters
    ----------
    rgb : ndarray
        ``uint8[h, w, 3]`` (a grey ``[h, w]`` image falls back to :func:`canny`).
    low, high, aperture, l2_gradient
        As for :func:`canny`.

    Returns
    -------
    ndarray
        ``uint8[h, w]`` with 255 on edge pixels.
    """
    if rgb.ndim == 2:
        return canny(rgb, low=low, high=high, aperture=aperture, l2_gradient=l2_gradient)
    out = np.zeros(rgb.shape[:2], dtype=np.uint8)
    for k in range(rgb.shape[2]):
        channel = np.ascontiguousarray(rgb[:, :, k])
        out |= canny(channel, low=low, high=high, aperture=aperture, l2_gradient=l2_gradient)
    return out
