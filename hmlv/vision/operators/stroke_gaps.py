"""Gaps in drawn strokes: stroke ends found on the band, and the gaps between them bridged.

A hand breaks its strokes: dashes, a lifted pen, a side that stops short of the corner.
:func:`stroke_ends` finds where a stroke of the closed edge band ends: a centre-line
pixel around which a circle a little wider than the band crosses the band once, over
no more than a stroke's width (inside a stroke the circle crosses it twice, at a corner
or junction more often); short pieces shorter than that circle (dashes) give their two
ends along their principal axis.  :func:`bridge_gaps` pairs ends that face each other
(a broken stroke) or whose rays meet ahead of both (a corner drawn with a gap), shortest
first, and draws the bridges into the maps.  How far a bridge may reach is measured on
the image, not fixed: :func:`gap_reach` takes the typical length of the gaps between
facing ends.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from hmlv.vision.operators.filters import nonzero_yx

__all__ = ["stroke_ends", "gap_links", "gap_reach", "bridge_gaps"]

#: samples on the circle of :func:`stroke_ends`
_CIRCLE_SAMPLES = 32


def stroke_ends(closed: np.ndarray, ridge: np.ndarray, *, width_px: float
                ) -> tuple[np.ndarray, np.ndarray]:
    """Where the strokes of a closed band end, and which way they point.

    Parameters
    ----------
    closed : ndarray
        ``uint8[h, w]`` band (non-zero = drawn), one region per stroke.
    ridge : ndarray
        ``bool[h, w]`` centre-line pixels of ``closed``.
    width_px : float
        The band's width (pixels).

    Returns
    -------
    points : ndarray
        ``float64[k, 2]`` end points ``x, y`` (the tip of each end).
    directions : ndarray
        ``float64[k, 2]`` unit vectors pointing out of the stroke at each end.

    Examples
    --------
    >>> band = np.zeros((40, 80), np.uint8)
    >>> band[18:23, 10:70] = 255
    >>> from hmlv.vision.operators.ellipses import ridge_map
    >>> pts, dirs = stroke_ends(band, ridge_map(band), width_px=5)
    >>> sorted(round(float(x)) for x in pts[:, 0]), sorted(round(float(d)) for d in dirs[:, 0])
    ([12, 67], [-1, 1])
    """
    radius = max(3.0, 0.5 * width_px + 2.5)
    h, w = closed.shape[:2]
    ys, xs = nonzero_yx(ridge & (closed > 0))
    ends_p: list[np.ndarray] = []
    ends_u: list[np.ndarray] = []
    if len(xs):
        angles = np.arange(_CIRCLE_SAMPLES) * (2 * math.pi / _CIRCLE_SAMPLES)
        cx, cy = np.cos(angles), np.sin(angles)
        sx = np.rint(xs[:, None] + radius * cx[None, :]).astype(np.int64)
        sy = np.rint(ys[:, None] + radius * cy[None, :]).astype(np.int64)
        inside = (sx >= 0) & (sx < w) & (sy >= 0) & (sy < h)
        on = np.zeros(sx.shape, dtype=bool)
        on[inside] = closed[sy[inside], sx[inside]] > 0
        starts = on & ~np.roll(on, 1, axis=1)
        arcs = starts.sum(axis=1)
        # the widest crossing a stroke's tip allows: its width seen from the circle
        span = 2.0 * math.asin(min(1.0, 0.5 * (width_px + 2.0) / radius))
        most = span / (2 * math.pi / _CIRCLE_SAMPLES) + 2
        count = on.sum(axis=1)
        tip = (arcs == 1) & (count <= most)
        if tip.any():
            mean = np.stack([(on[tip] * cx).sum(axis=1), (on[tip] * cy).sum(axis=1)], axis=1)
            out = -mean / np.maximum(np.hypot(mean[:, 0], mean[:, 1]), 1e-12)[:, None]
            ends_p, ends_u = _tips(xs[tip], ys[tip], out, (h, w))
    short_p, short_u = _short_pieces(closed, 3.0 * radius, ends_p)
    points = np.array(ends_p + short_p, dtype=np.float64).reshape(-1, 2)
    dirs = np.array(ends_u + short_u, dtype=np.float64).reshape(-1, 2)
    return points, dirs


def _tips(xs: np.ndarray, ys: np.ndarray, out: np.ndarray, shape: tuple[int, int]):
    """One end per cluster of candidate pixels: the one farthest out along the
    cluster's mean direction."""
    mask = np.zeros(shape, np.uint8)
    mask[ys, xs] = 1
    mask = cv2.dilate(mask, np.ones((3, 3), np.uint8), iterations=2)
    _, labels = cv2.connectedComponents(mask, connectivity=8)
    lab = labels[ys, xs]
    points, dirs = [], []
    for g in np.unique(lab):
        sel = lab == g
        u = out[sel].sum(axis=0)
        norm = float(np.hypot(*u))
        if norm < 1e-9:
            continue
        u = u / norm
        px = np.stack([xs[sel], ys[sel]], axis=1).astype(np.float64)
        k = int(np.argmax(px @ u))
        points.append(px[k])
        dirs.append(u)
    return points, dirs


