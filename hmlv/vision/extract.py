"""The layer-0 front end: image -> lines, sectors, corners, textures (thesis §3.3.1).

:func:`extract_layer0` runs named stages, each a function with its inputs and outputs in
view:

1. :func:`crop_and_zoom` - the region of interest, scaled by the preset's zoom;
2. :func:`estimate_image` - what the picture is like: ink polarity, stroke width,
   filled shapes, impulse share, Gaussian sigma, JPEG blocking;
3. :func:`denoise` - impulse noise removed where the estimate (or a drawing) calls for
   it;
4. :func:`edge_maps` - smoothed images, Canny edges (grey in drawings, with the
   chroma edges of lines the grey image lost; per colour channel in scenes) with
   thresholds raised to the measured noise (and in drawings to shares of the ink's
   edge), the dilated band,
   the closed band and its ridge; in drawings, gaps of broken strokes bridged (ends
   facing each other, corners drawn with a gap, strokes stopping short of a stroke),
   as far as the typical gap measured on the image;
5. :func:`drawing_primitives` or :func:`scene_primitives` - sectors and line
   segments: in drawings, curves standing alone first, then Hough segments on the band
   with the stroke repairs (segments merged across two offset parallel strokes split at
   the step, short strokes from their thin edges, corners closed along drawn gaps,
   strokes shared by shapes side by side split), then curves joined to
   lines; in scenes, polygon sides of the thin edge chains and near-exact curves;
6. :func:`circle_sectors` - Hough circles refined onto their outline (scenes);
7. :func:`corner_points` and :func:`textures_of` - eigenvalue corners scored by
   contours and line junctions; co-occurrence textures;
8. :func:`to_evidence` - everything mapped back to full-image pixels.

Constants of the stages live here, beside the stage that reads them; a preset
(:mod:`hmlv.vision.presets`) sets only what differs between datasets.  Lengths of the
drawing stage grow with the measured stroke width beyond :data:`STROKE_UNIT_PX`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import cv2
import numpy as np

from hmlv.errors import ConfigError
from hmlv.vision.evidence import Layer0
from hmlv.vision.geometry import Corner, Line, Sector, Texture
from hmlv.vision.io import as_grey
from hmlv.vision.operators.circle_refine import refine_circles, supported_circles
from hmlv.vision.operators.circles import hough_circles
from hmlv.vision.operators.colour_corners import colour_corners
from hmlv.vision.operators.colour_edges import (
    border_runs,
    canny_lab,
    drop_short_chains,
    flat_steps,
)
from hmlv.vision.operators.corners import (
    add_junctions,
    eigen_corners,
    line_junctions,
    score_contours,
    select_corners,
)
from hmlv.vision.operators.edges import canny, canny_colour, despeckle
from hmlv.vision.operators.ellipses import (
    centreline_groups,
    centreline_points,
    chord_segments,
    closing_halves,
    erase_sectors,
    erase_segments,
    extend_by_chords,
    fit_sectors,
    halves_on_line_ends,
    lines_on_sectors,
    merge_sectors,
    ridge_map,
    snap_to_sectors,
    split_at_diameters,
)
from hmlv.vision.operators.estimate import (
    IMPULSE_LEVEL,
    ImageEstimate,
    estimate_image,
    gradient_noise_gain,
    gradient_step_gain,
    local_gradient,
    noise_sigma,
)
from hmlv.vision.operators.filters import dilate, gaussian_smooth, nonzero_yx
from hmlv.vision.operators.lines import (
    close_corners,
    hough_segments,
    join_bent_pieces,
    longest_on_band,
    merge_segments,
    split_at_junctions,
    split_at_steps,
    straight_segments,
    stroke_wobble,
)
from hmlv.vision.operators.polylines import drop_contained, joined_segments, polygon_segments
from hmlv.vision.operators.stroke_gaps import bridge_gaps
from hmlv.vision.operators.texture import texture_regions
from hmlv.vision.presets import Preset, VisionParams
from hmlv.vision.routines.tolerances import Tolerances

__all__ = [
    "extract_layer0",
    "check_roi",
    "parse_roi",
    "View",
    "EdgeMaps",
    "Primitives",
    "crop_and_zoom",
    "denoise",
    "edge_maps",
    "drawing_primitives",
    "scene_primitives",
    "circle_sectors",
    "corner_points",
    "textures_of",
    "to_evidence",
]

# -- constants of the stages ---------------------------------------------------------
#: strokes up to this wide (pixels) use the drawing stage's lengths as they are; wider
#: strokes scale them by ``stroke / STROKE_UNIT_PX``
STROKE_UNIT_PX = 5.0
#: the largest such factor
MAX_STROKE_SCALE = 3.0
#: dilation of the edge map: iterations of a 3 x 3 square
DILATE_ITERATIONS = 1
#: thickness (pixels) of the strokes that erase found lines and curves from the band
ERASE_PX = 11
#: smallest semi-axis (pixels) of a fitted ellipse
MIN_AXIS_PX = 6.0
#: an arc covering this many degrees is a full ellipse; extents on 10-degree bins
FULL_MIN_DEG, BIN_DEG = 300.0, 10.0
#: drawings: an arc's extent also counts stretches of the ellipse this close (pixels)
#: to the drawing's centre lines (where erased lines touch the curve)
ARC_SUPPORT_PX = 2.0
#: drawings: line ends this close (pixels) to an arc's major-axis vertex move onto it
#: when the vertex lies within ``2 ARC_SUPPORT_PX + 1`` px of the line, plus this many
#: times the strokes' measured wobble (:func:`~hmlv.vision.operators.lines.stroke_wobble`:
#: the fitted line and the fitted curve each miss the drawn stroke by about as much)
SNAP_PX, SNAP_WOBBLE = 24.0, 3.0
#: drawings: straightness check of Hough segments: strip half-width, largest bow,
#: smallest share of supporting centre-line points, end extension (pixels)
STRIP_PX, MAX_SAGITTA_PX, MIN_SUPPORT, EXTEND_PX = 5.0, 1.5, 0.3, 1.2
#: drawings: collinear pieces merge across a gap up to this share of the shorter piece
#: besides ``line_merge.gap_px`` (hand-drawn strokes break)
MERGE_GAP_REL = 0.25
#: straight_segments: a stroke may bow by this share of its length and still be a line;
#: on clean paper (see :data:`CLEAN_MAX_SIGMA`) by the second (a hand-drawn side's
#: wobble); under Gaussian noise a curve's chord would pass as well
MAX_SAGITTA_REL, CLEAN_SAGITTA_REL = 0.02, 0.03
#: ... and, on clean paper, by this share when the stroke is smooth (nearly all its
#: centre-line points on one parabola: a hand-drawn side's bend, not a step)
SMOOTH_SAGITTA_REL = 0.05
#: drawings on clean paper: pieces of a bent stroke this many degrees apart, ends within
#: ``line_merge.gap_px``, are joined when their union passes the straightness check
BENT_JOIN_DEG = 15.0
#: drawings: second Hough transform on the thin edges of unexplained strokes:
#: threshold, shortest segment, largest gap
EDGE_HOUGH = (20, 20.0, 3.0)
#: drawings: a segment merged across two parallel strokes (a train's cab side a few
#: pixels beside the body's) is split where they step aside by at least this many
#: pixels (scaled with the strokes) and this many times the strokes' measured wobble (a
#: hand's wander is no step)
STEP_MIN_PX, STEP_WOBBLE = 1.5, 3.0
#: drawings: a line end stopping this short (pixels) of another line, over a drawn gap,
#: moves onto it
CORNER_REACH_PX = 24.0
#: drawings: a line is cut to its longest run on the drawing (grown by this many
#: pixels) and dropped when that run is less than this share of its span on it
BAND_GROW_PX, MIN_BAND_SHARE = 2.0, 0.85
#: drawings: gaps in a broken stroke up to this many stroke widths, or up to the
#: merge's ``line_merge.gap_px`` (pieces merged across a gap are one stroke), and at
#: most :data:`GAP_REL` of the shorter run beside them, count as drawn in that run
GAP_STROKES, GAP_REL = 4.0, 0.5
#: ... on clean paper: images whose measured Gaussian noise is below this sigma (grey
#: levels)
CLEAN_MAX_SIGMA = 1.0
#: drawings: bridges over the gaps of broken strokes reach this many times the typical
#: gap between facing stroke ends (pen lifts vary in length, and two may run into one),
#: and at most this share of the image diagonal (:func:`_bridged`)
BRIDGE_GAP_FACTOR, BRIDGE_MAX_REL = 3.0, 0.04
#: scenes: Douglas-Peucker tolerance, largest RMS distance and bow of polygon sides
POLY_EPSILON_PX, POLY_RMS_PX, POLY_SAGITTA_PX = 2.0, 1.0, 0.7
#: scenes: faint steps between two flat faces (two evenly lit faces of one box):
#: least step (Sobel of the smoothed colour image), largest mean gradient on both
#: sides relative to the step's, distance (pixels) of those sides from it
#: (:func:`~hmlv.vision.operators.colour_edges.flat_steps`)
FLAT_STEP, FLAT_RATIO, FLAT_LEVEL, FLAT_REACH_PX = 3.0, 0.5, 2.5, 6.0
#: scenes: joined sides: largest end gap and distance from the other's line (pixels)
JOIN_GAP_PX, JOIN_DISTANCE_PX = 3.0, 3.0
#: Hough circles: accumulator resolution, least centre distance, Canny threshold,
#: smallest radius; refinement search (share of the radius) and least outline cover
CIRCLE_DP, CIRCLE_MIN_DIST, CIRCLE_PARAM1, CIRCLE_MIN_RADIUS = 1.0, 20.0, 100.0, 8
CIRCLE_SEARCH_REL, CIRCLE_MIN_COVER = 0.25, 0.6
#: drawings: Hough circles on drawn strokes are nearly right; the refinement searches
#: this share of the radius only, after the cheap support check
DRAWN_CIRCLE_SEARCH_REL = 0.1
#: corners: most corners, least distance (pixels), block size, contour scoring radius
#: factor, least contour area, largest score; scenes look within 2 px of an edge
CORNER_MAX, CORNER_MIN_DISTANCE, CORNER_BLOCK = 200, 7.0, 3
CORNER_RADIUS_FACTOR, CORNER_MIN_AREA, CORNER_MAX_SCORE = 1.6, 100.0, 1.0e6
SCENE_CORNER_EDGE_PX = 2
#: scenes: an eigenvalue corner is kept only this close (pixels) to a segment end; the
#: detector also fires along edges on a textured table, where no vertex is
SCENE_CORNER_END_PX = 6.0
#: scenes: a segment whose end stops this short (pixels) of another segment's interior,
#: meeting it at 30 degrees or more, makes a vertex where its line crosses the other (an
#: edge between two equally lit faces fades before the side it ends on)
SCENE_T_REACH_PX, SCENE_T_MIN_DEG = 20.0, 30.0
#: impulses above this share of the pixels are removed in scenes too
SCENE_IMPULSE_SHARE = 5e-4
#: Canny thresholds are at least this many times the noise of the gradient Canny sees:
#: the measured Gaussian sigma through the smoothing and the Sobel aperture
#: (:func:`~hmlv.vision.operators.estimate.gradient_noise_gain`)
NOISE_LOW, NOISE_HIGH = 2.0, 6.0
#: drawings: Canny thresholds are at least these shares of the gradient of an edge of
#: the ink's measured contrast (:func:`~hmlv.vision.operators.estimate.gradient_step_gain`):
#: JPEG ringing and faint colour speckle that survive the impulse filter stay below
#: them; the initial column's thresholds lie above them already, the relaxed column's
#: (a 5 x 5 aperture at 50 / 100) at a fiftieth of a stroke's edge would trace them
INK_LOW, INK_HIGH = 0.02, 0.1
#: drawings in colour: chroma edges count only this many closing widths
#: (``ellipses.close_px``) away from the grey edges (and grown back along themselves as far)
COLOUR_REACH = 2
#: drawings in colour: the chroma planes' upper Canny threshold is at least this share
#: of the ink's edge (as :data:`INK_HIGH`): a line of ink on a fill of another hue
#: steps by a third of it, the chroma JPEG smears around a stroke by a tenth
CHROMA_HIGH = 0.2
#: scenes: an edge pixel stays only where the gradient is this many times its local
#: level over a window of this many pixels
#: (:func:`~hmlv.vision.operators.estimate.local_gradient`): a table's texture coarsens
#: towards the camera, which one threshold for the whole image cannot follow
LOCAL_CONTRAST, LOCAL_WINDOW_PX = 2.5, 41


def parse_roi(text: str | None) -> tuple[int, int, int, int] | None:
    """Parse the CLI's ``--roi x,y,w,h`` (``None`` passes through).

    Raises
    ------
    ConfigError
        Not four comma-separated integers.
    """
    if text is None:
        return None
    parts = [p.strip() for p in text.split(",")]
    try:
        if len(parts) != 4:
            raise ValueError
        x, y, w, h = (int(p) for p in parts)
    except ValueError:
        raise ConfigError(f"--roi expects x,y,w,h (four integers); got '{text}'") from None
    return x, y, w, h


def check_roi(roi, width: int, height: int) -> tuple[int, int, int, int]:
    """Validate ``(x, y, w, h)`` against a ``width x height`` image.

    Raises
    ------
    ConfigError
        Not four integers, empty, or not inside the image.
    """
    try:
        x, y, w, h = (int(v) for v in roi)
    except (TypeError, ValueError):
        raise ConfigError(f"a region of interest is x,y,w,h (four integers); got {roi!r}") from None
    if w <= 0 or h <= 0:
        raise ConfigError(f"region of interest {x},{y},{w},{h} is empty")
    if x < 0 or y < 0 or x + w > width or y + h > height:
        raise ConfigError(
            f"region of interest {x},{y},{w},{h} lies outside the {width}x{height} image"
        )
    return x, y, w, h


@dataclass(frozen=True)
class View:
    """The pixels the operators see: a region of interest, zoomed.

    ``x0``, ``y0``: the region's offset in the full image; ``zoom``: its scale;
    ``size``: the full image's ``(width, height)``.
    """

    pixels: np.ndarray
    x0: int
    y0: int
    zoom: float
    size: tuple[int, int]


@dataclass(frozen=True)
class EdgeMaps:
    """Edge maps of one view (:func:`edge_maps`).

    ``grey`` the denoised grey image; ``smooth`` it smoothed; ``colour`` the smoothed
    colour image (``None`` for grey images); ``edges`` thin Canny edges; ``band`` the
    dilated edges; ``closed`` the band closed (one region per stroke); ``ridge`` the
    closed band's distance transform.
    """

    grey: np.ndarray
    smooth: np.ndarray
    colour: np.ndarray | None
    edges: np.ndarray
    band: np.ndarray
    closed: np.ndarray
    ridge: np.ndarray


@dataclass(frozen=True)
class Primitives:
    """Line segments ``float[n, 4]`` and sectors found on a view, with the edge band
    left once stand-alone curves are erased (``band``, what corners and textures
    delimit regions by)."""

    segments: np.ndarray
    sectors: list[Sector]
    band: np.ndarray


def extract_layer0(
    image: np.ndarray,
    preset: Preset,
    *,
    roi: tuple[int, int, int, int] | None = None,
    image_name: str = "<array>",
) -> Layer0:
    """Run the layer-0 stages of a preset on an image.

    Parameters
    ----------
    image : ndarray
        RGB or grey ``uint8`` image (see :func:`hmlv.vision.io.load_image`).
    preset : Preset
        Operator parameters (initial or relaxed column) and tolerances.
    roi : (int, int, int, int), optional
        ``(x, y, w, h)``: process only this region; coordinates stay full-image.
    image_name : str
        Name recorded in the result.

    Returns
    -------
    Layer0
        Lines (longest first), sectors (longest arc first), corners, textures.
    """
    p, tol = preset.params, preset.tolerances
    view = crop_and_zoom(image, roi, p.zoom)
    estimate = estimate_image(view.pixels)
    clean = denoise(view.pixels, estimate, p.pipeline)
    colour = view.pixels if view.pixels.ndim == 3 else None
    maps = edge_maps(clean, estimate, p, colour)
    found = (drawing_primitives(maps, estimate, p, tol, view.zoom) if p.pipeline == "drawing"
             else scene_primitives(maps, p, view.zoom, image_sides(view)))
    sectors = merge_sectors(found.sectors + circle_sectors(maps, estimate, p, view.zoom),
                            center_px=tol.same_center_px * view.zoom)
    if p.pipeline == "drawing":
        sectors = split_at_diameters(sectors, found.segments, tol_px=tol.meet_px * view.zoom,
                                     round_ratio=tol.round_ratio, support=maps.closed)
    corners = corner_points(maps, found, p, view.zoom)
    textures = textures_of(clean, maps, found.band, p, view.zoom)
    return to_evidence(image_name, view, found.segments, sectors, corners, textures)


def crop_and_zoom(image: np.ndarray, roi: tuple[int, int, int, int] | None,
                  zoom: float) -> View:
    """Stage 1: the region of interest (checked against the image), scaled by ``zoom``."""
    height, width = image.shape[:2]
    x0, y0 = 0, 0
    if roi is not None:
        x0, y0, w, h = check_roi(roi, width, height)
        image = image[y0 : y0 + h, x0 : x0 + w]
    if zoom != 1.0:
        image = cv2.resize(image, dsize=None, fx=zoom, fy=zoom, interpolation=cv2.INTER_LINEAR)
    return View(image, x0, y0, zoom, (width, height))


def denoise(pixels: np.ndarray, estimate: ImageEstimate, pipeline: str) -> np.ndarray:
    """Stage 3: the grey image with impulse noise removed.

    Drawings go through :func:`~hmlv.vision.operators.edges.despeckle` when the
    estimate found any impulse (it leaves a clean drawing as it was: a pixel it would
    replace is an impulse of the estimate too); scenes when the estimated impulse share
    exceeds :data:`SCENE_IMPULSE_SHARE`.
    """
    grey = as_grey(pixels)
    limit = 0.0 if pipeline == "drawing" else SCENE_IMPULSE_SHARE
    if estimate.impulse_share > limit:
        grey = despeckle(grey, threshold=IMPULSE_LEVEL)
    return grey


def _canny_thresholds(p: VisionParams, estimate: ImageEstimate) -> tuple[float, float]:
    """The preset's Canny thresholds, raised to the measured noise of the gradient and,
    in drawings, to shares of the ink's edge (:data:`INK_LOW`, :data:`INK_HIGH`)."""
    noise = estimate.sigma * gradient_noise_gain(p.smoothing.ksize, p.canny.aperture)
    low, high = max(p.canny.low, NOISE_LOW * noise), max(p.canny.high, NOISE_HIGH * noise)
    if p.pipeline == "drawing":
        ink = estimate.contrast * gradient_step_gain(p.smoothing.ksize, p.canny.aperture)
        high = max(high, INK_HIGH * ink)
        low = max(low, INK_LOW * ink)
    return low, high


