"""Gaussian smoothing, dilation, and the positions of a map's true pixels."""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["gaussian_smooth", "dilate", "nonzero_yx"]


def gaussian_smooth(image: np.ndarray, *, ksize: int = 9, sigma: float = 0.0) -> np.ndarray:
    """Smooth with a ``ksize x ksize`` Gaussian kernel (``cv2.GaussianBlur``).

    Parameters
    ----------
    image : ndarray
        Grey or colour ``uint8`` image.
    ksize : int
        Odd kernel size; 0 or 1 returns the image unchanged.
    sigma : float
        Standard deviation; 0 lets OpenCV derive it from ``ksize``.

    Returns
    -------
    ndarray
        Smoothed image, same shape and dtype.
    """
    if ksize <= 1:
        return image
    return cv2.GaussianBlur(image, ksize=(ksize, ksize), sigmaX=sigma, sigmaY=sigma)


def dilate(mask: np.ndarray, *, iterations: int = 1, ksize: int = 3) -> np.ndarray:
    """Dilate a binary ``uint8`` map with a ``ksize`` square kernel, ``iterations`` times.

    Returns
    -------
    ndarray
        The dilated map (``iterations <= 0`` returns the input).
    """
    if iterations <= 0:
        return mask
    kernel = np.ones((ksize, ksize), dtype=np.uint8)
    return cv2.dilate(mask, kernel=kernel, iterations=iterations)


def nonzero_yx(on: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rows and columns of the true (non-zero) pixels of a 2-D map, in row-major order:
    ``np.nonzero(on)``, from flat indices (several times faster)."""
    return np.divmod(np.flatnonzero(on), on.shape[1])
