"""Probabilistic Hough line segments, and merging of collinear duplicates.

A drawn edge of some thickness gives several Hough segments (both sides of the
stroke, pieces split by noise); :func:`merge_segments` joins those that lie on one
line so that one drawn edge gives one segment.  Collinear edges of different shapes
drawn end to end are one stroke too; :func:`split_at_junctions` adds the pieces
between the points where other edges end on it.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

__all__ = [
    "hough_segments",
    "merge_segments",
    "split_at_junctions",
    "straight_segments",
    "stroke_wobble",
    "join_bent_pieces",
    "close_corners",
    "longest_on_band",
    "split_at_steps",
]


def hough_segments(
    edges: np.ndarray,
    *,
    threshold: int,
    min_length: float,
    max_gap: float,
    rho: float = 1.0,
    theta_deg: float = 1.0,
) -> np.ndarray:
    """Line segments of a binary edge map (``cv2.HoughLinesP``).

    Parameters
    ----------
    edges : ndarray
        ``uint8[h, w]`` edge map (non-zero = edge).
    threshold : int
        Accumulator threshold (votes).
    min_length : float
        Shortest segment returned.
    max_gap : float
        Largest gap between collinear points linked into one segment.
    rho, theta_deg : float
        Accumulator resolution in pixels and degrees.

    Returns
    -------
    ndarray
        ``float64[n, 4]`` rows ``x1, y1, x2, y2``.
    """
    found = cv2.HoughLinesP(
        edges,
        rho=rho,
        theta=math.radians(theta_deg),
        threshold=int(threshold),
        minLineLength=min_length,
        maxLineGap=max_gap,
    )
    if found is None:
        return np.zeros((0, 4))
    return found.reshape(-1, 4).astype(np.float64)


def merge_segments(
    segments: np.ndarray,
    *,
    angle_deg: float = 4.0,
    distance_px: float = 5.0,
    gap_px: float = 12.0,
    gap_rel: float = 0.0,
) -> np.ndarray:
    """Merge segments lying on one line into a single segment.

    Segments are taken longest first; each joins the first existing group whose
    fitted line it matches: the angle between them is at most ``angle_deg``, both of
    its endpoints lie within ``distance_px`` of the group's line, and the gap between
    its projection and the group's extent along the line is at most ``gap_px``
    (overlap counts as no gap) plus ``gap_rel`` times the shorter of the segment and the
    group's extent (a gap in a long hand-drawn stroke is wider).  A group's line is
    refitted (length-weighted principal axis of its endpoints) after each join, and the
    merged segment spans the extreme projections of its members' endpoints.  Groups are
    re-merged until nothing changes.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    angle_deg, distance_px, gap_px, gap_rel : float
        The merge tolerances.

    Returns
    -------
    ndarray
        ``float64[m, 4]``, ``m <= n``, ordered longest first.
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    while True:
        merged = _merge_pass(segs, angle_deg, distance_px, gap_px, gap_rel)
        if len(merged) == len(segs):
            return merged
        segs = merged


def _merge_pass(segs: np.ndarray, angle_deg: float, distance_px: float, gap_px: float,
                gap_rel: float = 0.0):
    n = len(segs)
    if n == 0:
        return np.zeros((0, 4))
    lengths = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    order = np.argsort(-lengths, kind="stable")
    cos_tol = math.cos(math.radians(angle_deg))
    # per group (preallocated): weighted moments of the member endpoints, fitted line
    # (centre, direction) and the extent of the members along it
    # (the moments as Python floats: the same double arithmetic as numpy scalars,
    # without an array per update)
    moments: list[list[float]] = []  # sum w, sum wx, sum wy, sum wxx, sum wxy, sum wyy
    centre = np.zeros((n, 2))
    direction = np.zeros((n, 2))
    extent = np.zeros((n, 2))
    members: list[list[int]] = []
    coords = segs.tolist()
    for i in order.tolist():
        x1, y1, x2, y2 = coords[i]
        length = float(lengths[i])
        g = -1
        m = len(members)
        if m and length > 0:
            u = np.array([(x2 - x1) / length, (y2 - y1) / length])
            cx, cy = centre[:m, 0], centre[:m, 1]
            dx, dy = direction[:m, 0], direction[:m, 1]
            cosang = np.abs(direction[:m] @ u)
            px, py = x1 - cx, y1 - cy
            qx, qy = x2 - cx, y2 - cy
            dp = np.abs(px * -dy + py * dx)
            dq = np.abs(qx * -dy + qy * dx)
            tp = px * dx + py * dy
            tq = qx * dx + qy * dy
            lo, hi = extent[:m, 0], extent[:m, 1]
            gap = np.maximum(np.minimum(tp, tq) - hi, lo - np.maximum(tp, tq))
            reach = gap_px + gap_rel * np.minimum(length, hi - lo)
            ok = (cosang >= cos_tol) & (dp <= distance_px) & (dq <= distance_px) & (gap <= reach)
            hits = np.flatnonzero(ok)
            if len(hits):
                g = int(hits[0])
        if g < 0:
            g = len(members)
            members.append([])
            moments.append([0.0] * 6)
        members[g].append(i)
        w = length + 1e-9
        mom = moments[g]
        for x, y in ((x1, y1), (x2, y2)):
            mom[0] += w
            mom[1] += w * x
            mom[2] += w * y
            mom[3] += w * x * x
            mom[4] += w * x * y
            mom[5] += w * y * y
        _refit(g, mom, centre, direction, extent, segs, members[g], (x2 - x1, y2 - y1))
    out = np.empty((len(members), 4))
    for g in range(len(members)):
        c, d, (lo, hi) = centre[g], direction[g], extent[g]
        out[g, :2] = c + lo * d
        out[g, 2:] = c + hi * d
    lens = np.hypot(out[:, 2] - out[:, 0], out[:, 3] - out[:, 1])
    return out[np.argsort(-lens, kind="stable")]


