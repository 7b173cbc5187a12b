"""Refinement of circle candidates against the edge map: best-supported circle nearby.

A Hough circle of a shaded sphere often settles on the shading ring or on the shadow:
its centre is a few pixels off and its radius too small or too large.  Around each
candidate ``(cx, cy, r)`` this searches centres within ``search_rel * r`` (1 px grid)
and radii within ``[1 - search_rel, 1 + search_rel] * r`` (centres on a 2 px grid,
then every pixel around the best) for the circle that the thin
edge pixels support over the widest range of directions (``bin_deg`` bins with an edge
pixel within ``tol_px`` of the circle), then fits an ellipse to those supporting
pixels.  A candidate whose best circle is supported over less than ``min_cover`` of
the turn is dropped.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from hmlv.vision.operators.ellipses import fit_ellipse
from hmlv.vision.operators.filters import nonzero_yx

__all__ = ["refine_circle", "refine_circles", "supported_circles"]


def refine_circle(
    edge_points: np.ndarray,
    circle: tuple[float, float, float],
    *,
    search_rel: float = 0.25,
    tol_px: float = 1.5,
    bin_deg: float = 5.0,
) -> tuple[tuple[float, float], tuple[float, float], float, float] | None:
    """Best-supported ellipse near one circle candidate.

    Parameters
    ----------
    edge_points : ndarray
        ``float[n, 2]`` edge pixel coordinates ``x, y``.
    circle : (float, float, float)
        Candidate ``cx, cy, r``.
    search_rel : float
        Search range for the centre (``search_rel * r`` in x and y) and the radius.
    tol_px : float
        Largest distance of a supporting edge pixel from the circle.
    bin_deg : float
        Width of the direction bins.

    Returns
    -------
    tuple or None
        ``(centre, (a, b), angle, cover)``: the fitted ellipse (semi-axes ``a >= b``,
        ``angle`` in degrees, ``cv2.ellipse`` convention) and the fraction of direction
        bins the best circle is supported in; None when no edge pixel is near.
    """
    cx, cy, r = (float(v) for v in circle)
    if r <= 0:
        return None
    reach = search_rel * r
    pts = np.asarray(edge_points, dtype=np.float64).reshape(-1, 2)
    d0 = np.hypot(pts[:, 0] - cx, pts[:, 1] - cy)
    pts = pts[(d0 >= (1 - 2 * search_rel) * r) & (d0 <= (1 + 2 * search_rel) * r + reach)]
    if len(pts) < 5:
        return None
    n_bins = max(8, round(360.0 / bin_deg))
    offsets = np.arange(-math.floor(reach), math.floor(reach) + 1, dtype=np.float64)
    r_lo, r_hi = (1 - search_rel) * r, (1 + search_rel) * r
    r_step = tol_px
    n_r = max(1, math.ceil((r_hi - r_lo) / r_step) + 1)
    # coarse grid of centres (2 px), then every pixel around the best one
    coarse = offsets[::2]
    best = _best_circle(pts, cx, cy, coarse, r_lo, r_step, n_r, n_bins)
    fine = np.arange(-2.0, 3.0)
    best = _best_circle(pts, best[1], best[2], fine, r_lo, r_step, n_r, n_bins)
    hits, x, y, rad = best
    if hits <= 0:
        return None
    dist = np.hypot(pts[:, 0] - x, pts[:, 1] - y)
    support = pts[np.abs(dist - rad) <= tol_px]
    cover = hits / n_bins
    if len(support) >= 6:
        (ex, ey), (w, h), ang = fit_ellipse(cv2.fitEllipse, support.astype(np.float32))
        a, b = w / 2.0, h / 2.0
        if a < b:
            a, b, ang = b, a, ang + 90.0
        if np.isfinite([ex, ey, a, b]).all() and math.hypot(ex - x, ey - y) <= tol_px + 0.2 * rad:
            return (float(ex), float(ey)), (float(a), float(b)), float(ang % 180.0), cover
    return (x, y), (rad, rad), 0.0, cover


def _best_circle(pts, cx, cy, offsets, r_lo, r_step, n_r, n_bins):
    """(bins, x, y, r) of the best-supported circle with centre on a grid around ``cx, cy``.

    Every (centre, point) pair is binned by radius and direction; a circle's support is
    the number of direction bins holding at least one of its points.  The offsets and
    the bins are in float32 (half the work of float64; pixel offsets from the centre
    are exact in it), the direction bin from ``arctan2`` directly; bins and cells are
    int32 (they are small).
    """
    m = len(offsets)
    n_c = m * m
    # centre k = (i, j) lies at (cx + offsets[j], cy + offsets[i]): x offsets only
    # depend on j, y offsets on i, so the differences are m x n, broadcast to m x m x n
    dx = (pts[None, :, 0] - (cx + offsets)[:, None]).astype(np.float32)
    dy = (pts[None, :, 1] - (cy + offsets)[:, None]).astype(np.float32)
    vx = np.broadcast_to(dx[None, :, :], (m, m, len(pts)))
    vy = np.broadcast_to(dy[:, None, :], (m, m, len(pts)))
    rf = np.hypot(vx, vy)
    rf -= np.float32(r_lo)
    rf *= np.float32(1.0 / r_step)
    np.rint(rf, out=rf)
    rb = rf.astype(np.int32)
    turns = np.arctan2(vy, vx)
    turns *= np.float32(n_bins / (2.0 * np.pi))
    turns += np.float32(n_bins)
    ab = turns.astype(np.int32)
    ab %= n_bins
    ok = (rb >= 0) & (rb < n_r)
    cell = rb
    cell += (np.arange(n_c, dtype=np.int32) * n_r).reshape(m, m, 1)
    cell *= n_bins
    cell += ab
    occupied = np.zeros(n_c * n_r * n_bins, dtype=bool)
    occupied[cell[ok]] = True
    counts = occupied.reshape(n_c, n_r, n_bins).sum(axis=2)  # K x n_r
    k, j = divmod(int(np.argmax(counts)), n_r)
    row, col = divmod(k, m)
    return int(counts[k, j]), float(cx + offsets[col]), float(cy + offsets[row]), r_lo + j * r_step


def refine_circles(
    edges: np.ndarray,
    circles: np.ndarray,
    *,
    search_rel: float = 0.25,
    tol_px: float = 1.5,
    bin_deg: float = 5.0,
    min_cover: float = 0.6,
) -> list[tuple[tuple[float, float], tuple[float, float], float, float]]:
    """:func:`refine_circle` for each candidate; keep those supported over ``min_cover``.

    Parameters
    ----------
    edges : ndarray
        ``uint8[h, w]`` thin edge map (non-zero = edge).
    circles : ndarray
        ``float[n, 3]`` candidates ``cx, cy, r``.
    search_rel, tol_px, bin_deg
        As for :func:`refine_circle`.
    min_cover : float
        Smallest fraction of direction bins with support.

    Returns
    -------
    list of tuple
        ``(centre, (a, b), angle, cover)`` per kept candidate.
    """
    ys, xs = nonzero_yx(edges)
    pts = np.column_stack([xs, ys]).astype(np.float64)
    out = []
    for circle in np.asarray(circles, dtype=np.float64).reshape(-1, 3):
        fit = refine_circle(
            pts, tuple(circle), search_rel=search_rel, tol_px=tol_px, bin_deg=bin_deg
        )
        if fit is not None and fit[3] >= min_cover:
            out.append(fit)
    return out


def supported_circles(
    edges: np.ndarray,
    circles: np.ndarray,
    *,
    tol_px: float = 1.5,
    bin_deg: float = 5.0,
    min_cover: float = 0.6,
) -> np.ndarray:
    """The candidates ``cx, cy, r`` whose own circle the edges support over at least
    ``min_cover`` of the turn (``bin_deg`` direction bins with an edge pixel within
    ``tol_px`` of it): the cheap check for drawn circles, whose Hough centre and radius
    are already right.

    Returns
    -------
    ndarray
        ``float[m, 3]``, the supported candidates.
    """
    circles = np.asarray(circles, dtype=np.float64).reshape(-1, 3)
    if not len(circles):
        return circles
    ys, xs = nonzero_yx(edges)
    pts = np.column_stack([xs, ys]).astype(np.float64)
    n_bins = max(8, round(360.0 / bin_deg))
    keep = np.zeros(len(circles), dtype=bool)
    for i, (cx, cy, r) in enumerate(circles):
        box = (np.abs(pts[:, 0] - cx) <= r + tol_px) & (np.abs(pts[:, 1] - cy) <= r + tol_px)
        v = pts[box] - (cx, cy)
        near = np.abs(np.hypot(v[:, 0], v[:, 1]) - r) <= tol_px
        bins = ((np.degrees(np.arctan2(v[near, 1], v[near, 0])) % 360.0)
                * (n_bins / 360.0)).astype(np.int64) % n_bins
        keep[i] = len(np.unique(bins)) >= min_cover * n_bins
    return circles[keep]