def edge_maps(grey: np.ndarray, estimate: ImageEstimate, p: VisionParams,
              colour: np.ndarray | None = None) -> EdgeMaps:
    """Stage 4: smoothed images, Canny edges, the dilated and the closed band.

    Drawings: Canny of the smoothed grey image, in colour with the Canny edges of the
    chroma planes (:func:`_chroma_edges`) that lie farther than :data:`COLOUR_REACH`
    closing widths from the grey edges (:func:`_lost_lines`), closed with
    ``ellipses.close_px`` grown with strokes wider than :data:`STROKE_UNIT_PX` (odd
    sizes), the gaps of broken strokes bridged on both bands (:func:`_bridged`; not in
    filled shapes, whose outlines are region edges); scenes: Canny of each channel of
    the smoothed colour image (``colour``, the view's RGB pixels; grey images fall back
    to grey Canny), combined; edge pixels below :data:`LOCAL_CONTRAST` times their local
    gradient level and chains shorter than the shortest side are dropped.
    """
    k = p.smoothing.ksize
    smooth = gaussian_smooth(grey, ksize=k)
    scene = p.pipeline == "scene"
    colour_smooth = gaussian_smooth(colour, ksize=k) if scene and colour is not None else None
    low, high = _canny_thresholds(p, estimate)
    if colour_smooth is not None:
        edges = canny_colour(colour_smooth, low=low, high=high, aperture=p.canny.aperture)
    else:
        edges = canny(smooth, low=low, high=high, aperture=p.canny.aperture)
    close = p.ellipses.close_px
    if not scene and close > 1:
        # the two edges of a stroke wider than STROKE_UNIT_PX lie farther apart
        close = 2 * round(close * _stroke_scale(estimate) / 2 - 0.5) + 1
    if not scene and _chromatic(colour):
        # lines the grey image lost (ink on a fill as bright as itself), not a
        # stroke's edges found again beside its grey ones
        edges |= _lost_lines(_chroma_edges(colour, estimate, p), edges,
                             reach=COLOUR_REACH * max(close, 1))
    if p.pipeline == "scene":
        mag, local = local_gradient(colour_smooth if colour_smooth is not None else smooth,
                                    round(LOCAL_WINDOW_PX * p.zoom))
        # (Canny's uint8 edges times the bool test: np.where's result in one pass)
        edges = np.multiply(edges, mag >= LOCAL_CONTRAST * local, dtype=np.uint8)
        # a chain shorter than the shortest side looked for is table texture
        edges = drop_short_chains(edges, round(p.hough_lines.min_length * p.zoom))
    band = dilate(edges, iterations=DILATE_ITERATIONS, ksize=3)
    closed = band
    if close > 1:
        kernel = np.ones((close, close), np.uint8)
        closed = cv2.morphologyEx(band, op=cv2.MORPH_CLOSE, kernel=kernel)
    ridge = ridge_map(closed)
    if p.pipeline == "drawing" and not estimate.filled:
        band, closed, ridge = _bridged(band, closed, ridge, estimate, p.zoom)
    return EdgeMaps(grey, smooth, colour_smooth, edges, band, closed, ridge)


