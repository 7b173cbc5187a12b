"""Edges on an opponent-colour image: lightness plus amplified chroma (CIE Lab).

On rendered table-top scenes a coloured object and the table can have nearly the
same grey level, while the table's fine texture and the shadows change mainly the
lightness.  Canny on ``L`` alone misses such boundaries; Canny on each RGB channel
finds them but doubles edges where channels disagree by a pixel.  Here the image is
converted to Lab, the chroma channels ``a`` and ``b`` are multiplied by a gain about
their neutral value 128, and OpenCV's multi-channel Canny takes at each pixel the
gradient of the channel where it is largest.  With the lightness weakened as well
(``lightness_gain`` < 1) cast shadows and shading barely give edges while object
outlines do: the texture regions of the ``real`` preset are delimited that way.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["lab_chroma_image", "canny_lab", "drop_short_chains"]


def lab_chroma_image(
    rgb: np.ndarray, *, chroma_gain: float, lightness_gain: float = 1.0
) -> np.ndarray:
    """``uint8[h, w, 3]`` Lab image, ``a``, ``b`` scaled by ``chroma_gain`` about 128.

    Parameters
    ----------
    rgb : ndarray
        ``uint8[h, w, 3]`` RGB.
    chroma_gain : float
        Factor on the chroma channels (1: plain Lab); values are clipped to 0..255.
    lightness_gain : float
        Factor on ``L`` (below 1 weakens edges of lightness alone: shadows, shading).

    Returns
    -------
    ndarray
        ``uint8[h, w, 3]`` channels ``L, a', b'``.
    """
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2Lab).astype(np.float32)
    lab[..., 0] *= float(lightness_gain)
    lab[..., 1:] = 128.0 + (lab[..., 1:] - 128.0) * float(chroma_gain)
    return np.clip(np.rint(lab), 0, 255).astype(np.uint8)


def canny_lab(
    rgb: np.ndarray,
    *,
    low: float,
    high: float,
    chroma_gain: float = 3.0,
    lightness_gain: float = 1.0,
    aperture: int = 3,
    l2_gradient: bool = False,
) -> np.ndarray:
    """Canny edges of :func:`lab_chroma_image` (largest channel gradient per pixel).

    Parameters
    ----------
    rgb : ndarray
        ``uint8[h, w, 3]`` RGB (a grey ``[h, w]`` image is used as it is).
    low, high : float
        Hysteresis thresholds.
    chroma_gain, lightness_gain : float
        Factors on the chroma channels and on ``L``.
    aperture : int
        Sobel aperture, 3, 5 or 7.
    l2_gradient : bool
        L2 norm of the gradient instead of L1.

    Returns
    -------
    ndarray
        ``uint8[h, w]`` with 255 on edge pixels.
    """
    src = (
        rgb
        if rgb.ndim == 2
        else lab_chroma_image(rgb, chroma_gain=chroma_gain, lightness_gain=lightness_gain)
    )
    return cv2.Canny(
        np.ascontiguousarray(src),
        threshold1=low,
        threshold2=high,
        apertureSize=aperture,
        L2gradient=l2_gradient,
    )


def drop_short_chains(edges: np.ndarray, min_pixels: int) -> np.ndarray:
    """``edges`` without the 8-connected chains of fewer than ``min_pixels`` pixels.

    A textured table (granite, wood grain) leaves many short edge fragments that no
    straight side or outline of the length looked for can come from; the polygon and
    ellipse fits would otherwise examine every one of them.

    Examples
    --------
    >>> e = np.zeros((10, 30), np.uint8)
    >>> e[2, 1:4] = 255
    >>> e[6, 5:25] = 255
    >>> int(drop_short_chains(e, 10).sum() // 255)
    20
    """
    if min_pixels <= 1 or not edges.any():
        return edges
    n, labels, stats, _ = cv2.connectedComponentsWithStats(
        (edges > 0).astype(np.uint8), connectivity=8)
    keep = stats[:, cv2.CC_STAT_AREA] >= min_pixels
    keep[0] = False
    return np.where(keep[labels], edges, 0).astype(edges.dtype)