def _refit(g, mom, centre, direction, extent, segs, idx, u0) -> None:
    """Length-weighted principal axis of a group's endpoints (moments ``mom``), and
    its extent."""
    sw, sx, sy, sxx, sxy, syy = mom
    cx, cy = sx / sw, sy / sw
    vxx, vxy, vyy = sxx / sw - cx * cx, sxy / sw - cx * cy, syy / sw - cy * cy
    if len(idx) == 1:
        norm = max(float(np.hypot(*u0)), 1e-12)
        d = (u0[0] / norm, u0[1] / norm)
    else:
        theta = 0.5 * math.atan2(2.0 * vxy, vxx - vyy)
        d = (math.cos(theta), math.sin(theta))
    centre[g] = (cx, cy)
    direction[g] = d
    pts = segs[idx].reshape(-1, 2)
    t = (pts[:, 0] - cx) * d[0] + (pts[:, 1] - cy) * d[1]
    extent[g] = (float(t.min()), float(t.max()))


#: straight_segments: largest offset of a stroke's own centre-line point from its line
_INLIER_PX = 1.5
#: straight_segments: share of a stroke's points near its first parabola fit for the
#: larger bow ``smooth_sagitta_rel`` to be allowed
_SMOOTH_SHARE = 0.9
#: straight_segments: a bent stroke whose parabola goes on this share of its length past
#: an end is an arc
_GOES_ON_REL = 0.25
#: ... when points near it (within 1.5 px plus this many px per px past the end) cover
#: this share of that stretch
_GOES_ON_SLOPE, _GOES_ON_COVER = 0.4, 0.6


def _straight_fit(t, off, length: float, min_support: float, max_sagitta: float,
                  max_bow: float | None = None):
    """The points ``(t / length - 0.5, offset)`` of a straight stroke, or ``None``: the
    points cover ``min_support`` of the length (3 px bins) and the parabola fitted to
    them (refitted once without points off it by more than 1.5 px) bows by at most
    ``max_sagitta``, or by at most ``max_bow`` when at least :data:`_SMOOTH_SHARE` of
    the points lie within 1.5 px of the first fit (one smooth stroke bowing a little,
    not two offset strokes that a parabola bridges).  Returns the points and, when
    only that larger bow lets them pass, the parabola's coefficients (else ``None``),
    and the bow."""
    covered = 3 * len(np.unique(np.floor(t / 3.0).astype(int)))
    if covered < min_support * length:
        return None
    tn = t / length - 0.5
    smooth = True
    for k in range(2):  # fit, then refit without stray points (other strokes at junctions)
        c2, c1, c0 = _polyfit(tn, off, 2)
        res = off - ((c2 * tn + c1) * tn + c0)
        good = np.abs(res) <= _INLIER_PX
        if k == 0:
            smooth = good.mean() >= _SMOOTH_SHARE
        if good.sum() < 5 or good.all():
            break
        tn, off = tn[good], off[good]
    bow = abs(c2) / 4.0
    if bow <= max_sagitta:
        return tn, off, None, bow
    if smooth and max_bow is not None and bow <= max_bow:
        return tn, off, (c2, c1, c0), bow
    return None


def straight_segments(
    segments: np.ndarray,
    centreline: np.ndarray,
    *,
    strip_px: float = 4.0,
    max_sagitta_px: float = 1.2,
    min_support: float = 0.5,
    extend_px: float = 1.2,
    max_sagitta_rel: float = 0.0,
    smooth_sagitta_rel: float = 0.0,
) -> np.ndarray:
    """Keep the segments whose supporting centre-line points lie on a straight line,
    refitted to those points.

    A Hough segment can be a chord of a curve.  The centre-line points within
    ``strip_px`` of a segment (and within its extent) are fitted with a parabola of
    their offset against the position along the segment (only those within 1.5 px of
    the median offset: the stroke's own points); the segment is kept when the
    parabola's sagitta over the segment, ``|c2| L^2 / 4``, is at most ``max_sagitta_px``
    (or ``max_sagitta_rel * L``: a hand-drawn stroke bows a little along its length)
    and the points cover at least ``min_support`` of its length (3 px bins).  A bow up
    to ``smooth_sagitta_rel * L`` passes too when nine in ten of the points lie within
    1.5 px of the parabola: one smooth stroke, bent or wobbling as a hand draws it,
    rather than two parallel strokes offset by a step, which a parabola bridges only
    with many points off it.  A segment bowing more than ``max_sagitta_px`` is dropped
    when its parabola goes on past one of its ends (a chord of an arc; a bent side ends
    at a corner), and one passing only with the smooth allowance also when its points
    over the whole extent, ends included, bow more than that.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]``.
    centreline : ndarray
        ``float[k, 2]`` centre-line points of the strokes.

    A kept segment is moved onto the least-squares line through its inlier points
    (its ends are the projections of its old ends onto that line), then extended along
    that line while centre-line points within ``extend_px`` of it continue it (steps of
    at most 3 px): Hough segments often stop short of a stroke's end.

    Returns
    -------
    ndarray
        The kept segments, refitted, ``float64[m, 4]``.
    """
    segs = np.array(segments, dtype=np.float64).reshape(-1, 4)
    pts = np.asarray(centreline, dtype=np.float64).reshape(-1, 2)
    keep = np.zeros(len(segs), dtype=bool)
    for i, (x1, y1, x2, y2) in enumerate(segs):
        d = np.array([x2 - x1, y2 - y1])
        length = float(np.hypot(*d))
        if length < 1:
            continue
        u = d / length
        rel = pts - (x1, y1)
        t = rel @ u
        off = rel @ np.array([-u[1], u[0]])
        margin = min(1.5 * strip_px, 0.2 * length)  # other strokes meet at the ends
        sel = (np.abs(off) <= strip_px) & (t >= margin) & (t <= length - margin)
        t, off = t[sel], off[sel]
        if len(t) < 5:
            continue
        # the stroke's own points: near the dominant offset, when the other points lie
        # together well off it (a parallel stroke close by, merged into the band by the
        # closing, pulls a plain fit off the line; a curve leaving a chord does not)
        own = np.abs(off - np.median(off)) <= _INLIER_PX
        others = off[~own]
        if (own.sum() >= 5 and len(others) >= 5 and np.ptp(others) <= 2 * _INLIER_PX
                and abs(np.median(others) - np.median(off)) >= 2 * _INLIER_PX):
            t, off = t[own], off[own]
        fit = _straight_fit(t, off, length, min_support,
                            max(max_sagitta_px, max_sagitta_rel * length),
                            smooth_sagitta_rel * length)
        if fit is None:
            continue
        tn, off, bent, bow = fit
        if bent is not None and not _bent_side(rel @ u, rel @ np.array([-u[1], u[0]]),
                                               length, strip_px,
                                               smooth_sagitta_rel * length, bent):
            continue
        if bent is None and bow > max_sagitta_px and _curve_goes_on(
                rel @ u, rel @ np.array([-u[1], u[0]]), length, _polyfit(tn, off, 2)):
            continue
        keep[i] = True
        # straight refit: offset = k1 * tn + k0 along the old segment
        k1, k0 = _polyfit(tn, off, 1)
        n = np.array([-u[1], u[0]])
        p1 = np.array([x1, y1]) + n * (k0 - 0.5 * k1)
        p2 = np.array([x2, y2]) + n * (k0 + 0.5 * k1)
        segs[i] = _extend(p1, p2, pts, tol=extend_px, gap=3.0)
    return segs[keep]


