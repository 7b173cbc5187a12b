"""What kind of picture an image is: a line drawing, a plain scene, or a textured object.

:func:`estimate_style` measures the picture itself (never its file name):

* **in-between share** -- a drawing is ink (or fills) on a flat background with
  sharp steps between them; after a 5x5 median (which removes impulse noise and
  most Gaussian noise) nearly every pixel is either close to the background colour
  or far from it.  Rendered or photographed scenes have shading, soft shadows and
  surface texture: a sizeable share of pixels lies in between.
* **patchwork** -- a textured object such as a Rubik's-style cube is many small
  patches of strongly saturated, different hues packed together (stickers
  between dark grid lines); a plain object is one patch of one hue.  Saturated
  pixels are grouped into blobs (dilated so that thin grid lines join them); the
  largest count of separate patches in one blob, and the number of hues among
  them, tell the two apart.
* **background spread** -- a drawing's sheet is flat: averaged over patches away from
  the ink it keeps one level (noise averages out).  A rendered or photographed
  table is lit unevenly (the light falls off across it) or textured, so its patch
  means spread over many levels.  A lone object on a softly lit table leaves few
  pixels in between (the first measure alone takes it for a drawing); the spread,
  compared with the sheet's own pixel-to-patch variation (noise), tells it apart.

The measures are relative (shares of pixels, counts of patches), so they do not
depend on the image size, the ink or background colour, or the line width.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["StyleEstimate", "estimate_style", "STYLES"]

#: the styles :func:`estimate_style` tells apart
STYLES = ("drawing", "render", "textured")

#: largest share of pixels between background and ink in a drawing
DRAWING_MAX_OFF_PALETTE = 0.02
#: a dominant colour covers at least this share of the (median-filtered) image
_DOMINANT_SHARE = 0.01
#: grey levels (largest channel difference) from the background: up to the first,
#: background; beyond the second, ink or fill
_NEAR_LEVELS = 32
_INK_LEVELS = 96
#: saturation (of 255) of a strongly saturated pixel (a sticker, a painted object; not a
#: wooden table's grain)
_SATURATED = 190
#: fewest patches and hues in one blob of a textured object
TEXTURED_MIN_PATCHES = 4
TEXTURED_MIN_HUES = 2
#: a picture whose background patch means spread (95th less 5th percentile, grey levels)
#: by at least this much, and by :data:`SPREAD_NOISE_RATIO` times the background's mean
#: deviation from its patch means, is lit or textured like a scene, not a flat sheet
RENDER_MIN_SPREAD = 6.0
SPREAD_NOISE_RATIO = 4.0
#: patches of this share of the shorter image side (at least 5 px)
_PATCH_REL = 1.0 / 32.0


@dataclass(frozen=True)
class StyleEstimate:
    """What :func:`estimate_style` measured, and the style it concludes.

    Attributes
    ----------
    style : {"drawing", "render", "textured"}
    off_palette : float
        Share of pixels neither near the background colour nor far from it (ink).
    n_colours : int
        Number of dominant colours (each at least 1 % of the image).
    saturation : float
        Share of strongly saturated pixels.
    patches : int
        Largest number of separate saturated patches packed in one blob.
    hues : int
        Number of hues (30-degree bins) among that blob's patches.
    spread : float
        Spread of the background's patch means (grey levels, see :func:`background_spread`).
    grain : float
        Mean deviation of background pixels from their patch mean (noise, fine texture).
    """

    style: str
    off_palette: float
    n_colours: int
    saturation: float
    patches: int
    hues: int
    spread: float = 0.0
    grain: float = 0.0


def _as_rgb(pixels: np.ndarray) -> np.ndarray:
    import cv2

    img = np.asarray(pixels)
    if img.dtype != np.uint8:
        img = np.clip(img, 0, 255).astype(np.uint8)
    if img.ndim == 2:
        img = cv2.cvtColor(img, cv2.COLOR_GRAY2RGB)
    elif img.shape[2] == 4:
        img = np.ascontiguousarray(img[..., :3])
    longest = max(img.shape[:2])
    if longest > 800:  # the measures are shares: a smaller copy gives the same answer
        scale = 640.0 / longest
        img = cv2.resize(img, (max(1, int(img.shape[1] * scale)),
                               max(1, int(img.shape[0] * scale))),
                         interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(img)


def _background_centre(smooth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Largest channel difference of each pixel from the background colour (the most
    common colour, 16 levels per channel), and the bincount of those colours."""
    import cv2

    q = (smooth >> 4).astype(np.int32)
    key = ((q[..., 0] << 8) | (q[..., 1] << 4) | q[..., 2]).ravel()
    counts = np.bincount(key, minlength=4096)
    background = smooth.reshape(-1, 3)[key == int(np.argmax(counts))]
    centre = np.round(background.mean(axis=0)).astype(np.uint8)
    return cv2.absdiff(smooth, np.full_like(smooth, centre)).max(axis=2), counts


