"""Object parts: the typed constants that travel up the hierarchy, with their geometry.

A :class:`Part` is one constant of one layer (``L3``, ``LS4``): its kind (see
:class:`hmlv.hierarchy.manifest.Kind`), its geometry in full-image pixels, the
probability the layer that produced it gave it (1 for layer-0 primitives), the
constants it was made of, and the set of layer-0 constants under it.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from hmlv.vision import geometry as vgeom

__all__ = ["Part", "UnionGeometry", "compose_geometry", "bbox_of", "iou", "part_rows"]


@dataclass(frozen=True)
class UnionGeometry(vgeom.Geometry):
    """Geometry of a composite without a dedicated class: the union of its parts."""

    parts: tuple
    kind = "union"

    def points(self) -> np.ndarray:
        """All characteristic points of all parts."""
        return np.vstack([p.points() for p in self.parts])


@dataclass(frozen=True, eq=False)
class Part:
    """One object part (a constant of some layer).

    Attributes
    ----------
    name : str
        Constant name (``L3``, ``LS4``).
    kind : str
        Kind name from the manifest (``line``, ``lstruct``).
    geometry : hmlv.vision.geometry.Geometry
        Full-image geometry; composites carry their parts' geometry.
    probability : float
        Marginal of the output atom that made it (1.0 for layer-0 primitives).
    children : tuple of str
        Constants it was made of, in argument order (empty for primitives).
    primitives : frozenset of str
        Layer-0 constants under it (itself for a primitive).
    predicate : str
        The output predicate that produced it (empty for primitives).
    layer : int
        Index of the layer that produced it (0 for primitives).
    quality : float
        How well the image supports it, in [0, 1] (1 for primitives and for parts of
        a model that grades none; see :func:`hmlv.hierarchy.runner.atom_quality`).
    """

    name: str
    kind: str
    geometry: vgeom.Geometry
    probability: float = 1.0
    children: tuple[str, ...] = ()
    primitives: frozenset = frozenset()
    predicate: str = ""
    layer: int = 0
    quality: float = 1.0

    @functools.cached_property
    def extent(self) -> tuple[float, float, float, float]:
        """``(x0, y0, x1, y1)``: the smallest and largest coordinates of the geometry's
        points (computed once)."""
        pts = np.asarray(self.geometry.points(), dtype=float).reshape(-1, 2)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        return (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1]))

    @functools.cached_property
    def box(self) -> tuple[float, float, float, float]:
        """``(x, y, w, h)`` of the geometry (computed once; as :func:`bbox_of`)."""
        x0, y0, x1, y1 = self.extent
        return (x0, y0, x1 - x0, y1 - y0)

    @functools.cached_property
    def row(self) -> np.ndarray:
        """The geometry as one row of :func:`hmlv.vision.routines.as_array` (computed
        once; raises ``TypeError`` for a geometry without an array form)."""
        from hmlv.vision.routines import as_array

        return as_array([self.geometry])[0]

    def bbox(self) -> tuple[float, float, float, float]:
        """``(x, y, w, h)`` of the geometry."""
        return self.box


def part_rows(parts: list[Part]) -> np.ndarray:
    """The parts' geometries as :func:`hmlv.vision.routines.as_array` rows, from each
    part's cached :attr:`Part.row`."""
    return np.array([p.row for p in parts], dtype=np.float64)


def compose_geometry(class_name: str, parts: list[vgeom.Geometry]) -> vgeom.Geometry:
    """Build a composite geometry from its parts' geometries.

    ``class_name`` names a class of :mod:`hmlv.vision.geometry` taking the parts
    positionally (``LStruct(l1, l2)``); empty or unusable: :class:`UnionGeometry`.
    """
    cls = getattr(vgeom, class_name, None) if class_name else None
    if isinstance(cls, type) and issubclass(cls, vgeom.Geometry):
        try:
            return cls(*parts)
        except TypeError:
            pass
    return UnionGeometry(tuple(parts))


def bbox_of(geometry: vgeom.Geometry) -> tuple[float, float, float, float]:
    """Bounding box ``(x, y, w, h)`` of a geometry (of its points)."""
    pts = np.asarray(geometry.points(), dtype=float).reshape(-1, 2)
    lo = pts.min(axis=0)
    hi = pts.max(axis=0)
    return (float(lo[0]), float(lo[1]), float(hi[0] - lo[0]), float(hi[1] - lo[1]))


def iou(a, b) -> float:
    """Intersection over union of two ``(x, y, w, h)`` boxes (0 when both are empty).

    Examples
    --------
    >>> iou((0, 0, 10, 10), (5, 0, 10, 10))
    0.3333333333333333
    """
    ax2, ay2 = a[0] + a[2], a[1] + a[3]
    bx2, by2 = b[0] + b[2], b[1] + b[3]
    iw = max(0.0, min(ax2, bx2) - max(a[0], b[0]))
    ih = max(0.0, min(ay2, by2) - max(a[1], b[1]))
    inter = iw * ih
    union = a[2] * a[3] + b[2] * b[3] - inter
    return float(inter / union) if union > 0 else 0.0