def stroke_wobble(segments: np.ndarray, centreline: np.ndarray, *, strip_px: float,
                  min_length: float) -> float:
    """How far a drawing's straight strokes wander off their lines (pixels): the median,
    over the segments at least ``min_length`` long, of the largest offset (90th
    percentile) of the centre-line points within half ``strip_px`` of a segment (away
    from its ends; a parallel stroke close by stays out) from the straight line fitted
    to them, offsets up to that half strip; 0 without such segments.

    A ruled stroke's centre line stays within about half a pixel of its line (the pixel
    grid); a hand's wobbles by its amplitude.

    Examples
    --------
    >>> x = np.arange(0.0, 120.0)
    >>> wavy = np.stack([x, 50 + 2 * np.sin(x / 12)], axis=1)
    >>> ruled = np.stack([x, np.full_like(x, 50.0)], axis=1)
    >>> seg = np.array([[0.0, 50, 119, 50]])
    >>> [round(stroke_wobble(seg, pts, strip_px=5, min_length=40), 1) for pts in (wavy, ruled)]
    [2.2, 0.0]
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    pts = np.asarray(centreline, dtype=np.float64).reshape(-1, 2)
    found = []
    for x1, y1, x2, y2 in segs:
        d = np.array([x2 - x1, y2 - y1])
        length = float(np.hypot(*d))
        if length < min_length:
            continue
        u = d / length
        rel = pts - (x1, y1)
        t, off = rel @ u, rel @ np.array([-u[1], u[0]])
        margin = min(1.5 * strip_px, 0.2 * length)
        sel = (np.abs(off) <= 0.5 * strip_px) & (t >= margin) & (t <= length - margin)
        if sel.sum() < 10:
            continue
        tn = t[sel] / length
        k1, k0 = _polyfit(tn, off[sel], 1)
        res = np.abs(off[sel] - (k1 * tn + k0))
        found.append(float(np.percentile(res[res <= 0.5 * strip_px], 90)))
    return float(np.median(found)) if found else 0.0


def join_bent_pieces(
    segments: np.ndarray,
    centreline: np.ndarray,
    *,
    max_angle_deg: float,
    gap_px: float,
    **straight,
) -> np.ndarray:
    """Join the two pieces of a bent stroke: their union replaces them when it is straight.

    A hand-drawn side that bends along its length gives Hough segments on either side of
    the bend, a few degrees apart, which :func:`merge_segments` keeps apart.  Two
    segments are candidate pieces when an end of one lies within ``gap_px`` of an end
    of the other and their directions differ by at most ``max_angle_deg``; the segment
    between their far ends replaces both when it passes :func:`straight_segments` with
    the ``straight`` tolerances on ``centreline`` (a bow, not a corner: the strokes at a
    corner meet at a wider angle, and an arc goes on past its chord).  Longest unions
    first; each segment joins at most once per pass, and passes repeat until nothing
    joins.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    centreline : ndarray
        ``float[k, 2]`` centre-line points of the strokes.
    max_angle_deg, gap_px : float
        See above.
    **straight
        Keyword arguments of :func:`straight_segments`.

    Returns
    -------
    ndarray
        ``float64[m, 4]``, ``m <= n``: the segments left, then the unions.

    Examples
    --------
    >>> x = np.arange(0.0, 100.5, 0.5)
    >>> pts = np.stack([x, 100 + 16 * (x / 100) * (1 - x / 100)], axis=1)
    >>> segs = np.array([[0.0, 100, 48, 104], [52.0, 104, 100, 100]])
    >>> out = join_bent_pieces(segs, pts, max_angle_deg=12, gap_px=8, strip_px=5,
    ...                        max_sagitta_px=1.5, smooth_sagitta_rel=0.05)
    >>> len(out), bool(out[0, 0] < 2 and out[0, 2] > 98)
    (1, True)
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    cos_max = math.cos(math.radians(max_angle_deg))
    while len(segs) >= 2:
        n = len(segs)
        ends = segs.reshape(n, 2, 2)
        d = segs[:, 2:] - segs[:, :2]
        u = d / np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)[:, None]
        gaps = np.hypot(*(ends[:, None, :, None, :] - ends[None, :, None, :, :]).transpose(
            4, 0, 1, 2, 3))                                   # [i, j, end of i, end of j]
        near = gaps.reshape(n, n, 4).min(axis=2)
        pairs = np.argwhere((near <= gap_px) & (np.abs(u @ u.T) >= cos_max)
                            & np.triu(np.ones((n, n), dtype=bool), 1))
        unions = []
        for i, j in pairs:
            a, b = np.unravel_index(int(np.argmin(gaps[i, j])), (2, 2))
            far_i, far_j = ends[i][1 - a], ends[j][1 - b]
            length = float(np.hypot(*(far_j - far_i)))
            longest = max(float(np.hypot(*d[i])), float(np.hypot(*d[j])))
            if length > longest + 0.5 * gap_px:      # the pieces continue each other
                unions.append((length, int(i), int(j), np.concatenate([far_i, far_j])))
        used = np.zeros(n, dtype=bool)
        joined = []
        for _, i, j, union in sorted(unions, key=lambda x: -x[0]):
            if used[i] or used[j]:
                continue
            kept = straight_segments(union[None], centreline, **straight)
            if len(kept):
                used[i] = used[j] = True
                joined.append(kept[0])
        if not joined:
            break
        segs = np.vstack([segs[~used], np.array(joined)])
    return segs