def _chromatic(colour: np.ndarray | None) -> bool:
    """Whether ``colour`` is an RGB image whose channels differ anywhere (a grey picture
    stored as RGB has nothing to add to its grey edges)."""
    if colour is None or colour.ndim != 3:
        return False
    planes = cv2.split(colour)
    return not all(np.array_equal(planes[0], other) for other in planes[1:])


def _lost_lines(extra: np.ndarray, edges: np.ndarray, reach: int) -> np.ndarray:
    """The pixels of ``extra`` (edges of another image of the view) that lie farther
    than ``reach`` pixels from every pixel of ``edges``, grown back along ``extra`` by as
    many steps: lines ``edges`` lost, whole up to where they meet its lines, and not a
    stroke's other edge again beside one of them."""
    near = dilate(edges, iterations=reach, ksize=3)
    kept = np.multiply(extra, near == 0, dtype=np.uint8)
    if not kept.any():
        return kept
    kernel = np.ones((3, 3), np.uint8)
    for _ in range(reach):
        kept = cv2.bitwise_and(cv2.dilate(kept, kernel), extra)
    return kept


def _chroma_edges(colour: np.ndarray, estimate: ImageEstimate, p: VisionParams) -> np.ndarray:
    """Drawings in colour: Canny edges of the two chroma planes (CIE Lab ``a``, ``b``)
    each, impulses removed plane by plane where the estimate found any, thresholds
    raised to the noise measured on that plane and the upper one to
    :data:`CHROMA_HIGH` of the ink's edge.  Ink of another hue than a shape's fill
    makes a faint grey step (the two can be equally bright) but a strong chroma one; the
    grey edges already hold the lightness steps, and the chroma planes of a grey
    drawing hold only noise, which their own thresholds stay above."""
    lab = cv2.cvtColor(np.ascontiguousarray(colour), cv2.COLOR_RGB2LAB)
    ink = estimate.contrast * gradient_step_gain(p.smoothing.ksize, p.canny.aperture)
    edges = np.zeros(colour.shape[:2], dtype=np.uint8)
    for plane in cv2.split(lab)[1:]:
        if estimate.impulse_share > 0.0:
            plane = despeckle(plane, threshold=IMPULSE_LEVEL)
        # noise in the channels shows in the grey image too: without it, none to measure
        sigma = noise_sigma(plane) if estimate.sigma > 0.0 else 0.0
        low, high = _canny_thresholds(p, replace(estimate, sigma=sigma))
        high = max(high, CHROMA_HIGH * ink)
        edges |= canny(gaussian_smooth(plane, ksize=p.smoothing.ksize), low=low, high=high,
                       aperture=p.canny.aperture)
    return edges


