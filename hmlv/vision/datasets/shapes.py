"""Geometry of the synthetic shapes: straight segments and elliptical arcs in pixels.

Coordinates are image pixels, ``x`` to the right and ``y`` down.  Ellipses use
OpenCV's convention (``cv2.ellipse``): ``axes`` are the semi-axes ``(a, b)``,
``angle`` (degrees) rotates the ``a`` axis from +x towards +y, and the point at
parameter ``t`` (degrees, ``start <= t <= end``) is::

    x = cx + a cos t cos(angle) - b sin t sin(angle)
    y = cy + a cos t sin(angle) + b sin t cos(angle)

so with ``angle = 0`` the parameter range 0..180 is the lower half (larger ``y``).

Object layouts (unrotated; ``s`` is the object's size parameter):

* **square**: side ``s``; four segments.
* **triangle**: base ``s`` (horizontal, at the bottom), height ``h`` in ``[0.7 s, 1.1 s]``,
  apex shifted horizontally from the base's middle by up to ``0.25 s``; three segments.
* **cone**: base ellipse with semi-axes ``(s/2, b)``, ``b`` in ``[0.18 s, 0.3 s]``, drawn
  *full* (0..360, so layer 0 sees a full curve as the thesis's ``fullCurve`` needs);
  apex ``h`` in ``[0.9 s, 1.3 s]`` above the ellipse centre; two sides from the apex to
  the ellipse's ends ``(cx -/+ s/2, cy)``.
* **cylinder**: width ``s`` (semi-axis ``a = s/2``), height ``h`` in ``[0.9 s, 1.4 s]``,
  end ellipses with minor semi-axis ``b`` in ``[0.18 s, 0.3 s]``; the top ellipse full
  (0..360), the bottom one its lower half only (0..180, the visible front); two
  parallel sides joining the ellipses' ends ``(cx -/+ a, top)`` to ``(cx -/+ a, bottom)``.
* **train**: body square of side ``s`` with its top-left corner at the origin
  (``[0, s] x [0, s]``); two wheels, full circles of radius ``r = 0.2 s`` centred at
  ``(0.27 s, s + r)`` and ``(0.73 s, s + r)``, i.e. tangent to the body's lower edge
  from below (``abutsWheel``); a front square of side ``f = 0.65 s`` at
  ``[s, s + f] x [s - f, s]``, its left side lying on the body's right side, bottoms
  aligned (``abutsFront``); a top square (cab) of side ``c = 0.45 s`` centred on the
  front's top edge, ``[s + (f - c)/2, s + (f + c)/2] x [s - f - c, s - f]``, its lower
  side lying on the front's upper side (``abutsTop``).  The cab's top is ``0.1 s``
  above the body's top and its left side ``0.1 s`` right of the body's right side, so
  no two separate edges are collinear.  12 segments and 2 arcs; the shared edges are
  listed once per square.

Variants (``make_shape``'s keywords; the defaults are the layouts above):

* ``cone_base="front"``: the cone's base is only its visible front half (0..180), the
  back half hidden as in a drawing of a solid cone.
* ``wheels="sectors"``: the train stands on one wheel instead of two, a circle of
  radius ``R = 0.3 s`` centred at ``(0.5 s, s + R)`` (tangent to the body from below)
  split by its vertical diameter into two semicircular sectors (the thesis's
  ``cylinderSectors``); recorded as the two half circles (90..270 and -90..90) and the
  diameter.

A rotation by ``theta`` degrees turns the whole object counter-clockwise *as seen on
screen* about the centre of its unrotated bounding box; an ellipse's ``angle``
becomes ``angle - theta``.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = [
    "Segment",
    "Arc",
    "ShapeGeometry",
    "SYNTHETIC_LABELS",
    "CONE_BASES",
    "WHEELS",
    "make_shape",
    "rotate_shape",
    "translate_shape",
    "arc_points",
    "segment_points",
    "shape_extent",
]

#: the classes of the synthetic set
SYNTHETIC_LABELS: tuple[str, ...] = ("square", "triangle", "cone", "cylinder", "train")


class Segment(NamedTuple):
    """A straight edge ``((x1, y1), (x2, y2))`` in pixels."""

    p1: tuple[float, float]
    p2: tuple[float, float]


class Arc(NamedTuple):
    """An elliptical arc ``(center, axes, angle, start, end)`` in OpenCV's convention.

    ``center`` and ``axes`` (semi-axes) in pixels; ``angle``, ``start`` and ``end`` in
    degrees; ``end - start == 360`` for a full ellipse.
    """

    center: tuple[float, float]
    axes: tuple[float, float]
    angle: float
    start: float
    end: float

    @property
    def full(self) -> bool:
        """Whether the arc is the whole ellipse."""
        return self.end - self.start >= 360.0 - 1e-9


class ShapeGeometry(NamedTuple):
    """The primitives of one object."""

    label: str
    segments: tuple[Segment, ...]
    arcs: tuple[Arc, ...]


def _seg(x1: float, y1: float, x2: float, y2: float) -> Segment:
    return Segment((float(x1), float(y1)), (float(x2), float(y2)))


def _rect(x0: float, y0: float, w: float, h: float) -> list[Segment]:
    return [
        _seg(x0, y0, x0 + w, y0),
        _seg(x0 + w, y0, x0 + w, y0 + h),
        _seg(x0 + w, y0 + h, x0, y0 + h),
        _seg(x0, y0 + h, x0, y0),
    ]


#: the cone-base variants: the full ellipse, or its visible front half only
CONE_BASES: tuple[str, ...] = ("full", "front")
#: the train-wheel variants: two separate wheels, or one wheel split into two sectors
WHEELS: tuple[str, ...] = ("separate", "sectors")


def make_shape(
    label: str,
    size: float,
    rng: np.random.Generator,
    *,
    cone_base: str = "full",
    wheels: str = "separate",
) -> ShapeGeometry:
    """Build an unrotated object of class ``label`` (layouts in the module docstring).

    Parameters
    ----------
    label : str
        One of :data:`SYNTHETIC_LABELS`.
    size : float
        The size parameter ``s`` in pixels.
    rng : numpy.random.Generator
        Draws the class's free proportions.
    cone_base : {"full", "front"}
        A cone's base ellipse whole, or its front half only.
    wheels : {"separate", "sectors"}
        A train's two wheels, or one wheel split by a diameter into two sectors.

    Returns
    -------
    ShapeGeometry
        Primitives in an arbitrary frame (translate and rotate afterwards).
    """
    s = float(size)
    if label == "square":
        return ShapeGeometry(label, tuple(_rect(0.0, 0.0, s, s)), ())
    if label == "triangle":
        h = s * rng.uniform(0.7, 1.1)
        apex_x = s / 2 + s * rng.uniform(-0.25, 0.25)
        segs = (_seg(0, h, s, h), _seg(s, h, apex_x, 0), _seg(apex_x, 0, 0, h))
        return ShapeGeometry(label, segs, ())
    if label == "cone":
        a = s / 2
        b = s * rng.uniform(0.18, 0.3)
        h = s * rng.uniform(0.9, 1.3)
        cx, cy = a, h
        segs = (_seg(cx, 0, cx - a, cy), _seg(cx, 0, cx + a, cy))
        span = 360.0 if cone_base == "full" else 180.0
        return ShapeGeometry(label, segs, (Arc((cx, cy), (a, b), 0.0, 0.0, span),))
    if label == "cylinder":
        a = s / 2
        b = s * rng.uniform(0.18, 0.3)
        h = s * rng.uniform(0.9, 1.4)
        top, bottom = b, b + h
        segs = (_seg(0, top, 0, bottom), _seg(s, top, s, bottom))
        arcs = (
            Arc((a, top), (a, b), 0.0, 0.0, 360.0),
            Arc((a, bottom), (a, b), 0.0, 0.0, 180.0),
        )
        return ShapeGeometry(label, segs, arcs)
    if label == "train":
        r = 0.2 * s
        f = 0.65 * s
        c = 0.45 * s
        segs = _rect(0, 0, s, s) + _rect(s, s - f, f, f) + _rect(s + (f - c) / 2, s - f - c, c, c)
        if wheels == "sectors":
            big = 0.3 * s
            centre = (0.5 * s, s + big)
            halves = (Arc(centre, (big, big), 0.0, 90.0, 270.0),
                      Arc(centre, (big, big), 0.0, -90.0, 90.0))
            diameter = _seg(0.5 * s, s, 0.5 * s, s + 2 * big)
            return ShapeGeometry(label, (*segs, diameter), halves)
        arcs = (
            Arc((0.27 * s, s + r), (r, r), 0.0, 0.0, 360.0),
            Arc((0.73 * s, s + r), (r, r), 0.0, 0.0, 360.0),
        )
        return ShapeGeometry(label, tuple(segs), arcs)
    raise ValueError(f"unknown synthetic label {label!r}")


def segment_points(segment: Segment, step: float = 2.0) -> np.ndarray:
    """Points along ``segment`` about ``step`` pixels apart (both ends included), ``N x 2``."""
    p1 = np.asarray(segment.p1, dtype=np.float64)
    p2 = np.asarray(segment.p2, dtype=np.float64)
    count = max(2, int(np.ceil(np.linalg.norm(p2 - p1) / step)) + 1)
    t = np.linspace(0.0, 1.0, count)[:, None]
    return p1 + t * (p2 - p1)


def arc_points(arc: Arc, step: float = 2.0) -> np.ndarray:
    """Points along ``arc`` about ``step`` pixels apart (ends included), ``N x 2``."""
    a, b = arc.axes
    span = np.deg2rad(arc.end - arc.start)
    count = max(3, int(np.ceil(span * max(a, b) / step)) + 1)
    t = np.deg2rad(arc.start) + np.linspace(0.0, span, count)
    phi = np.deg2rad(arc.angle)
    ca, sa = np.cos(phi), np.sin(phi)
    x = arc.center[0] + a * np.cos(t) * ca - b * np.sin(t) * sa
    y = arc.center[1] + a * np.cos(t) * sa + b * np.sin(t) * ca
    return np.column_stack([x, y])


def shape_extent(shape: ShapeGeometry) -> tuple[float, float, float, float]:
    """Geometric extent ``(xmin, ymin, xmax, ymax)`` of the primitives' centre lines."""
    pts = [segment_points(seg, 50.0) for seg in shape.segments]
    pts += [arc_points(arc, 0.5) for arc in shape.arcs]
    allpts = np.vstack(pts)
    xmin, ymin = allpts.min(axis=0)
    xmax, ymax = allpts.max(axis=0)
    return float(xmin), float(ymin), float(xmax), float(ymax)


