"""Geometry of layer-0 primitives and of the composite object parts built from them.

All coordinates are full-image pixels, ``x`` to the right and ``y`` downwards.
Angles are in degrees; an angle measured "in the image" turns from the ``+x`` axis
towards ``+y`` (clockwise on screen), the convention of OpenCV.

Every geometry has a class attribute ``kind`` (the argument kind of Table 4.2, such
as ``"line"`` or ``"lstruct"``), ``points()`` (its characteristic corner points as
an ``(n, 2)`` array) and ``bbox()`` (``(x, y, w, h)``).  Composites keep their parts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = [
    "Geometry",
    "Line",
    "Sector",
    "Corner",
    "Texture",
    "LStruct",
    "TriangleTwoSides",
    "CylLines",
    "CylSectors",
    "CornerPair",
    "CpairLStruct",
    "SquareFace",
    "SquareCorners",
    "TrainBody",
    "TrainBodyFront",
    "line_intersection",
    "order_polygon",
]

Point = tuple[float, float]


def _bbox(points: np.ndarray) -> tuple[float, float, float, float]:
    lo = points.min(axis=0)
    hi = points.max(axis=0)
    return (float(lo[0]), float(lo[1]), float(hi[0] - lo[0]), float(hi[1] - lo[1]))


class Geometry:
    """Base of every geometry type: ``kind``, ``points()`` and ``bbox()``."""

    kind: str = ""

    def points(self) -> np.ndarray:  # pragma: no cover - overridden
        """Characteristic points, ``float64[n, 2]``."""
        raise NotImplementedError

    def bbox(self) -> tuple[float, float, float, float]:
        """Axis-aligned bounding box ``(x, y, w, h)`` of :meth:`points`."""
        return _bbox(self.points())


def line_intersection(p1, p2, q1, q2) -> tuple[float, float] | None:
    """Intersection of the infinite lines through ``p1 p2`` and ``q1 q2`` (``None`` if parallel)."""
    d1 = (p2[0] - p1[0], p2[1] - p1[1])
    d2 = (q2[0] - q1[0], q2[1] - q1[1])
    den = d1[0] * d2[1] - d1[1] * d2[0]
    n1 = math.hypot(*d1) * math.hypot(*d2)
    if n1 == 0 or abs(den) < 1e-9 * n1:
        return None
    t = ((q1[0] - p1[0]) * d2[1] - (q1[1] - p1[1]) * d2[0]) / den
    return (p1[0] + t * d1[0], p1[1] + t * d1[1])


def order_polygon(points: np.ndarray) -> np.ndarray:
    """Sort points by their angle around the centroid (a simple polygon for convex sets)."""
    centre = points.mean(axis=0)
    angles = np.arctan2(points[:, 1] - centre[1], points[:, 0] - centre[0])
    return points[np.argsort(angles, kind="stable")]


# --------------------------------------------------------------------------- primitives


@dataclass(frozen=True)
class Line(Geometry):
    """A straight segment from ``p1`` to ``p2``."""

    p1: Point
    p2: Point
    kind = "line"

    @property
    def length(self) -> float:
        """Euclidean length in pixels."""
        return math.hypot(self.p2[0] - self.p1[0], self.p2[1] - self.p1[1])

    @property
    def angle(self) -> float:
        """Undirected orientation in degrees, in ``[0, 180)``."""
        a = math.degrees(math.atan2(self.p2[1] - self.p1[1], self.p2[0] - self.p1[0]))
        return a % 180.0

    @property
    def midpoint(self) -> Point:
        """Centre of the segment."""
        return ((self.p1[0] + self.p2[0]) / 2.0, (self.p1[1] + self.p2[1]) / 2.0)

    def points(self) -> np.ndarray:
        """The two endpoints."""
        return np.array([self.p1, self.p2], dtype=float)


@dataclass(frozen=True)
class Sector(Geometry):
    """An elliptical sector (arc) in OpenCV's ``cv2.ellipse`` convention.

    The arc is ``center + R(angle) @ (a cos t, b sin t)`` for ``t`` from ``start``
    to ``end`` (degrees, ``0 <= start < 360``, ``start < end <= start + 360``).

    Parameters
    ----------
    center : (float, float)
    axes : (float, float)
        Semi-axes ``(a, b)`` with ``a >= b``.
    angle : float
        Orientation of the ``a`` axis in the image, degrees in ``[0, 180)``.
    start, end : float
        Parametric start and end angle of the arc, degrees.
    full : bool
        Whether the arc covers (nearly) the whole ellipse.
    """

    center: Point
    axes: tuple[float, float]
    angle: float
    start: float = 0.0
    end: float = 360.0
    full: bool = True
    kind = "sector"

    @property
    def extent(self) -> float:
        """Angular extent of the arc in degrees."""
        return self.end - self.start

    @property
    def major_direction(self) -> Point:
        """Unit vector along the ``a`` axis."""
        r = math.radians(self.angle)
        return (math.cos(r), math.sin(r))

    def vertices(self) -> np.ndarray:
        """The two ends of the major axis, ``center -/+ a * u``."""
        u = np.array(self.major_direction)
        c = np.array(self.center, dtype=float)
        return np.array([c - self.axes[0] * u, c + self.axes[0] * u])

    def arc_points(self, n: int = 36) -> np.ndarray:
        """``n`` points along the arc from ``start`` to ``end``."""
        t = np.radians(np.linspace(self.start, self.end, n))
        r = math.radians(self.angle)
        x = self.axes[0] * np.cos(t)
        y = self.axes[1] * np.sin(t)
        return np.stack(
            [
                self.center[0] + x * math.cos(r) - y * math.sin(r),
                self.center[1] + x * math.sin(r) + y * math.cos(r),
            ],
            axis=1,
        )

    def points(self) -> np.ndarray:
        """Points along the arc (the bounding box is that of the drawn arc)."""
        return self.arc_points()


@dataclass(frozen=True)
class Corner(Geometry):
    """A corner point."""

    p: Point
    kind = "corner"

    def points(self) -> np.ndarray:
        """The point itself."""
        return np.array([self.p], dtype=float)


@dataclass(frozen=True)
class Texture(Geometry):
    """A textured region: its contour polygon and its GLCM features."""

    contour: tuple[Point, ...]
    features: dict = field(default_factory=dict, hash=False, compare=False)
    kind = "texture"

    @property
    def area(self) -> float:
        """Polygon area (shoelace formula)."""
        p = np.asarray(self.contour, dtype=float)
        x, y = p[:, 0], p[:, 1]
        return float(abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))) / 2.0)

    def points(self) -> np.ndarray:
        """The contour vertices."""
        return np.asarray(self.contour, dtype=float)


# --------------------------------------------------------------------------- composites


def _vertex_and_ends(a1, a2, b1, b2) -> tuple[Point, Point, Point]:
    """Meeting point of two segments and the far end of each from it."""
    x = line_intersection(a1, a2, b1, b2)
    if x is None:  # parallel: take the closest pair of endpoints
        pairs = [(p, q) for p in (a1, a2) for q in (b1, b2)]
        p, q = min(pairs, key=lambda pq: math.dist(pq[0], pq[1]))
        x = ((p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0)
    far_a = a1 if math.dist(a1, x) > math.dist(a2, x) else a2
    far_b = b1 if math.dist(b1, x) > math.dist(b2, x) else b2
    return (float(x[0]), float(x[1])), far_a, far_b


@dataclass(frozen=True)
class _TwoSegments(Geometry):
    """Two segments meeting at a vertex; the shared code of L-structures and V shapes."""

    def segments(self) -> tuple[tuple[Point, Point], tuple[Point, Point]]:  # pragma: no cover
        raise NotImplementedError

    @property
    def vertex(self) -> Point:
        """Intersection of the two (infinite) lines."""
        (a1, a2), (b1, b2) = self.segments()
        return _vertex_and_ends(a1, a2, b1, b2)[0]

    @property
    def ends(self) -> tuple[Point, Point]:
        """The far end of each segment from the vertex."""
        (a1, a2), (b1, b2) = self.segments()
        _, fa, fb = _vertex_and_ends(a1, a2, b1, b2)
        return fa, fb

    def points(self) -> np.ndarray:
        """``[end_1, vertex, end_2]``."""
        (a1, a2), (b1, b2) = self.segments()
        v, fa, fb = _vertex_and_ends(a1, a2, b1, b2)
        return np.array([fa, v, fb], dtype=float)

    def completed(self) -> np.ndarray:
        """The four corners of the parallelogram the two arms span: ``[e1, v, e2, e1+e2-v]``."""
        e1, v, e2 = self.points()
        return np.array([e1, v, e2, e1 + e2 - v])


class _TwoLines(_TwoSegments):
    """Two segments given as lines ``l1`` and ``l2`` (fields of the subclass)."""

    def segments(self):
        """The two lines as endpoint pairs."""
        return (self.l1.p1, self.l1.p2), (self.l2.p1, self.l2.p2)


@dataclass(frozen=True)
class LStruct(_TwoLines):
    """An L-structure: two lines meeting at a right angle."""

    l1: Line
    l2: Line
    kind = "lstruct"


@dataclass(frozen=True)
class TriangleTwoSides(_TwoLines):
    """Two sides of a triangle meeting at the apex (:attr:`vertex`); ``ends`` are the base ends."""

    l1: Line
    l2: Line
    kind = "triangletwosides"


@dataclass(frozen=True)
class CylLines(Geometry):
    """The two parallel side lines of a cylinder."""

    l1: Line
    l2: Line
    kind = "cyllines"

    def points(self) -> np.ndarray:
        """The four endpoints."""
        return np.array([self.l1.p1, self.l1.p2, self.l2.p1, self.l2.p2], dtype=float)


@dataclass(frozen=True)
class CylSectors(Geometry):
    """The two end sectors of a cylinder (or the two wheels of a train)."""

    s1: Sector
    s2: Sector
    kind = "cylsectors"

    def points(self) -> np.ndarray:
        """Points along both arcs."""
        return np.vstack([self.s1.points(), self.s2.points()])


@dataclass(frozen=True)
class CornerPair(Geometry):
    """Two corner points, read as the segment between them."""

    c1: Corner
    c2: Corner
    kind = "cpair"

    def as_line(self) -> Line:
        """The segment from ``c1`` to ``c2``."""
        return Line(self.c1.p, self.c2.p)

    def points(self) -> np.ndarray:
        """The two corners."""
        return np.array([self.c1.p, self.c2.p], dtype=float)


@dataclass(frozen=True)
class CpairLStruct(_TwoSegments):
    """An L-structure made of two corner pairs."""

    cp1: CornerPair
    cp2: CornerPair
    kind = "cpairlstruct"

    def segments(self):
        """The two corner pairs as endpoint pairs."""
        return (self.cp1.c1.p, self.cp1.c2.p), (self.cp2.c1.p, self.cp2.c2.p)


@dataclass(frozen=True)
class _FourCorners(Geometry):
    """A quadrilateral from two L-shapes at opposite corners."""

    def _lshapes(self) -> tuple[_TwoSegments, _TwoSegments]:  # pragma: no cover
        raise NotImplementedError

    def points(self) -> np.ndarray:
        """The four corners in angular order around the centroid.

        The two vertices, plus the arm ends of both shapes merged pairwise (each arm
        end of the first shape with the nearest arm end of the second).
        """
        a, b = self._lshapes()
        ea1, va, ea2 = a.points()
        eb1, vb, eb2 = b.points()
        if np.linalg.norm(ea1 - eb1) + np.linalg.norm(ea2 - eb2) <= np.linalg.norm(
            ea1 - eb2
        ) + np.linalg.norm(ea2 - eb1):
            m1, m2 = (ea1 + eb1) / 2, (ea2 + eb2) / 2
        else:
            m1, m2 = (ea1 + eb2) / 2, (ea2 + eb1) / 2
        return order_polygon(np.array([va, m1, vb, m2]))

    def sides(self) -> np.ndarray:
        """Side lengths of the ordered quadrilateral, ``float64[4]``."""
        p = self.points()
        return np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)

    @property
    def centroid(self) -> Point:
        """Mean of the four corners."""
        c = self.points().mean(axis=0)
        return (float(c[0]), float(c[1]))


@dataclass(frozen=True)
class SquareFace(_FourCorners):
    """A square (cube face) from two L-structures at opposite corners."""

    ls1: LStruct
    ls2: LStruct
    kind = "square"

    def _lshapes(self):
        return self.ls1, self.ls2


@dataclass(frozen=True)
class SquareCorners(_FourCorners):
    """A square found from corner points: two corner-pair L-structures."""

    cpls1: CpairLStruct
    cpls2: CpairLStruct
    kind = "squarecorners"

    def _lshapes(self):
        return self.cpls1, self.cpls2


@dataclass(frozen=True)
class TrainBody(Geometry):
    """A train body: a square face with two wheel sectors along one side."""

    face: SquareFace
    wheels: CylSectors
    kind = "trainbody"

    def points(self) -> np.ndarray:
        """The face corners and the wheel arcs."""
        return np.vstack([self.face.points(), self.wheels.points()])


@dataclass(frozen=True)
class TrainBodyFront(Geometry):
    """A train body with its front square."""

    body: TrainBody
    front: SquareFace
    kind = "trainbodyfront"

    def points(self) -> np.ndarray:
        """All corners of both faces and the wheels."""
        return np.vstack([self.body.points(), self.front.points()])