def _bridged(band: np.ndarray, closed: np.ndarray, ridge: np.ndarray,
             estimate: ImageEstimate, zoom: float):
    """The band and closed band with the gaps of broken strokes bridged
    (:func:`~hmlv.vision.operators.stroke_gaps.bridge_gaps`), and the closed band's
    ridge.  The band's width is measured on its ridge; bridges reach at least
    :data:`GAP_STROKES` stroke widths and at most :data:`BRIDGE_MAX_REL` of the image
    diagonal, as far as :data:`BRIDGE_GAP_FACTOR` times the typical gap between facing
    stroke ends."""
    dist = cv2.distanceTransform(closed, distanceType=cv2.DIST_L2, maskSize=3)
    values = dist[ridge]
    if not values.size:
        return band, closed, ridge
    width = float(2.0 * np.median(values))
    (band, closed), count = bridge_gaps(
        [band, closed], closed, ridge, width_px=width,
        least_px=GAP_STROKES * estimate.stroke_px,
        most_px=BRIDGE_MAX_REL * estimate.diagonal_px * zoom,
        thickness=max(1, round(width - 1.0)), factor=BRIDGE_GAP_FACTOR)
    return band, closed, (ridge_map(closed) if count else ridge)


def _sector_fitter(maps: EdgeMaps, p: VisionParams, zoom: float, drawing: bool):
    """``fit(mask, split)``: sectors of a mask with the preset's ellipse tolerances."""
    ep = p.ellipses

    def fit(mask: np.ndarray, split: bool = False) -> list[Sector]:
        return fit_sectors(
            mask, ridge=maps.ridge, split=split, min_points=ep.min_points,
            max_residual_px=ep.max_residual_px * zoom, max_residual_rel=ep.max_residual_rel,
            min_axis_px=MIN_AXIS_PX * zoom, max_axis_px=ep.max_axis_px * zoom,
            min_extent_deg=ep.min_extent_deg, full_min_deg=FULL_MIN_DEG, bin_deg=BIN_DEG,
            support_px=(ARC_SUPPORT_PX if drawing else 0.0) * zoom, support_mask=maps.closed,
        )

    return fit


