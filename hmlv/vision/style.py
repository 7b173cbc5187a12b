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
    """

    style: str
    off_palette: float
    n_colours: int
    saturation: float
    patches: int
    hues: int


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


def _palette(smooth: np.ndarray) -> tuple[float, int]:
    """Share of pixels between the background and the ink, and the number of dominant
    colours.

    The background is the most common colour (16 levels per channel); a pixel that
    differs from it by a little (``_NEAR_LEVELS``) is background, by a lot
    (``_INK_LEVELS``) ink or a fill; the share in between is what shading, shadows
    and surface texture leave, and what a drawing's sharp strokes (a few blended
    pixels along each) hardly have.
    """
    import cv2

    # whole-array OpenCV operations on the three planes: a tenth of the time of
    # numpy's strided per-channel arithmetic and reductions on a 640x480 image
    planes = cv2.split(smooth)
    key = np.zeros(planes[0].shape, dtype=np.uint16)
    for shift, plane in zip((8, 4, 0), planes, strict=True):
        key |= (plane >> 4).astype(np.uint16) << shift
    counts = np.bincount(key.ravel(), minlength=4096)
    background = (key == int(np.argmax(counts))).view(np.uint8)
    centre = np.round(cv2.mean(smooth, mask=background)[:3])
    diff = cv2.absdiff(planes[0], float(centre[0]))
    for plane, level in zip(planes[1:], centre[1:], strict=True):
        diff = cv2.max(diff, cv2.absdiff(plane, float(level)))
    between = cv2.inRange(diff, _NEAR_LEVELS + 1, _INK_LEVELS)
    return (cv2.countNonZero(between) / diff.size,
            int((counts >= _DOMINANT_SHARE * diff.size).sum()))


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
        most :data:`DRAWING_MAX_OFF_PALETTE` in between); otherwise ``"textured"``
        when some blob packs at least :data:`TEXTURED_MIN_PATCHES` saturated patches
        of at least :data:`TEXTURED_MIN_HUES` hues, else ``"render"``.
    """
    import cv2

    rgb = _as_rgb(pixels)
    smooth = cv2.medianBlur(rgb, 5)
    off, n_colours = _palette(smooth)
    saturation, patches, hues = _patchwork(smooth)
    if off <= DRAWING_MAX_OFF_PALETTE:
        style = "drawing"
    elif patches >= TEXTURED_MIN_PATCHES and hues >= TEXTURED_MIN_HUES:
        style = "textured"
    else:
        style = "render"
    return StyleEstimate(style, off, n_colours, saturation, patches, hues)
