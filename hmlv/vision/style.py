"""What kind of picture an image is: a line drawing, a plain scene, or a textured object.

:func:`estimate_style` measures the picture itself (never its file name):

* **in-between share** -- a drawing is ink (or fills) on a flat background with
  sharp steps between them; after a 5x5 median (which removes impulse noise and
  most Gaussian noise) nearly every pixel is either close to the background colour
  or far from it.  Rendered or photographed scenes have shading, soft shadows and
  surface texture: a sizeable share of pixels lies in between.
* **thick in-between share** -- the in-between pixels of a drawing are the thin
  blended rims of its strokes and fills (a pixel or two wide); those of a scene
  form solid regions (a shadow, a shaded side, a dimly lit face).  The in-between
  pixels whose whole 5x5 neighbourhood lies in between tell a scene with a small
  object or two on a large plain table (too few in-between pixels in all) from a
  drawing.
* **dominant colours** -- a drawing is paper, ink and perhaps a flat fill or two:
  a light fill lies in between by its colour, but it is flat (one colour) and at
  most :data:`DRAWING_MAX_COLOURS` colours cover the picture; a scene's lighting
  spreads its shadows, its table and every object over more.
* **shades** -- a lit solid shows one surface colour at several brightnesses (the
  faces of a cube, the shading of a sphere), where a drawing's fill is flat; this
  tells a single flat-faced cube on a plain table from a drawing.
* **background spread** -- a drawing's sheet is flat: averaged over patches away
  from the ink it keeps one level (noise averages out), while a rendered or
  photographed table is lit unevenly or textured, so its patch means spread over
  many levels.  Asked only of pictures with solid objects (a photographed outline
  drawing under uneven light has none, and stays a drawing).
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
from typing import NamedTuple

import numpy as np

__all__ = ["StyleEstimate", "estimate_style", "background_spread", "STYLES"]

#: the styles :func:`estimate_style` tells apart
STYLES = ("drawing", "render", "textured")

#: largest share of pixels between background and ink in a drawing
DRAWING_MAX_OFF_PALETTE = 0.02
#: largest share of pixels inside solid in-between regions (5x5 neighbourhoods all
#: in between) in a drawing: a 21x21 px patch in a 640x480 image
DRAWING_MAX_THICK = 0.0015
#: most dominant colours (each at least 1 % of the picture) of a drawing with
#: in-between fills: paper, ink and one fill colour
DRAWING_MAX_COLOURS = 3
#: least share of a drawing's solid in-between regions in its dominant colours
DRAWING_MIN_FLAT_FILL = 0.8
#: fewest 16-level value bins between two shades of one hue that make a lit solid
SCENE_MIN_SHADES = 2
#: the least share of a hue's pixels that makes a shade, and the least object
#: interior (share of the picture) looked at; saturation and value (of 255) of a
#: coloured pixel
_SHADE_SHARE = 0.15
_SHADE_MIN_AREA = 0.001
_SHADE_MIN_SATURATION = 60
_SHADE_MIN_VALUE = 40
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
#: a picture with solid objects whose background patch means spread (95th less 5th
#: percentile, grey levels) by at least this much, and by :data:`SPREAD_NOISE_RATIO`
#: times the background's mean deviation from its patch means, is lit or textured
#: like a scene, not a flat sheet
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
    thick : float
        Share of those in-between pixels whose 5x5 neighbourhood is all in between.
    flat_fill : float
        Share of the latter in one of the dominant colours (a flat fill; a shadow or
        a shaded surface spreads over many colours).
    shades : int
        How many 16-level brightness bins apart the extreme common shades of the
        objects' commonest hue lie (:func:`_shades`).
    n_colours : int
        Number of dominant colours (each at least 1 % of the image).
    saturation : float
        Share of strongly saturated pixels.
    patches : int
        Largest number of separate saturated patches packed in one blob.
    hues : int
        Number of hues (30-degree bins) among that blob's patches.
    spread : float
        Spread of the background's patch means (grey levels, see
        :func:`background_spread`; measured only where the other measures say drawing).
    grain : float
        Mean deviation of background pixels from their patch mean (noise, fine texture).
    """

    style: str
    off_palette: float
    thick: float
    flat_fill: float
    shades: int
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


class _Palette(NamedTuple):
    between: float    # share of in-between pixels
    solid: float      # share of in-between pixels inside solid in-between regions
    n_colours: int    # dominant colours
    flat_fill: float  # share of the solid in-between pixels in a dominant colour
    diff: np.ndarray  # each pixel's largest channel difference from the background