def _curves_joined_to_lines(maps: EdgeMaps, closed: np.ndarray, ridge: np.ndarray,
                            segs: np.ndarray, p: VisionParams, zoom: float, erase: int, fit):
    """Segments that are chords of curves dropped; the curves left once the lines are
    erased fitted as sectors.  ``ridge``: centre-line points of ``closed``.  Returns
    ``(segments, sectors, curves mask)``."""
    ep = p.ellipses
    curves = erase_segments(closed, segs, thickness=erase)
    if len(segs):
        pieces = centreline_groups(curves, min_points=5, ridge=maps.ridge)
        chords = chord_segments(
            segs, pieces, ridge, reach_px=erase / 2 + 3 * zoom, strip_px=STRIP_PX * zoom,
            max_residual_px=ep.max_residual_px * zoom, min_axis_px=MIN_AXIS_PX * zoom,
            max_axis_px=ep.max_axis_px * zoom,
        )
        if chords.any():
            segs = segs[~chords]
            curves = erase_segments(closed, segs, thickness=erase)
    return segs, fit(curves, split=True), curves


def drawing_primitives(maps: EdgeMaps, estimate: ImageEstimate, p: VisionParams,
                       tol: Tolerances, zoom: float) -> Primitives:
    """Stage 5 for line drawings: curves, Hough segments and the stroke repairs.

    Curves standing alone are fitted and erased first (so the Hough transform cannot
    cut them into chords); Hough segments of the band are merged, split where a merge
    ran across two offset parallel strokes (:func:`_split_steps`), checked for
    straightness on the centre lines, shortened by the dilation, and cut to their run
    on the drawing; curves joined to lines are fitted once the lines are erased; short
    strokes neither explains are taken from their thin edges; lines along sectors are
    dropped, line ends snapped to arc vertices, moved onto the line they stop short of,
    and split where other lines end on them.  Lengths scale with the stroke width
    beyond :data:`STROKE_UNIT_PX` (:func:`_stroke_scale`).
    """
    s = zoom * _stroke_scale(estimate)
    erase = max(1, round(ERASE_PX * s))
    fit = _sector_fitter(maps, p, zoom, drawing=True)
    sectors = fit(maps.closed)
    band, closed = maps.band, maps.closed
    if sectors:
        band = erase_sectors(band, sectors, thickness=erase)
        closed = erase_sectors(closed, sectors, thickness=erase)
    hl, lm = p.hough_lines, p.line_merge
    # a gap in a broken stroke (the stroke width is measured on the zoomed view); none
    # in a filled shape's outline (a region's edge) nor where Gaussian noise can break
    # the band as well as the pen
    clean = estimate.sigma < CLEAN_MAX_SIGMA
    gap = (max(GAP_STROKES * estimate.stroke_px, lm.gap_px * zoom)
           if clean and not estimate.filled else 0.0)
    merge = {"angle_deg": lm.angle_deg, "distance_px": lm.distance_px * zoom,
             "gap_px": lm.gap_px * zoom, "gap_rel": MERGE_GAP_REL}
    straight = {"strip_px": STRIP_PX * s, "max_sagitta_px": MAX_SAGITTA_PX * s,
                "max_sagitta_rel": CLEAN_SAGITTA_REL if clean else MAX_SAGITTA_REL,
                "smooth_sagitta_rel": SMOOTH_SAGITTA_REL if clean else 0.0,
                "min_support": MIN_SUPPORT, "extend_px": EXTEND_PX * s}
    raw = hough_segments(band, threshold=hl.threshold, min_length=hl.min_length * zoom,
                         max_gap=hl.max_gap * zoom, rho=1.0, theta_deg=1.0)
    ridge = centreline_points(closed, maps.ridge)
    segs = _split_steps(merge_segments(raw, **merge), ridge, maps.edges, estimate, s,
                        hl.min_length * zoom)
    segs = straight_segments(segs, ridge, **straight)
    segs = merge_segments(segs, **merge)
    if clean:
        segs = join_bent_pieces(segs, ridge, max_angle_deg=BENT_JOIN_DEG,
                                gap_px=lm.gap_px * zoom, **straight)
    segs = _shorten(segs, DILATE_ITERATIONS)
    if len(segs):
        r = max(0, round(BAND_GROW_PX * s))
        near = cv2.dilate(maps.closed, np.ones((2 * r + 1, 2 * r + 1), np.uint8))
        segs, share = longest_on_band(segs, near, gap_rel=GAP_REL,
                                      max_gap_px=gap)
        segs = segs[share >= MIN_BAND_SHARE]
    segs, found, curves = _curves_joined_to_lines(maps, closed, ridge, segs, p, zoom, erase,
                                                  fit)
    sectors += found
    rest = erase_sectors(curves, found, thickness=erase) if found else curves
    segs = _lines_on_edges(segs, maps.edges, rest, merge, straight, zoom)
    segs = segs[~lines_on_sectors(segs, sectors, tol_px=2.0 * zoom)]
    if sectors:
        # a wobbling stroke's fitted line and curve miss each other by about the wobble
        wobble = stroke_wobble(segs, ridge, strip_px=STRIP_PX * s,
                               min_length=hl.min_length * zoom)
        segs = snap_to_sectors(segs, sectors, reach_px=SNAP_PX * s,
                               tol_px=(2.0 * ARC_SUPPORT_PX + 1.0) * zoom
                               + SNAP_WOBBLE * wobble)
    min_angle = 90.0 - tol.perpendicular_deg
    segs = close_corners(segs, maps.closed, reach_px=CORNER_REACH_PX * s,
                         tol_px=tol.meet_px * zoom, min_angle_deg=min_angle)
    if sectors:
        ep = p.ellipses
        sectors, taken = extend_by_chords(sectors, segs, maps.ridge, strip_px=STRIP_PX * s,
                                          max_residual_px=ep.max_residual_px * zoom,
                                          max_residual_rel=ep.max_residual_rel,
                                          full_min_deg=FULL_MIN_DEG, bin_deg=BIN_DEG)
        segs = segs[~taken]
        sectors = halves_on_line_ends(sectors, segs, reach_px=SNAP_PX * s,
                                      max_residual_px=ep.max_residual_px * zoom,
                                      max_residual_rel=ep.max_residual_rel, ridge=maps.ridge)
        found = closing_halves(sectors, segs, maps.ridge, reach_px=SNAP_PX * s,
                               max_residual_px=ep.max_residual_px * zoom,
                               max_residual_rel=ep.max_residual_rel,
                               min_axis_px=MIN_AXIS_PX * zoom)
        if found:
            sectors = sectors + found
            segs = segs[~lines_on_sectors(segs, found, tol_px=2.0 * zoom)]
        # a half's vertices can slide back along lines that run on past them
        segs = snap_to_sectors(segs, sectors, reach_px=SNAP_PX * s,
                               tol_px=(2.0 * ARC_SUPPORT_PX + 1.0) * zoom)
    segs = split_at_junctions(segs, tol_px=tol.meet_px * zoom, tol_rel=tol.meet_rel,
                              min_piece_px=2.0 * STRIP_PX * s, min_angle_deg=min_angle)
    return Primitives(segs, sectors, band)


