"""The bridge from the manifest's routine names to the visual routines of :mod:`hmlv.vision`.

A layer's spatial predicates are computed by the routines registered in
:data:`hmlv.vision.routines.ROUTINES` under the name the manifest gives; the
signature is picked by the geometry kinds of the arguments.  Binary routines run
on all pairs at once (:func:`hmlv.vision.routines.evaluate_pairs`, vectorised for
lines, sectors, corners and corner pairs); results are memoised per routine and
argument lists, since later layers see the same parts again.

The composite *contact* routines of the synthetic model (:data:`CONTACT_ROUTINES`)
are not vectorised; they are only called on the pairs whose reach boxes lie within
a necessary distance of each other (:func:`near_pairs`), every other pair being
false.  This is exact, not a heuristic: each of those routines requires a point of
one shape to lie within ``meet_px + meet_rel * size`` or ``abut_px`` of a point of
the other (a wheel's centre within ``abut_px`` of a side's extent and ``a + abut_px``
of its line puts the wheel's box within ``1.5 abut_px``), so a pair whose boxes are
farther apart than ``meet_px + 2 abut_px + meet_rel * larger box diagonal`` on some
axis cannot hold.
The cost of a layer is then proportional to the number of nearby pairs, not to the
square of the number of parts.
"""

from __future__ import annotations

import dataclasses
import itertools
import math

import numpy as np

from hmlv.errors import ConfigError, ModelError
from hmlv.hierarchy.parts import part_rows
from hmlv.vision import routines as vision_routines
from hmlv.vision.geometry import Geometry, Sector
from hmlv.vision.routines import composites

__all__ = ["RoutineEvaluator", "check_routine", "CONTACT_ROUTINES", "reach_box", "near_pairs"]

#: looped two-argument routines that only hold for shapes touching within the
#: tolerances (ends meeting within ``meet_px + meet_rel * size``, sides abutting
#: within ``abut_px``): evaluated on :func:`near_pairs` only
CONTACT_ROUTINES = frozenset({"intersects", "closedThreeSides", "closedObj", "closedObjLine",
                              "formsCylinder", "abutsWheel", "abutsFront", "abutsTop"})


def check_routine(name: str) -> None:
    """Raise :class:`ModelError` when no visual routine is called ``name``."""
    try:
        vision_routines.get_routine(name)
    except ConfigError as error:
        raise ModelError(f"manifest names an {error.message}") from None


def _sectors(geometry, depth: int = 0):
    """The sectors inside a (composite) geometry."""
    if isinstance(geometry, Sector):
        yield geometry
        return
    if depth > 4 or not dataclasses.is_dataclass(geometry):
        return
    for f in dataclasses.fields(geometry):
        value = getattr(geometry, f.name)
        if isinstance(value, Geometry):
            yield from _sectors(value, depth + 1)


def reach_box(geometry) -> tuple[float, float, float, float]:
    """``(x0, y0, x1, y1)`` holding every point a routine may look at.

    The box of ``geometry.points()``, grown to hold the whole ellipse (centre plus
    or minus the major semi-axis) of every sector inside it: routines use a
    sector's centre and major-axis vertices, which need not lie on its arc.
    """
    pts = np.asarray(geometry.points(), dtype=np.float64).reshape(-1, 2)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    for s in _sectors(geometry):
        c, a = np.asarray(s.center, dtype=np.float64), float(s.axes[0])
        lo, hi = np.minimum(lo, c - a), np.maximum(hi, c + a)
    return float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])


