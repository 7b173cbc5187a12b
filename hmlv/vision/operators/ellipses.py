"""Contours with ellipse fitting: elliptical sectors, full or partial.

The dilated edge map, with the found line segments erased, leaves the curved parts
of the drawing.  The centre line of each remaining connected part is fitted with an
ellipse (``cv2.fitEllipseAMS``); a good fit becomes a sector whose start and end angles are the
ends of the arc its points cover, in ``cv2.ellipse``'s parametric convention.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from hmlv.vision.geometry import Sector
from hmlv.vision.operators.filters import nonzero_yx

__all__ = [
    "fit_sectors",
    "fit_ellipse",
    "centreline_groups",
    "centreline_points",
    "arc_extent",
    "ellipse_residual",
    "merge_sectors",
    "erase_segments",
    "erase_sectors",
    "lines_on_sectors",
    "ridge_map",
    "chord_segments",
    "supported_points",
    "arc_coverage",
    "snap_to_sectors",
    "halves_on_line_ends",
    "closing_halves",
    "extend_by_chords",
    "split_at_diameters",
    "thin",
    "junctions",
    "cut_at_junctions",
]


def erase_segments(
    mask: np.ndarray, segments: np.ndarray, *, thickness: int, extend: float = 0.0
) -> np.ndarray:
    """Copy of a binary map with each segment drawn over in black, ``thickness`` wide,
    lengthened by ``extend`` pixels at both ends."""
    out = mask.copy()
    for x1, y1, x2, y2 in np.asarray(segments).reshape(-1, 4):
        length = math.hypot(x2 - x1, y2 - y1)
        if extend > 0 and length > 0:
            ux, uy = (x2 - x1) / length, (y2 - y1) / length
            x1, y1, x2, y2 = x1 - extend * ux, y1 - extend * uy, x2 + extend * ux, y2 + extend * uy
        cv2.line(
            out,
            pt1=(round(x1), round(y1)),
            pt2=(round(x2), round(y2)),
            color=0,
            thickness=int(thickness),
        )
    return out


def _frame_xy(points: np.ndarray, center, angle: float) -> tuple[np.ndarray, np.ndarray]:
    """The two coordinates of :func:`_to_frame`, as separate contiguous arrays."""
    r = math.radians(angle)
    c, s = math.cos(r), math.sin(r)
    x = points[:, 0] - np.float64(center[0])
    y = points[:, 1] - np.float64(center[1])
    # y c - x s is -x s + y c exactly (negation and the order of two terms are exact)
    return x * c + y * s, y * c - x * s


def _to_frame(points: np.ndarray, center, angle: float) -> np.ndarray:
    return np.stack(_frame_xy(points, center, angle), axis=1)


def ellipse_residual(points: np.ndarray, center, axes, angle: float) -> float:
    """RMS distance (pixels) of points from an ellipse, by the Sampson approximation.

    With ``F = (x'/a)^2 + (y'/b)^2 - 1`` in the ellipse's frame, a point's distance is
    approximately ``|F| / |grad F|`` (exact to first order near the curve).
    """
    pts = np.asarray(points, dtype=float)
    if len(pts) == 0:
        return math.nan
    return _residual_xy(pts[:, 0], pts[:, 1], center, axes, angle)


def _residual_xy(x: np.ndarray, y: np.ndarray, center, axes, angle: float) -> float:
    """:func:`ellipse_residual` of the points ``x, y`` (``float64``, at least one), with
    in-place steps: the same operations in the same order, so the same bits."""
    a, b = axes
    r = math.radians(angle)
    c, s = math.cos(r), math.sin(r)
    dx = x - np.float64(center[0])
    dy = y - np.float64(center[1])
    u = dx * c
    u += dy * s
    v = dy * c
    v -= dx * s   # -dx s + dy c
    value = u / a
    value *= value
    w = v / b
    w *= w
    value += w
    value -= 1.0
    u *= 2.0
    u /= a**2
    v *= 2.0
    v /= b**2
    grad = np.hypot(u, v, out=u)
    np.maximum(grad, 1e-12, out=grad)
    value /= grad   # |value| / grad squared below: the sign cannot matter
    value *= value
    return math.sqrt(float(np.add.reduce(value)) / len(value))


def arc_extent(
    points: np.ndarray, center, axes, angle: float, *, bin_deg: float = 10.0
) -> tuple[float, float]:
    """Start and end (degrees) of the arc that points on an ellipse cover.

    Each point's parametric angle ``t = atan2(y' / b, x' / a)`` (``x', y'`` in the
    ellipse's frame) falls into a ``bin_deg`` wide bin; the arc is the complement of the
    largest circular run of empty bins.  No empty bin gives ``(0, 360)``.

    Returns
    -------
    (float, float)
        ``start`` in ``[0, 360)`` and ``end`` with ``start < end <= start + 360``.
    """
    a, b = axes
    f = _to_frame(np.asarray(points, dtype=float), center, angle)
    t = np.degrees(np.arctan2(f[:, 1] / b, f[:, 0] / a)) % 360.0
    n_bins = max(1, round(360.0 / bin_deg))
    width = 360.0 / n_bins
    occupied = np.zeros(n_bins, dtype=bool)
    occupied[np.minimum((t / width).astype(int), n_bins - 1)] = True
    if occupied.all():
        return 0.0, 360.0
    # largest circular run of empty bins
    empty = ~occupied
    doubled = np.concatenate([empty, empty])
    best_len, best_start, run = 0, 0, 0
    for i, e in enumerate(doubled):
        run = run + 1 if e else 0
        if run > best_len and run <= n_bins:
            best_len, best_start = run, i - run + 1
    gap_end = (best_start + best_len) % n_bins  # first occupied bin after the gap
    # refine with the actual angles of the points at the arc's two ends
    start_bin = gap_end
    end_bin = (best_start - 1) % n_bins
    in_start = t[np.minimum((t / width).astype(int), n_bins - 1) == start_bin]
    in_end = t[np.minimum((t / width).astype(int), n_bins - 1) == end_bin]
    start = float(in_start.min())
    end = float(in_end.max())
    if end <= start:
        end += 360.0
    return start, end


#: the seed of OpenCV's random generator before every ellipse fit (see
#: :func:`fit_ellipse`)
FIT_RNG_SEED = 12345


def fit_ellipse(method, points: np.ndarray):
    """``method(points)`` (one of ``cv2.fitEllipse``, ``cv2.fitEllipseAMS``,
    ``cv2.fitEllipseDirect``) with OpenCV's random generator seeded first.

    On nearly straight points the three fits perturb them with draws from OpenCV's
    generator of the calling thread; seeded with :data:`FIT_RNG_SEED` before each fit,
    a fit depends on its points only, not on the fits made before it.
    """
    cv2.setRNGSeed(FIT_RNG_SEED)
    return method(points)


def _fit_points(points: np.ndarray):
    """Best of OpenCV's three ellipse fits (AMS, direct, plain) by :func:`ellipse_residual`.

    On a partial arc the algebraic fits can differ widely; the one closest to the
    points is kept.
    """
    pts = points.astype(np.float32)
    xs = np.ascontiguousarray(points[:, 0], dtype=np.float64)
    ys = np.ascontiguousarray(points[:, 1], dtype=np.float64)
    best, best_res = None, np.inf
    for method in (cv2.fitEllipseAMS, cv2.fitEllipseDirect, cv2.fitEllipse):
        try:
            (cx, cy), (w, h), ang = fit_ellipse(method, pts)
        except cv2.error:  # an algebraic fit can fail to converge on degenerate points
            continue
        a, b = w / 2.0, h / 2.0
        if a < b:
            a, b = b, a
            ang += 90.0
        if not all(math.isfinite(q) for q in (a, b, cx, cy)) or b <= 0:
            continue
        fit = ((float(cx), float(cy)), (float(a), float(b)), float(ang % 180.0))
        res = _residual_xy(xs, ys, *fit)
        if res < best_res:
            best, best_res = fit, res
    if best is None:
        return (math.nan, math.nan), (math.nan, math.nan), 0.0
    return best


def ridge_map(mask: np.ndarray) -> np.ndarray:
    """Centre-line pixels of a binary map, ``bool[h, w]`` (see :func:`centreline_groups`)."""
    return _ridge(mask)


def _ridge(mask: np.ndarray) -> np.ndarray:
    dist = cv2.distanceTransform(mask, distanceType=cv2.DIST_L2, maskSize=3)
    return (dist > 0) & (dist >= cv2.dilate(dist, np.ones((3, 3), np.uint8)))


def centreline_points(mask: np.ndarray, ridge: np.ndarray | None = None) -> np.ndarray:
    """Centre-line pixels of a binary map, ``float64[k, 2]`` (see :func:`centreline_groups`)."""
    on = _ridge(mask) if ridge is None else np.logical_and(ridge, mask)
    ys, xs = nonzero_yx(on)
    return np.stack([xs, ys], axis=1).astype(np.float64)


#: two pieces that each cover at least :data:`DETERMINED_DEG` of their own ellipse join
#: only when the joint fit's residual is at most this many times the larger of their
#: own (plus 0.1 px): two wheels side by side, each a clear arc, fit one wide ellipse
#: through both within the absolute join limit when they are small
JOIN_RATIO = 1.5
#: see :data:`JOIN_RATIO`: an arc this long fixes its ellipse's centre and axes
DETERMINED_DEG = 180.0


def _determined(points: np.ndarray, fits) -> bool:
    """Whether points fit an acceptable ellipse and cover :data:`DETERMINED_DEG` of it."""
    fit = fits(points)
    if fit is None:
        return False
    start, end = arc_extent(points, *fit)
    return end - start >= DETERMINED_DEG


def _join_pieces(pieces, fits, residual_of, join_px: float,
                 cut: list[bool]) -> tuple[list[np.ndarray], list[bool]]:
    """Agglomerate curve pieces, best joint fit first (see :func:`fit_sectors`).

    The joint residuals live in a matrix (``inf`` for pairs that are not near or do
    not fit); a join deletes the two rows and adds one for the joined piece, so each
    pair is fitted once and every step is one ``argmin`` (the first minimum in
    row-major order, as a scan over the pairs ``i < j`` would pick).  ``cut`` marks the
    pieces cut at junctions; a joined piece is cut when one of its two was.
    """
    clusters = [q for q in pieces]
    cut = list(cut)
    res = [residual_of(q) for q in clusters]
    whole: list[bool | None] = [None] * len(clusters)   # _determined, when first asked

    def determined(k: int) -> bool:
        if whole[k] is None:
            whole[k] = _determined(clusters[k], fits)
        return bool(whole[k])

    def box(q: np.ndarray) -> tuple[float, float, float, float]:
        lo, hi = q.min(axis=0), q.max(axis=0)
        mid = (lo + hi) / 2
        return float(mid[0]), float(mid[1]), float(np.linalg.norm(hi - lo)), 0.0

    def near(i: int, others: np.ndarray) -> np.ndarray:
        # near: box centres within the sum of the two box diagonals
        b = boxes[others]
        gap = np.hypot(b[:, 0] - boxes[i, 0], b[:, 1] - boxes[i, 1])
        return gap <= b[:, 2] + boxes[i, 2]

    def joint_residual(i: int, j: int) -> float:
        joint = np.vstack([clusters[i], clusters[j]])
        limit = join_px + 1.5 * min(res[i], res[j])
        if fits(joint, limit) is None:
            return np.inf
        r = residual_of(joint)
        if r > JOIN_RATIO * max(res[i], res[j]) + 0.1 and determined(i) and determined(j):
            return np.inf   # two curves each fixed by its own points: they must agree
        return r if r == r else np.inf   # a NaN residual is never the best join

    n = len(clusters)
    boxes = np.array([box(q) for q in clusters]).reshape(n, 4)
    table = np.full((n, n), np.inf)
    for i in range(n):
        later = np.arange(i + 1, n)
        for j in later[near(i, later)].tolist():
            table[i, j] = joint_residual(i, j)
    while len(clusters) > 1:
        flat = int(np.argmin(table))
        i, j = divmod(flat, len(clusters))
        if not np.isfinite(table[i, j]):
            break
        joint = np.vstack([clusters[i], clusters[j]])
        for k in (j, i):
            del clusters[k], res[k], whole[k]
        joint_cut = cut[i] or cut[j]
        for k in (j, i):
            del cut[k]
        cut.append(joint_cut)
        keep = np.ones(len(table), dtype=bool)
        keep[[i, j]] = False
        table = table[keep][:, keep]
        clusters.append(joint)
        res.append(residual_of(joint))
        whole.append(None)
        boxes = np.vstack([boxes[keep], box(joint)])
        m = len(clusters)
        grown = np.full((m, m), np.inf)
        grown[: m - 1, : m - 1] = table
        earlier = np.arange(m - 1)
        for k in earlier[near(m - 1, earlier)].tolist():
            grown[k, m - 1] = joint_residual(k, m - 1)
        table = grown
    return clusters, cut


def centreline_groups(
    mask: np.ndarray, *, min_points: int, ridge: np.ndarray | None = None
) -> list[np.ndarray]:
    """Centre-line pixels of each connected part of a binary map.

    The centre line of a stroke is the set of its pixels where the distance to the
    background (``cv2.distanceTransform``) is a local maximum over 3 x 3; fitting on it
    rather than on a contour keeps the two sides of a thick stroke from biasing the fit.

    Returns
    -------
    list of ndarray
        ``float64[k, 2]`` point arrays (``x, y``), one per part with ``k >= min_points``.
    """
    n, labels, box = _labels(mask)
    if n <= 1:
        return []
    on = _ridge(mask)[box] if ridge is None else np.logical_and(ridge[box], mask[box])
    return _groups_of(labels, on, box, min_points)


def _labels(mask: np.ndarray) -> tuple[int, np.ndarray | None, tuple[slice, slice]]:
    """``cv2.connectedComponents`` (8-connected) of a map's bounding box of true pixels:
    ``(n, labels of the box, box)``; ``n`` is 1 and the labels ``None`` on an empty map.

    The box starts on even rows and columns: OpenCV labels the parts in the order of the
    2 x 2 blocks it scans, so the labels in the box are those of the whole map (at a
    fraction of the cost on a sparse map).
    """
    x, y, w, h = cv2.boundingRect(mask)
    if w == 0:
        return 1, None, (slice(0, 0), slice(0, 0))
    box = (slice(y & ~1, y + h), slice(x & ~1, x + w))
    n, labels = cv2.connectedComponents(mask[box], connectivity=8)
    return n, labels, box


def _groups_of(labels: np.ndarray, on: np.ndarray, box: tuple[slice, slice],
               min_points: int) -> list[np.ndarray]:
    """The groups of :func:`centreline_groups` from the labels and centre line of a map's
    box (:func:`_labels`)."""
    flat = np.flatnonzero(on)
    lab = labels.ravel()[flat]
    ys, xs = np.divmod(flat, on.shape[1])
    ys += box[0].start
    xs += box[1].start
    order = np.argsort(lab, kind="stable")
    lab, xs, ys = lab[order], xs[order], ys[order]
    bounds = np.flatnonzero(np.diff(lab)) + 1
    groups = []
    for chunk_x, chunk_y in zip(np.split(xs, bounds), np.split(ys, bounds), strict=True):
        if len(chunk_x) >= max(min_points, 5):
            groups.append(np.stack([chunk_x, chunk_y], axis=1).astype(np.float64))
    return groups


def _curve_pieces(mask: np.ndarray, min_points: int, ridge: np.ndarray | None,
                  fits) -> tuple[list[np.ndarray], list[bool]]:
    """Centre-line groups of a map's connected parts, the parts that no ellipse fits whole
    cut at their junctions (:func:`cut_at_junctions`).

    A curve touching other strokes (a wheel on a train's body, two wheels side by side,
    a wheel and its diameter) is one part with the strokes it touches; between the
    junctions it falls apart into arcs, which the join of :func:`fit_sectors` brings
    together again, and straight pieces, which no ellipse fits.  Returns the groups and
    which of them were cut.
    """
    ridge = _ridge(mask) if ridge is None else np.logical_and(ridge, mask)
    n, labels, box = _labels(mask)
    if n <= 1:
        return [], []
    groups = _groups_of(labels, ridge[box], box, min_points)
    keep, failed = [], np.zeros(n, dtype=bool)
    for g in groups:
        if fits(g) is not None:
            keep.append(g)
        else:
            x, y = int(g[0, 0]) - box[1].start, int(g[0, 1]) - box[0].start
            failed[labels[y, x]] = True
    failed[0] = False
    cut = [False] * len(keep)
    if failed.any():
        part = np.zeros(mask.shape, np.uint8)
        part[box] = np.where(failed[labels], mask[box], 0)
        more = centreline_groups(cut_at_junctions(part), min_points=min_points, ridge=ridge)
        keep += more
        cut += [True] * len(more)
    return keep, cut


def fit_sectors(
    mask: np.ndarray,
    *,
    min_points: int = 25,
    max_residual_px: float = 1.5,
    max_residual_rel: float = 0.05,
    min_axis_px: float = 6.0,
    max_axis_px: float = 1000.0,
    min_extent_deg: float = 60.0,
    full_min_deg: float = 300.0,
    bin_deg: float = 10.0,
    join_px: float = 0.5,
    ridge: np.ndarray | None = None,
    split: bool = False,
    support_px: float = 0.0,
    min_cover: float = 0.8,
    support_mask: np.ndarray | None = None,
) -> list[Sector]:
    """Elliptical sectors of the connected parts of a binary map.

    Each connected part's centre line (:func:`centreline_groups`) is fitted with an
    ellipse (the best of OpenCV's fits); the arc its points cover gives start and end.
    Nearby parts are joined, best joint fit first, while the ellipse fitted to both
    together has an RMS residual of at most ``join_px`` plus 1.5 times the smaller
    residual of the two alone, so a curve cut into pieces (where lines touching it were
    erased) gives one sector.  With ``split``, a part that no ellipse fits whole is first
    cut at its skeleton's junctions (:func:`cut_at_junctions`: wheels touching each other,
    the body or their diameter), its pieces joined as above (two pieces that each cover
    :data:`DETERMINED_DEG` of their own ellipse only when the joint fit is nearly as good,
    :data:`JOIN_RATIO`) and fitted within ``max_residual_px`` alone (no allowance
    relative to ``b``, which a straight stroke's end would pass); a piece that still fits
    nothing is split in two by 2-means (twice at most).

    Parameters
    ----------
    mask : ndarray
        ``uint8[h, w]`` binary map (dilated edges with straight segments erased).
    min_points : int
        Parts with fewer centre-line points are skipped, unless they have half as many
        and cover at least :data:`DETERMINED_DEG` of their ellipse (a small wheel).
    max_residual_px, max_residual_rel : float
        A fit is accepted when the RMS radial residual (:func:`ellipse_residual`) is at
        most ``max_residual_px + max_residual_rel * b``.
    min_axis_px, max_axis_px : float
        Accepted range of the minor and major semi-axis.
    min_extent_deg : float
        Shorter arcs are skipped (their fits are unstable), and so are nearly straight
        ones (bowing out of their chord by less than :data:`FLAT_REL` of it).
    full_min_deg : float
        Arcs at least this long are full (``Sector.full``).
    bin_deg : float
        Bin width of :func:`arc_extent`.
    join_px : float
        Residual limit of a joint fit of two parts.
    split : bool
        Split parts that fit no ellipse (only safe once straight lines are erased).
    support_px : float
        With ``ridge`` given and ``support_px > 0``, the arc's extent also counts the
        points of the fitted ellipse within ``support_px`` of the drawing (see
        :func:`supported_points`): where a line touching the curve was erased, the
        curve is still drawn (without ``split``, only inside the arc the curve's own
        points cover).  An open curve that a path of at most three straight pieces
        fits about as well is a corner, not a sector.  Each accepted fit is refined
        (twice at most) on all ``ridge`` points of ``mask`` within ``support_px`` of it,
        while the refit is accepted.  A fit is then also rejected when less than
        ``min_cover`` of the arc its points span lies on the support (so pieces of two
        different curves are not joined into one ellipse through empty space).
    min_cover : float
        See ``support_px``.
    support_mask : ndarray, optional
        More drawing to measure support on, as is, besides ``ridge`` grown by
        ``support_px``: a map of whole strokes (the closed edge band before any
        erasing), for strokes whose centre line lies between two ridges.
    ridge : ndarray, optional
        Precomputed :func:`ridge_map` of a map that contains ``mask`` (saves a distance
        transform; the centre lines are then those of that map, restricted to ``mask``).

    Returns
    -------
    list of Sector
        Before de-duplication (see :func:`merge_sectors`).
    """
    limit_rel = max_residual_rel

    support = None
    if ridge is not None and support_px > 0:
        r = math.ceil(support_px + 1.0)  # + 1: samples are rounded to pixels
        disk = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
        support = cv2.dilate(ridge.astype(np.uint8), disk) > 0
        if support_mask is not None:
            support |= support_mask > 0
        ys, xs = nonzero_yx(np.logical_and(ridge, mask))  # not on erased lines: they bias the refit
        ridge_pts = np.stack([xs, ys], axis=1).astype(np.float64)

    # one fit and residual per point array (the same arrays are asked about several
    # times: whole, as join candidates, in the main loop); arrays are kept alive so
    # that their ids stay unique
    memo: dict[int, tuple] = {}

    def fit_of(pts: np.ndarray):
        key = id(pts)
        if key not in memo:
            fit = _fit_points(pts)
            ok = np.isfinite([*fit[1], *fit[0]]).all() and min(fit[1]) > 0
            res = ellipse_residual(pts, *fit) if ok else np.inf
            memo[key] = (pts, fit, res)
        return memo[key][1], memo[key][2]

    def fits(pts: np.ndarray, limit: float | None = None):
        (center, (a, b), ang), res = fit_of(pts)
        if not np.isfinite([a, b, *center]).all() or not (min_axis_px <= b and a <= max_axis_px):
            return None
        bound = max_residual_px + limit_rel * b if limit is None else limit
        if res > bound:
            return None
        if support is not None:
            start, end = arc_extent(pts, center, (a, b), ang, bin_deg=bin_deg)
            if arc_coverage(support, center, (a, b), ang, start, end) < min_cover:
                return None
        return center, (a, b), ang

    def _residual_of(pts: np.ndarray) -> float:
        return fit_of(pts)[1]

    # pieces of one curve (split where lines were erased) are joined when a joint fit holds
    least = max(5, min_points // 3)
    if split:
        pieces, cut = _curve_pieces(mask, least, ridge, fits)
    else:
        pieces = centreline_groups(mask, min_points=least, ridge=ridge)
        cut = [False] * len(pieces)
    clusters, cut = _join_pieces(pieces, fits, _residual_of, join_px, cut)
    out: list[Sector] = []
    todo = [(pts, 0, c) for pts, c in zip(clusters, cut, strict=True)]
    while todo:
        pts, depth, was_cut = todo.pop()
        if len(pts) < max(min_points // 2, 5):
            continue
        # a piece cut out of a larger part may hold a straight stroke's end: the
        # relative allowance for a wobbly pen would pass it
        fit = fits(pts, max_residual_px if was_cut else None)
        if fit is None:
            # two curves touching (wheels side by side) form one part: split it in two
            if split and depth < 2 and len(pts) >= 2 * min_points:
                todo.extend((half, depth + 1, was_cut) for half in _two_means(pts))
            continue
        center, (a, b), ang = fit
        if len(pts) < min_points:
            # a small wheel has fewer points than min_points: enough when they cover
            # half of their ellipse or more
            r0, r1 = arc_extent(pts, center, (a, b), ang, bin_deg=bin_deg)
            if r1 - r0 < DETERMINED_DEG:
                continue
        raw = pts
        if support is not None:
            pts, (center, (a, b), ang) = _refine(pts, fit, ridge_pts, support_px, fits)
            extra = supported_points(support, center, (a, b), ang)
            if not split:
                extra = _inside_arc(extra, pts, center, (a, b), ang, bin_deg)
            pts = np.vstack([pts, extra])
        start, end = arc_extent(pts, center, (a, b), ang, bin_deg=bin_deg)
        if end - start < min_extent_deg or _flat(center, (a, b), ang, start, end):
            continue
        # the drawing's own points decide polygon or polyline: grown by the support, a
        # corner of a small square can come round to a full arc
        r0, r1 = arc_extent(raw, center, (a, b), ang, bin_deg=bin_deg)
        closed = min(end - start, r1 - r0) >= _CLOSED_DEG
        if closed and _polygon(raw, center, (a, b), ang):
            continue
        if support is not None and not closed and _polyline(raw, center, (a, b), ang):
            continue
        full = end - start >= full_min_deg
        out.append(Sector(center, (a, b), ang, start, end, full))
    return out


def _inside_arc(extra: np.ndarray, pts: np.ndarray, center, axes, angle: float,
                bin_deg: float) -> np.ndarray:
    """The points of ``extra`` within the arc that ``pts`` cover (see :func:`arc_extent`).

    A curve fitted whole (nothing erased) needs its drawing's support only across its
    own gaps: past its ends the ellipse runs along the lines that leave it there (the
    sides of a cylinder or a cone), and the arc would grow onto them and be erased with
    them.
    """
    if len(extra) == 0:
        return extra
    start, end = arc_extent(pts, center, axes, angle, bin_deg=bin_deg)
    f = _to_frame(extra, center, angle)
    t = np.degrees(np.arctan2(f[:, 1] / axes[1], f[:, 0] / axes[0])) % 360.0
    return extra[(t - start) % 360.0 <= end - start]


#: an arc bowing out of its chord by less than this share of the chord is a line
FLAT_REL = 0.08


def _flat(center, axes, angle: float, start: float, end: float) -> bool:
    """Whether the arc from ``start`` to ``end`` is nearly straight: its largest distance
    from its chord below :data:`FLAT_REL` times the chord (a wobbly or slightly bowed
    stroke that a huge ellipse fits)."""
    pts = Sector(center, axes, angle, start, end, False).arc_points(33)
    d = pts[-1] - pts[0]
    chord = float(np.hypot(*d))
    if chord < 1e-9:
        return False
    off = np.abs((pts[:, 0] - pts[0, 0]) * d[1] - (pts[:, 1] - pts[0, 1]) * d[0]) / chord
    return float(off.max()) < FLAT_REL * chord


#: curves covering at least this arc are checked for being polygons (:func:`_polygon`)
_CLOSED_DEG = 270.0
#: a closed curve is a polygon when its points lie at most this many times as far from
#: a polygon of at most 5 sides as from the fitted ellipse (drawn ellipses: 5 and more;
#: small squares that an ellipse fits within its residual bound: about 1 and less)
POLYGON_RATIO = 1.5


def _polygon(pts: np.ndarray, center, axes, angle: float) -> bool:
    """Whether a closed curve's points are a polygon's outline: the Douglas-Peucker
    polygon of their convex hull (tolerance 5 % of its perimeter) has 3 to 5 vertices and
    the RMS distance of the points from its sides is under :data:`POLYGON_RATIO` times
    their RMS distance from the ellipse."""
    hull = cv2.convexHull(pts.astype(np.float32))
    poly = cv2.approxPolyDP(hull, 0.05 * cv2.arcLength(hull, True), True).reshape(-1, 2)
    if not 3 <= len(poly) <= 5:
        return False
    p0 = poly.astype(np.float64)
    return _nearer_to_pieces(pts, p0, np.roll(p0, -1, axis=0) - p0, center, axes, angle)


def _nearer_to_pieces(pts: np.ndarray, p0: np.ndarray, d: np.ndarray, center, axes,
                      angle: float) -> bool:
    """Whether the RMS distance of ``pts`` from the straight pieces ``p0 + s d`` (``s``
    in ``[0, 1]``) is under :data:`POLYGON_RATIO` times their RMS distance from the
    ellipse."""
    rel = pts[:, None, :] - p0[None, :, :]
    s = np.clip((rel * d).sum(axis=2) / np.maximum((d * d).sum(axis=1), 1e-12), 0.0, 1.0)
    gap = rel - s[..., None] * d[None, :, :]
    to_pieces = np.sqrt(np.mean(np.min((gap ** 2).sum(axis=2), axis=1)))
    to_ellipse = np.sqrt(np.mean(_point_distance(pts, center, axes, angle) ** 2))
    return bool(to_pieces < POLYGON_RATIO * to_ellipse)


#: an open curve is a corner when its points, ordered along the fitted ellipse, lie at
#: most :data:`POLYGON_RATIO` times as far from a path of at most this many straight
#: pieces (Douglas-Peucker, tolerance 5 % of the path's length) as from the ellipse
_OPEN_PIECES = 3
#: ... where the ordered points jump by more than this share of the ellipse's perimeter,
#: the path breaks into runs, each with at most :data:`_OPEN_PIECES` pieces (strokes of
#: a small square on either side of a junction, which one ellipse fits)
_RUN_GAP_REL = 0.15


def _polyline(pts: np.ndarray, center, axes, angle: float) -> bool:
    """Whether an open curve's points are a corner of straight strokes rather than an arc
    (an L or a hooked stroke end that an ellipse fits within its residual bound)."""
    f = _to_frame(pts, center, angle)
    t = np.arctan2(f[:, 1] / axes[1], f[:, 0] / axes[0])
    gap = np.diff(np.sort(t), append=np.sort(t)[0] + 2 * np.pi)
    # start the ordering after the largest angular gap (the arc's missing part)
    t0 = np.sort(t)[int(np.argmax(gap))]
    order = np.argsort(np.mod(t - t0 - 1e-9, 2 * np.pi))
    path = pts[order]
    jump = np.hypot(*np.diff(path, axis=0).T)
    perimeter = math.pi * (axes[0] + axes[1])
    breaks = np.flatnonzero(jump > max(4.0, _RUN_GAP_REL * perimeter)) + 1
    starts, ends = [], []
    for run in np.split(path, breaks):
        if len(run) < 2:
            continue
        curve = run.astype(np.float32).reshape(-1, 1, 2)
        poly = cv2.approxPolyDP(curve, 0.05 * cv2.arcLength(curve, False), False)
        poly = poly.reshape(-1, 2).astype(np.float64)
        if len(poly) - 1 > _OPEN_PIECES:
            return False
        starts.append(poly[:-1])
        ends.append(poly[1:])
    if sum(len(q) for q in starts) < 2:
        return False
    p0 = np.vstack(starts)
    return _nearer_to_pieces(pts, p0, np.vstack(ends) - p0, center, axes, angle)


def _point_distance(points: np.ndarray, center, axes, angle: float) -> np.ndarray:
    """Sampson distance of each point from an ellipse (see :func:`ellipse_residual`)."""
    a, b = axes
    f = _to_frame(points, center, angle)
    value = (f[:, 0] / a) ** 2 + (f[:, 1] / b) ** 2 - 1.0
    grad = np.hypot(2.0 * f[:, 0] / a**2, 2.0 * f[:, 1] / b**2)
    return np.abs(value) / np.maximum(grad, 1e-12)


def _refine(pts: np.ndarray, fit, ridge_pts: np.ndarray, tol_px: float, fits, rounds: int = 2):
    """Refit an ellipse on every centre-line point within ``tol_px`` of it.

    Where lines touching a curve were erased, the fit saw only part of the curve; the
    drawing's centre line near the fitted ellipse restores the rest.  A refit replaces
    the fit only when ``fits`` accepts it.
    """
    center, (a, b), _ = fit
    for _ in range(rounds):
        lo = np.asarray(center) - a - tol_px
        hi = np.asarray(center) + a + tol_px
        box = ridge_pts[((ridge_pts >= lo) & (ridge_pts <= hi)).all(axis=1)]
        if len(box) == 0:
            break
        near = box[_point_distance(box, *fit) <= tol_px]
        if len(near) <= len(pts):
            break
        refit = fits(near)
        if refit is None:
            break
        pts, fit = near, refit
        center, (a, b), _ = fit
    return pts, fit


def supported_points(support: np.ndarray, center, axes, angle: float) -> np.ndarray:
    """Points of an ellipse that fall on a binary support map.

    The ellipse is sampled about every pixel of its perimeter (at least every degree
    of the parametric angle); the samples inside the image where ``support`` is true
    are returned.

    Parameters
    ----------
    support : ndarray
        ``bool[h, w]``.
    center, axes, angle
        The ellipse in ``cv2.ellipse``'s convention (semi-axes, degrees).

    Returns
    -------
    ndarray
        ``float64[k, 2]`` points ``x, y``.
    """
    a, b = axes
    n = max(360, math.ceil(2.0 * math.pi * max(a, b)))
    t = np.linspace(0.0, 2.0 * math.pi, n, endpoint=False)
    r = math.radians(angle)
    c, s = math.cos(r), math.sin(r)
    x = center[0] + a * np.cos(t) * c - b * np.sin(t) * s
    y = center[1] + a * np.cos(t) * s + b * np.sin(t) * c
    xi, yi = np.rint(x).astype(int), np.rint(y).astype(int)
    h, w = support.shape
    inside = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
    on = np.zeros(n, dtype=bool)
    on[inside] = support[yi[inside], xi[inside]]
    return np.stack([x[on], y[on]], axis=1)


def arc_coverage(
    support: np.ndarray, center, axes, angle: float, start: float, end: float
) -> float:
    """Fraction of an elliptical arc that lies on a binary support map.

    The arc from ``start`` to ``end`` (parametric degrees, ``cv2.ellipse``'s
    convention) is sampled about every pixel; returns the fraction of samples inside
    the image where ``support`` is true (0 for an empty arc).
    """
    a, b = axes
    span = math.radians(max(0.0, end - start))
    n = max(8, math.ceil(span * max(a, b)))
    t = math.radians(start) + np.linspace(0.0, span, n)
    r = math.radians(angle)
    c, s = math.cos(r), math.sin(r)
    xi = np.rint(center[0] + a * np.cos(t) * c - b * np.sin(t) * s).astype(int)
    yi = np.rint(center[1] + a * np.cos(t) * s + b * np.sin(t) * c).astype(int)
    h, w = support.shape
    inside = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
    if span == 0:
        return 0.0
    return float(support[yi[inside], xi[inside]].sum() / n)


def _two_means(points: np.ndarray, iterations: int = 8) -> list[np.ndarray]:
    """Split points into two groups by 2-means, started from two far-apart points."""
    first = points[np.argmax(np.linalg.norm(points - points.mean(axis=0), axis=1))]
    second = points[np.argmax(np.linalg.norm(points - first, axis=1))]
    centres = np.array([first, second])
    for _ in range(iterations):
        d = np.linalg.norm(points[:, None, :] - centres[None, :, :], axis=2)
        label = np.argmin(d, axis=1)
        if label.min() == label.max():
            return [points]
        centres = np.array([points[label == k].mean(axis=0) for k in (0, 1)])
    return [points[label == 0], points[label == 1]]


def merge_sectors(sectors: list[Sector], *, center_px: float = 6.0, axes_rel: float = 0.2):
    """Merge sectors that are one curve found twice (both sides of a stroke, or fit + circle).

    Two sectors are the same when their centres are within
    ``max(center_px, 0.1 * a)`` and both semi-axes differ by at most
    ``max(center_px, axes_rel * a)``; the one covering the longer arc is kept.

    Returns
    -------
    list of Sector
    """
    kept: list[Sector] = []
    for s in sorted(sectors, key=lambda s: -s.extent):
        for k in kept:
            tol = max(center_px, 0.1 * k.axes[0])
            atol = max(center_px, axes_rel * k.axes[0])
            if (
                math.dist(s.center, k.center) <= tol
                and abs(s.axes[0] - k.axes[0]) <= atol
                and abs(s.axes[1] - k.axes[1]) <= atol
            ):
                break
        else:
            kept.append(s)
    return kept


def split_at_diameters(sectors: list[Sector], segments: np.ndarray, *, tol_px: float,
                       round_ratio: float = 0.8, full_deg: float = 300.0,
                       support: np.ndarray | None = None) -> list[Sector]:
    """Round full sectors cut by a diameter, each read as its two half sectors.

    A circle split by a diameter into two semicircular sectors (a train's wheel drawn
    as the thesis's ``cylinderSectors``) is one closed curve to the fitters.  A
    segment is a diameter of a round (minor/major at least ``round_ratio``) sector
    covering at least ``full_deg`` when the sector's centre lies within
    ``max(tol_px, 0.1 a)`` of the segment's line and its two ends lie on opposite sides
    of the centre, inside the curve grown by a quarter of its radius, one of them
    within that quarter of the curve (a diameter drawn short at one end).  Such a sector is
    replaced by the two halves on either side of the diameter (``full=False``).  With
    ``support`` (the drawing's strokes), a diameter too short for the line finder counts
    as well: a chord through the centre lying on the drawing along
    :data:`DIAMETER_COVER` of its inner part (to :data:`DIAMETER_REACH` of the radius
    on either side, shifted sideways by up to ``min(tol_px, max(2, 0.1 r))``), while the
    chord across it is not (a filled or crossed disk).

    Parameters
    ----------
    sectors : list of Sector
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    tol_px : float
        Smallest distance allowed between the centre and the diameter's line.
    round_ratio, full_deg : float
        What counts as a round and a full sector.
    support : ndarray, optional
        ``uint8`` or ``bool[h, w]`` map of the drawn strokes.

    Returns
    -------
    list of Sector
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if not len(segs) and support is None:
        return list(sectors)
    out: list[Sector] = []
    for s in sectors:
        a, b = s.axes
        diameter = None
        if b >= round_ratio * a and s.extent >= full_deg and len(segs):
            c = np.asarray(s.center, dtype=np.float64)
            p, q = segs[:, :2] - c, segs[:, 2:] - c
            d = q - p
            length = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-12)
            off = np.abs(p[:, 0] * d[:, 1] - p[:, 1] * d[:, 0]) / length
            rp, rq = np.hypot(p[:, 0], p[:, 1]), np.hypot(q[:, 0], q[:, 1])
            r = (a + b) / 2
            ok = ((off <= max(tol_px, 0.1 * r)) & (np.maximum(rp, rq) >= 0.75 * r)
                  & (np.maximum(rp, rq) <= 1.25 * r) & ((p * q).sum(axis=1) < 0))
            if ok.any():
                diameter = d[int(np.argmax(np.where(ok, length, -1.0)))]
        if diameter is None and support is not None and b >= round_ratio * a \
                and s.extent >= full_deg:
            diameter = _drawn_diameter(support, s, min(tol_px, max(2.0, 0.1 * (a + b) / 2)))
        if diameter is None:
            out.append(s)
            continue
        t0 = (math.degrees(math.atan2(diameter[1], diameter[0])) - s.angle) % 180.0
        out += [Sector(s.center, s.axes, s.angle, t0, t0 + 180.0, False),
                Sector(s.center, s.axes, s.angle, t0 + 180.0, t0 + 360.0, False)]
    return out


#: a drawn diameter lies on the strokes along at least this share of its inner part ...
DIAMETER_COVER = 0.9
#: ... which reaches this share of the radius from the centre on either side (the
#: rest runs into the rim's stroke)
DIAMETER_REACH = 0.75


def _chord_cover(support: np.ndarray, centre: np.ndarray, units: np.ndarray, reach: float,
                 offset_px: float = 0.0) -> np.ndarray:
    """For each unit direction ``u`` (rows of ``units``), the largest share on ``support``
    of a chord ``centre + s n + t u``, ``|t| <= reach``, over offsets ``s`` (whole pixels
    up to ``offset_px``) along the normal ``n``: the centre line of a stroke drawn as its
    two edges (a filled drawing) lies between them."""
    n = max(8, math.ceil(2.0 * reach))
    t = np.linspace(-reach, reach, n)
    units = np.asarray(units, dtype=np.float64).reshape(-1, 2)
    normals = np.stack([-units[:, 1], units[:, 0]], axis=1)
    offs = np.arange(-math.floor(offset_px), math.floor(offset_px) + 1, dtype=np.float64)
    # [direction, offset, sample]
    x = (centre[0] + offs[None, :, None] * normals[:, None, None, 0]
         + t[None, None, :] * units[:, None, None, 0])
    y = (centre[1] + offs[None, :, None] * normals[:, None, None, 1]
         + t[None, None, :] * units[:, None, None, 1])
    xi, yi = np.rint(x).astype(int), np.rint(y).astype(int)
    h, w = support.shape
    inside = (xi >= 0) & (xi < w) & (yi >= 0) & (yi < h)
    on = np.zeros(xi.shape, dtype=bool)
    on[inside] = support[yi[inside], xi[inside]] > 0
    return on.sum(axis=2).max(axis=1) / n


def _drawn_diameter(support: np.ndarray, s: Sector, tol_px: float) -> np.ndarray | None:
    """Direction of a diameter drawn across a round sector (see
    :func:`split_at_diameters`; offsets up to ``tol_px``), or ``None``."""
    centre = np.asarray(s.center, dtype=np.float64)
    reach = DIAMETER_REACH * min(s.axes)
    step = 2
    rad = np.radians(np.arange(0, 180, step))
    units = np.stack([np.cos(rad), np.sin(rad)], axis=1)
    covers = _chord_cover(support, centre, units, reach, tol_px)
    k = int(np.argmax(covers))
    if covers[k] < DIAMETER_COVER:
        return None
    # a stroke wider than one direction's chord: the middle of the directions as good
    good = covers >= covers[k] - 0.02
    lo = hi = 0
    while lo < len(units) // 2 and good[(k - lo - 1) % len(units)]:
        lo += 1
    while hi < len(units) // 2 and good[(k + hi + 1) % len(units)]:
        hi += 1
    r = math.radians(step * (k + (hi - lo) / 2.0))
    best = np.array([math.cos(r), math.sin(r)])
    across = np.array([-best[1], best[0]])
    if _chord_cover(support, centre, across, reach, tol_px)[0] >= 0.5:
        return None
    return best


def erase_sectors(mask: np.ndarray, sectors: list[Sector], *, thickness: int) -> np.ndarray:
    """Copy of a binary map with each sector's arc drawn over in black, ``thickness`` wide."""
    out = mask.copy()
    for s in sectors:
        pts = np.rint(s.arc_points(n=max(16, int(s.extent / 3)))).astype(np.int32)
        cv2.polylines(out, [pts.reshape(-1, 1, 2)], isClosed=False, color=0, thickness=thickness)
    return out


def lines_on_sectors(segments: np.ndarray, sectors: list[Sector], *, tol_px: float) -> np.ndarray:
    """Which segments lie along a sector's ellipse (chords of a found curve).

    A segment lies on an ellipse when 9 points spread evenly along it are all within
    ``tol_px`` of the ellipse (Sampson distance, :func:`ellipse_residual`).

    Returns
    -------
    ndarray
        ``bool[n]``.
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    out = np.zeros(len(segs), dtype=bool)
    w = np.linspace(0.0, 1.0, 9)[:, None]
    for i, (x1, y1, x2, y2) in enumerate(segs):
        pts = (1 - w) * np.array([x1, y1]) + w * np.array([x2, y2])
        for s in sectors:
            f = _to_frame(pts, s.center, s.angle)
            a, b = s.axes
            value = (f[:, 0] / a) ** 2 + (f[:, 1] / b) ** 2 - 1.0
            grad = np.hypot(2.0 * f[:, 0] / a**2, 2.0 * f[:, 1] / b**2)
            if (np.abs(value) / np.maximum(grad, 1e-12)).max() <= tol_px:
                out[i] = True
                break
    return out


def snap_to_sectors(
    segments: np.ndarray, sectors: list[Sector], *, reach_px: float, tol_px: float
) -> np.ndarray:
    """Move segment ends that meet a sector at its major-axis vertex onto that vertex.

    Straight edges joined to a curve at the ends of its major axis (a cylinder's sides,
    tangent to its end ellipses there) are lengthened along the curve by line
    detection.  An end within ``reach_px`` of a sector's vertex
    (:meth:`~hmlv.vision.geometry.Sector.vertices`), with the vertex within ``tol_px``
    of the segment's line, moves along the line to the vertex's projection (the
    nearest such vertex wins).  A move that would leave less than half the segment is
    not made.

    Parameters
    ----------
    segments : ndarray
        ``float[n, 4]``.
    sectors : list of Sector
    reach_px, tol_px : float
        See above.

    Returns
    -------
    ndarray
        ``float64[n, 4]``, the same segments with snapped ends.
    """
    segs = np.array(segments, dtype=np.float64).reshape(-1, 4)
    if not sectors or not len(segs):
        return segs
    vertices = np.vstack([s.vertices() for s in sectors])
    for i in range(len(segs)):
        p1, p2 = segs[i, :2].copy(), segs[i, 2:].copy()
        length = float(np.hypot(*(p2 - p1)))
        if length <= 0:
            continue
        u = (p2 - p1) / length
        rel = vertices - p1
        off = np.abs(rel @ np.array([-u[1], u[0]]))
        t = rel @ u
        ends = [0.0, length]
        for k, end in enumerate((p1, p2)):
            dist = np.hypot(*(vertices - end).T)
            ok = (dist <= reach_px) & (off <= tol_px)
            if ok.any():
                ends[k] = float(t[ok][np.argmin(dist[ok])])
        if ends[1] - ends[0] >= 0.5 * length:
            segs[i, :2] = p1 + ends[0] * u
            segs[i, 2:] = p1 + ends[1] * u
    return segs


def halves_on_line_ends(sectors: list[Sector], segments: np.ndarray, *, reach_px: float,
                        max_residual_px: float, max_residual_rel: float,
                        ridge: np.ndarray | None = None) -> list[Sector]:
    """Partial sectors refitted as half ellipses ending where two lines end.

    A half ellipse drawn without its back (a cylinder's bottom, a cone's front base)
    ends at its major-axis vertices, where the side lines end; a free fit of half an
    ellipse is poorly held along its chord (and a broken one fits only a piece), so its
    vertices miss the lines.  Each pair of ends of two different segments inside the
    sector's ellipse grown by ``reach_px`` (and its major axis doubled) is tried as the
    major axis: the two segments must leave it on the side away from the arc, at
    :data:`SIDE_MIN_DEG` or more, the arc must
    lie on one side of it and within its span, the least-squares minor semi-axis ``b``
    must be the shorter one, and the arc's RMS distance from that half ellipse at most
    ``max_residual_px + max_residual_rel * b``.  The best fitting pair's half ellipse
    replaces the sector.

    With ``ridge`` (the drawing's centre lines), the half ellipse is first fitted on the
    drawing itself: its centre-line points farther than ``reach_px / 8`` from every
    segment, within the chord's span on the side where
    most of them lie (the bulge; the lines must leave on the other), from 1 px off the
    chord to ``a`` away.  The vertices may slide back along the two lines (up to
    :data:`SLIDE_REL` of the shorter), to where the half fits those points best: sides
    tangent to the curve at its vertices are found running on along it.  With the
    drawing along the half (within ``max_residual_px``) the points must cover
    :data:`HALF_COVER` of the half ellipse's parameter range, and the points it was
    fitted on lie within the same residual bound.  A free fit of the bulge alone (its
    ends erased with the lines) can be far off, and its arc then is no guide.

    Parameters
    ----------
    sectors : list of Sector
    segments : ndarray
        ``float[n, 4]`` rows ``x1, y1, x2, y2``.
    reach_px, max_residual_px, max_residual_rel : float
        See above.
    ridge : ndarray, optional
        ``bool[h, w]`` centre-line map of the drawing (:func:`ridge_map`).

    Returns
    -------
    list of Sector
        The same sectors, in order, some refitted (half arcs from vertex to vertex).
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if not len(segs):
        return list(sectors)
    ends = np.vstack([segs[:, :2], segs[:, 2:]])
    away = np.vstack([segs[:, 2:] - segs[:, :2], segs[:, :2] - segs[:, 2:]])
    owner = np.concatenate([np.arange(len(segs)), np.arange(len(segs))])
    out = []
    for sec in sectors:
        if not sec.full:
            drawn = whole = None
            if ridge is not None:
                r = 2.0 * sec.axes[0] + reach_px
                x0, y0 = (max(0, math.floor(c - r)) for c in sec.center)
                x1, y1 = (math.ceil(c + r) + 1 for c in sec.center)
                ys, xs = nonzero_yx(ridge[y0:y1, x0:x1])
                drawn = whole = np.stack([xs + x0, ys + y0], axis=1).astype(np.float64)
                # the lines' own strokes are no part of the curve
                for seg in segs:
                    if len(drawn):
                        drawn = drawn[_segment_distance(drawn, seg) > reach_px / 8.0]
            half = _half_on_ends(sec, ends, away, owner, reach_px, max_residual_px,
                                 max_residual_rel, drawn, whole)
            if half is not None:
                center, axes, angle, arc = half
                start, end = arc_extent(arc, center, axes, angle, bin_deg=1.0)
                sec = Sector(center, axes, angle, start, end, False)
        out.append(sec)
    return out


def extend_by_chords(sectors: list[Sector], segments: np.ndarray, ridge: np.ndarray, *,
                     strip_px: float, max_residual_px: float, max_residual_rel: float,
                     full_min_deg: float = 300.0, bin_deg: float = 10.0,
                     rounds: int = 2) -> tuple[list[Sector], np.ndarray]:
    """Open sectors refitted with the segments that are flat stretches of their curve.

    A wobbly curve's flatter stretch (the front of a hand-drawn cylinder's top) is
    found as a line and erased before the curves are fitted, so the sector covers only
    the rest and its ellipse is off.  For each open sector covering at least
    :data:`DETERMINED_DEG` (its own points hold its ellipse), a segment with both ends
    inside its ellipse grown by :data:`EXTEND_GROW` is tried: its centre-line points
    (within ``strip_px`` of it) and the sector's own (within ``strip_px`` of its arc)
    are fitted together (:func:`fit_ellipse`'s three fits, the best).  The fit is kept
    when its major semi-axis and its centre are within :data:`EXTEND_GROW` of ``a`` of
    the sector's, its RMS residual, and the segment's points' alone, are at most
    ``max_residual_px + max_residual_rel * b`` and the arc the points cover (with the
    drawing within :data:`EXTEND_ON_REL` of ``strip_px`` of the new ellipse) grows by
    :data:`EXTEND_MIN_DEG` or more; the best such segment is taken (``rounds`` times at
    most per sector) and is no line any more.

    Returns
    -------
    (list of Sector, ndarray)
        The sectors (refitted ones in place; ``full`` when they cover ``full_min_deg``)
        and ``bool[n]``, the segments taken into them.
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    taken = np.zeros(len(segs), dtype=bool)
    if not len(segs):
        return list(sectors), taken
    ys, xs = nonzero_yx(ridge)
    points = np.stack([xs, ys], axis=1).astype(np.float64)
    out = []
    for sec in sectors:
        for _ in range(rounds):
            if sec.full or sec.extent < DETERMINED_DEG:
                break
            grown = _extended(sec, segs, taken, points, strip_px, max_residual_px,
                              max_residual_rel, bin_deg)
            if grown is None:
                break
            k, (center, axes, angle), start, end = grown
            taken[k] = True
            sec = Sector(center, axes, angle, start, end, end - start >= full_min_deg)
        out.append(sec)
    return out, taken


#: see :func:`extend_by_chords`: segment ends must lie inside the sector's ellipse with
#: both semi-axes grown by this share, and the joint fit's major semi-axis and centre
#: stay within this share of ``a`` of the sector's ...
EXTEND_GROW = 0.3
#: ... and the joint fit's arc must be this many degrees longer than the sector's;
#: the arc counts the drawing within this share of ``strip_px`` of the new ellipse
EXTEND_MIN_DEG, EXTEND_ON_REL = 20.0, 0.4


def _extended(sec: Sector, segs: np.ndarray, taken: np.ndarray, points: np.ndarray,
              strip_px: float, max_residual_px: float, max_residual_rel: float,
              bin_deg: float):
    """``(segment, fit, start, end)`` of the best segment of :func:`extend_by_chords` for
    one sector, or ``None``."""
    a, b = sec.axes
    reach = (1.0 + EXTEND_GROW) * a + strip_px
    near = points[(np.abs(points - np.asarray(sec.center)) <= reach).all(axis=1)]
    if len(near) < 10:
        return None
    f = _to_frame(near, sec.center, sec.angle)
    t = np.degrees(np.arctan2(f[:, 1] / b, f[:, 0] / a)) % 360.0
    own = near[(_point_distance(near, sec.center, sec.axes, sec.angle) <= strip_px)
               & ((t - sec.start) % 360.0 <= sec.extent)]
    if len(own) < 10:
        return None
    ends = _to_frame(np.vstack([segs[:, :2], segs[:, 2:]]), sec.center, sec.angle)
    inside = ((ends[:, 0] / ((1.0 + EXTEND_GROW) * a)) ** 2
              + (ends[:, 1] / ((1.0 + EXTEND_GROW) * b)) ** 2 <= 1.0)
    candidates = np.flatnonzero(inside[: len(segs)] & inside[len(segs):] & ~taken)
    best, best_res = None, np.inf
    for k in candidates.tolist():
        mine = near[_segment_distance(near, segs[k]) <= strip_px]
        if len(mine) < 5:
            continue
        joint = np.unique(np.vstack([own, mine]), axis=0)
        fit = _fit_points(joint)
        center, (fa, fb), angle = fit
        if not np.isfinite([fa, fb, *center]).all() or fb <= 0:
            continue
        if abs(fa - a) > EXTEND_GROW * a or math.dist(center, sec.center) > EXTEND_GROW * a:
            continue   # another curve, not this one's missing stretch
        bound = max_residual_px + max_residual_rel * fb
        res = ellipse_residual(joint, *fit)
        if res > bound or ellipse_residual(mine, *fit) > bound or res >= best_res:
            continue
        # the arc: the joint points and the drawing along the new ellipse
        on = near[_point_distance(near, *fit) <= EXTEND_ON_REL * strip_px]
        start, end = arc_extent(np.vstack([joint, on]), *fit, bin_deg=bin_deg)
        if end - start < sec.extent + EXTEND_MIN_DEG:
            continue
        best, best_res = (k, fit, start, end), res
    return best


def closing_halves(sectors: list[Sector], segments: np.ndarray, ridge: np.ndarray, *,
                   reach_px: float, max_residual_px: float, max_residual_rel: float,
                   min_axis_px: float) -> list[Sector]:
    """Half ellipses that close two lines where no sector does: new sectors.

    A cylinder's bottom or a cone's base whose curve was lost (cut short where the
    lines that run smoothly into it were erased, then read as short lines) still lies
    on the drawing between the two lines' ends.  Each pair of ends of two different
    segments, the lines leaving the chord between them steeply on one side
    (:data:`SIDE_MIN_DEG`) and towards each other or in parallel, at angles with the
    chord within :data:`MIRROR_DEG` of each other (the sides of a cone or a cylinder
    are mirror images about the curve's minor axis), each line at least
    :data:`SIDE_MIN_REL` of the chord long (of these, the :data:`MAX_PAIRS` most nearly
    mirrored pairs), the chord at least
    ``2 min_axis_px`` long and no segment lying along it, no other segment of
    :data:`CORNER_REL` of the chord or longer within ``reach_px / 8`` of an end (a
    corner) and no sector's two vertices
    on the lines by the ends already, is tried as in :func:`halves_on_line_ends`
    (:func:`_half_on_drawing`) on the centre-line points of ``ridge`` off the two lines
    (farther than ``reach_px / 8``).  A half is kept when its minor semi-axis is at least
    ``min_axis_px`` and :data:`FLAT_REL` of the chord, and the RMS distance of its points
    at most ``max_residual_px + max_residual_rel * b``; of the halves sharing an end,
    the best fitting.  Halves that :func:`merge_sectors` would take for a sector found
    already, or whose other half lies on the drawing (within ``reach_px / 8``) along
    :data:`BACK_COVER` of it, are left out.

    Returns
    -------
    list of Sector
        The new half sectors (``full=False``).
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if len(segs) < 2:
        return []
    ends = np.vstack([segs[:, :2], segs[:, 2:]])
    away = np.vstack([segs[:, 2:] - segs[:, :2], segs[:, :2] - segs[:, 2:]])
    owner = np.concatenate([np.arange(len(segs)), np.arange(len(segs))])
    tol = reach_px / 8.0
    vertices = [sec.vertices() for sec in sectors]
    ys, xs = nonzero_yx(ridge)
    points = np.stack([xs, ys], axis=1).astype(np.float64)
    r = max(1, math.ceil(tol))
    support = cv2.dilate(ridge.astype(np.uint8), np.ones((2 * r + 1, 2 * r + 1), np.uint8)) > 0
    corner = _corner_length(ends, owner, segs, tol)
    i, j = np.triu_indices(len(ends), k=1)
    chord = ends[j] - ends[i]
    span = np.hypot(chord[:, 0], chord[:, 1])
    length = np.hypot(away[:, 0], away[:, 1])
    keep = (owner[i] != owner[j]) & (span >= 2.0 * min_axis_px)
    # a cone's side is at least half its base; a cylinder's seldom much shorter
    keep &= np.minimum(length[i], length[j]) >= SIDE_MIN_REL * span
    keep &= np.maximum(corner[i], corner[j]) < CORNER_REL * span
    keep &= (away[i] * away[j]).sum(axis=1) > 0.0        # parallel or converging
    normal = np.stack([-chord[:, 1], chord[:, 0]], axis=1) / np.maximum(span, 1e-12)[:, None]
    si, sj = (away[i] * normal).sum(axis=1), (away[j] * normal).sum(axis=1)
    steep = math.sin(math.radians(SIDE_MIN_DEG))
    li = np.maximum(np.hypot(away[i, 0], away[i, 1]), 1e-12)
    lj = np.maximum(np.hypot(away[j, 0], away[j, 1]), 1e-12)
    keep &= (si * sj > 0) & (np.abs(si) / li >= steep) & (np.abs(sj) / lj >= steep)
    # a cone's or cylinder's sides lie symmetric about the curve's minor axis (where
    # their axis projects): equal angles with the chord, within MIRROR_DEG
    along = (chord / np.maximum(span, 1e-12)[:, None])
    ci, cj = (away[i] * along).sum(axis=1) / li, -(away[j] * along).sum(axis=1) / lj
    mirror = np.abs(np.degrees(np.arccos(np.clip(ci, -1.0, 1.0))
                               - np.arccos(np.clip(cj, -1.0, 1.0))))
    keep &= mirror <= MIRROR_DEG
    # the most nearly mirrored pairs first, MAX_PAIRS at most (a noisy view holds many
    # short strokes; each pair tried costs a fit)
    tried = np.flatnonzero(keep)
    tried = tried[np.argsort(mirror[tried], kind="stable")][:MAX_PAIRS]
    found = []
    for m in tried.tolist():
        p1, p2 = ends[i[m]], ends[j[m]]
        lines = segs[[owner[i[m]], owner[j[m]]]]
        if any(_on_lines(v, p1, p2, lines, reach_px, tol) for v in vertices):
            continue
        if _segment_along(segs, p1, p2, tol):
            continue
        a = span[m] / 2.0
        mid = (p1 + p2) / 2.0
        near = points[(np.abs(points - mid) <= 2.0 * a + 2.0).all(axis=1)]
        if len(near) < 8:
            continue
        whole = near
        for k in (owner[i[m]], owner[j[m]]):
            near = near[_segment_distance(near, segs[k]) > tol]
        half = _half_on_drawing(near, p1, p2, away[[i[m], j[m]]], whole, max_residual_px)
        if half is None:
            continue
        fit, arc, fitted = half
        b = fit[1][1]
        if b < max(min_axis_px, FLAT_REL * 2.0 * fit[1][0]):
            continue
        res = float(np.sqrt(np.mean(_point_distance(fitted, *fit) ** 2)))
        if res <= max_residual_px + max_residual_rel * b and not _polyline(fitted, *fit):
            found.append((res, i[m], j[m], fit, arc))
    out, used = [], set()
    for _, e1, e2, fit, arc in sorted(found, key=lambda q: q[0]):
        if e1 in used or e2 in used:
            continue
        used |= {e1, e2}
        start, end = arc_extent(arc, *fit, bin_deg=1.0)
        half = Sector(fit[0], fit[1], fit[2], start, end, False)
        # a curve found already (a wheel's circle touched by two lines) is no new half,
        # and neither is one whose back is drawn too (a closed curve)
        back = arc_coverage(support, fit[0], fit[1], fit[2], end, start + 360.0)
        if back < BACK_COVER and len(merge_sectors([*sectors, half])) > len(sectors):
            out.append(half)
    return out


#: the two lines of a closing half (:func:`closing_halves`) are each at least this share
#: of its chord long ...
SIDE_MIN_REL = 0.3
#: ... and make angles with its chord that differ by at most this many degrees
MIRROR_DEG = 20.0
#: at most this many pairs of line ends are tried (:func:`closing_halves`)
MAX_PAIRS = 48
#: a closing half (:func:`closing_halves`) whose other half lies on the drawing along
#: this share of it or more is part of a closed curve
BACK_COVER = 0.5


#: a line end where another segment at least this share of the chord long meets the
#: line is a corner (a square's, a triangle's), closed by that segment
CORNER_REL = 0.75


def _corner_length(ends: np.ndarray, owner: np.ndarray, segs: np.ndarray,
                   tol: float) -> np.ndarray:
    """For each line end, the length of the longest other segment within ``tol`` of it
    (0 where none is), ``float[len(ends)]``."""
    p, d = segs[None, :, :2], segs[None, :, 2:] - segs[None, :, :2]
    rel = ends[:, None, :] - p
    t = np.clip((rel * d).sum(axis=2) / np.maximum((d * d).sum(axis=2), 1e-12), 0.0, 1.0)
    gap = np.hypot(*np.moveaxis(rel - t[..., None] * d, 2, 0))
    gap[np.arange(len(ends)), owner] = np.inf
    length = np.hypot(d[0, :, 0], d[0, :, 1])
    return np.where(gap <= tol, length[None, :], 0.0).max(axis=1)


def _on_lines(v: np.ndarray, p1: np.ndarray, p2: np.ndarray, lines: np.ndarray,
              reach_px: float, tol: float) -> bool:
    """Whether the two vertices ``v`` of a sector lie on the two ``lines`` within ``tol``,
    each within ``reach_px`` of the line's end ``p1``, ``p2`` (either way round)."""
    def on(u: np.ndarray, end: np.ndarray, line: np.ndarray) -> bool:
        return (math.hypot(*(u - end)) <= reach_px
                and float(_segment_distance(u[None, :], line)[0]) <= tol)
    return ((on(v[0], p1, lines[0]) and on(v[1], p2, lines[1]))
            or (on(v[0], p2, lines[1]) and on(v[1], p1, lines[0])))


def _segment_along(segs: np.ndarray, p1: np.ndarray, p2: np.ndarray, tol: float) -> bool:
    """Whether a segment lies along the chord ``p1 p2`` (both its ends within ``tol`` of
    the chord) over half of it or more: a straight side closes the two lines."""
    chord = np.concatenate([p1, p2])
    d1 = _segment_distance(segs[:, :2], chord)
    d2 = _segment_distance(segs[:, 2:], chord)
    along = (d1 <= tol) & (d2 <= tol)
    length = np.hypot(segs[:, 2] - segs[:, 0], segs[:, 3] - segs[:, 1])
    return bool((along & (length >= 0.5 * math.hypot(*(p2 - p1)))).any())


def _half_on_ends(sec: Sector, ends: np.ndarray, away: np.ndarray, owner: np.ndarray,
                  reach_px: float, max_residual_px: float, max_residual_rel: float,
                  drawn: np.ndarray | None = None, whole: np.ndarray | None = None):
    """``(center, axes, angle, arc points)`` of the best half ellipse of
    :func:`halves_on_line_ends` for one sector, or ``None`` (``drawn``: the drawing's
    centre-line points off the lines, ``whole``: all of them)."""
    arc = sec.arc_points(64)
    f = _to_frame(ends, sec.center, sec.angle)
    # a broken arc may be fitted on a piece only: its ellipse can be half as long
    near = np.hypot(f[:, 0] / (2.0 * sec.axes[0] + reach_px),
                    f[:, 1] / (sec.axes[1] + reach_px))
    idx = np.flatnonzero(near <= 1.0)
    best, best_res = None, np.inf
    for m, i in enumerate(idx):
        for j in idx[m + 1:]:
            if owner[i] == owner[j]:
                continue
            found = None
            if drawn is not None and len(drawn):
                found = _half_on_drawing(drawn, ends[i], ends[j], away[[i, j]],
                                         whole, max_residual_px)
            if found is None:
                found = _half_through(arc, ends[i], ends[j], away[[i, j]])
            if found is None:
                continue
            half, inner = found[:2]
            # the residual of the points the half was fitted on (the drawing's points
            # added along it lie on it by construction)
            res = float(np.sqrt(np.mean(_point_distance(found[-1], *half) ** 2)))
            if res <= max_residual_px + max_residual_rel * half[1][1] and res < best_res:
                best, best_res, best_arc = half, res, inner
    if best is None:
        return None
    p_arc = np.vstack([best_arc, *_vertices_of(best)])
    return (*best, p_arc)


def _vertices_of(fit) -> np.ndarray:
    (cx, cy), (a, _), angle = fit
    u = np.array([math.cos(math.radians(angle)), math.sin(math.radians(angle))])
    return np.array([[cx, cy] - a * u, [cx, cy] + a * u])


#: the side lines leave a half ellipse's major axis at least this steeply (degrees): a
#: line running on along the axis is a piece of the curve taken for a chord
SIDE_MIN_DEG = 30.0


def _along_chord(away: np.ndarray, normal: np.ndarray) -> bool:
    """Whether a line leaves the chord at less than :data:`SIDE_MIN_DEG`."""
    length = np.maximum(np.hypot(away[:, 0], away[:, 1]), 1e-12)
    sine = np.abs(away @ normal) / length
    return bool((sine < math.sin(math.radians(SIDE_MIN_DEG))).any())


def _chord_frame(p1: np.ndarray, p2: np.ndarray):
    """``(a, mid, angle, normal)`` of the major axis ``p1 p2``, or ``None`` when shorter
    than 2 px."""
    chord = p2 - p1
    a = float(np.hypot(*chord)) / 2.0
    if a < 1.0:
        return None
    angle = math.degrees(math.atan2(chord[1], chord[0])) % 180.0
    r = math.radians(angle)
    return a, (p1 + p2) / 2.0, angle, np.array([-math.sin(r), math.cos(r)])


def _sides_leave(away: np.ndarray, normal: np.ndarray, side: float) -> bool:
    """Whether both lines leave the axis on the side away from the bulge, steeply."""
    return not (away @ normal * side > 0).any() and not _along_chord(away, normal)


def _half_axes(g: np.ndarray, a: float, mid: np.ndarray, angle: float):
    """The half ellipse of major semi-axis ``a`` whose least-squares minor semi-axis fits
    the points ``g`` (in the chord's frame), or ``None`` when that is not the shorter."""
    w = np.clip(1.0 - (g[:, 0] / a) ** 2, 0.0, None)
    b = math.sqrt(float((g[:, 1] ** 2 * w).sum()) / max(float((w * w).sum()), 1e-12))
    if not 1.0 <= b <= a:
        return None
    return (float(mid[0]), float(mid[1])), (a, b), angle


#: share of a half ellipse's parameter range (10-degree bins) the drawing must cover
HALF_COVER = 0.7


def _half_on_drawing(drawn: np.ndarray, p1: np.ndarray, p2: np.ndarray, away: np.ndarray,
                     whole: np.ndarray | None = None, tol_px: float = 1.5):
    """The half ellipse with major axis ``p1 p2`` fitted on the drawing's centre-line
    points (see :func:`halves_on_line_ends`) and those points, or ``None``.

    A side line that runs smoothly into the curve (a cylinder's side, tangent to its
    bottom ellipse at the vertex) is found longer than it is: its end lies past the
    vertex, on the curve.  The vertices therefore slide back along the two lines
    (:func:`_slide_back`) to where the half ellipse fits the curve's points best; the
    drawing along the lines past the vertices (``whole``, within ``tol_px`` of the half
    ellipse) then counts as the curve's.
    """
    frame = _chord_frame(p1, p2)
    if frame is None:
        return None
    a, mid, angle, normal = frame
    g = _to_frame(drawn, mid, angle)
    off = np.abs(g[:, 1])
    band = (np.abs(g[:, 0]) <= a + 2.0) & (off > 1.0) & (off <= a + 2.0)
    if band.sum() < 8:
        return None
    side = float(np.sign(np.sign(g[band, 1]).sum()))
    if side == 0.0 or not _sides_leave(away, normal, side):
        return None
    inner = band & (g[:, 1] * side > 0)
    fitted = drawn[inner]
    half = _slide_back(fitted, p1, p2, away, side)
    if half is None:
        return None
    points = fitted
    if whole is not None and len(whole):
        (cx, cy), _, ang = half
        h = _to_frame(whole, (cx, cy), ang)
        on = (_point_distance(whole, *half) <= tol_px) & (h[:, 1] * side > 0)
        points = np.unique(np.vstack([points, whole[on]]), axis=0)
    (cx, cy), (a, b), ang = half
    h = _to_frame(points, (cx, cy), ang)
    t = np.degrees(np.arctan2(np.clip(h[:, 1] * side / b, 0.0, None), h[:, 0] / a))
    bins = np.unique(np.minimum((t / 10.0).astype(int), 17))
    if len(bins) < HALF_COVER * 18:
        return None
    return half, points, fitted


#: the vertices of :func:`_half_on_drawing` slide back along the lines by up to this
#: share of the shorter line (and at most the half chord)
SLIDE_REL = 0.4


def _slide_back(points: np.ndarray, p1: np.ndarray, p2: np.ndarray, away: np.ndarray,
                side: float):
    """The half ellipse (:func:`_half_axes`) with major axis ``q1 q2``, ``q = p + s u``
    (``u`` each line's direction from its end, ``s`` whole pixels from 0 up to
    :data:`SLIDE_REL` of the shorter line), that fits ``points`` best (RMS distance), or
    ``None``.  ``points`` lie on the ``side`` of ``p1 p2`` away from the lines (the side
    of the chord frame of :func:`_chord_frame`).  All shifts at once: ``[shift, point]``.
    """
    length = np.maximum(np.hypot(away[:, 0], away[:, 1]), 1e-12)
    units = away / length[:, None]
    half_chord = float(np.hypot(*(p2 - p1))) / 2.0
    shifts = np.arange(0.0, math.floor(min(SLIDE_REL * float(length.min()), half_chord)) + 1.0)
    q1 = p1 + shifts[:, None] * units[0]
    q2 = p2 + shifts[:, None] * units[1]
    chord = q2 - q1
    a = np.hypot(chord[:, 0], chord[:, 1]) / 2.0
    # the normal of the unshifted chord frame, to keep the sides of every shift
    r0 = math.radians(_chord_frame(p1, p2)[2])
    n0 = np.array([-math.sin(r0), math.cos(r0)])
    d = chord / np.maximum(2.0 * a, 1e-12)[:, None]
    normal = np.stack([-d[:, 1], d[:, 0]], axis=1)
    normal *= np.sign(normal @ n0)[:, None] + (normal @ n0 == 0)[:, None]
    # the lines must leave every shifted chord steeply, on the side away from the bulge
    sine = np.abs(normal @ away.T) / length[None, :]
    ok = (a >= 1.0) & ((normal @ away.T) * side <= 0).all(axis=1) \
        & (sine >= math.sin(math.radians(SIDE_MIN_DEG))).all(axis=1)
    ok &= np.cumprod(ok).astype(bool)   # the first shift that fails ends the slide
    if not ok.any():
        return None
    mid = (q1 + q2) / 2.0
    rel = points[None, :, :] - mid[:, None, :]
    gx = np.einsum("kij,kj->ki", rel, d)
    gy = np.einsum("kij,kj->ki", rel, normal) * side
    aa = np.maximum(a, 1e-12)[:, None]
    w = np.clip(1.0 - (gx / aa) ** 2, 0.0, None) * (gy > 0)
    b = np.sqrt((gy ** 2 * w).sum(axis=1) / np.maximum((w * w).sum(axis=1), 1e-12))
    ok &= (b >= 1.0) & (b <= a)
    if not ok.any():
        return None
    bb = np.maximum(b, 1e-12)[:, None]
    value = (gx / aa) ** 2 + (gy / bb) ** 2 - 1.0
    grad = np.maximum(np.hypot(2.0 * gx / aa ** 2, 2.0 * gy / bb ** 2), 1e-12)
    res = np.sqrt(np.mean((value / grad) ** 2, axis=1))
    k = int(np.argmin(np.where(ok, res, np.inf)))
    angle = math.degrees(math.atan2(d[k, 1], d[k, 0])) % 180.0
    return (float(mid[k, 0]), float(mid[k, 1])), (float(a[k]), float(b[k])), angle


#: share of a sector's arc that must lie on the bulge's side of a candidate major axis
#: and within its span (:func:`_half_through`)
HALF_INNER = 0.7


def _half_through(arc: np.ndarray, p1: np.ndarray, p2: np.ndarray, away: np.ndarray):
    """The half ellipse with major axis ``p1 p2`` fitting ``arc`` (see
    :func:`halves_on_line_ends`) and the part of ``arc`` it was fitted on, or ``None``.

    The arc of a free fit can run on past the vertices along the side lines (its
    extent grown by their support): only its part on the bulge's side of the chord and
    within the chord's span is fitted, and that part must hold :data:`HALF_INNER` of it.
    """
    frame = _chord_frame(p1, p2)
    if frame is None:
        return None
    a, mid, angle, normal = frame
    g = _to_frame(arc, mid, angle)
    side = np.sign(np.median(g[:, 1]))
    inner = (np.abs(g[:, 0]) <= a + 2.0) & (np.sign(g[:, 1]) == side)
    if inner.mean() < HALF_INNER or not _sides_leave(away, normal, side):
        return None
    half = _half_axes(g[inner], a, mid, angle)
    return None if half is None else (half, arc[inner])


def _segment_distance(points: np.ndarray, seg: np.ndarray) -> np.ndarray:
    p, q = seg[:2], seg[2:]
    d = q - p
    length2 = float(d @ d)
    t = np.clip(((points - p) @ d) / max(length2, 1e-12), 0.0, 1.0)
    return np.hypot(*(points - (p + t[:, None] * d)).T)


def chord_segments(
    segments: np.ndarray,
    pieces: list[np.ndarray],
    support: np.ndarray,
    *,
    reach_px: float,
    strip_px: float,
    max_residual_px: float,
    join_px: float = 0.5,
    min_axis_px: float = 0.0,
    max_axis_px: float = math.inf,
) -> np.ndarray:
    """Which segments are chords of a curve: they continue curve pieces smoothly.

    For a segment, the curve pieces (centre-line point groups left after the segments
    were erased) with a point within ``reach_px`` of it are its neighbours; with at
    least one neighbour, the segment's own support (``support`` points within
    ``strip_px`` of it) and its neighbours are fitted with one ellipse.  The segment is a
    chord when that fit's RMS residual is at most ``max_residual_px`` and at most
    ``join_px`` plus 1.5 times the best residual of a neighbour alone, and the fitted
    ellipse is one that :func:`fit_sectors` could accept: minor semi-axis at least
    ``min_axis_px``, major at most ``max_axis_px``.  (A straight segment and a short
    parallel stroke beside it, two sides of nearby squares, fit a needle-thin ellipse
    almost exactly; no curve is there to be a chord of.)

    Returns
    -------
    ndarray
        ``bool[n]``.
    """
    segs = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    out = np.zeros(len(segs), dtype=bool)
    if not pieces or len(support) == 0:
        return out
    # all pieces' points in one array: one distance pass per segment, minimum per piece
    flat = np.vstack(pieces)
    starts = np.cumsum([0] + [len(q) for q in pieces[:-1]])
    for i, seg in enumerate(segs):
        closest = np.minimum.reduceat(_segment_distance(flat, seg), starts)
        hits = np.flatnonzero(closest <= reach_px).tolist()
        near = [pieces[k] for k in hits]
        if not near:
            continue
        own = support[_segment_distance(support, seg) <= strip_px]
        if len(own) < 5:
            continue
        pts = np.vstack([own, *near])
        center, axes, ang = _fit_points(pts)
        if not np.isfinite([*axes, *center]).all() or min(axes) <= 0:
            continue
        if min(axes) < min_axis_px or max(axes) > max_axis_px:
            continue
        res = ellipse_residual(pts, center, axes, ang)
        # each neighbour fitted anew for every segment (each fit is seeded: see
        # fit_ellipse)
        alone = []
        for q in near:
            c, a, g = _fit_points(q)
            if np.isfinite([*a, *c]).all() and min(a) > 0:
                alone.append(ellipse_residual(q, c, a, g))
        best = min(alone) if alone else max_residual_px
        out[i] = res <= max_residual_px and res <= join_px + 1.5 * best
    return out


# -- curve pieces between junctions ---------------------------------------------------
# neighbours of a pixel in the order P2..P9 of Zhang and Suen (N, NE, E, SE, S, SW, W, NW)
_NEIGHBOURS = ((-1, 0), (-1, 1), (0, 1), (1, 1), (1, 0), (1, -1), (0, -1), (-1, -1))


_CODE_KERNEL = np.zeros((3, 3), np.float32)
for _k, (_dy, _dx) in enumerate(_NEIGHBOURS):
    _CODE_KERNEL[1 + _dy, 1 + _dx] = 2.0**_k


def _neighbour_code(img: np.ndarray) -> np.ndarray:
    """Each pixel's 8 neighbours as bits (bit ``k`` for ``_NEIGHBOURS[k]``), ``uint8[h, w]``
    (one correlation: the weights are the bits' values, the sum at most 255)."""
    return cv2.filter2D(img.astype(np.uint8), cv2.CV_8U, _CODE_KERNEL,
                        borderType=cv2.BORDER_CONSTANT)


def _transitions(code: np.ndarray) -> np.ndarray:
    """Number of 0 -> 1 steps around the neighbour ring P2, P3, ..., P9, P2."""
    bits = (code[..., None] >> np.arange(8)) & 1
    return ((bits == 0) & (np.roll(bits, -1, axis=-1) == 1)).sum(axis=-1)


#: :func:`_transitions` of every neighbour code
_TRANSITIONS = _transitions(np.arange(256))


def _thinning_tables() -> tuple[np.ndarray, np.ndarray]:
    codes = np.arange(256)
    bits = (codes[:, None] >> np.arange(8)) & 1
    p2, p4, p6, p8 = bits[:, 0], bits[:, 2], bits[:, 4], bits[:, 6]
    count = bits.sum(axis=1)
    ok = (count >= 2) & (count <= 6) & (_TRANSITIONS == 1)
    first = ok & (p2 * p4 * p6 == 0) & (p4 * p6 * p8 == 0)
    second = ok & (p2 * p4 * p8 == 0) & (p2 * p6 * p8 == 0)
    return first, second


_THIN_FIRST, _THIN_SECOND = _thinning_tables()


def thin(mask: np.ndarray, max_iterations: int = 64) -> np.ndarray:
    """One-pixel skeleton of a binary map by Zhang-Suen thinning, ``bool[h, w]``."""
    ys, xs = nonzero_yx(mask)
    if len(xs) == 0:
        return np.zeros(mask.shape, dtype=bool)
    y0, y1, x0, x1 = ys.min(), ys.max() + 1, xs.min(), xs.max() + 1
    out = np.zeros(mask.shape, dtype=bool)
    out[y0:y1, x0:x1] = _thin_box(mask[y0:y1, x0:x1] > 0, max_iterations)
    return out


def _thin_box(img: np.ndarray, max_iterations: int = 64) -> np.ndarray:
    """:func:`thin` of a ``bool`` map (its box of true pixels, or any larger one)."""
    for _ in range(max_iterations):
        changed = False
        for table in (_THIN_FIRST, _THIN_SECOND):
            gone = img & table[_neighbour_code(img)]
            if gone.any():
                img = img & ~gone
                changed = True
        if not changed:
            break
    return img


def junctions(skeleton: np.ndarray) -> np.ndarray:
    """Branch points of a one-pixel skeleton (three or more branches leave them),
    ``int[k, 2]`` rows ``x, y``."""
    ys, xs = nonzero_yx(skeleton)
    if len(xs) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    y0, x0 = max(0, ys.min() - 1), max(0, xs.min() - 1)
    box = skeleton[y0 : ys.max() + 2, x0 : xs.max() + 2]
    code = _neighbour_code(box)
    ys, xs = nonzero_yx(box & (_TRANSITIONS[code] >= 3))
    return np.stack([xs + x0, ys + y0], axis=1)


def cut_at_junctions(mask: np.ndarray, *, grow_px: float = 1.5) -> np.ndarray:
    """Copy of a binary map with a disk removed at every branch point of its skeleton
    (:func:`thin`, :func:`junctions`), so that strokes meeting there fall apart into
    the pieces between junctions.  A disk's radius is the stroke's half width there (the
    distance to the background) plus ``grow_px``."""
    out = mask.copy()
    x, y, w, h = cv2.boundingRect(mask)
    if w == 0:
        return out
    # all on the box of the map's pixels: the neighbour codes of the skeleton's pixels
    # (zero beyond the box) are those of the whole map
    skeleton = _thin_box(mask[y : y + h, x : x + w] > 0)
    ys, xs = nonzero_yx(skeleton & (_TRANSITIONS[_neighbour_code(skeleton)] >= 3))
    if len(xs) == 0:
        return out
    # the distance transform on the box grown by a background pixel (or the image's
    # edge) on each side: every path to the background crosses that ring
    y0, x0 = max(0, y - 1), max(0, x - 1)
    dist = cv2.distanceTransform(mask[y0 : y + h + 1, x0 : x + w + 1],
                                 distanceType=cv2.DIST_L2, maskSize=3)
    for px, py in zip((xs + x).tolist(), (ys + y).tolist(), strict=True):
        r = int(math.ceil(dist[py - y0, px - x0] + grow_px))
        cv2.circle(out, (px, py), r, 0, thickness=-1)
    return out