def background_spread(smooth: np.ndarray, diff: np.ndarray) -> tuple[float, float]:
    """Spread of the background's patch means and its grain, in grey levels.

    Background pixels are those within ``_NEAR_LEVELS`` of the background colour
    (``diff``, :func:`_background_centre`); only pixels whose whole patch (a square of
    :data:`_PATCH_REL` of the shorter side) is background count, so no ink enters a
    mean.  ``spread`` is the 95th less the 5th percentile of the patch means of the
    grey image; ``grain`` the mean absolute deviation of those pixels from their
    patch mean (noise or fine texture, which the spread must exceed).

    Examples
    --------
    >>> flat = np.full((96, 128, 3), 200, np.uint8)
    >>> d = np.zeros((96, 128), np.uint8)
    >>> background_spread(flat, d)
    (0.0, 0.0)
    >>> ramp = np.repeat(np.linspace(150, 200, 128).astype(np.uint8)[None, :, None], 96, 0)
    >>> spread, grain = background_spread(np.repeat(ramp, 3, axis=2), d)
    >>> bool(spread > 30 and grain < 1)
    True
    """
    import cv2

    side = max(5, round(min(smooth.shape[:2]) * _PATCH_REL)) | 1
    kernel = np.ones((side, side), np.uint8)
    core = cv2.erode((diff <= _NEAR_LEVELS).astype(np.uint8), kernel,
                     borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)
    if not core.any():
        return 0.0, 0.0
    grey = cv2.cvtColor(smooth, cv2.COLOR_RGB2GRAY).astype(np.float32)
    means = cv2.blur(grey, (side, side))
    values = means[core]
    lo, hi = np.percentile(values, (5.0, 95.0))
    grain = float(np.abs(grey[core] - values).mean())
    return float(hi - lo), grain


def _palette(diff: np.ndarray, counts: np.ndarray) -> tuple[float, int]:
    """Share of pixels between the background and the ink, and the number of dominant
    colours.

    The background is the most common colour (16 levels per channel); a pixel that
    differs from it by a little (``_NEAR_LEVELS``) is background, by a lot
    (``_INK_LEVELS``) ink or a fill; the share in between is what shading, shadows
    and surface texture leave, and what a drawing's sharp strokes (a few blended
    pixels along each) hardly have.
    """
    between = (diff > _NEAR_LEVELS) & (diff <= _INK_LEVELS)
    return float(between.mean()), int((counts >= _DOMINANT_SHARE * diff.size).sum())


def _patchwork(smooth: np.ndarray) -> tuple[float, int, int]:
    """Share of saturated pixels, and the most patches / hues packed in one blob."""
    import cv2

    hsv = cv2.cvtColor(smooth, cv2.COLOR_RGB2HSV)
    sat = (hsv[..., 1] >= _SATURATED) & (hsv[..., 2] >= 70)
    share = float(sat.mean())
    if not sat.any():
        return share, 0, 0
    mask = sat.astype(np.uint8)
    side = max(3, int(round(min(smooth.shape[:2]) / 80)) | 1)
    n_patch, patch = cv2.connectedComponents(mask, connectivity=4)
    joined = cv2.dilate(mask, cv2.getStructuringElement(cv2.MORPH_RECT, (side, side)))
    _, blob = cv2.connectedComponents(joined, connectivity=8)
    min_patch = max(8, smooth.shape[0] * smooth.shape[1] // 20000)
    ids = patch[sat]
    areas = np.bincount(ids, minlength=n_patch)
    # every patch lies in one blob (the blobs are the dilated patches)
    blob_of = np.zeros(n_patch, dtype=np.int64)
    blob_of[ids] = blob[sat]
    # the hue (30-degree bin) of each patch, by its most common one
    hue_bin = (hsv[..., 0][sat].astype(np.int64) * 12) // 180
    hue_of = np.bincount(ids * 12 + hue_bin, minlength=n_patch * 12).reshape(n_patch, 12)
    hue_of = hue_of.argmax(axis=1)
    kept = np.flatnonzero(areas >= min_patch)
    kept = kept[kept > 0]
    best_patches, best_hues = 0, 0
    for b in np.unique(blob_of[kept]).tolist():
        members = kept[blob_of[kept] == b]
        n_hues = len(np.unique(hue_of[members])) if len(members) >= 2 else 0
        if len(members) < 2:
            best_patches = max(best_patches, len(members))
            continue
        if len(members) * n_hues > best_patches * best_hues:
            best_patches, best_hues = len(members), n_hues
    return share, best_patches, best_hues


def estimate_style(pixels: np.ndarray) -> StyleEstimate:
    """Estimate the kind of picture ``pixels`` is (an RGB or grey ``uint8`` array).

    Returns
    -------
    StyleEstimate
        ``style`` is ``"drawing"`` when nearly every pixel is background or ink (at
        most :data:`DRAWING_MAX_OFF_PALETTE` in between) and the background is flat
        (its patch means spread less than :data:`RENDER_MIN_SPREAD`, or less than
        :data:`SPREAD_NOISE_RATIO` times its grain); otherwise ``"textured"``
        when some blob packs at least :data:`TEXTURED_MIN_PATCHES` saturated patches
        of at least :data:`TEXTURED_MIN_HUES` hues, else ``"render"``.
    """
    import cv2

    rgb = _as_rgb(pixels)
    smooth = cv2.medianBlur(rgb, 5)
    diff, counts = _background_centre(smooth)
    off, n_colours = _palette(diff, counts)
    saturation, patches, hues = _patchwork(smooth)
    spread, grain = 0.0, 0.0
    if off <= DRAWING_MAX_OFF_PALETTE:
        spread, grain = background_spread(smooth, diff)
    lit = spread >= max(RENDER_MIN_SPREAD, SPREAD_NOISE_RATIO * grain)
    if off <= DRAWING_MAX_OFF_PALETTE and not lit:
        style = "drawing"
    elif patches >= TEXTURED_MIN_PATCHES and hues >= TEXTURED_MIN_HUES:
        style = "textured"
    else:
        style = "render"
    return StyleEstimate(style, off, n_colours, saturation, patches, hues, spread, grain)