def near_pairs(geoms_a, geoms_b, tol) -> np.ndarray:
    """``bool[len(a), len(b)]``: reach boxes within the contact distance on both axes.

    The distance allowed for a pair is ``meet_px + 2 abut_px + meet_rel * d``, ``d`` the
    larger of the two box diagonals (a bound on every tolerance radius of
    :data:`CONTACT_ROUTINES`).
    """
    if not len(geoms_a) or not len(geoms_b):
        return np.zeros((len(geoms_a), len(geoms_b)), dtype=bool)
    ba = np.array([reach_box(g) for g in geoms_a])
    bb = np.array([reach_box(g) for g in geoms_b])
    da = np.hypot(ba[:, 2] - ba[:, 0], ba[:, 3] - ba[:, 1])
    db = np.hypot(bb[:, 2] - bb[:, 0], bb[:, 3] - bb[:, 1])
    reach = tol.meet_px + 2 * tol.abut_px + tol.meet_rel * np.maximum(da[:, None], db[None, :])
    gap_x = np.maximum(ba[:, None, 0] - bb[None, :, 2], bb[None, :, 0] - ba[:, None, 2])
    gap_y = np.maximum(ba[:, None, 1] - bb[None, :, 3], bb[None, :, 1] - ba[:, None, 3])
    return (gap_x <= reach) & (gap_y <= reach)