def _short_pieces(closed: np.ndarray, longest: float, found: list):
    """Both ends of each elongated piece of the band no longer than ``longest`` with no
    end among ``found`` (a dash too short for the circle of :func:`stroke_ends`)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStats(closed, connectivity=8)
    has_end = np.zeros(n, dtype=bool)
    for x, y in found:
        has_end[labels[int(y), int(x)]] = True
    points, dirs = [], []
    for k in range(1, n):
        x, y, bw, bh, area = stats[k]
        if max(bw, bh) > longest or area < 4 or has_end[k]:
            continue
        ys, xs = np.nonzero(labels[y : y + bh, x : x + bw] == k)
        pts = np.stack([xs + x, ys + y], axis=1).astype(np.float64)
        centre = pts.mean(axis=0)
        _, sv, vt = np.linalg.svd(pts - centre, full_matrices=False)
        if len(sv) < 2 or sv[0] < 2.0 * sv[1]:
            continue  # a blob, not a dash
        u = vt[0]
        t = (pts - centre) @ u
        points += [centre + t.max() * u, centre + t.min() * u]
        dirs += [u, -u]
    return points, dirs


def gap_links(points: np.ndarray, dirs: np.ndarray, *, reach_px: float,
              max_angle_deg: float = 30.0, min_corner_deg: float = 30.0
              ) -> list[tuple[float, int, int, np.ndarray]]:
    """Candidate bridges between stroke ends, cheapest first.

    Two ends are bridged straight when each points at the other within
    ``max_angle_deg`` (a broken stroke; the cost is their distance), or through the
    crossing of their rays when those meet ahead of both and at least
    ``min_corner_deg`` apart (a corner drawn with a gap; the cost is the length of
    both legs).  Only bridges costing at most ``reach_px`` are returned.

    Returns
    -------
    list of (cost, i, j, path)
        ``path`` is ``float64[m, 2]``: the end of ``i``, the corner if any, the end of ``j``.
    """
    p = np.asarray(points, dtype=np.float64).reshape(-1, 2)
    u = np.asarray(dirs, dtype=np.float64).reshape(-1, 2)
    cos_max = math.cos(math.radians(max_angle_deg))
    sin_min = math.sin(math.radians(min_corner_deg))
    out = []
    for i in range(len(p) - 1):
        v = p[i + 1 :] - p[i]
        d = np.hypot(v[:, 0], v[:, 1])
        for k in np.flatnonzero((d <= reach_px) & (d > 0)):
            j = i + 1 + int(k)
            e = v[k] / d[k]
            if u[i] @ e >= cos_max and -(u[j] @ e) >= cos_max:
                out.append((float(d[k]), i, j, np.stack([p[i], p[j]])))
                continue
            cross = u[i, 0] * u[j, 1] - u[i, 1] * u[j, 0]
            if abs(cross) < sin_min:
                continue
            s = (v[k, 0] * u[j, 1] - v[k, 1] * u[j, 0]) / cross
            t = (v[k, 0] * u[i, 1] - v[k, 1] * u[i, 0]) / cross
            if s > 0 and t > 0 and s + t <= reach_px:
                out.append((float(s + t), i, j, np.stack([p[i], p[i] + s * u[i], p[j]])))
    out.sort(key=lambda x: x[0])
    return out


def gap_reach(links: list, *, least_px: float, most_px: float, factor: float = 2.0) -> float:
    """How far bridges may reach on this image: ``factor`` times the median cost of
    the links each of whose ends has no cheaper link (the typical gap), between
    ``least_px`` and ``most_px``; ``least_px`` without such links."""
    best: dict[int, float] = {}
    for cost, i, j, _ in links:
        best.setdefault(i, cost)
        best.setdefault(j, cost)
    mutual = [cost for cost, i, j, _ in links if best[i] == cost and best[j] == cost]
    if not mutual:
        return least_px
    return float(min(most_px, max(least_px, factor * float(np.median(mutual)))))


def bridge_gaps(maps: list[np.ndarray], closed: np.ndarray, ridge: np.ndarray, *,
                width_px: float, least_px: float, most_px: float,
                thickness: int, factor: float = 2.0) -> tuple[list[np.ndarray], int]:
    """Draw bridges over the gaps of broken strokes into copies of ``maps``.

    Ends (:func:`stroke_ends` on ``closed``) are linked by :func:`gap_links` within
    ``most_px``; the reach actually allowed is :func:`gap_reach` of those links (with
    ``factor``); links
    are taken cheapest first, each end at most once, and only where some of the way is
    off the band (a gap, not a stroke already drawn); an end left over is bridged to
    the band where a ray from it meets the band again within that reach
    (:func:`_ray_hit`).

    Returns
    -------
    maps : list of ndarray
        The maps with the bridges drawn (``thickness`` px, value 255); the inputs
        themselves when nothing was bridged.
    count : int
        Bridges drawn.
    """
    points, dirs = stroke_ends(closed, ridge, width_px=width_px)
    if len(points) < 2:
        return maps, 0
    links = gap_links(points, dirs, reach_px=most_px)
    reach = gap_reach(links, least_px=least_px, most_px=most_px, factor=factor)
    used = np.zeros(len(points), dtype=bool)
    paths = []
    h, w = closed.shape[:2]
    for cost, i, j, path in links:
        if cost > reach or used[i] or used[j]:
            continue
        if _drawn_share(closed, path, (h, w)) >= 1.0:
            continue
        used[i] = used[j] = True
        paths.append(np.rint(path).astype(np.int32))
    for i in np.flatnonzero(~used):
        hit = _ray_hit(closed, points[i], dirs[i], reach)
        if hit is not None:
            paths.append(np.rint(np.stack([points[i], hit])).astype(np.int32))
    if not paths:
        return maps, 0
    out = []
    for m in maps:
        m = m.copy()
        cv2.polylines(m, paths, isClosed=False, color=255, thickness=thickness)
        out.append(m)
    return out, len(paths)


#: :func:`_ray_hit`: the rays cast from an end, degrees off its direction (a wobbling
#: stroke's end direction is known to some degrees)
_RAY_DEG = (0.0, -8.0, 8.0, -16.0, 16.0)


def _ray_hit(closed: np.ndarray, point: np.ndarray, direction: np.ndarray,
             reach: float) -> np.ndarray | None:
    """Where rays from a stroke end, once off its own stroke, first meet the band again
    within ``reach`` pixels of the end (the nearest of the rays of :data:`_RAY_DEG`), or
    ``None``: a stroke stopping short of the stroke it was drawn to."""
    h, w = closed.shape[:2]
    steps = np.arange(1.0, reach + 1.0)
    best, best_d = None, math.inf
    for deg in _RAY_DEG:
        a = math.radians(deg)
        c, s = math.cos(a), math.sin(a)
        u = np.array([c * direction[0] - s * direction[1], s * direction[0] + c * direction[1]])
        pts = np.rint(point + steps[:, None] * u).astype(np.int64)
        inside = (pts[:, 0] >= 0) & (pts[:, 0] < w) & (pts[:, 1] >= 0) & (pts[:, 1] < h)
        on = np.zeros(len(pts), dtype=bool)
        on[inside] = closed[pts[inside, 1], pts[inside, 0]] > 0
        off = np.flatnonzero(~on)
        if not len(off):
            continue
        again = np.flatnonzero(on[off[0]:])
        if len(again) and steps[off[0] + again[0]] < best_d:
            best_d = float(steps[off[0] + again[0]])
            best = point + best_d * u
    return best


def _drawn_share(closed: np.ndarray, path: np.ndarray, shape: tuple[int, int]) -> float:
    """Share of the 1 px samples along a polyline that are set in ``closed``."""
    h, w = shape
    samples = []
    for a, b in zip(path[:-1], path[1:], strict=True):
        n = max(2, math.ceil(float(np.hypot(*(b - a)))) + 1)
        samples.append(a + np.linspace(0.0, 1.0, n)[:, None] * (b - a))
    pts = np.rint(np.vstack(samples)).astype(np.int64)
    inside = (pts[:, 0] >= 0) & (pts[:, 0] < w) & (pts[:, 1] >= 0) & (pts[:, 1] < h)
    drawn = np.zeros(len(pts), dtype=bool)
    drawn[inside] = closed[pts[inside, 1], pts[inside, 0]] > 0
    return float(drawn.mean())