def _stroke_scale(estimate: ImageEstimate) -> float:
    """Factor of the drawing stage's lengths: 1 up to :data:`STROKE_UNIT_PX` wide strokes,
    growing with wider ones up to :data:`MAX_STROKE_SCALE`; 1 for filled shapes (their
    edges are thin whatever the ink's thickness)."""
    if estimate.filled:
        return 1.0
    return min(MAX_STROKE_SCALE, max(1.0, estimate.stroke_px / STROKE_UNIT_PX))


def image_sides(view: View) -> tuple[bool, bool, bool, bool]:
    """Which sides (left, top, right, bottom) of the view are the full image's."""
    h, w = view.pixels.shape[:2]
    width, height = view.size
    return (view.x0 == 0, view.y0 == 0, view.x0 + w / view.zoom >= width - 0.5,
            view.y0 + h / view.zoom >= height - 0.5)


def scene_primitives(maps: EdgeMaps, p: VisionParams, zoom: float,
                     sides: tuple[bool, bool, bool, bool] = (False,) * 4) -> Primitives:
    """Stage 5 for rendered and photographed scenes: exact curves, polygon sides.

    Curves standing alone are fitted and erased first; segments are the straight
    sides of Douglas-Peucker polygons of the thin edge chains (they end at corners;
    with the faint steps between flat faces added, :data:`FLAT_STEP`, and the cut
    sides of objects the image frame cuts on the ``sides`` that are the image's),
    merged, with sides contained in others dropped and (``line_merge.join_angle_deg``)
    sides continuing each other joined; chords of curves are dropped and the curves
    joined to lines fitted.
    """
    erase = max(1, round(ERASE_PX * zoom))
    fit = _sector_fitter(maps, p, zoom, drawing=False)
    sectors = fit(maps.closed)
    band, closed = maps.band, maps.closed
    if sectors:
        band = erase_sectors(band, sectors, thickness=erase)
        closed = erase_sectors(closed, sectors, thickness=erase)
    lm = p.line_merge
    thin = np.where(band > 0, maps.edges, 0).astype(np.uint8)
    if maps.colour is not None:
        # the edge between two evenly lit faces is too faint for Canny's thresholds
        steps = flat_steps(maps.colour, min_step=FLAT_STEP, flat_ratio=FLAT_RATIO,
                           flat_level=FLAT_LEVEL, reach_px=FLAT_REACH_PX * zoom)
        steps = drop_short_chains(steps, round(p.hough_lines.min_length * zoom))
        thin = np.maximum(thin, steps)
        if any(sides):
            # an object the image frame cuts: its cut side is an edge too
            thin = np.maximum(thin, border_runs(maps.colour, sides, zoom=zoom))
    raw = polygon_segments(
        thin, epsilon_px=POLY_EPSILON_PX * zoom,
        min_length=p.hough_lines.min_length * zoom, max_rms_px=POLY_RMS_PX * zoom,
        max_sagitta_px=POLY_SAGITTA_PX * zoom,
    )
    segs = merge_segments(raw, angle_deg=lm.angle_deg, distance_px=lm.distance_px * zoom,
                          gap_px=lm.gap_px * zoom)
    segs = drop_contained(segs, distance_px=lm.distance_px * zoom)
    if lm.join_angle_deg > 0:
        segs = joined_segments(segs, angle_deg=lm.join_angle_deg,
                               distance_px=JOIN_DISTANCE_PX * zoom, gap_px=JOIN_GAP_PX * zoom)
    ridge = centreline_points(closed, maps.ridge)
    segs, found, _ = _curves_joined_to_lines(maps, closed, ridge, segs, p, zoom, erase, fit)
    sectors += found
    segs = segs[~lines_on_sectors(segs, sectors, tol_px=2.0 * zoom)]
    return Primitives(segs, sectors, band)