def _face_sides(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Starts, ends and outward unit normals of a polygon's sides (``(k, 2)`` each)."""
    s = points
    e = np.roll(points, -1, axis=0)
    d = e - s
    n = np.stack([-d[:, 1], d[:, 0]], axis=1) / np.maximum(
        np.linalg.norm(d, axis=1), 1e-12)[:, None]
    out = np.einsum("ij,ij->i", n, (s + e) / 2 - points.mean(axis=0)) < 0
    n[out] = -n[out]
    return s, e, n


def shared_side_many(face_a: np.ndarray, allowed: np.ndarray, faces_b: np.ndarray, tol
                     ) -> np.ndarray:
    """Which faces ``faces_b`` (``(B, 4, 2)``) abut a side of ``face_a`` (``(4, 2)``) from outside.

    The vectorised form of the shared-side test of ``abutsFront`` / ``abutsTop``
    (:mod:`hmlv.vision.routines.composites`): for an ``allowed`` side of ``face_a``
    (outward normal ``n``), ``face_b``'s centroid lies outside across it and some side
    of ``face_b`` is within ``square_angle_deg`` of parallel, both its ends within
    ``abut_px`` of the side's line, overlapping it for half the shorter side.
    """
    found = np.zeros(len(faces_b), dtype=bool)
    if not len(faces_b):
        return found
    cb = faces_b.mean(axis=1)
    s2 = faces_b
    e2 = np.roll(faces_b, -1, axis=1)
    d2 = e2 - s2
    l2 = np.linalg.norm(d2, axis=2)
    for s, e, n, ok in zip(*_face_sides(face_a), allowed, strict=True):
        if not ok:
            continue
        length = float(np.linalg.norm(e - s))
        u = (e - s) / max(length, 1e-12)
        outside = (cb - s) @ n > 0
        cos = np.abs(d2 @ u) / np.maximum(l2, 1e-12)
        parallel = np.degrees(np.arccos(np.minimum(1.0, cos))) <= tol.square_angle_deg
        near = np.maximum(np.abs((s2 - s) @ n), np.abs((e2 - s) @ n)) <= tol.abut_px
        t1, t2 = (s2 - s) @ u, (e2 - s) @ u
        overlap = np.minimum(length, np.maximum(t1, t2)) - np.maximum(0.0, np.minimum(t1, t2))
        long_enough = overlap >= 0.5 * np.minimum(length, l2)
        found |= outside & (parallel & near & long_enough).any(axis=1)
    return found


def _abuts_rows(first, faces: list, tol, top: bool) -> np.ndarray:
    """``abutsFront(body, face)`` (``top`` false) or ``abutsTop(tbf, face)`` for all faces."""
    body = first.body if top else first
    k_wheel = composites.wheel_side(body.face, body.wheels, tol)
    if top and k_wheel is None:
        return np.zeros(len(faces), dtype=bool)
    _, _, normals = _face_sides(np.asarray(body.face.points(), dtype=np.float64))
    if top:
        own = np.asarray(first.front.points(), dtype=np.float64)
        _, _, n_front = _face_sides(own)
        allowed = n_front @ normals[k_wheel] < -math.cos(math.radians(45))
    else:
        own = np.asarray(body.face.points(), dtype=np.float64)
        allowed = np.arange(len(own)) != (-1 if k_wheel is None else k_wheel)
    return shared_side_many(own, allowed, faces, tol)


#: row-vectorised forms of looped routines, by (name, argument kinds)
_ROWS = {("abutsFront", ("trainbody", "square")): False,
         ("abutsTop", ("trainbodyfront", "square")): True}


class RoutineEvaluator:
    """Callable ``(routine, arg_parts) -> bool array`` of where the routine holds.

    The array has one axis per argument (``out[i, j]`` for ``arg_parts[0][i]`` and
    ``arg_parts[1][j]``); a part is never paired with itself.

    Parameters
    ----------
    tolerances : Tolerances
        The preset's tolerances, passed to every routine.
    """

    def __init__(self, tolerances) -> None:
        self._tol = tolerances
        self._memo: dict[tuple, np.ndarray] = {}

    def __call__(self, routine: str, arg_parts: list[list]) -> np.ndarray:
        key = (routine,) + tuple(tuple(p.name for p in a) for a in arg_parts)
        found = self._memo.get(key)
        if found is None:
            try:
                found = self._evaluate(routine, arg_parts)
            except ConfigError as error:
                raise ModelError(f"cannot compute '{routine}': {error.message}") from None
            self._memo[key] = found
        return found

    def _evaluate(self, routine: str, arg_parts: list[list]) -> np.ndarray:
        geoms = [[p.geometry for p in a] for a in arg_parts]
        if len(arg_parts) == 1:
            return np.asarray(vision_routines.evaluate_unary(routine, geoms[0], self._tol),
                              dtype=bool)
        if len(arg_parts) == 2:
            a, b = arg_parts
            matrix = self._pairs(routine, geoms[0], geoms[1], a, b)
            if a is b or (a and b and a[0].kind == b[0].kind):
                position = {id(p): j for j, p in enumerate(b)}
                for i, p in enumerate(a):
                    j = position.get(id(p))
                    if j is not None:
                        matrix[i, j] = False
            return matrix
        out = np.zeros(tuple(len(a) for a in arg_parts), dtype=bool)
        for idx in itertools.product(*(range(len(a)) for a in arg_parts)):
            out[idx] = vision_routines.evaluate(
                routine, *(g[i] for g, i in zip(geoms, idx, strict=True)), tol=self._tol)
        return out

    def _pairs(self, routine: str, geoms_a: list, geoms_b: list, parts_a: list, parts_b: list
               ) -> np.ndarray:
        if not geoms_a or not geoms_b:
            return np.array(vision_routines.evaluate_pairs(routine, geoms_a, geoms_b, self._tol),
                            dtype=bool)
        kinds = (geoms_a[0].kind, geoms_b[0].kind)
        if routine not in CONTACT_ROUTINES:
            # a vectorised routine reads the parts' array rows, each computed once per part
            vectorised = vision_routines.get_routine(routine, list(kinds)).pairwise is not None
            rows = (part_rows(parts_a), part_rows(parts_b)) if vectorised else None
            return np.array(vision_routines.evaluate_pairs(routine, geoms_a, geoms_b, self._tol,
                                                           rows=rows), dtype=bool)
        top = _ROWS.get((routine, kinds))
        if top is not None and all(len(g.points()) == 4 for g in geoms_b):
            faces = np.array([g.points() for g in geoms_b], dtype=np.float64)
            near = near_pairs(geoms_a, geoms_b, self._tol)
            out = np.zeros((len(geoms_a), len(geoms_b)), dtype=bool)
            for i in np.flatnonzero(near.any(axis=1)).tolist():
                out[i] = _abuts_rows(geoms_a[i], faces, self._tol, top) & near[i]
            return out
        found = vision_routines.get_routine(routine, list(kinds))
        if found.pairwise is not None:
            return np.asarray(found.pairwise(part_rows(parts_a), part_rows(parts_b), self._tol),
                              dtype=bool)
        out = np.zeros((len(geoms_a), len(geoms_b)), dtype=bool)
        for i, j in np.argwhere(near_pairs(geoms_a, geoms_b, self._tol)).tolist():
            out[i, j] = found.func(geoms_a[i], geoms_b[j], tol=self._tol)
        return out
