"""What an image is like, measured before any threshold is set.

:func:`estimate_image` returns an :class:`ImageEstimate`: the ink's polarity (dark on
light or light on dark, Otsu's split of the grey histogram with the ink the minority
class), its stroke width (twice the distance-transform value on the ink's ridge), the
share of ink and its contrast with the paper, whether shapes are filled, the image's
scale (its diagonal), and the noise: the fraction of impulse pixels (far from their
3 x 3 median), the Gaussian sigma of Immerkaer (1996) measured away from edges with
the impulses removed, and JPEG blocking (gradient on the 8-pixel block grid against
elsewhere).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np

__all__ = ["ImageEstimate", "estimate_image", "stroke_width", "impulse_fraction", "noise_sigma",
           "jpeg_blocking", "local_gradient", "gradient_noise_gain",
           "gradient_step_gain", "stray_pixels"]

#: a pixel this far (grey levels) from its 3 x 3 median is an impulse
IMPULSE_LEVEL = 60.0
#: :func:`local_gradient`: the magnitude is capped at this many times its image median,
#: and at no less than this floor, before its local mean is taken
LEVEL_CAP, LEVEL_FLOOR = 3.0, 8.0


@dataclass(frozen=True)
class ImageEstimate:
    """Measured properties of one image (see :func:`estimate_image`)."""

    #: ``True``: the ink is darker than the paper
    dark_ink: bool
    #: stroke width in pixels (the ink's median thickness)
    stroke_px: float
    #: share of the pixels that are ink
    ink_share: float
    #: the ink forms filled regions (thick against the image) rather than strokes
    filled: bool
    #: image diagonal in pixels
    diagonal_px: float
    #: fraction of pixels that are impulses (salt-and-pepper)
    impulse_share: float
    #: Gaussian noise sigma in grey levels (Immerkaer, away from edges)
    sigma: float
    #: ratio of the mean gradient across 8-pixel block borders to elsewhere (1: none)
    blocking: float
    #: grey-level difference between the paper's and the ink's medians
    contrast: float = 0.0


def impulse_fraction(grey: np.ndarray, level: float = IMPULSE_LEVEL) -> float:
    """Share of pixels farther than ``level`` from their 3 x 3 median that stand alone.

    A pixel is an impulse when it is far from its median and no more than one of its
    eight neighbours is within ``level / 2`` of it (a stroke's pixels have neighbours
    like themselves).
    """
    return float(_impulses(grey, level)[0].size) / grey.size


def _impulses(grey: np.ndarray, level: float) -> tuple[np.ndarray, np.ndarray]:
    """Flat indices of the impulses of :func:`impulse_fraction`, and the 3 x 3 median."""
    med = cv2.medianBlur(grey, 3)
    far = np.flatnonzero(cv2.absdiff(grey, med) > level)
    if far.size == 0:
        return far, med
    return far[stray_pixels(grey, far, level / 2, 1, cv2.BORDER_REPLICATE)], med


def stray_pixels(grey: np.ndarray, flat: np.ndarray, level: float, max_similar: int = 1,
                 border: int = cv2.BORDER_REFLECT_101) -> np.ndarray:
    """Which pixels at flat indices ``flat`` of a grey ``uint8`` image stand apart: at
    most ``max_similar`` of their eight neighbours lie within ``level`` grey levels of
    them, and no two of those on nearly opposite sides (135 degrees apart or more: the
    pixel would continue a stroke through it, as a 1 px line's pixels do, rather than
    stick to one side of something).  The image's border is extended by the OpenCV
    ``border`` mode.

    Only the pixels asked about are visited: impulse tests look at the few pixels far
    from their median, not at the whole image.
    """
    w = grey.shape[1]
    values = cv2.copyMakeBorder(grey, 1, 1, 1, 1, border).astype(np.int16).reshape(-1)
    at = (flat // w + 1) * (w + 2) + flat % w + 1
    centre = values[at]
    ring = np.zeros(flat.size, dtype=np.uint8)
    for bit, (dy, dx) in enumerate(_RING):
        near = np.abs(values[at + dy * (w + 2) + dx] - centre) <= level
        ring |= near.astype(np.uint8) << bit
    return (_BIT_COUNT[ring] <= max_similar) & ~_THROUGH[ring]


#: :func:`stray_pixels`: the eight neighbours clockwise from the upper left, (dy, dx);
#: bits set in a ring of them; rings with two set bits 135 degrees apart or more
_RING = ((-1, -1), (-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1))
_BIT_COUNT = np.array([bin(m).count("1") for m in range(256)], dtype=np.uint8)
_THROUGH = np.array([any(m >> i & 1 and m >> j & 1 and min((j - i) % 8, (i - j) % 8) >= 3
                         for i in range(8) for j in range(i + 1, 8)) for m in range(256)])


def noise_sigma(grey: np.ndarray) -> float:
    """Gaussian noise sigma by Immerkaer's Laplacian-difference estimator.

    Only pixels away from strong edges (Sobel magnitude under its 90th percentile
    and under 3 times its median plus 8) count, so drawings' strokes do not read as
    noise.
    """
    g = grey.astype(np.int16)
    h, w = g.shape
    if h < 3 or w < 3:
        return 0.0

    def at(dy: int, dx: int) -> np.ndarray:
        # every other pixel of every other row (the estimate at a quarter of the
        # cost), shifted by (dy, dx): the 3 x 3 filters below need no border
        return g[1 + dy : h - 1 + dy : 2, 1 + dx : w - 1 + dx : 2]

    corners = at(-1, -1) + at(-1, 1) + at(1, -1) + at(1, 1)
    sides = at(-1, 0) + at(0, -1) + at(0, 1) + at(1, 0)
    lap = np.abs(corners - 2 * sides + 4 * at(0, 0))
    gx = (at(-1, 1) + 2 * at(0, 1) + at(1, 1) - at(-1, -1) - 2 * at(0, -1) - at(1, -1))
    gy = (at(1, -1) + 2 * at(1, 0) + at(1, 1) - at(-1, -1) - 2 * at(-1, 0) - at(-1, 1))
    mag = cv2.magnitude(gx.astype(np.float32), gy.astype(np.float32)).ravel()
    if mag.size < 100:
        return 0.0
    # percentiles from a histogram of whole grey levels (np.partition is slow on the
    # many equal values of a clean drawing)
    cum = np.cumsum(np.bincount(np.minimum(mag, 4095).astype(np.int32)))
    p50, p90 = (int(np.searchsorted(cum, q * mag.size)) for q in (0.5, 0.9))
    limit = min(float(p90), 3.0 * p50 + 8.0)
    flat = lap.ravel()[mag <= limit]
    if flat.size < 100:
        return 0.0
    return float(math.sqrt(math.pi / 2.0) * flat.mean(dtype=np.float64) / 6.0)


@lru_cache(maxsize=32)
def gradient_noise_gain(ksize: int, aperture: int) -> float:
    """Standard deviation of one Sobel derivative (``aperture``) of white noise of unit
    sigma smoothed by a ``ksize`` Gaussian (``cv2.GaussianBlur``; 0 or 1: none).

    Canny thresholds a magnitude whose noise level grows steeply with the aperture (a
    5 x 5 Sobel responds about 14 times as strongly as a 3 x 3 one): times the noise
    sigma, this puts a threshold in units of the noise the operator really sees.  The
    gain is the L2 norm of the combined kernel, taken from its impulse response.
    """
    half = max(int(ksize), int(aperture), 1) + 4
    delta = np.zeros((2 * half + 1, 2 * half + 1), np.float32)
    delta[half, half] = 1.0
    if ksize > 1:
        delta = cv2.GaussianBlur(delta, (ksize, ksize), 0)
    kernel = cv2.Sobel(delta, cv2.CV_32F, 1, 0, ksize=aperture)
    return float(np.sqrt(np.square(kernel, dtype=np.float64).sum()))


@lru_cache(maxsize=32)
def gradient_step_gain(ksize: int, aperture: int) -> float:
    """Largest Sobel derivative (``aperture``) of a unit step smoothed by a ``ksize``
    Gaussian: what an edge of contrast 1 gives Canny."""
    step = np.zeros((9, 64), np.float32)
    step[:, 32:] = 1.0
    if ksize > 1:
        step = cv2.GaussianBlur(step, (ksize, ksize), 0, borderType=cv2.BORDER_REPLICATE)
    grad = cv2.Sobel(step, cv2.CV_32F, 1, 0, ksize=aperture, borderType=cv2.BORDER_REPLICATE)
    return float(np.abs(grad[4]).max())


def jpeg_blocking(grey: np.ndarray) -> float:
    """Mean absolute horizontal and vertical difference across 8-pixel block borders,
    over the mean elsewhere (about 1 without JPEG blocking, higher with it)."""
    g = grey.astype(np.int16)
    dx = np.abs(np.diff(g, axis=1)).mean(axis=0)
    dy = np.abs(np.diff(g, axis=0)).mean(axis=1)
    ratios = []
    for d in (dx, dy):
        if d.size < 16:
            continue
        on = d[7::8].mean()
        off = np.delete(d, np.s_[7::8]).mean()
        ratios.append((on + 1e-3) / (off + 1e-3))
    return float(np.mean(ratios)) if ratios else 1.0


def _gradient_magnitude(smooth: np.ndarray) -> np.ndarray:
    """L1 Sobel magnitude (the norm ``cv2.Canny`` thresholds), largest over the channels.

    On ``uint8`` images the 3x3 Sobel sums are exact in ``int16`` (at most 2040), a
    quarter of the memory traffic of ``float32`` planes; the result is the same.
    """
    depth = cv2.CV_16S if smooth.dtype == np.uint8 else cv2.CV_32F
    mag = cv2.add(cv2.absdiff(cv2.Sobel(smooth, depth, 1, 0), 0),
                  cv2.absdiff(cv2.Sobel(smooth, depth, 0, 1), 0))
    if mag.ndim == 3:
        planes = cv2.split(mag)
        mag = planes[0]
        for plane in planes[1:]:
            mag = cv2.max(mag, plane)
    return mag.astype(np.float32, copy=False)


def local_gradient(smooth: np.ndarray, window_px: int) -> tuple[np.ndarray, np.ndarray]:
    """Gradient magnitude of a smoothed image and its local level.

    Returns ``(magnitude, level)``, both ``float32[h, w]``: ``level`` is the mean over
    ``window_px`` squares of the magnitude capped at :data:`LEVEL_CAP` times its median
    over the image (at least :data:`LEVEL_FLOOR`), so the table's texture counts where
    it is coarse (near the camera) and fine (far away) alike, while an object's few
    strong outline edges do not raise the level of the weak edges beside them.
    """
    mag = _gradient_magnitude(smooth)
    sub = mag[::2, ::2]
    median = _whole_median(sub) if smooth.dtype == np.uint8 else float(np.median(sub))
    cap = max(LEVEL_FLOOR, LEVEL_CAP * median)
    k = max(3, int(window_px) | 1)
    return mag, cv2.blur(np.minimum(mag, cap), (k, k), borderType=cv2.BORDER_REFLECT)


def _whole_median(values: np.ndarray) -> float:
    """``np.median`` of non-negative whole numbers (float32, below 2**23) from their
    histogram: the middle one, or the mean of the middle two (exact in float32)."""
    n = values.size
    cum = np.cumsum(np.bincount(values.astype(np.int32).ravel()))
    upper = np.float32(np.searchsorted(cum, n // 2 + 1))
    if n % 2:
        return float(upper)
    lower = np.float32(np.searchsorted(cum, n // 2))
    return float((lower + upper) / np.float32(2.0))


def stroke_width(ink: np.ndarray) -> float:
    """Median stroke width in pixels of a binary ink mask (0 when there is none).

    The distance transform's value on the ink's ridge (pixels not below any
    neighbour) is half the local width; twice its median, less the centre pixel, is
    the width.
    """
    if not ink.any():
        return 0.0
    # the ink's bounding box with a ring of paper around it where the image goes on:
    # the same distances (every path to paper outside crosses the ring) on fewer pixels
    x, y, w, h = cv2.boundingRect(ink.astype(np.uint8))
    x0, y0 = max(0, x - 1), max(0, y - 1)
    x1, y1 = min(ink.shape[1], x + w + 1), min(ink.shape[0], y + h + 1)
    dist = cv2.distanceTransform(ink[y0:y1, x0:x1].astype(np.uint8), cv2.DIST_L2, 3)
    ridge = (dist >= cv2.dilate(dist, np.ones((3, 3), np.uint8))) & (dist > 0)
    values = dist[ridge]
    return float(max(1.0, 2.0 * np.median(values) - 1.0)) if values.size else 1.0


def estimate_image(image: np.ndarray) -> ImageEstimate:
    """Measure polarity, stroke width, filling, scale and noise of an image.

    Parameters
    ----------
    image : ndarray
        RGB or grey ``uint8``.

    Returns
    -------
    ImageEstimate
    """
    grey = image if image.ndim == 2 else cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)
    h, w = grey.shape
    found, med = _impulses(grey, IMPULSE_LEVEL)
    impulses = float(found.size) / grey.size
    # the impulses alone replaced by their median: the rest (strokes, Gaussian noise
    # under the impulses) stays as the edge stages will see it
    clean = grey
    if found.size:
        clean = grey.copy()
        clean.reshape(-1)[found] = med.reshape(-1)[found]
    level, mask = cv2.threshold(clean, 0, 255, cv2.THRESH_BINARY + cv2.THRESH_OTSU)
    light = mask > 0
    dark_ink = np.count_nonzero(light) >= light.size / 2
    ink = ~light if dark_ink else light
    share = float(np.count_nonzero(ink)) / ink.size
    width = stroke_width(ink)
    diagonal = math.hypot(w, h)
    return ImageEstimate(
        dark_ink=bool(dark_ink),
        stroke_px=width,
        ink_share=share,
        filled=bool(width > 0.02 * diagonal),
        diagonal_px=diagonal,
        impulse_share=impulses,
        sigma=noise_sigma(clean),
        blocking=jpeg_blocking(grey),
        contrast=_contrast(clean, ink),
    )


def _contrast(grey: np.ndarray, ink: np.ndarray) -> float:
    """Difference between the medians of the paper and of the ink (0 without either)."""
    sub, inked = grey[::2, ::2], ink[::2, ::2]
    both = np.bincount(sub.ravel(), minlength=256)
    ink_hist = np.bincount(sub[inked], minlength=256)
    paper_hist = both - ink_hist
    if not ink_hist.any() or not paper_hist.any():
        return 0.0
    return abs(_histogram_median(paper_hist) - _histogram_median(ink_hist))


def _histogram_median(hist: np.ndarray) -> float:
    """The grey level at the middle of a histogram's mass."""
    cum = np.cumsum(hist)
    return float(np.searchsorted(cum, 0.5 * cum[-1]))
