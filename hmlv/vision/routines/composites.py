"""Routines on composite object parts (layers 2-5 of the thesis's hierarchies).

Every function takes geometry objects from :mod:`hmlv.vision.geometry` and a
:class:`~hmlv.vision.routines.tolerances.Tolerances` and returns a ``bool``.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from hmlv.vision.geometry import (
    CpairLStruct,
    CylLines,
    CylSectors,
    Line,
    LStruct,
    Sector,
    SquareCorners,
    SquareFace,
    Texture,
    TrainBody,
    TrainBodyFront,
    TriangleTwoSides,
)
from hmlv.vision.routines.composites_vec import translations
from hmlv.vision.routines.pairwise import split_wheel
from hmlv.vision.routines.tolerances import Tolerances

__all__ = [
    "intersects",
    "cpair_l_intersects",
    "closed_three_sides",
    "closed_obj_line",
    "closed_obj_sector",
    "forms_cylinder",
    "is_square",
    "abuts_wheel",
    "wheel_side",
    "abuts_front",
    "abuts_top",
    "is_translated",
    "forms_cube",
    "is_texture",
]


def _d(p, q) -> float:
    return math.hypot(p[0] - q[0], p[1] - q[1])


def _pairs_match(p1, p2, q1, q2, r: float) -> bool:
    """``{p1, p2}`` and ``{q1, q2}`` coincide within ``r`` under one of the two matchings."""
    return (_d(p1, q1) <= r and _d(p2, q2) <= r) or (_d(p1, q2) <= r and _d(p2, q1) <= r)


def _arm(shape) -> float:
    e1, v, e2 = shape.points()
    return float((np.linalg.norm(e1 - v) + np.linalg.norm(e2 - v)) / 2)


def _two_l_square(a, b, tol: Tolerances) -> bool:
    r = tol.meet_px + tol.meet_rel * min(_arm(a), _arm(b))
    ea1, va, ea2 = a.points()
    eb1, vb, eb2 = b.points()
    return _pairs_match(ea1, ea2, eb1, eb2, r) and _d(va, vb) > r


def intersects(ls1: LStruct, ls2: LStruct, tol: Tolerances) -> bool:
    """Two L-structures at opposite corners of one quadrilateral (a square's two L's).

    The arm ends of ``ls1`` coincide with those of ``ls2`` (either matching) within
    ``r = meet_px + meet_rel * shorter mean arm``, and the two vertices are farther than
    ``r`` apart.
    """
    return _two_l_square(ls1, ls2, tol)


def cpair_l_intersects(c1: CpairLStruct, c2: CpairLStruct, tol: Tolerances) -> bool:
    """:func:`intersects` for L-structures made of corner pairs (``cpairL-intersects``)."""
    return _two_l_square(c1, c2, tol)


def closed_three_sides(tts: TriangleTwoSides, line: Line, tol: Tolerances) -> bool:
    """The line joins the two base ends of the triangle's two sides.

    Both endpoints of ``line`` coincide with the base ends (``tts.ends``, either
    matching) within ``r = meet_px + meet_rel * min(line length, shorter side)``.
    """
    e1, e2 = tts.ends
    r = tol.meet_px + tol.meet_rel * min(line.length, tts.l1.length, tts.l2.length)
    return _pairs_match(line.p1, line.p2, e1, e2, r)


def closed_obj_line(tts: TriangleTwoSides, line: Line, tol: Tolerances) -> bool:
    """The three sides close a triangle of real area.

    :func:`closed_three_sides` holds and the apex lies at least ``min_height_rel`` times
    the base length away from the base line.
    """
    if not closed_three_sides(tts, line, tol) or line.length == 0:
        return False
    (ax, ay), (x1, y1), (x2, y2) = tts.vertex, line.p1, line.p2
    height = abs((x2 - x1) * (ay - y1) - (y2 - y1) * (ax - x1)) / line.length
    return height >= tol.min_height_rel * line.length


def closed_obj_sector(tts: TriangleTwoSides, sector: Sector, tol: Tolerances) -> bool:
    """A cone: the two sides end at the ends of the base ellipse's major axis.

    The base ends of ``tts`` coincide with the sector's major-axis vertices
    ``center -/+ a u`` (either matching) within ``r = meet_px + meet_rel * a``, and the
    apex lies outside the ellipse.
    """
    e1, e2 = tts.ends
    v1, v2 = sector.vertices()
    r = tol.meet_px + tol.meet_rel * sector.axes[0]
    if not _pairs_match(e1, e2, v1, v2, r):
        return False
    a, b = sector.axes
    th = math.radians(sector.angle)
    dx, dy = tts.vertex[0] - sector.center[0], tts.vertex[1] - sector.center[1]
    x = dx * math.cos(th) + dy * math.sin(th)
    y = -dx * math.sin(th) + dy * math.cos(th)
    return (x / a) ** 2 + (y / b) ** 2 > 1.0


def forms_cylinder(cyl: CylLines, cys: CylSectors, tol: Tolerances) -> bool:
    """The two end sectors close the two side lines.

    Each sector's major-axis vertices coincide (within ``r = meet_px + meet_rel * mean
    a``) with one endpoint of each line, the two sectors using opposite ends.
    """
    r = tol.meet_px + tol.meet_rel * (cys.s1.axes[0] + cys.s2.axes[0]) / 2
    a = (cyl.l1.p1, cyl.l1.p2)
    b = (cyl.l2.p1, cyl.l2.p2)
    v1 = cys.s1.vertices()
    v2 = cys.s2.vertices()
    for i in (0, 1):
        for j in (0, 1):
            one = (a[i], b[j])
            other = (a[1 - i], b[1 - j])
            if _pairs_match(*v1, *one, r) and _pairs_match(*v2, *other, r):
                return True
    return False


def _corner_angles(p: np.ndarray) -> np.ndarray:
    prev = np.roll(p, 1, axis=0) - p
    nxt = np.roll(p, -1, axis=0) - p
    cos = (prev * nxt).sum(axis=1) / np.maximum(
        np.linalg.norm(prev, axis=1) * np.linalg.norm(nxt, axis=1), 1e-12
    )
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def is_square(face: SquareFace | SquareCorners, tol: Tolerances) -> bool:
    """Four sides within ``square_side_rel`` of their mean, four corners within
    ``square_angle_deg`` of 90 degrees."""
    p = face.points()
    if len(p) != 4:
        return False
    sides = face.sides()
    mean = sides.mean()
    if mean <= 0 or np.abs(sides - mean).max() > tol.square_side_rel * mean:
        return False
    return bool(np.abs(_corner_angles(p) - 90.0).max() <= tol.square_angle_deg)


def _sides(face) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """(start, end, outward unit normal) of each side of a face."""
    p = face.points()
    c = p.mean(axis=0)
    out = []
    for k in range(len(p)):
        s, e = p[k], p[(k + 1) % len(p)]
        d = e - s
        n = np.array([-d[1], d[0]]) / max(np.linalg.norm(d), 1e-12)
        if n @ ((s + e) / 2 - c) < 0:
            n = -n
        out.append((s, e, n))
    return out


def wheel_side(face: SquareFace, wheels: CylSectors, tol: Tolerances) -> int | None:
    """Index of the face side both wheels abut (see :func:`abuts_wheel`), or ``None``."""
    if (_d(wheels.s1.center, wheels.s2.center) <= tol.same_center_px
            and not split_wheel(wheels.s1, wheels.s2, tol)):
        return None
    for k, (s, e, n) in enumerate(_sides(face)):
        length = float(np.linalg.norm(e - s))
        u = (e - s) / max(length, 1e-12)
        ok = True
        for w in (wheels.s1, wheels.s2):
            c = np.asarray(w.center)
            t = float((c - s) @ u)
            dist = float((c - s) @ n)
            if not (-tol.abut_px <= t <= length + tol.abut_px):
                ok = False
            elif not (-tol.abut_px <= dist <= w.axes[0] + tol.abut_px):
                ok = False
        if ok:
            return k
    return None


def abuts_wheel(face: SquareFace, wheels: CylSectors, tol: Tolerances) -> bool:
    """Both wheels sit along one side of the face, outside it.

    For some side (outward normal ``n``): each wheel centre projects onto the side
    within ``abut_px`` of its extent, and lies between ``-abut_px`` and ``a + abut_px``
    outside the side (``a`` the wheel's major semi-axis: touching or slightly
    overlapping).  The wheels must be two different sectors: two centres, or the two
    halves of one wheel split by a diameter (:func:`~.pairwise.split_wheel`).
    """
    return wheel_side(face, wheels, tol) is not None


def _shared_side(face_a, face_b, tol: Tolerances, allowed=None):
    """Side index of ``face_a`` that a side of ``face_b`` lies on, ``face_b`` outside."""
    cb = face_b.points().mean(axis=0)
    for k, (s, e, n) in enumerate(_sides(face_a)):
        if allowed is not None and not allowed(k, n):
            continue
        length = float(np.linalg.norm(e - s))
        u = (e - s) / max(length, 1e-12)
        if (cb - s) @ n <= 0:
            continue
        for s2, e2, _ in _sides(face_b):
            d2 = e2 - s2
            l2 = float(np.linalg.norm(d2))
            cos = abs(float(d2 @ u)) / max(l2, 1e-12)
            if math.degrees(math.acos(min(1.0, cos))) > tol.square_angle_deg:
                continue
            if max(abs(float((s2 - s) @ n)), abs(float((e2 - s) @ n))) > tol.abut_px:
                continue
            t1, t2 = float((s2 - s) @ u), float((e2 - s) @ u)
            overlap = min(length, max(t1, t2)) - max(0.0, min(t1, t2))
            if overlap >= 0.5 * min(length, l2):
                return k, n
    return None


def abuts_front(body: TrainBody, face: SquareFace, tol: Tolerances) -> bool:
    """A front square sharing a side of the body's face, outside it, not on the wheel side.

    Shared side: a side of ``face`` within ``square_angle_deg`` of parallel to a body
    side, both its ends within ``abut_px`` of that side's line, overlapping it for half
    the shorter side; ``face``'s centroid outside the body across that side.
    """
    k_wheel = wheel_side(body.face, body.wheels, tol)
    found = _shared_side(body.face, face, tol, allowed=lambda k, n: k != k_wheel)
    return found is not None


def abuts_top(tbf: TrainBodyFront, face: SquareFace, tol: Tolerances) -> bool:
    """A top square on the front square's side facing away from the wheels.

    As :func:`abuts_front` on ``tbf.front``, with the shared side's outward normal
    pointing away from the wheels (angle to the wheel side's outward normal over 135
    degrees).
    """
    k_wheel = wheel_side(tbf.body.face, tbf.body.wheels, tol)
    if k_wheel is None:
        return False
    down = _sides(tbf.body.face)[k_wheel][2]
    found = _shared_side(
        tbf.front, face, tol, allowed=lambda k, n: float(n @ down) < -math.cos(math.radians(45))
    )
    return found is not None


def is_translated(squarecorners: SquareCorners | SquareFace, ls: LStruct, tol: Tolerances) -> bool:
    """The L-face is a shifted copy of three adjacent corners of the square (a cube).

    For some corner ``k`` of the square (and either orientation), the L's points
    ``(e1, v, e2)`` minus the corners ``(p[k-1], p[k], p[k+1])`` give three shifts; their
    mean ``t`` must fit each within ``r = meet_px + meet_rel * mean side`` and have
    ``translate_min_rel * side <= |t| <= translate_max_rel * longest`` (``side`` the
    square's mean side, ``longest`` its longest: a face seen obliquely is foreshortened
    across, so its depth edges can outgrow its mean side, not its width).  A box seen with
    two faces shows one depth edge only: the L may also be ``p[k-1]`` and ``p[k]``
    moved by ``t`` with its other end on ``p[k]`` itself (within ``r``; the back edge
    and that depth edge), both moved points at least ``translate_min_rel * side``
    outside the square; see :func:`~.composites_vec.translations`.
    """
    p = squarecorners.points()
    sides = squarecorners.sides()
    side = float(sides.mean())
    r = tol.meet_px + tol.meet_rel * side
    least = tol.translate_min_rel * side
    most = tol.translate_max_rel * float(sides.max())
    for _, _, dev, t, beyond in translations(p, ls.points()):
        size = float(np.linalg.norm(t))
        if dev <= r and least <= size <= most and beyond >= least:
            return True
    return False


def forms_cube(cpls: CpairLStruct, tx: Texture, tol: Tolerances) -> bool:
    """The corner L-structure lies on the textured region and spans enough of it.

    Its three points lie inside the texture contour or within ``meet_px`` of it, and the
    parallelogram its arms span covers at least ``cube_cover_min`` of the region's area.
    """
    contour = np.asarray(tx.contour, dtype=np.float32).reshape(-1, 1, 2)
    e1, v, e2 = cpls.points()
    for q in (e1, v, e2):
        inside = cv2.pointPolygonTest(contour, (float(q[0]), float(q[1])), measureDist=True)
        if inside < -tol.meet_px:
            return False
    a, b = e1 - v, e2 - v
    area = abs(float(a[0] * b[1] - a[1] * b[0]))
    return area >= tol.cube_cover_min * tx.area


def is_texture(tx: Texture, tol: Tolerances) -> bool:
    """A face-like texture: area at least ``texture_min_area``, GLCM contrast at most
    ``texture_contrast_max`` and homogeneity at least ``texture_homogeneity_min``."""
    f = tx.features
    return (
        tx.area >= tol.texture_min_area
        and f.get("contrast", math.inf) <= tol.texture_contrast_max
        and f.get("homogeneity", -math.inf) >= tol.texture_homogeneity_min
    )
