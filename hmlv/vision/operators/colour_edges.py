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

:func:`flat_steps` finds the faint edges between two flat regions (two evenly lit
faces of one box differ by a few grey levels): steps too weak for the image's Canny
thresholds, kept only where the image is flat on both sides of them, which a table's
texture or an object's shading never is.

:func:`border_runs` closes the outline of an object the image frame cuts: where the
colour along an image side changes to another and back, the stretch between is the
object's cut side, an edge no operator sees.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["lab_chroma_image", "canny_lab", "drop_short_chains", "flat_steps", "border_runs"]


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
    mask = (edges > 0).astype(np.uint8)
    # 16-bit labels whenever they cannot overflow: OpenCV's sequential labelling, a
    # third of the CPU time of the threaded 32-bit one; the areas are the same
    ltype = cv2.CV_16U if cv2.countNonZero(mask) < 65535 else cv2.CV_32S
    n, labels, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(
        mask, 8, ltype, cv2.CCL_DEFAULT)
    keep = stats[:, cv2.CC_STAT_AREA] >= min_pixels
    keep[0] = False
    return np.where(keep[labels], edges, 0).astype(edges.dtype)


#: low hysteresis threshold of :func:`flat_steps`, relative to its ``min_step``: an
#: edge seeded by a step of ``min_step`` continues where the step fades a little
STEP_LOW = 0.8


