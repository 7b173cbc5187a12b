"""The pinhole camera shared by POV-Ray and the ground-truth projection.

POV-Ray's conventions (left-handed: ``x`` right, ``y`` up, ``z`` away from the
viewer) with a camera written as::

    camera { perspective location L right x*W/H up y angle A look_at T }

* ``direction`` points from ``L`` to ``T``; its length is ``0.5 * |right| / tan(A / 2)``
  (``angle`` is the horizontal field of view);
* ``right = normalize(sky x direction) * W/H`` and ``up = normalize(direction x right)``
  (``sky = y``), which for a camera looking along ``+z`` gives ``right = +x``, ``up = +y``;
* a point ``P`` with ``d = P - L`` lands on the image plane at
  ``u = (d . r^) / (d . D^) * |D|``, ``v = (d . u^) / (d . D^) * |D|``, and the image spans
  ``u`` in ``[-|right|/2, |right|/2]`` from left to right and ``v`` in ``[-1/2, 1/2]``
  from bottom to top, so in pixels (0 at the left/top image border)::

      x = (u / |right| + 1/2) * W,    y = (1/2 - v / |up|) * H
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PinholeCamera"]


def _unit(vector: np.ndarray) -> np.ndarray:
    norm = float(np.linalg.norm(vector))
    if norm == 0.0:
        raise ValueError("zero-length vector")
    return vector / norm


@dataclass(frozen=True)
class PinholeCamera:
    """A perspective camera in POV-Ray's conventions.

    Parameters
    ----------
    location : tuple of float
        Camera position.
    look_at : tuple of float
        The point at the image centre.
    angle : float
        Horizontal field of view in degrees.
    width, height : int
        Image size in pixels (``right`` is ``x * width / height``, ``up`` is ``y``).
    """

    location: tuple[float, float, float]
    look_at: tuple[float, float, float]
    angle: float
    width: int
    height: int

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Return POV-Ray's ``right``, ``up`` and ``direction`` vectors (with their lengths)."""
        aspect = self.width / self.height
        forward = _unit(np.subtract(self.look_at, self.location).astype(np.float64))
        sky = np.array([0.0, 1.0, 0.0])
        right = _unit(np.cross(sky, forward))
        up = _unit(np.cross(forward, right))
        length = 0.5 * aspect / np.tan(np.deg2rad(self.angle) / 2)
        return right * aspect, up, forward * length

    def project(self, points: np.ndarray) -> np.ndarray:
        """Project ``N x 3`` world points to ``N x 2`` pixel coordinates ``(x, y)``.

        Points at or behind the camera plane come out as NaN.
        """
        right, up, direction = self.basis()
        d = np.atleast_2d(np.asarray(points, dtype=np.float64)) - np.asarray(self.location)
        depth_len = float(np.linalg.norm(direction))
        depth = d @ (direction / depth_len)
        with np.errstate(divide="ignore", invalid="ignore"):
            u = (d @ (right / np.linalg.norm(right))) / depth * depth_len
            v = (d @ up) / depth * depth_len
        aspect = float(np.linalg.norm(right))
        x = (u / aspect + 0.5) * self.width
        y = (0.5 - v) * self.height
        out = np.column_stack([x, y])
        out[depth <= 1e-9] = np.nan
        return out

    def to_pov(self) -> str:
        """Return the POV-Ray ``camera`` block (``look_at`` last, as POV-Ray wants)."""
        loc = ", ".join(f"{v:.6f}" for v in self.location)
        target = ", ".join(f"{v:.6f}" for v in self.look_at)
        aspect = self.width / self.height
        return (
            f"camera {{ perspective location <{loc}> right x*{aspect:.8f} up y "
            f"angle {self.angle:.6f} look_at <{target}> }}"
        )
