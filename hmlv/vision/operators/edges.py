"""Canny edge detection, and removal of impulse (salt-and-pepper) noise before it."""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.vision.operators.estimate import stray_pixels

__all__ = ["canny", "canny_colour", "despeckle", "remove_impulses"]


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
    for channel in cv2.split(np.ascontiguousarray(rgb)):  # the planes in one pass
        out |= canny(channel, low=low, high=high, aperture=aperture, l2_gradient=l2_gradient)
    return out


def remove_impulses(grey: np.ndarray, *, threshold: float, max_similar: int = 1) -> np.ndarray:
    """Replace isolated impulse pixels (salt and pepper) by their 3 x 3 median.

    A pixel is an impulse when it differs from the median of its 3 x 3 neighbourhood by
    more than ``threshold`` and at most ``max_similar`` of its 8 neighbours lie within
    ``threshold`` of its own value, none two of them on nearly opposite sides
    (:func:`~hmlv.vision.operators.estimate.stray_pixels`).  A plain median filter also
    eats into thin strokes (a 2 px diagonal line has fewer than five dark pixels in some
    windows); a stroke pixel has similar neighbours on both sides along the stroke, so
    it is kept, even a 1 px line's with only two of them.

    Parameters
    ----------
    grey : ndarray
        ``uint8[h, w]``.
    threshold : float
        Grey-level difference (e.g. 60).
    max_similar : int
        Most similar neighbours an impulse may have.

    Returns
    -------
    ndarray
        ``uint8[h, w]``, a copy.
    """
    med = cv2.medianBlur(grey, ksize=3)
    # only pixels far from their median can be impulses: their neighbours are counted
    # there alone (a few per cent of a drawing's pixels), not over the whole image
    far = np.flatnonzero(cv2.absdiff(grey, med) > threshold)
    out = grey.copy()
    if far.size == 0:
        return out
    hit = far[stray_pixels(grey, far, threshold, max_similar, cv2.BORDER_REFLECT_101)]
    out.reshape(-1)[hit] = med.reshape(-1)[hit]
    return out


def despeckle(grey: np.ndarray, *, threshold: float, noisy_fraction: float = 0.001) -> np.ndarray:
    """Remove salt-and-pepper noise, harder when the image turns out to have some.

    First :func:`remove_impulses` with at most one similar neighbour (isolated pixels
    only).  When that changed at least ``noisy_fraction`` of the pixels, the image is
    noisy, and impulses stuck to strokes (up to three similar neighbours: a pepper
    pixel on a stroke's side) are removed as well; a clean drawing is left as it was.

    Returns
    -------
    ndarray
        ``uint8[h, w]``, a copy.
    """
    out = remove_impulses(grey, threshold=threshold, max_similar=1)
    if np.count_nonzero(out != grey) >= noisy_fraction * grey.size:
        out = remove_impulses(out, threshold=threshold, max_similar=3)
    return out