def circle_sectors(maps: EdgeMaps, estimate: ImageEstimate, p: VisionParams,
                   zoom: float) -> list[Sector]:
    """Stage 6: Hough circles (``hough_circles.enabled``).

    Scenes: circles of each smoothed colour channel, each refined onto the
    best-supported circle of the edges nearby and refitted as an ellipse (a shaded
    sphere's Hough centre sits on its shading ring or shadow).  Drawings: circles of
    the smoothed grey image that the edges follow over most of the turn (within half
    the measured stroke width), refined within a tenth of their radius: wheels that
    touch each other or the body, which the contour fits see as one curve.
    """
    if not p.hough_circles.enabled:
        return []
    planes = [maps.smooth]
    if maps.colour is not None:
        planes = [np.ascontiguousarray(maps.colour[:, :, k]) for k in range(3)]
    circles = np.vstack([
        hough_circles(plane, dp=CIRCLE_DP, min_dist=CIRCLE_MIN_DIST * zoom,
                      param1=CIRCLE_PARAM1, param2=p.hough_circles.param2,
                      min_radius=round(CIRCLE_MIN_RADIUS * zoom), max_radius=0)
        for plane in planes
    ])
    search = CIRCLE_SEARCH_REL
    if p.pipeline == "drawing":
        circles = supported_circles(maps.edges, circles, min_cover=CIRCLE_MIN_COVER,
                                    tol_px=max(1.5, 0.5 * estimate.stroke_px + 1.0))
        search = DRAWN_CIRCLE_SEARCH_REL
    return [Sector(centre, axes, angle, 0.0, 360.0, True)
            for centre, axes, angle, _ in refine_circles(
                maps.edges, circles, search_rel=search, min_cover=CIRCLE_MIN_COVER)]


def corner_points(maps: EdgeMaps, found: Primitives, p: VisionParams, zoom: float) -> np.ndarray:
    """Stage 7a: eigenvalue corners kept by the thesis's contour scoring, plus line
    junctions (``corners.junction_px``).  Scenes pool the colour channels and look
    only near edges.  Returns ``float[n, 2]``."""
    cp = p.corners
    if not cp.enabled:
        return np.zeros((0, 2))
    scene = p.pipeline == "scene" and maps.colour is not None
    near = dilate(maps.edges, iterations=SCENE_CORNER_EDGE_PX, ksize=3) if scene else None
    find = colour_corners if scene else eigen_corners
    points = find(maps.colour if scene else maps.smooth, max_corners=CORNER_MAX,
                  quality=cp.quality, min_distance=CORNER_MIN_DISTANCE * zoom,
                  block_size=CORNER_BLOCK, use_harris=False, mask=near)
    contours, _ = cv2.findContours(found.band, mode=cv2.RETR_EXTERNAL,
                                   method=cv2.CHAIN_APPROX_SIMPLE)
    scores = score_contours(points, list(contours), radius_factor=CORNER_RADIUS_FACTOR,
                            min_contour_area=CORNER_MIN_AREA * zoom * zoom)
    corners = select_corners(points, scores, max_score=CORNER_MAX_SCORE * zoom * zoom)
    if scene:
        corners = _near_segment_ends(corners, found.segments, SCENE_CORNER_END_PX * zoom)
    if cp.junction_px > 0:
        junctions = line_junctions(found.segments, reach_px=cp.junction_px * zoom)
        if scene:
            tees = end_on_segments(found.segments, reach_px=SCENE_T_REACH_PX * zoom,
                                   min_angle_deg=SCENE_T_MIN_DEG)
            junctions = np.vstack([junctions, _near_segment_ends(
                tees, junctions, CORNER_MIN_DISTANCE * zoom, far=True)])
        corners = add_junctions(corners, junctions, CORNER_MIN_DISTANCE * zoom)
    return corners


def end_on_segments(segs: np.ndarray, *, reach_px: float, min_angle_deg: float) -> np.ndarray:
    """Where segment ends stopping short of (or just past) another segment's interior
    meet it: the crossing of the two lines, ``float[m, 2]``.

    The crossing must lie within ``reach_px`` of the end, beyond 0 along the segment
    from its other end (the end moves on, not back), and inside the other segment
    away from its ends by ``reach_px`` (ends meeting ends are :func:`line_junctions`).

    Examples
    --------
    >>> segs = np.array([[0.0, 0, 100, 0], [50.0, 8, 50, 60]])
    >>> end_on_segments(segs, reach_px=10, min_angle_deg=30).round(1).tolist()
    [[50.0, 0.0]]
    """
    s = np.asarray(segs, dtype=np.float64).reshape(-1, 4)
    out: list[np.ndarray] = []
    if len(s) < 2:
        return np.zeros((0, 2))
    d = s[:, 2:] - s[:, :2]
    length = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)
    u = d / length[:, None]
    sin_min = math.sin(math.radians(min_angle_deg))
    for i in range(len(s)):
        for end, direction in ((s[i, 2:], u[i]), (s[i, :2], -u[i])):
            for j in range(len(s)):
                if j == i:
                    continue
                cross = direction[0] * u[j, 1] - direction[1] * u[j, 0]
                if abs(cross) < sin_min:
                    continue
                w = s[j, :2] - end
                t = (w[0] * u[j, 1] - w[1] * u[j, 0]) / cross      # along this segment
                r = (w[0] * direction[1] - w[1] * direction[0]) / cross  # along the other
                if -reach_px <= t <= reach_px and reach_px <= r <= length[j] - reach_px:
                    out.append(end + t * direction)
    return np.array(out).reshape(-1, 2)