def _bent_side(t: np.ndarray, off: np.ndarray, length: float, strip_px: float,
               max_bow: float, parabola) -> bool:
    """Whether a stroke that passed only with the larger bow is a bent side, not an arc.

    Its points within ``strip_px`` of the segment over its whole extent, ends included
    (they are left out of the first fit, where other strokes meet), refitted with a
    parabola (once more without points off it by more than 1.5 px), still bow by at most
    ``max_bow``: a strip that cuts through a small circle sees only its flat top, and the
    circle's points near the chord's ends betray the bow.  And the parabola does not go
    on past either end (:func:`_curve_goes_on`).
    """
    sel = (np.abs(off) <= strip_px) & (t >= 0) & (t <= length)
    tn, o = t[sel] / length - 0.5, off[sel]
    if len(tn) >= 5:
        for _ in range(2):
            c2, c1, c0 = _polyfit(tn, o, 2)
            good = np.abs(o - ((c2 * tn + c1) * tn + c0)) <= _INLIER_PX
            if good.sum() < 5 or good.all():
                break
            tn, o = tn[good], o[good]
        if abs(c2) / 4.0 > max_bow:
            return False
    return not _curve_goes_on(t, off, length, parabola)


def _curve_goes_on(t: np.ndarray, off: np.ndarray, length: float, parabola) -> bool:
    """Whether a bent stroke's parabola (offset against ``t / length - 0.5``) goes on
    beyond either end of the segment.

    It does when the stroke's centre-line points follow the parabola (within 1.5 px,
    in steps of at most 3 px) :data:`_GOES_ON_REL` times the length past an end, or
    when, past the stroke's end (where they stop following it), by ``d`` pixels up
    to :data:`_GOES_ON_REL` times the length, centre-line points within
    ``1.5 + d * _GOES_ON_SLOPE`` px of the parabola (a circle turns faster than its
    parabola) cover :data:`_GOES_ON_COVER` of that stretch (3 px bins).  A bent side
    of a polygon ends at a corner, where the next side turns away steeply, or runs on a
    few pixels (an overshoot); an arc keeps bending as before.
    """
    c2, c1, c0 = parabola
    reach = _GOES_ON_REL * length
    tn = t / length - 0.5
    miss = np.abs(off - ((c2 * tn + c1) * tn + c0))
    for d in (t - length, -t):
        # the stroke's own end first: along the parabola in steps of at most 3 px (a
        # Hough segment often stops short of it)
        end = 0.0
        for v in np.sort(d[(d > 0) & (miss <= _INLIER_PX)]):
            if v - end > 3.0:
                break
            end = v
        if end >= reach:
            return True
        d = d - end
        near = (d > 0) & (d <= reach) & (miss <= _INLIER_PX + _GOES_ON_SLOPE * d)
        if 3 * len(np.unique(np.floor(d[near] / 3.0).astype(int))) >= _GOES_ON_COVER * reach:
            return True
    return False


def _extend(p1: np.ndarray, p2: np.ndarray, pts: np.ndarray, *, tol: float, gap: float):
    """Grow a segment along its line while centre-line points continue it.

    Points within ``tol`` of the infinite line count; an end moves outwards to the
    farthest point reachable in steps of at most ``gap`` pixels.
    """
    d = p2 - p1
    length = float(np.hypot(*d))
    if tol <= 0 or length == 0:
        return (*p1, *p2)
    u = d / length
    rel = pts - p1
    on = np.abs(rel @ np.array([-u[1], u[0]])) <= tol
    t = np.sort(rel[on] @ u)
    hi, lo = length, 0.0
    for v in t[t > length]:
        if v - hi > gap:
            break
        hi = v
    for v in t[t < 0][::-1]:
        if lo - v > gap:
            break
        lo = v
    a, b = p1 + lo * u, p1 + hi * u
    return (*a, *b)