def _palette(smooth: np.ndarray) -> _Palette:
    """Share of pixels between the background and the ink, the share of those inside
    solid in-between regions, the number of dominant colours, how much of the solid
    in-between regions is one of those colours (a flat fill), and each pixel's largest
    channel difference from the background colour.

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
    solid = cv2.erode(between, np.ones((5, 5), np.uint8))
    n_solid = cv2.countNonZero(solid)
    dominant = counts >= _DOMINANT_SHARE * diff.size
    flat = float(dominant[key[solid > 0]].mean()) if n_solid else 0.0
    return _Palette(cv2.countNonZero(between) / diff.size, n_solid / diff.size,
                    int(dominant.sum()), flat, diff)


def _shades(hsv: np.ndarray, diff: np.ndarray) -> tuple[int, float]:
    """How far apart (in 16-level bins of HSV value) the two most distant common shades
    of the commonest hue lie inside the solid objects, and the share of the picture
    inside solid objects (``hsv``: the median-filtered image in HSV; ``diff``: as
    :func:`_palette` measures it).

    Inside the objects (off the background, eroded by 7x7 so that strokes vanish),
    the saturated pixels of the commonest hue are binned by brightness; the bins
    holding at least :data:`_SHADE_SHARE` of them are that hue's shades.  A lit solid
    shows one surface colour at several brightnesses (a cube's faces, a sphere's
    shading); a drawing's fill is one flat colour.
    """
    import cv2

    inside = cv2.erode((diff > _NEAR_LEVELS).astype(np.uint8), np.ones((7, 7), np.uint8))
    least = _SHADE_MIN_AREA * diff.size
    n_inside = cv2.countNonZero(inside)
    if n_inside < least:
        return 0, n_inside / diff.size
    hsv = hsv[inside > 0]
    coloured = hsv[(hsv[:, 1] >= _SHADE_MIN_SATURATION) & (hsv[:, 2] >= _SHADE_MIN_VALUE)]
    if len(coloured) < least:
        return 0, n_inside / diff.size
    hue = (coloured[:, 0].astype(np.int64) * 12) // 180
    value = coloured[hue == np.bincount(hue, minlength=12).argmax(), 2]
    shares = np.bincount(value >> 4, minlength=16) / len(value)
    common = np.flatnonzero(shares >= _SHADE_SHARE)
    return (int(common.max() - common.min()) if len(common) else 0), n_inside / diff.size


def background_spread(smooth: np.ndarray, diff: np.ndarray) -> tuple[float, float]:
    """Spread of the background's patch means and its grain, in grey levels.

    Background pixels are those within ``_NEAR_LEVELS`` of the background colour
    (``diff``, as :func:`_palette` measures it); only pixels whose whole patch (a square of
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


def _patchwork(smooth: np.ndarray, hsv: np.ndarray) -> tuple[float, int, int]:
    """Share of saturated pixels, and the most patches / hues packed in one blob
    (``hsv``: ``smooth`` in HSV)."""
    import cv2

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
        most :data:`DRAWING_MAX_OFF_PALETTE` in between, and at most
        :data:`DRAWING_MAX_THICK` inside solid in-between regions), or when at most
        :data:`DRAWING_MAX_COLOURS` colours cover it and its solid in-between
        regions are flat fills of them (at least :data:`DRAWING_MIN_FLAT_FILL`), and
        no solid object shows one hue in shades :data:`SCENE_MIN_SHADES` bins apart,
        and, when it holds solid objects, its background is flat (its patch means
        spread less than :data:`RENDER_MIN_SPREAD`, or less than
        :data:`SPREAD_NOISE_RATIO` times its grain); otherwise ``"textured"``
        when some blob packs at least :data:`TEXTURED_MIN_PATCHES` saturated patches
        of at least :data:`TEXTURED_MIN_HUES` hues, else ``"render"``.
    """
    import cv2

    rgb = _as_rgb(pixels)
    smooth = cv2.medianBlur(rgb, 5)
    hsv = cv2.cvtColor(smooth, cv2.COLOR_RGB2HSV)  # once, for the shades and the patches
    off, thick, n_colours, flat_fill, diff = _palette(smooth)
    shades, objects = _shades(hsv, diff)
    saturation, patches, hues = _patchwork(smooth, hsv)
    sharp = off <= DRAWING_MAX_OFF_PALETTE and thick <= DRAWING_MAX_THICK
    filled = n_colours <= DRAWING_MAX_COLOURS and flat_fill >= DRAWING_MIN_FLAT_FILL
    drawing = (sharp or filled) and shades < SCENE_MIN_SHADES
    spread, grain = 0.0, 0.0
    if drawing and objects >= _SHADE_MIN_AREA:
        spread, grain = background_spread(smooth, diff)
        drawing = spread < max(RENDER_MIN_SPREAD, SPREAD_NOISE_RATIO * grain)
    if drawing:
        style = "drawing"
    elif patches >= TEXTURED_MIN_PATCHES and hues >= TEXTURED_MIN_HUES:
        style = "textured"
    else:
        style = "render"
    return StyleEstimate(style, off, thick, flat_fill, shades, n_colours, saturation, patches,
                         hues, spread, grain)