def _near_segment_ends(points: np.ndarray, segs: np.ndarray, reach_px: float,
                       far: bool = False) -> np.ndarray:
    """The ``points`` within ``reach_px`` of an end of some segment (none without
    segments): a vertex of an outline is where its sides end.  ``segs`` may also be
    ``[n, 2]`` points.  ``far``: the points farther than that from every end instead."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    if not len(pts) or not len(segs):
        return pts if far else pts[:0]
    ends = np.asarray(segs, dtype=np.float64).reshape(-1, 2)
    d = np.hypot(pts[:, None, 0] - ends[None, :, 0], pts[:, None, 1] - ends[None, :, 1])
    near = d.min(axis=1) <= reach_px
    return pts[~near] if far else pts[near]


def textures_of(grey: np.ndarray, maps: EdgeMaps, band: np.ndarray, p: VisionParams,
                zoom: float) -> list:
    """Stage 7b: co-occurrence textures of the regions the band (or, with
    ``texture.chroma_gain``, the chroma-weighted Lab edges) delimits."""
    tp = p.texture
    if not tp.enabled:
        return []
    regions = band
    if tp.chroma_gain > 0 and maps.colour is not None:
        edges = canny_lab(maps.colour, low=p.canny.low, high=p.canny.high,
                          chroma_gain=tp.chroma_gain, lightness_gain=tp.lightness_gain,
                          aperture=p.canny.aperture)
        regions = dilate(edges, iterations=DILATE_ITERATIONS, ksize=3)
        if p.ellipses.close_px > 1:
            kernel = np.ones((p.ellipses.close_px, p.ellipses.close_px), np.uint8)
            regions = cv2.morphologyEx(regions, op=cv2.MORPH_CLOSE, kernel=kernel)
    return texture_regions(grey, regions, min_area=tp.min_area * zoom * zoom,
                           levels=tp.levels, distance=tp.distance, max_regions=50)


def to_evidence(image_name: str, view: View, segs: np.ndarray, sectors: list[Sector],
                corners: np.ndarray, textures: list) -> Layer0:
    """Stage 8: primitives mapped from view to full-image pixels, as layer-0 evidence."""
    zoom, x0, y0 = view.zoom, view.x0, view.y0

    def pt(x: float, y: float) -> tuple[float, float]:
        return (float(x) / zoom + x0, float(y) / zoom + y0)

    lines = [Line(pt(a, b), pt(c, d)) for a, b, c, d in segs]
    out_sectors = [
        Sector(pt(*s.center), (s.axes[0] / zoom, s.axes[1] / zoom), s.angle, s.start, s.end,
               s.full)
        for s in sectors
        if all(math.isfinite(v) for v in (*s.center, *s.axes))
    ]
    out_corners = [Corner(pt(x, y)) for x, y in corners]
    out_textures = [Texture(tuple(pt(x, y) for x, y in poly), feats) for poly, feats in textures]
    return Layer0.from_primitives(image_name, view.size, lines, out_sectors, out_corners,
                                  out_textures)


def _lines_on_edges(segs: np.ndarray, edges: np.ndarray, rest: np.ndarray, merge: dict,
                    straight: dict, zoom: float) -> np.ndarray:
    """``segs`` with the Hough segments of the thin edges inside ``rest`` merged in.

    ``rest`` is the band left once the lines and curves found so far are erased.  On the
    dilated band a short stroke's votes spread over a few degrees (segments crossing
    the band diagonally win), so it comes out at a wrong angle, fails the straightness
    check and stays unexplained; its two thin edges give its direction exactly, and
    merging joins them into its centre line, or onto a found line that stopped short.
    The new segments pass the same straightness check as the first ones, on the thin
    edge points.
    """
    threshold, min_length, max_gap = EDGE_HOUGH
    rest_edges = np.where(rest > 0, edges, 0).astype(np.uint8)
    thin = hough_segments(rest_edges, threshold=threshold, min_length=min_length * zoom,
                          max_gap=max_gap * zoom, rho=1.0, theta_deg=1.0)
    if len(thin) == 0:
        return segs
    ys, xs = nonzero_yx(rest_edges)
    thin = straight_segments(merge_segments(thin, **merge),
                             np.stack([xs, ys], axis=1).astype(np.float64), **straight)
    if len(thin) == 0:
        return segs
    return merge_segments(np.vstack([segs, _shorten(thin, DILATE_ITERATIONS)]), **merge)


def _split_steps(segs: np.ndarray, ridge: np.ndarray, edges: np.ndarray,
                 estimate: ImageEstimate, scale: float, min_length: float) -> np.ndarray:
    """``segs`` with the segments merged across two offset parallel strokes split at
    the step (:func:`~hmlv.vision.operators.lines.split_at_steps`).

    Merging the Hough segments joins two parallel strokes a few pixels apart into one
    segment tilted across both, which the straightness check and the cut to the drawing
    then drop or shorten: the sides of a train's body, front and cab are lost.  The
    least step is the larger of :data:`STEP_MIN_PX` and :data:`STEP_WOBBLE` times the
    strokes' measured wobble (:func:`~hmlv.vision.operators.lines.stroke_wobble`);
    pieces are at least twice :data:`STRIP_PX` long; lengths scale with the strokes.
    """
    if len(segs) == 0:
        return segs
    strip = STRIP_PX * scale
    wobble = stroke_wobble(segs, ridge, strip_px=strip, min_length=min_length)
    ys, xs = nonzero_yx(edges)
    return split_at_steps(segs, ridge, strip_px=strip,
                          min_step_px=max(STEP_MIN_PX * scale, STEP_WOBBLE * wobble),
                          min_piece_px=2.0 * strip,
                          edges=np.stack([xs, ys], axis=1).astype(np.float64),
                          half_width_px=0.5 * estimate.stroke_px)


def _shorten(segs: np.ndarray, amount: float) -> np.ndarray:
    """Move both ends of each segment inwards by ``amount`` (never past the middle).

    Dilation grows the band by one pixel per iteration at each end of a stroke.
    """
    if amount <= 0 or len(segs) == 0:
        return segs
    d = segs[:, 2:] - segs[:, :2]
    length = np.hypot(d[:, 0], d[:, 1])
    cut = np.minimum(amount, 0.25 * length)
    u = d / np.maximum(length, 1e-12)[:, None]
    out = segs.copy()
    out[:, :2] += u * cut[:, None]
    out[:, 2:] -= u * cut[:, None]
    return out