def _polyfit(x: np.ndarray, y: np.ndarray, degree: int) -> np.ndarray:
    """Least-squares polynomial coefficients, highest power first (normal equations)."""
    powers = np.vander(x, degree + 1)
    gram = powers.T @ powers
    try:
        return np.linalg.solve(gram, powers.T @ y)
    except np.linalg.LinAlgError:
        return np.zeros(degree + 1)


def split_at_junctions(
    segments: np.ndarray,
    *,
    tol_px: float,
    min_piece_px: float,
    tol_rel: float = 0.0,
    min_angle_deg: float = 30.0,
) -> np.ndarray:
    """Add, for each segment, its pieces between the junctions on it.

    A junction on segment ``A`` is where another segment ``B`` ends on it: ``B`` at
    least ``min_angle_deg`` away from ``A``'s direction, the nearer end of ``B``
    within ``tol_px + tol_rel * len(B)`` of the crossing point of the two lines, and
    that point at least ``min_piece_px`` inside both of ``A``'s ends.  Two squares side
    by side share collinear edges that one stroke draws; the corner where the squares
    meet is where the other square's side ends.  The segment itself is kept whole (it
    may be one edge that another edge merely touches) and its pieces between
    consecutive junctions (and its ends) are added, and those spanning two such pieces
    (a stroke that ends on a square's side, a wheel's diameter, say, does not end its
    edge there); pieces shorter than ``min_piece_px`` are dropped.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    tol_px, tol_rel, min_piece_px, min_angle_deg : float
        The junction tolerances (see above).

    Returns
    -------
    ndarray
        ``float64[m, 4]``, ``m >= n``: the input rows first, in order, then the pieces.
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if len(segs) < 2:
        return segs.copy()
    p, q = segs[:, :2], segs[:, 2:]
    d = q - p
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / np.maximum(length, 1e-12)[:, None]
    sin_min = math.sin(math.radians(min_angle_deg))
    reach = tol_px + tol_rel * length
    pieces = []
    for i in range(len(segs)):
        if length[i] < 2 * min_piece_px:
            continue
        n = np.array([-u[i, 1], u[i, 0]])
        # crossing of B's line with A's line: p_B + s u_B with (p_B + s u_B - p_A) . n = 0
        denom = u @ n
        ok = (np.abs(denom) >= sin_min) & (np.arange(len(segs)) != i) & (length > 0)
        s_cross = np.where(ok, -((p - p[i]) @ n) / np.where(ok, denom, 1.0), 0.0)
        cross = p + s_cross[:, None] * u
        near = np.minimum(np.abs(s_cross), np.abs(s_cross - length))
        t = (cross - p[i]) @ u[i]
        hit = ok & (near <= reach) & (t >= min_piece_px) & (t <= length[i] - min_piece_px)
        if not hit.any():
            continue
        cuts = np.unique(np.concatenate([[0.0], np.sort(t[hit]), [length[i]]]))
        for skip in (1, 2):
            for a, b in zip(cuts[:-skip], cuts[skip:], strict=True):
                if b - a >= min_piece_px and b - a < length[i] - 1e-9:
                    pieces.append(np.concatenate([p[i] + a * u[i], p[i] + b * u[i]]))
    if not pieces:
        return segs.copy()
    return np.vstack([segs, np.array(pieces)])


def close_corners(
    segments: np.ndarray,
    band: np.ndarray,
    *,
    reach_px: float,
    reach_rel: float = 0.5,
    tol_px: float = 8.0,
    min_angle_deg: float = 30.0,
    min_cover: float = 0.9,
) -> np.ndarray:
    """Extend segment ends that stop short of another segment along a drawn stroke.

    Where strokes meet, the centre line of the thick band wanders (a blob where three
    strokes join, a short stroke close beside), and a segment's end often stops some
    pixels short of the edge it meets.  An end of segment ``A`` moves forward along
    ``A``'s line to where that line crosses segment ``B``'s line when: ``B`` is at least
    ``min_angle_deg`` away from ``A``'s direction; the crossing lies ahead of the end by
    at most ``min(reach_px, reach_rel * len(A))``; it lies within ``B``'s extent or within
    ``tol_px`` beyond one of its ends; and at least ``min_cover`` of the pixels on the
    way (1 px steps) are set in ``band`` (the gap is drawn, not empty paper).  The
    nearest such crossing wins; an end is never moved backwards.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    band : ndarray
        ``uint8[h, w]`` map of the drawn strokes (non-zero = drawn).
    reach_px, reach_rel, tol_px, min_angle_deg, min_cover : float
        See above.

    Returns
    -------
    ndarray
        ``float64[n, 4]``, the same segments with the ends moved.
    """
    segs = np.array(segments, dtype=np.float64).reshape(-1, 4)
    if len(segs) < 2 or reach_px <= 0:
        return segs
    p, q = segs[:, :2].copy(), segs[:, 2:].copy()
    d = q - p
    length = np.hypot(d[:, 0], d[:, 1])
    u = d / np.maximum(length, 1e-12)[:, None]
    sin_min = math.sin(math.radians(min_angle_deg))
    h, w = band.shape[:2]
    for i in range(len(segs)):
        if length[i] <= 0:
            continue
        reach = min(reach_px, reach_rel * length[i])
        for k, (end, sign) in enumerate(((p[i], -1.0), (q[i], 1.0))):
            ray = sign * u[i]
            # crossing of A's ray with B's line: (end + s ray - p_B) . n_B = 0
            n_b = np.stack([-u[:, 1], u[:, 0]], axis=1)
            denom = n_b @ ray
            ok = (np.abs(denom) >= sin_min) & (np.arange(len(segs)) != i) & (length > 0)
            s = np.where(ok, ((p - end) * n_b).sum(axis=1) / np.where(ok, denom, 1.0), -1.0)
            cross = end + s[:, None] * ray
            t_b = ((cross - p) * u).sum(axis=1)
            ok &= (s > 0.5) & (s <= reach) & (t_b >= -tol_px) & (t_b <= length + tol_px)
            for j in np.flatnonzero(ok)[np.argsort(s[ok], kind="stable")]:
                steps = np.arange(1, math.ceil(s[j]) + 1, dtype=np.float64)
                pts = np.rint(end + steps[:, None] * ray).astype(int)
                inside = (pts[:, 0] >= 0) & (pts[:, 0] < w) & (pts[:, 1] >= 0) & (pts[:, 1] < h)
                drawn = np.zeros(len(pts), dtype=bool)
                drawn[inside] = band[pts[inside, 1], pts[inside, 0]] > 0
                if drawn.mean() >= min_cover:
                    segs[i, 2 * k : 2 * k + 2] = cross[j]
                    break
    return segs





def longest_on_band(segments: np.ndarray, band: np.ndarray, *, max_gap_px: float = 0.0,
                    gap_rel: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """The longest unbroken run of each segment on a drawn band, and its share.

    Each segment is sampled every pixel (ends included) and the samples are rounded to
    pixels (off the image counts as off the band).  The longest run of consecutive
    samples on the band becomes the segment; its share is its number of samples over
    the number between the first and the last sample on the band.  A segment that
    overshoots a stroke's end, or runs on into another stroke after a small gap, keeps
    its run along the stroke with a share near 1; one that crosses from stroke to stroke
    over the paper between them has a share well below 1.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    band : ndarray
        ``uint8[h, w]`` map of the drawn strokes (non-zero = drawn), typically grown by
        a pixel or two so that a slightly tilted fit of a long stroke stays on it.
    max_gap_px, gap_rel : float
        A gap in a broken stroke: two runs separated by at most ``max_gap_px`` samples
        off the band, and by at most ``gap_rel`` times the shorter of the two, count as
        one run (the gap's samples count as on the band).  0: no gap is bridged.

    Returns
    -------
    runs : ndarray
        ``float64[n, 4]``, each segment cut to its longest run (unchanged when no
        sample is on the band).
    share : ndarray
        ``float64[n]`` in ``[0, 1]`` (0 when no sample is on the band).
    """
    segs = np.array(segments, dtype=np.float64).reshape(-1, 4)
    h, w = band.shape[:2]
    share = np.zeros(len(segs))
    for i, (x1, y1, x2, y2) in enumerate(segs.copy()):
        n = max(2, math.ceil(math.hypot(x2 - x1, y2 - y1)) + 1)
        t = np.linspace(0.0, 1.0, n)
        xi = np.rint(x1 + t * (x2 - x1)).astype(int)
        yi = np.rint(y1 + t * (y2 - y1)).astype(int)
        inside = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
        on = np.zeros(n, dtype=bool)
        on[inside] = band[yi[inside], xi[inside]] > 0
        hits = np.flatnonzero(on)
        if len(hits) == 0:
            continue
        # runs of consecutive on-band samples: starts where the previous one is off
        edges = np.diff(np.concatenate([[0], on.astype(np.int8), [0]]))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        if max_gap_px > 0 and len(starts) > 1:
            starts, stops = _bridge_gaps(starts, stops, max_gap_px, gap_rel)
        k = int(np.argmax(stops - starts))
        lo, hi = int(starts[k]), int(stops[k]) - 1
        share[i] = (hi - lo + 1) / (hits[-1] - hits[0] + 1)
        a, b = t[lo], t[hi]
        segs[i] = (x1 + a * (x2 - x1), y1 + a * (y2 - y1), x1 + b * (x2 - x1), y1 + b * (y2 - y1))
    return segs, share


def _bridge_gaps(starts: np.ndarray, stops: np.ndarray, max_gap: float,
                 gap_rel: float) -> tuple[np.ndarray, np.ndarray]:
    """Runs ``[starts[i], stops[i])`` joined across gaps of at most ``max_gap`` samples
    and at most ``gap_rel`` times the shorter neighbouring run (shortest gap first)."""
    runs = [[int(a), int(b)] for a, b in zip(starts, stops, strict=True)]
    while len(runs) > 1:
        best, best_gap = -1, math.inf
        for j in range(len(runs) - 1):
            gap = runs[j + 1][0] - runs[j][1]
            shorter = min(runs[j][1] - runs[j][0], runs[j + 1][1] - runs[j + 1][0])
            if gap <= max_gap and gap <= gap_rel * shorter and gap < best_gap:
                best, best_gap = j, gap
        if best < 0:
            break
        runs[best][1] = runs.pop(best + 1)[1]
    arr = np.array(runs, dtype=np.int64)
    return arr[:, 0], arr[:, 1]


#: split_at_steps: bin length (pixels) along a segment, and the largest spread of a bin's
#: offsets (times the least step) for the bin to show one stroke
_STEP_BIN_PX, _STEP_SPREAD = 3.0, 0.5
#: split_at_steps: share of the bins that must lie within half the step of the two runs
_STEP_CLEAN = 0.85
#: split_at_steps: the two runs' squared residual is at most this share of one line's
_STEP_GAIN = 0.25
#: split_at_steps: each run's line leaves the segment by at least this share of the step
_STEP_ACROSS = 0.15


def split_at_steps(segments: np.ndarray, centreline: np.ndarray, *, strip_px: float,
                   min_step_px: float, min_piece_px: float,
                   edges: np.ndarray | None = None, half_width_px: float = 0.0) -> np.ndarray:
    """Split each segment that two parallel strokes offset by a step give.

    Merging joins near-collinear pieces whose ends lie close to one line, so two
    parallel strokes a few pixels apart, end to end, can become one segment slightly
    tilted across both.  Along each segment the centre-line points within ``strip_px``
    are binned (:data:`_STEP_BIN_PX` px along it); bins whose offsets spread by more than
    :data:`_STEP_SPREAD` times ``min_step_px`` (a crossing stroke, or both strokes where
    they overlap) are left out, and each remaining bin gives its median offset.  The
    bins are fitted with two runs, before and after a split point, sharing one slope
    and each with its own offset; the segment is split when the best such fit offsets
    the runs by at least ``min_step_px``, at least :data:`_STEP_CLEAN` of the bins lie
    within half that offset of their run, each run is at least ``min_piece_px`` long,
    and on those bins the runs' squared residual is at most :data:`_STEP_GAIN` of one
    line's (the fit is made twice, the second time without the bins far off the first:
    strays where other strokes meet), and each run's line leaves the segment by at
    least :data:`_STEP_ACROSS` of the step somewhere along its run (the segment runs
    across both strokes; one lying on a stroke, with another beside it, stays).  Each
    piece lies on its run's line, from the segment's end to its run's last bin before
    the step and on while points within half the step of that line continue it (the
    strokes may overlap along the segment); pieces are split again in turn.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    centreline : ndarray
        ``float[k, 2]`` centre-line points of the strokes.
    strip_px : float
        Half-width of the strip along a segment searched for its points.
    min_step_px : float
        Least offset between two runs to split (more than a stroke's wobble).
    min_piece_px : float
        Shortest run split off.
    edges : ndarray, optional
        ``float[e, 2]`` edge points of the strokes: a piece's inner end also goes on
        while edges lie on both sides of its line, within twice ``half_width_px`` or
        that plus two pixels (Canny's edge pixels lie just outside the ink): a stroke
        is drawn there, its centre line lost where the two strokes run close; the
        other stroke, a step aside, has its edges on one side only.  A piece grown
        back over the whole segment keeps the segment whole (the other stroke runs
        beside it).
    half_width_px : float
        Half the stroke width.

    Returns
    -------
    ndarray
        ``float64[m, 4]``, ``m >= n``; unsplit segments unchanged, in their order, with
        the pieces in place of a split one.

    Examples
    --------
    >>> x = np.arange(0.0, 60.0)
    >>> pts = np.concatenate([np.stack([x, np.full(60, 50.0)], 1),
    ...                       np.stack([x + 60, np.full(60, 54.0)], 1)])
    >>> split_at_steps(np.array([[0.0, 50, 119, 54]]), pts, strip_px=5, min_step_px=2,
    ...                min_piece_px=10).round().tolist()
    [[0.0, 50.0, 60.0, 50.0], [60.0, 54.0, 119.0, 54.0]]
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    pts = np.asarray(centreline, dtype=np.float64).reshape(-1, 2)
    if edges is not None:
        edges = np.asarray(edges, dtype=np.float64).reshape(-1, 2)
    out: list[np.ndarray] = []
    for seg in segs:
        todo, depth = [seg], 0
        while todo and depth < 8:
            depth += 1
            cur = todo.pop(0)
            pieces = _step_split(cur, pts, strip_px, min_step_px, min_piece_px)
            if pieces is None:
                out.append(cur)
                continue
            span = float(np.hypot(*(cur[2:] - cur[:2])))
            if edges is not None and len(edges):
                pieces = [_on_edges(q, edges, half_width_px, inner, span)
                          for q, inner in zip(pieces, (1, 0), strict=True)]
            # a piece grown back over the whole segment: the segment is that stroke (the
            # other one runs beside it), kept as it is
            if any(np.hypot(*(q[2:] - q[:2])) >= span - 2 * _STEP_BIN_PX for q in pieces):
                out.append(cur)
            else:
                todo = list(pieces) + todo
        out.extend(todo)
    return np.array(out, dtype=np.float64).reshape(-1, 4)


def _step_split(seg: np.ndarray, pts: np.ndarray, strip_px: float, min_step: float,
                min_piece: float):
    """The two pieces of ``seg`` at its step (see :func:`split_at_steps`), or ``None``."""
    x1, y1, x2, y2 = seg
    length = float(np.hypot(x2 - x1, y2 - y1))
    if length < 2 * min_piece or len(pts) == 0:
        return None
    u = np.array([x2 - x1, y2 - y1]) / length
    n = np.array([-u[1], u[0]])
    rel = pts - (x1, y1)
    t, off = rel @ u, rel @ n
    sel = (np.abs(off) <= strip_px) & (t >= 0) & (t <= length)
    if sel.sum() < 10:
        return None
    b = np.floor(t[sel] / _STEP_BIN_PX).astype(int)
    o = o_all = off[sel]
    order = np.lexsort((o, b))
    b, o = b[order], o[order]
    keys, first, counts = np.unique(b, return_index=True, return_counts=True)
    lo, hi = o[first], o[first + counts - 1]
    med = 0.5 * (o[first + (counts - 1) // 2] + o[first + counts // 2])
    one = (hi - lo) <= _STEP_SPREAD * min_step
    keys, med = keys[one], med[one]
    m = len(keys)
    if m < 6:
        return None
    x = (keys + 0.5) * _STEP_BIN_PX
    runs = _two_runs(x, med, min_piece)
    if runs is None:
        return None
    # once more without the bins far off the first fit (strays where strokes meet)
    near = np.abs(med - _runs_at(runs, x)) <= 0.5 * min_step
    if near.sum() < 6:
        return None
    runs = _two_runs(x[near], med[near], min_piece)
    if runs is None:
        return None
    split_x, slope, a_left, a_right = runs
    step = abs(a_right - a_left)
    if step < min_step:
        return None
    fit = _runs_at(runs, x)
    inl = np.abs(med - fit) <= 0.5 * step
    before = x < split_x
    if (inl.mean() < _STEP_CLEAN or (inl & before).sum() < 3
            or (inl & ~before).sum() < 3):
        return None
    # on those bins the runs must fit much better than one line: a step, not a tilt
    line = np.polyval(_polyfit(x[inl], med[inl], 1), x[inl])
    if np.sum((med - fit)[inl] ** 2) > _STEP_GAIN * np.sum((med[inl] - line) ** 2):
        return None
    # the segment runs across both strokes (a merge's compromise), on neither of them
    for a, xs in ((a_left, x[inl & before]), (a_right, x[inl & ~before])):
        if np.max(np.abs(a + slope * xs)) < _STEP_ACROSS * step:
            return None
    k = int(np.searchsorted(x, split_x))
    p0 = np.array([x1, y1])
    # the outer ends stay; the inner ones go on from the runs' last bins before the
    # step while points on the run's line continue it (where the strokes overlap)
    tol = 0.5 * step
    tv = t[sel]
    pieces = []
    for a, ends, sign in ((a_left, [0.0, x[:k][inl[:k]][-1] + 0.5 * _STEP_BIN_PX], 1),
                          (a_right, [x[k:][inl[k:]][0] - 0.5 * _STEP_BIN_PX, length], -1)):
        along = np.sort(sign * tv[np.abs(o_all - (a + slope * tv)) <= tol])
        inner = sign * ends[0 if sign < 0 else 1]
        for v in along[along > inner]:
            if v - inner > _STEP_BIN_PX:
                break
            inner = v
        ends[0 if sign < 0 else 1] = min(max(sign * inner, 0.0), length)
        ends = np.array(ends)
        offs = a + slope * ends
        e = p0 + np.outer(ends, u) + np.outer(offs, n)
        pieces.append(e.reshape(4))
    return pieces


def _on_edges(piece: np.ndarray, edges: np.ndarray, half_width: float, inner: int,
              span: float) -> np.ndarray:
    """``piece`` with its ``inner`` end (0: first, 1: second) moved outwards, at most to
    ``span`` from its other end, over the 3 px bins where edges lie on both sides of
    its line (see :func:`split_at_steps`)."""
    p, q = (piece[:2], piece[2:]) if inner == 1 else (piece[2:], piece[:2])
    length = float(np.hypot(*(q - p)))
    if length < 1:
        return piece
    u = (q - p) / length
    rel = edges - p
    t, off = rel @ u, rel @ np.array([-u[1], u[0]])
    near = (np.abs(off) <= max(2.0 * half_width, half_width + 2.0)) & (t > length) & (t <= span)
    b = np.floor((t[near] - length) / _STEP_BIN_PX).astype(int)
    side = off[near] > 0
    both = np.intersect1d(b[side], b[~side])
    reach = 0
    while reach in both:
        reach += 1
    if reach == 0:
        return piece
    q = p + u * min(span, length + reach * _STEP_BIN_PX)
    return np.concatenate([p, q]) if inner == 1 else np.concatenate([q, p])


def _two_runs(x: np.ndarray, y: np.ndarray, min_piece: float):
    """Least-squares fit of ``y`` over ``x`` (sorted) by two runs sharing one slope, each
    with its own offset, split between two bins, each run at least ``min_piece`` long:
    ``(split_x, slope, offset_before, offset_after)``, or ``None``."""
    m = len(x)
    if m < 2:
        return None
    sums = np.zeros((6, m + 1))
    np.cumsum(np.stack([np.ones(m), x, y, x * x, x * y, y * y]), axis=1, out=sums[:, 1:])
    ks = np.arange(1, m)
    long_enough = ((x[ks - 1] - x[0] + _STEP_BIN_PX >= min_piece)
                   & (x[-1] - x[ks] + _STEP_BIN_PX >= min_piece))
    ks = ks[long_enough]
    if len(ks) == 0:
        return None
    left = sums[:, ks]
    right = sums[:, m:m + 1] - left
    cen = []
    for cnt, sx, sy, sxx, sxy, syy in (left, right):
        cen.append((sxx - sx * sx / cnt, sxy - sx * sy / cnt, syy - sy * sy / cnt,
                    sx / cnt, sy / cnt))
    sxx = cen[0][0] + cen[1][0]
    sxy = cen[0][1] + cen[1][1]
    slope = np.where(sxx > 1e-9, sxy / np.maximum(sxx, 1e-9), 0.0)
    sse = cen[0][2] + cen[1][2] - slope * sxy
    j = int(np.argmin(sse))
    k = int(ks[j])
    return (0.5 * (x[k - 1] + x[k]), float(slope[j]),
            float(cen[0][4][j] - slope[j] * cen[0][3][j]),
            float(cen[1][4][j] - slope[j] * cen[1][3][j]))


def _runs_at(runs, x: np.ndarray) -> np.ndarray:
    """The two-run fit ``runs`` (see :func:`_two_runs`) at ``x``."""
    split_x, slope, a_before, a_after = runs
    return np.where(x < split_x, a_before, a_after) + slope * x