def rotate_shape(
    shape: ShapeGeometry, theta: float, center: tuple[float, float] | None = None
) -> ShapeGeometry:
    """Rotate ``shape`` counter-clockwise on screen by ``theta`` degrees about ``center``.

    ``center`` defaults to the middle of the shape's extent.
    """
    if center is None:
        xmin, ymin, xmax, ymax = shape_extent(shape)
        center = ((xmin + xmax) / 2, (ymin + ymax) / 2)
    cx, cy = center
    rad = np.deg2rad(theta)
    c, s = float(np.cos(rad)), float(np.sin(rad))

    def turn(p: tuple[float, float]) -> tuple[float, float]:
        dx, dy = p[0] - cx, p[1] - cy
        return (cx + c * dx + s * dy, cy - s * dx + c * dy)

    segs = tuple(Segment(turn(seg.p1), turn(seg.p2)) for seg in shape.segments)
    arcs = tuple(
        Arc(turn(arc.center), arc.axes, (arc.angle - theta) % 360.0, arc.start, arc.end)
        for arc in shape.arcs
    )
    return ShapeGeometry(shape.label, segs, arcs)


def translate_shape(shape: ShapeGeometry, dx: float, dy: float) -> ShapeGeometry:
    """Move ``shape`` by ``(dx, dy)`` pixels."""

    def move(p: tuple[float, float]) -> tuple[float, float]:
        return (p[0] + dx, p[1] + dy)

    segs = tuple(Segment(move(seg.p1), move(seg.p2)) for seg in shape.segments)
    arcs = tuple(Arc(move(a.center), a.axes, a.angle, a.start, a.end) for a in shape.arcs)
    return ShapeGeometry(shape.label, segs, arcs)
