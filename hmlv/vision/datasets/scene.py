"""3D scene objects for the rendered sets, as POV-Ray text and as points for projection.

Units are metres; POV-Ray's left-handed frame (``x`` right, ``y`` up, ``z`` away
from the front camera); the table top is the plane ``y = 0``.  Objects are placed
with a rotation matrix ``R`` (about ``y`` by ``yaw`` degrees, :func:`yaw_matrix`)
and written to POV-Ray with an explicit ``matrix`` so the scene and the
ground-truth projection share one transform (POV-Ray's ``matrix <v00, ..., v32>``
maps ``x' = v00 x + v10 y + v20 z + v30``, i.e. ``v[i][j] = R[j][i]``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .camera import PinholeCamera

__all__ = ["Cube", "Sphere", "RubikCube", "Light", "yaw_matrix", "pov_matrix"]

Vec3 = tuple[float, float, float]

_FLAT = "pigment { rgb 1 } finish { ambient 1 diffuse 0 specular 0 }"


def yaw_matrix(yaw: float) -> np.ndarray:
    """Rotation about ``+y`` by ``yaw`` degrees: local ``+x`` goes to ``(cos, 0, sin)``."""
    rad = np.deg2rad(yaw)
    c, s = np.cos(rad), np.sin(rad)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def pov_matrix(rotation: np.ndarray, translation: Vec3) -> str:
    """POV-Ray ``matrix`` for ``world = rotation @ local + translation``."""
    values = [rotation[j][i] for i in range(3) for j in range(3)] + list(translation)
    return "matrix <" + ", ".join(f"{v:.8f}" for v in values) + ">"


def _rgb(colour: Vec3) -> str:
    return "rgb <" + ", ".join(f"{c:.4f}" for c in colour) + ">"


def _box_corners(low: np.ndarray, high: np.ndarray) -> np.ndarray:
    grid = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)
    return low + grid * (high - low)


@dataclass(frozen=True)
class Cube:
    """A plain-coloured cube resting on the table.

    Parameters
    ----------
    center : tuple of float
        Centre of the cube (its ``y`` is half the side when it rests on the table).
    size : float
        Side length.
    yaw : float
        Rotation about the vertical axis in degrees.
    colour : tuple of float
        RGB in 0..1.
    """

    center: Vec3
    size: float
    yaw: float
    colour: Vec3
    label: str = "cube"

    def points(self, camera: PinholeCamera) -> np.ndarray:
        """World points whose projection bounds the silhouette: the 8 corners."""
        half = self.size / 2
        local = _box_corners(np.full(3, -half), np.full(3, half))
        return local @ yaw_matrix(self.yaw).T + np.asarray(self.center)

    def pov(self, flat: bool = False) -> str:
        """POV-Ray text (``flat``: unlit white, for masks)."""
        half = self.size / 2
        look = (
            _FLAT
            if flat
            else (
                f"pigment {{ {_rgb(self.colour)} }} "
                "finish { ambient 0.12 diffuse 0.75 specular 0.1 }"
            )
        )
        return (
            f"box {{ <{-half:.6f}, {-half:.6f}, {-half:.6f}>, <{half:.6f}, {half:.6f}, {half:.6f}> "
            f"{look} {pov_matrix(yaw_matrix(self.yaw), self.center)} }}"
        )


@dataclass(frozen=True)
class Sphere:
    """A plain-coloured sphere resting on the table.

    Parameters
    ----------
    center : tuple of float
        Centre (``y`` equals the radius when it rests on the table).
    radius : float
        Radius.
    colour : tuple of float
        RGB in 0..1.
    """

    center: Vec3
    radius: float
    colour: Vec3
    label: str = "sphere"

    def points(self, camera: PinholeCamera, count: int = 720) -> np.ndarray:
        """Points of the silhouette (the circle where lines of sight graze the sphere).

        With ``d = center - camera``, ``D = |d|``, the grazing points form a circle of
        radius ``r sqrt(1 - r^2/D^2)`` centred at ``center - (r^2 / D) d / D`` in the plane
        perpendicular to ``d``.
        """
        centre = np.asarray(self.center, dtype=np.float64)
        d = centre - np.asarray(camera.location, dtype=np.float64)
        dist = float(np.linalg.norm(d))
        axis = d / dist
        r = self.radius
        ring_centre = centre - (r * r / dist) * axis
        ring_radius = r * np.sqrt(max(0.0, 1.0 - (r / dist) ** 2))
        helper = np.array([0.0, 1.0, 0.0]) if abs(axis[1]) < 0.9 else np.array([1.0, 0.0, 0.0])
        e1 = np.cross(axis, helper)
        e1 /= np.linalg.norm(e1)
        e2 = np.cross(axis, e1)
        t = np.linspace(0.0, 2 * np.pi, count, endpoint=False)[:, None]
        return ring_centre + ring_radius * (np.cos(t) * e1 + np.sin(t) * e2)

    def pov(self, flat: bool = False) -> str:
        """POV-Ray text (``flat``: unlit white, for masks)."""
        look = (
            _FLAT
            if flat
            else (
                f"pigment {{ {_rgb(self.colour)} }} finish {{ ambient 0.12 diffuse 0.75 "
                "specular 0.3 roughness 0.02 }"
            )
        )
        c = ", ".join(f"{v:.6f}" for v in self.center)
        return f"sphere {{ <{c}>, {self.radius:.6f} {look} }}"


@dataclass(frozen=True)
class RubikCube:
    """A Rubik's-style cube: a dark body with 3 x 3 stickers on each face.

    Parameters
    ----------
    center : tuple of float
        Centre of the body.
    size : float
        Side of the body.
    yaw : float
        Rotation about the vertical axis in degrees.
    stickers : tuple of RGB tuples
        54 colours: 9 per face, faces in the order ``+x, -x, +y, -y, +z, -z``, each
        face's stickers row by row.
    """

    center: Vec3
    size: float
    yaw: float
    stickers: tuple[Vec3, ...]
    label: str = "cube"

    #: sticker side as a fraction of a third of the body, and how far it stands out
    STICKER_FILL = 0.86
    STICKER_DEPTH = 0.012

    def _sticker_boxes(self) -> list[tuple[np.ndarray, np.ndarray]]:
        half = self.size / 2
        third = self.size / 3
        side = third * self.STICKER_FILL / 2
        depth = self.size * self.STICKER_DEPTH
        boxes = []
        for axis in range(3):
            for sign in (1.0, -1.0):
                others = [a for a in range(3) if a != axis]
                for row in range(3):
                    for col in range(3):
                        centre = np.zeros(3)
                        centre[axis] = sign * half
                        centre[others[0]] = (row - 1) * third
                        centre[others[1]] = (col - 1) * third
                        low = centre.copy()
                        high = centre.copy()
                        low[others] -= side
                        high[others] += side
                        low[axis] = min(sign * half, sign * (half + depth))
                        high[axis] = max(sign * half, sign * (half + depth))
                        boxes.append((low, high))
        return boxes

    def points(self, camera: PinholeCamera) -> np.ndarray:
        """The body's and every sticker's corners (their projection bounds the silhouette)."""
        half = self.size / 2
        local = [_box_corners(np.full(3, -half), np.full(3, half))]
        local += [_box_corners(low, high) for low, high in self._sticker_boxes()]
        return np.vstack(local) @ yaw_matrix(self.yaw).T + np.asarray(self.center)

    def pov(self, flat: bool = False) -> str:
        """POV-Ray text (``flat``: unlit white, for masks)."""
        half = self.size / 2
        parts = [
            f"box {{ <{-half:.6f}, {-half:.6f}, {-half:.6f}>, <{half:.6f}, {half:.6f}, {half:.6f}> "
            + (_FLAT if flat else "pigment { rgb <0.03, 0.03, 0.03> } finish { ambient 0.05 }")
            + " }"
        ]
        for (low, high), colour in zip(self._sticker_boxes(), self.stickers, strict=True):
            look = (
                _FLAT
                if flat
                else (
                    f"pigment {{ {_rgb(colour)} }} "
                    "finish { ambient 0.08 diffuse 0.8 specular 0.15 }"
                )
            )
            lo = ", ".join(f"{v:.6f}" for v in low)
            hi = ", ".join(f"{v:.6f}" for v in high)
            parts.append(f"box {{ <{lo}>, <{hi}> {look} }}")
        body = "\n  ".join(parts)
        return f"union {{\n  {body}\n  {pov_matrix(yaw_matrix(self.yaw), self.center)}\n}}"


@dataclass(frozen=True)
class Light:
    """A point light.

    Parameters
    ----------
    location : tuple of float
        Position.
    colour : tuple of float
        RGB intensity.
    fade_distance : float or None
        POV-Ray ``fade_distance`` (with ``fade_power 2``) for light that falls off.
    shadows : bool
        Whether it casts shadows.
    area : float or None
        Side in metres of a square area light (6 x 6 samples, adaptive, circular,
        oriented towards each point it lights) for soft shadows; None: a point light.
    """

    location: Vec3
    colour: Vec3
    fade_distance: float | None = None
    shadows: bool = True
    area: float | None = None

    def pov(self) -> str:
        """POV-Ray text."""
        loc = ", ".join(f"{v:.6f}" for v in self.location)
        extra = ""
        if self.fade_distance is not None:
            extra += f" fade_distance {self.fade_distance:.6f} fade_power 2"
        if self.area is not None:
            side = f"{self.area:.6f}"
            extra += (f" area_light <{side}, 0, 0>, <0, 0, {side}>, 6, 6"
                      " adaptive 1 circular orient")
        if not self.shadows:
            extra += " shadowless"
        return f"light_source {{ <{loc}> color {_rgb(self.colour)}{extra} }}"