def flat_steps(
    smooth: np.ndarray,
    *,
    min_step: float,
    flat_ratio: float,
    flat_level: float,
    reach_px: float,
) -> np.ndarray:
    """Edges of weak steps between two flat regions of a smoothed image.

    Canny on the image smoothed once more in floating point (Sobel of the channel
    with the largest gradient, L2 norm, so a diagonal step is no stronger than a
    straight one) with hysteresis thresholds :data:`STEP_LOW` times ``min_step`` and
    ``min_step``: a step of ``min_step`` seeds an edge.  An edge pixel stays when on
    both sides, ``reach_px`` away along its gradient, the image is flat, absolutely
    and *relative to the step*: the mean gradient magnitude over 5 x 5 pixels there
    is at most ``flat_level`` and at most ``flat_ratio`` times the pixel's own.
    Within the flat faces of a rendered object the gradient is nearly zero, so a step of a few grey
    levels to the next face stands out; on a textured table or a shaded (curved)
    surface the gradient beside an edge pixel is as large as its own.

    Parameters
    ----------
    smooth : ndarray
        ``uint8[h, w, 3]`` (or ``[h, w]``) smoothed image.
    min_step : float
        Least step that seeds an edge (the high hysteresis threshold), Sobel units
        (about 1.5 per grey level of a step smoothed as the scene pipeline smooths:
        two faces two levels apart reach 3; a rendered shading's one-level
        quantisation bands stay below 2).
    flat_ratio : float
        Largest mean gradient beside an edge pixel, relative to its own gradient.
    flat_level : float
        Largest mean gradient beside an edge pixel (Sobel units).
    reach_px : float
        Distance of the two flat samples from the edge pixel.

    Returns
    -------
    ndarray
        ``uint8[h, w]`` with 255 on the kept edge pixels.

    Examples
    --------
    >>> img = np.full((40, 60), 100, np.uint8)
    >>> img[:, 30:] = 103                         # two flat faces, 3 levels apart
    >>> e = flat_steps(cv2.GaussianBlur(img, (9, 9), 0), min_step=3.0, flat_ratio=0.5,
    ...                flat_level=2.5, reach_px=6.0)
    >>> sorted(set(np.nonzero(e)[1].tolist()))
    [29]
    >>> one = cv2.GaussianBlur(np.where(img > 100, 101, 100).astype(np.uint8), (9, 9), 0)
    >>> int(flat_steps(one, min_step=3.0, flat_ratio=0.5, flat_level=2.5, reach_px=6.0).sum())
    0
    >>> rng = np.random.default_rng(0)            # a textured table: no flat side
    >>> tex = cv2.GaussianBlur(rng.integers(60, 140, (40, 60)).astype(np.uint8), (9, 9), 0)
    >>> int(flat_steps(tex, min_step=3.0, flat_ratio=0.5, flat_level=2.5, reach_px=6.0).sum())
    0
    """
    # a smoothed uint8 step is a staircase of equal differences, whose gradient is a
    # plateau that non-maximum suppression drops: smooth again in floating point
    # (per plane: the same as one blur of the float colour image, without its
    # costly float split)
    planes = cv2.split(smooth) if np.ndim(smooth) == 3 else (smooth,)
    gx, gy, mag = None, None, None
    for channel in planes:
        plane = cv2.GaussianBlur(np.asarray(channel, dtype=np.float32), (5, 5), 0)
        px = cv2.Sobel(plane, cv2.CV_32F, 1, 0)
        py = cv2.Sobel(plane, cv2.CV_32F, 0, 1)
        pm = cv2.magnitude(px, py)
        if mag is None:
            gx, gy, mag = px, py, pm
        else:
            # in place by OpenCV: the same selection as np.copyto(where=pm > mag)
            more = cv2.compare(pm, mag, cv2.CMP_GT)
            cv2.copyTo(px, more, gx)
            cv2.copyTo(py, more, gy)
            cv2.max(pm, mag, mag)
    scale = 16.0            # Canny on integer gradients: keep a sixteenth of a level
    # rounded to the nearest and saturated, as np.rint and a clip to int16 would
    dx = cv2.multiply(gx, scale, dtype=cv2.CV_16S)
    dy = cv2.multiply(gy, scale, dtype=cv2.CV_16S)
    edges = cv2.Canny(dx, dy, threshold1=STEP_LOW * float(min_step) * scale,
                      threshold2=float(min_step) * scale, L2gradient=True)
    # the mean gradient over 5 x 5 pixels (one pixel of a texture can be flat)
    level = cv2.blur(mag, (5, 5))
    # both samples lie within reach_px (rounded) of the pixel: where no flat level
    # is that near (a textured table), no edge pixel can stay, and none is looked at
    window = 2 * int(np.ceil(reach_px + 0.5)) + 1
    flat_near = cv2.erode(level, np.ones((window, window), np.uint8)) <= flat_level
    # Canny marks edges 255: and-ed with the 0/1 mask, the pixels of both, listed
    # row by row as np.nonzero lists them
    found = cv2.findNonZero(cv2.bitwise_and(edges, flat_near.view(np.uint8)))
    if found is None:
        return np.zeros_like(edges)
    xs, ys = found.reshape(-1, 2).T
    h, w = level.shape
    own = mag[ys, xs]
    ux, uy = gx[ys, xs] / np.maximum(own, 1e-6), gy[ys, xs] / np.maximum(own, 1e-6)
    keep = np.ones(len(ys), dtype=bool)
    for sign in (1.0, -1.0):
        sx = np.rint(xs + sign * reach_px * ux).astype(np.int64)
        sy = np.rint(ys + sign * reach_px * uy).astype(np.int64)
        inside = (sx >= 0) & (sx < w) & (sy >= 0) & (sy < h)
        ok = np.zeros(len(ys), dtype=bool)
        side = level[sy[inside], sx[inside]]
        ok[inside] = (side <= flat_ratio * own[inside]) & (side <= flat_level)
        keep &= ok
    out = np.zeros_like(edges)
    out[ys[keep], xs[keep]] = 255
    return out


#: :func:`border_runs`: least colour step (grey levels of the smoothed image), distance
#: (pixels) either side of a point the step is measured over, shortest run, length of
#: the stretches beyond a run it is compared with
BORDER_STEP, BORDER_REACH_PX, BORDER_MIN_RUN_PX, BORDER_CONTEXT_PX = 12.0, 3, 15, 12
#: :func:`border_runs`: largest colour spread (standard deviation) within a run,
#: relative to its steps: an object's face is nearly flat, a textured table is not
BORDER_FLAT_RATIO = 0.5


