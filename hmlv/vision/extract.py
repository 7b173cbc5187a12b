"""The layer-0 pipeline: image -> lines, sectors, corners, textures (thesis §3.3.1).

grey image (region of interest, zoom) -> Gaussian smoothing -> Canny -> dilation ->
probabilistic Hough segments, merged -> (segments erased) contours fitted with
ellipses [+ Hough circles] -> sectors; eigenvalue corners scored by contours;
GLCM texture over large contours.  Coordinates are mapped back to full-image pixels.

Operators for rendered scenes, each used only when a preset enables it:
``colour_edges`` (colour-aware Canny instead of ``canny``), ``polygon_lines`` (polygon
sides of the thin edge chains instead of the Hough transform), ``hough_circles.refine``
(circles moved onto the best-supported outline), ``corners.colour`` and
``corners.edge_mask_px`` (corners pooled over colour channels, near edges only) and
``texture.chroma_gain`` (texture regions delimited by chroma-weighted edges).

Line repairs for line drawings (synthetic preset): ``hough_lines.edge_threshold`` (a
second Hough transform on the thin edges of strokes still unexplained),
``line_merge.corner_reach_px`` (ends that stop short of a line along a drawn gap are
moved onto it); chords of curves are only those of ellipses the sector fits accept.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from hmlv.errors import ConfigError
from hmlv.vision.evidence import Layer0
from hmlv.vision.geometry import Corner, Line, Sector, Texture
from hmlv.vision.io import as_grey
from hmlv.vision.operators.circle_refine import refine_circles
from hmlv.vision.operators.circles import hough_circles
from hmlv.vision.operators.colour_corners import colour_corners
from hmlv.vision.operators.colour_edges import canny_lab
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
    erase_sectors,
    erase_segments,
    fit_sectors,
    lines_on_sectors,
    merge_sectors,
    ridge_map,
    snap_to_sectors,
)
from hmlv.vision.operators.filters import dilate, gaussian_smooth
from hmlv.vision.operators.lines import (
    close_corners,
    hough_segments,
    longest_on_band,
    merge_segments,
    split_at_junctions,
    straight_segments,
)
from hmlv.vision.operators.polylines import drop_contained, joined_segments, polygon_segments
from hmlv.vision.operators.texture import texture_regions
from hmlv.vision.presets import Preset

__all__ = ["extract_layer0", "check_roi", "parse_roi"]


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


def extract_layer0(
    image: np.ndarray,
    preset: Preset,
    *,
    roi: tuple[int, int, int, int] | None = None,
    image_name: str = "<array>",
) -> Layer0:
    """Run the layer-0 operators of a preset on an image.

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
    p = preset.params
    height, width = image.shape[:2]
    x0, y0 = 0, 0
    if roi is not None:
        x0, y0, w, h = check_roi(roi, width, height)
        image = image[y0 : y0 + h, x0 : x0 + w]
    zoom = p.zoom
    if zoom != 1.0:
        image = cv2.resize(image, dsize=None, fx=zoom, fy=zoom, interpolation=cv2.INTER_LINEAR)
    grey = as_grey(image)
    if p.smoothing.impulse_threshold > 0:
        grey = despeckle(grey, threshold=p.smoothing.impulse_threshold)

    smooth = gaussian_smooth(grey, ksize=p.smoothing.ksize, sigma=p.smoothing.sigma)
    cn = p.canny
    if p.colour_edges.enabled and image.ndim == 3:
        edges = _colour_edges(image, p)
    elif cn.colour and image.ndim == 3:
        colour = gaussian_smooth(image, ksize=p.smoothing.ksize, sigma=p.smoothing.sigma)
        edges = canny_colour(
            colour, low=cn.low, high=cn.high, aperture=cn.aperture, l2_gradient=cn.l2_gradient
        )
    else:
        edges = canny(
            smooth, low=cn.low, high=cn.high, aperture=cn.aperture, l2_gradient=cn.l2_gradient
        )
    band = dilate(edges, iterations=p.dilation.iterations, ksize=p.dilation.ksize)

    closed = band
    if p.ellipses.close_px > 1:
        kernel = np.ones((p.ellipses.close_px, p.ellipses.close_px), np.uint8)
        closed = cv2.morphologyEx(band, op=cv2.MORPH_CLOSE, kernel=kernel)
    ep = p.ellipses
    erase = max(1, round(ep.erase_px * zoom))

    ridge_img = ridge_map(closed)  # one distance transform serves all later steps
    drawn = closed  # the whole drawing, before anything is erased: support of the curves

    def sectors_of(mask: np.ndarray, split: bool = False) -> list[Sector]:
        return fit_sectors(
            mask,
            ridge=ridge_img,
            split=split,
            min_points=ep.min_points,
            max_residual_px=ep.max_residual_px * zoom,
            max_residual_rel=ep.max_residual_rel,
            min_axis_px=ep.min_axis_px * zoom,
            max_axis_px=ep.max_axis_px * zoom,
            min_extent_deg=ep.min_extent_deg,
            full_min_deg=ep.full_min_deg,
            bin_deg=ep.bin_deg,
            support_px=ep.support_px * zoom,
            support_mask=drawn,
        )

    # 1. curves standing alone (a whole connected part fits an ellipse) are taken first
    # and removed, so that the Hough transform cannot cut them into chords
    sectors: list[Sector] = sectors_of(closed) if ep.enabled else []
    if sectors:
        band = erase_sectors(band, sectors, thickness=erase)
        closed = erase_sectors(closed, sectors, thickness=erase)

    # 2. straight segments
    ridge = centreline_points(closed, ridge_img)
    hl = p.hough_lines
    pl = p.polygon_lines
    if pl.enabled:
        # thin edge chains where the (sector-erased) band still is
        raw = polygon_segments(
            np.where(band > 0, edges, 0).astype(np.uint8),
            epsilon_px=pl.epsilon_px * zoom,
            min_length=pl.min_length * zoom,
            max_rms_px=pl.max_rms_px * zoom,
            max_sagitta_px=pl.max_sagitta_px * zoom,
        )
    else:
        raw = hough_segments(
            band,
            threshold=hl.threshold,
            min_length=hl.min_length * zoom,
            max_gap=hl.max_gap * zoom,
            rho=hl.rho,
            theta_deg=hl.theta_deg,
        )
    lm = p.line_merge
    segs = merge_segments(
        raw, angle_deg=lm.angle_deg, distance_px=lm.distance_px * zoom, gap_px=lm.gap_px * zoom
    )
    if pl.enabled:
        segs = drop_contained(segs, distance_px=lm.distance_px * zoom)
        if pl.join_angle_deg > 0:
            segs = joined_segments(segs, angle_deg=pl.join_angle_deg,
                                   distance_px=pl.join_distance_px * zoom,
                                   gap_px=pl.join_gap_px * zoom)
    else:
        # (polygon sides are already fitted to the thin chains and end at the corners)
        segs = straight_segments(
            segs,
            ridge,
            strip_px=lm.strip_px * zoom,
            max_sagitta_px=lm.max_sagitta_px * zoom,
            min_support=lm.min_support,
            extend_px=lm.extend_px * zoom,
        )
        segs = merge_segments(
            segs, angle_deg=lm.angle_deg, distance_px=lm.distance_px * zoom, gap_px=lm.gap_px * zoom
        )
        # dilation grows the band by this much at each end of a stroke
        grow = p.dilation.iterations * (p.dilation.ksize // 2)
        segs = _shorten(segs, grow)
        if lm.min_band_share > 0 and len(segs):
            # merging can chain Hough pieces that cross nearby strokes at a small angle
            # into one straight segment that leaves the drawing between them
            r = max(0, round(lm.band_grow_px * zoom))
            near = cv2.dilate(drawn, np.ones((2 * r + 1, 2 * r + 1), np.uint8)) if r else drawn
            segs, share = longest_on_band(segs, near)
            segs = segs[share >= lm.min_band_share]

    # 3. curves joined to lines: what is left once the lines are erased
    if ep.enabled:
        curves = erase_segments(closed, segs, thickness=erase, extend=ep.erase_extend_px * zoom)
        if len(segs):
            # segments that continue curve pieces smoothly are chords of a curve
            pieces = centreline_groups(curves, min_points=5, ridge=ridge_img)
            chords = chord_segments(
                segs,
                pieces,
                ridge,
                reach_px=erase / 2 + 3 * zoom,
                strip_px=lm.strip_px * zoom,
                max_residual_px=ep.max_residual_px * zoom,
                min_axis_px=ep.min_axis_px * zoom,
                max_axis_px=ep.max_axis_px * zoom,
            )
            if chords.any():
                segs = segs[~chords]
                curves = erase_segments(
                    closed, segs, thickness=erase, extend=ep.erase_extend_px * zoom
                )
        found = sectors_of(curves, split=True)
        sectors += found
        if hl.edge_threshold > 0 and not pl.enabled:
            # 4. strokes neither a line nor a curve explains: lines on their thin edges
            rest = erase_sectors(curves, found, thickness=erase) if found else curves
            segs = _lines_on_edges(segs, edges, rest, p, zoom)
        segs = segs[~lines_on_sectors(segs, sectors, tol_px=2.0 * zoom)]
        if ep.snap_px > 0 and sectors:
            segs = snap_to_sectors(
                segs, sectors, reach_px=ep.snap_px * zoom, tol_px=(2.0 * ep.support_px + 1.0) * zoom
            )
    if lm.corner_reach_px > 0 and not pl.enabled:
        segs = close_corners(
            segs,
            drawn,
            reach_px=lm.corner_reach_px * zoom,
            tol_px=preset.tolerances.meet_px * zoom,
            min_angle_deg=90.0 - preset.tolerances.perpendicular_deg,
        )
    if lm.junction_split:
        # collinear edges of shapes side by side, drawn as one stroke: add the pieces
        segs = split_at_junctions(
            segs,
            tol_px=preset.tolerances.meet_px * zoom,
            tol_rel=preset.tolerances.meet_rel,
            min_piece_px=2.0 * lm.strip_px * zoom,
            min_angle_deg=90.0 - preset.tolerances.perpendicular_deg,
        )
    hc = p.hough_circles
    if hc.enabled:
        planes = [smooth]
        if hc.colour and image.ndim == 3:
            colour = gaussian_smooth(image, ksize=p.smoothing.ksize, sigma=p.smoothing.sigma)
            planes = [np.ascontiguousarray(colour[:, :, k]) for k in range(colour.shape[2])]
        circles = np.vstack(
            [
                hough_circles(
                    plane,
                    dp=hc.dp,
                    min_dist=hc.min_dist * zoom,
                    param1=hc.param1,
                    param2=hc.param2,
                    min_radius=round(hc.min_radius * zoom),
                    max_radius=round(hc.max_radius * zoom),
                )
                for plane in planes
            ]
        )
        if hc.refine:
            for centre, axes, angle, _ in refine_circles(
                edges, circles, search_rel=hc.refine_search_rel, min_cover=hc.refine_min_cover
            ):
                sectors.append(Sector(centre, axes, angle, 0.0, 360.0, True))
        else:
            for cx, cy, r in circles:
                sectors.append(Sector((cx, cy), (r, r), 0.0, 0.0, 360.0, True))
    sectors = merge_sectors(sectors, center_px=preset.tolerances.same_center_px * zoom)

    corners = np.zeros((0, 2))
    cp = p.corners
    if cp.enabled:
        near_edges = None
        if cp.edge_mask_px > 0:
            near_edges = dilate(edges, iterations=cp.edge_mask_px, ksize=3)
        corner_image = smooth
        if cp.colour and image.ndim == 3:
            corner_image = gaussian_smooth(image, ksize=p.smoothing.ksize, sigma=p.smoothing.sigma)
        find = colour_corners if cp.colour else eigen_corners
        found = find(
            corner_image,
            max_corners=cp.max_corners,
            quality=cp.quality,
            min_distance=cp.min_distance * zoom,
            block_size=cp.block_size,
            use_harris=cp.use_harris,
            mask=near_edges,
        )
        contours, _ = cv2.findContours(band, mode=cv2.RETR_EXTERNAL, method=cv2.CHAIN_APPROX_SIMPLE)
        scores = score_contours(
            found,
            list(contours),
            radius_factor=cp.radius_factor,
            min_contour_area=cp.min_contour_area * zoom * zoom,
        )
        corners = select_corners(found, scores, max_score=cp.max_score * zoom * zoom)
        if cp.junction_px > 0:
            corners = add_junctions(corners, line_junctions(segs, reach_px=cp.junction_px * zoom),
                                    cp.min_distance * zoom)

    textures = []
    tp = p.texture
    if tp.enabled:
        regions = band
        if tp.chroma_gain > 0 and image.ndim == 3:
            regions = _chroma_band(image, p)
        textures = texture_regions(
            grey,
            regions,
            min_area=tp.min_area * zoom * zoom,
            levels=tp.levels,
            distance=tp.distance,
            max_regions=tp.max_regions,
        )

    def pt(x: float, y: float) -> tuple[float, float]:
        return (float(x) / zoom + x0, float(y) / zoom + y0)

    lines = [Line(pt(a, b), pt(c, d)) for a, b, c, d in segs]
    out_sectors = [
        Sector(
            pt(*s.center),
            (s.axes[0] / zoom, s.axes[1] / zoom),
            s.angle,
            s.start,
            s.end,
            s.full,
        )
        for s in sectors
        if all(math.isfinite(v) for v in (*s.center, *s.axes))
    ]
    out_corners = [Corner(pt(x, y)) for x, y in corners]
    out_textures = [Texture(tuple(pt(x, y) for x, y in poly), feats) for poly, feats in textures]
    return Layer0.from_primitives(
        image_name, (width, height), lines, out_sectors, out_corners, out_textures
    )


def _lines_on_edges(segs: np.ndarray, edges: np.ndarray, rest: np.ndarray, p,
                    zoom: float) -> np.ndarray:
    """``segs`` with the Hough segments of the thin edges inside ``rest`` merged in.

    ``rest`` is the band left once the lines and curves found so far are erased.  On the
    dilated band a short stroke's votes spread over a few degrees (segments crossing
    the band diagonally win), so it comes out at a wrong angle, fails the straightness
    check and stays unexplained; its two thin edges give its direction exactly, and
    merging joins them into its centre line, or onto a found line that stopped short.
    The new segments pass the same straightness check as the first ones, on the thin
    edge points (the closed band's centre line runs between strokes a few pixels
    apart, such as a train's cab side beside its body side).
    """
    hl, lm = p.hough_lines, p.line_merge
    rest_edges = np.where(rest > 0, edges, 0).astype(np.uint8)
    thin = hough_segments(
        rest_edges,
        threshold=hl.edge_threshold,
        min_length=hl.edge_min_length * zoom,
        max_gap=hl.edge_max_gap * zoom,
        rho=hl.rho,
        theta_deg=hl.theta_deg,
    )
    if len(thin) == 0:
        return segs
    merge = {"angle_deg": lm.angle_deg, "distance_px": lm.distance_px * zoom,
             "gap_px": lm.gap_px * zoom}
    ys, xs = np.nonzero(rest_edges)
    thin = straight_segments(
        merge_segments(thin, **merge),
        np.stack([xs, ys], axis=1).astype(np.float64),
        strip_px=lm.strip_px * zoom,
        max_sagitta_px=lm.max_sagitta_px * zoom,
        min_support=lm.min_support,
        extend_px=lm.extend_px * zoom,
    )
    if len(thin) == 0:
        return segs
    grow = p.dilation.iterations * (p.dilation.ksize // 2)
    return merge_segments(np.vstack([segs, _shorten(thin, grow)]), **merge)


def _colour_edges(image: np.ndarray, p) -> np.ndarray:
    """The ``colour_edges`` operator: Canny per RGB channel, or on chroma-scaled Lab."""
    ce, cn = p.colour_edges, p.canny
    colour = gaussian_smooth(image, ksize=p.smoothing.ksize, sigma=p.smoothing.sigma)
    if ce.chroma_gain > 0:
        return canny_lab(
            colour,
            low=ce.low,
            high=ce.high,
            chroma_gain=ce.chroma_gain,
            aperture=cn.aperture,
            l2_gradient=cn.l2_gradient,
        )
    return canny_colour(
        colour, low=ce.low, high=ce.high, aperture=cn.aperture, l2_gradient=cn.l2_gradient
    )


def _chroma_band(image: np.ndarray, p) -> np.ndarray:
    """Dilated and closed Canny edges of the chroma-weighted Lab image (texture regions)."""
    colour = gaussian_smooth(image, ksize=p.smoothing.ksize, sigma=p.smoothing.sigma)
    ce = p.colour_edges
    low, high = (ce.low, ce.high) if ce.enabled else (p.canny.low, p.canny.high)
    edges = canny_lab(
        colour,
        low=low,
        high=high,
        chroma_gain=p.texture.chroma_gain,
        lightness_gain=p.texture.lightness_gain,
        aperture=p.canny.aperture,
        l2_gradient=p.canny.l2_gradient,
    )
    band = dilate(edges, iterations=p.dilation.iterations, ksize=p.dilation.ksize)
    if p.ellipses.close_px > 1:
        kernel = np.ones((p.ellipses.close_px, p.ellipses.close_px), np.uint8)
        band = cv2.morphologyEx(band, op=cv2.MORPH_CLOSE, kernel=kernel)
    return band


def _shorten(segs: np.ndarray, amount: float) -> np.ndarray:
    """Move both ends of each segment inwards by ``amount`` (never past the middle)."""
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
