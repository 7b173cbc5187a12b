"""Eigenvalue corners pooled over the colour channels.

A cube's vertex where a coloured face meets a table of the same grey level is no
corner of the grey image, but is one in some colour channel.  Corners are found on
each channel (``cv2.goodFeaturesToTrack``, see
:func:`hmlv.vision.operators.corners.eigen_corners`) and pooled, strongest first
within each channel, dropping any closer than ``min_distance`` to one already kept.
"""

from __future__ import annotations

import numpy as np

from hmlv.vision.operators.corners import eigen_corners

__all__ = ["colour_corners"]


def colour_corners(
    image: np.ndarray,
    *,
    max_corners: int = 200,
    quality: float = 0.01,
    min_distance: float = 7.0,
    block_size: int = 3,
    use_harris: bool = False,
    mask: np.ndarray | None = None,
) -> np.ndarray:
    """Corners of every channel of ``image``, pooled without near duplicates.

    Parameters
    ----------
    image : ndarray
        ``uint8[h, w, c]`` (or ``[h, w]``: the grey corners).
    max_corners, quality, min_distance, block_size, use_harris, mask
        As for :func:`~hmlv.vision.operators.corners.eigen_corners`, per channel
        (``quality`` is relative to each channel's strongest corner).

    Returns
    -------
    ndarray
        ``float64[n, 2]`` rows ``x, y``; at most ``max_corners``.
    """
    channels = [image] if image.ndim == 2 else [image[:, :, k] for k in range(image.shape[2])]
    kept: list[np.ndarray] = []
    for channel in channels:
        found = eigen_corners(
            np.ascontiguousarray(channel),
            max_corners=max_corners,
            quality=quality,
            min_distance=min_distance,
            block_size=block_size,
            use_harris=use_harris,
            mask=mask,
        )
        if kept and len(found):
            # each channel's corners are already min_distance apart among themselves
            near = np.hypot(*(found[:, None, :] - np.asarray(kept)[None, :, :]).transpose(2, 0, 1))
            found = found[(near >= min_distance).all(axis=1)]
        kept.extend(found)
    if not kept:
        return np.zeros((0, 2))
    return np.asarray(kept[:max_corners], dtype=np.float64)