def border_runs(
    smooth: np.ndarray,
    sides: tuple[bool, bool, bool, bool],
    *,
    zoom: float = 1.0,
) -> np.ndarray:
    """Edges along the image sides where an object the frame cuts meets them.

    Along each chosen side (``left, top, right, bottom``; the sides of a region of
    interest that are the image's own), one pixel in, the colour profile of the
    smoothed image steps where an object's outline reaches the frame (the largest
    channel difference over :data:`BORDER_REACH_PX` either side, at least
    :data:`BORDER_STEP` levels, local maxima).  A run between two consecutive steps,
    :data:`BORDER_MIN_RUN_PX` long or more, whose mean colour differs by the step from
    the :data:`BORDER_CONTEXT_PX` beyond each end and whose spread is at most
    :data:`BORDER_FLAT_RATIO` of those differences, is the object's cut side: its
    pixels are marked, so the object's outline closes and its face has four sides.

    Parameters
    ----------
    smooth : ndarray
        ``uint8[h, w, 3]`` (or ``[h, w]``) smoothed image.
    sides : tuple of bool
        Which of ``left, top, right, bottom`` are image sides.
    zoom : float
        Scale of the view (lengths grow with it).

    Returns
    -------
    ndarray
        ``uint8[h, w]`` with 255 on the marked pixels.

    Examples
    --------
    >>> img = np.full((60, 80, 3), 120, np.uint8)
    >>> img[20:40, :30] = (200, 60, 60)                  # an object cut by the left side
    >>> e = border_runs(img, (True, True, True, True))
    >>> sorted(set(np.nonzero(e)[1].tolist())), int(e.sum() // 255) in range(18, 24)
    ([1], True)
    >>> int(border_runs(img, (False, True, True, True)).sum())
    0
    """
    img = np.asarray(smooth, dtype=np.float32)
    if img.ndim == 2:
        img = img[..., None]
    h, w = img.shape[:2]
    out = np.zeros((h, w), np.uint8)
    reach = max(1, round(BORDER_REACH_PX * zoom))
    min_run = BORDER_MIN_RUN_PX * zoom
    context = max(2, round(BORDER_CONTEXT_PX * zoom))
    lines = ((img[:, 1], lambda a, b: (slice(a, b), 1)),
             (img[1, :], lambda a, b: (1, slice(a, b))),
             (img[:, w - 2], lambda a, b: (slice(a, b), w - 2)),
             (img[h - 2, :], lambda a, b: (h - 2, slice(a, b))))
    for chosen, (profile, where) in zip(sides, lines, strict=True):
        n = len(profile)
        if not chosen or n < 2 * (reach + context) + min_run:
            continue
        step = np.zeros(n)
        step[reach:n - reach] = np.abs(profile[2 * reach:] - profile[:n - 2 * reach]).max(axis=1)
        inner = step[1:-1]
        peaks = (np.flatnonzero((inner >= BORDER_STEP) & (inner >= step[:-2])
                                & (inner > step[2:])) + 1).tolist()
        for a, b in zip(peaks[:-1], peaks[1:], strict=True):
            if b - a < min_run or a - reach - context < 0 or b + reach + context > n:
                continue
            run = profile[a + reach:b - reach + 1]
            mean = run.mean(axis=0)
            before = profile[a - reach - context:a - reach].mean(axis=0)
            after = profile[b + reach:b + reach + context].mean(axis=0)
            change = min(float(np.abs(mean - before).max()), float(np.abs(mean - after).max()))
            if change >= BORDER_STEP and float(run.std(axis=0).max()) <= BORDER_FLAT_RATIO * change:
                out[where(a, b + 1)] = 255
    return out
