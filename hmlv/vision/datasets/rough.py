"""A rough-sketch line-drawing generator: every stroke drawn as two loose passes.

The look of sketching libraries in the manner of rough.js, by another method than
both :mod:`~hmlv.vision.datasets.synth` (one wobbled polyline per edge) and
:mod:`~hmlv.vision.datasets.mpl_drawings`: the objects' geometry comes from
:mod:`~hmlv.vision.datasets.shapes`, but each edge is drawn **twice**, each pass a
cubic Bezier curve from jittered end points through two control points pushed
sideways (the *bowing*, growing with the edge's length), and each arc twice as a
closed or open curve of jittered radius, a full ellipse running on past its start
(the closing overlap of a quick hand).  The same random breaks cut both passes of a
stroke (a pen lifted: gaps of 2-5 stroke widths).  Strokes are rasterised at twice
the resolution with OpenCV's anti-aliased lines and reduced by area averaging.

The truth box of an object is the extent of its pixels covered at least a quarter.
Ink and paper colours are drawn per image (dark ink of any hue on light paper).
"""

from __future__ import annotations

import colorsys
import math
import os
from collections.abc import Callable
from dataclasses import dataclass

import cv2
import numpy as np

from hmlv.errors import ConfigError

from .image_sets import balanced, write_image_set
from .shapes import (
    SYNTHETIC_LABELS,
    Arc,
    Segment,
    ShapeGeometry,
    make_shape,
    rotate_shape,
    shape_extent,
    translate_shape,
)
from .truth import TruthImage, TruthObject, TruthSet

__all__ = ["RoughSpec", "draw_rough", "generate_rough_set"]

#: rasterisation factor (strokes drawn at this many times the resolution)
_SCALE = 2


@dataclass(frozen=True)
class RoughSpec:
    """Options of the rough-sketch generator.

    Parameters
    ----------
    size : tuple of int
        Image ``(width, height)``.
    n_objects : int
        Objects per image.
    classes : tuple of str
        Drawn from (``square, triangle, cone, cylinder, train``), balanced over a set.
    rotations : tuple of float
        Degrees, counter-clockwise on screen.
    width : tuple of float
        Range of the stroke width in pixels (one per object).
    roughness : tuple of float
        Range of the end-point jitter of a pass, pixels (one per object).
    bowing : tuple of float
        Range of the sideways push of a pass's control points, as a share of the
        edge's length (one per object).
    gap_rate : tuple of float
        Range of the pen lifts per 100 px of stroke (Poisson; one rate per object).
    size_range, train_size_range : tuple of float
        Object size as a share of ``min(width, height)``.
    min_gap : int
        Least distance in pixels between objects' boxes and from the border.
    """

    size: tuple[int, int] = (640, 480)
    n_objects: int = 2
    classes: tuple[str, ...] = SYNTHETIC_LABELS
    rotations: tuple[float, ...] = (0.0, 30.0, 45.0, 60.0, 90.0)
    width: tuple[float, float] = (1.2, 3.0)
    roughness: tuple[float, float] = (1.5, 4.0)
    bowing: tuple[float, float] = (0.01, 0.04)
    gap_rate: tuple[float, float] = (0.5, 1.5)
    size_range: tuple[float, float] = (0.16, 0.3)
    train_size_range: tuple[float, float] = (0.25, 0.4)
    min_gap: int = 10

    def __post_init__(self) -> None:
        for label in self.classes:
            if label not in SYNTHETIC_LABELS:
                raise ConfigError(f"unknown rough-sketch class '{label}'")
        if not self.classes or not self.rotations:
            raise ConfigError("no classes or no rotations given")
        for name, (low, high) in (("width", self.width), ("roughness", self.roughness),
                                  ("bowing", self.bowing), ("gap rate", self.gap_rate)):
            if not 0 <= low <= high:
                raise ConfigError(f"bad {name} range ({low}, {high})")


def _bezier(p0, p1, p2, p3, step: float = 1.5) -> np.ndarray:
    """Points of a cubic Bezier curve about ``step`` px apart."""
    length = float(np.linalg.norm(p1 - p0) + np.linalg.norm(p2 - p1) + np.linalg.norm(p3 - p2))
    t = np.linspace(0.0, 1.0, max(3, math.ceil(length / step) + 1))[:, None]
    return ((1 - t) ** 3 * p0 + 3 * (1 - t) ** 2 * t * p1 + 3 * (1 - t) * t * t * p2
            + t ** 3 * p3)


def _line_pass(seg: Segment, rough: float, bow: float, rng: np.random.Generator) -> np.ndarray:
    """One loose pass over a straight edge."""
    a, b = np.asarray(seg.p1, float), np.asarray(seg.p2, float)
    length = float(np.linalg.norm(b - a))
    if length < 1e-9:
        return np.stack([a, b])
    u = (b - a) / length
    n = np.array([-u[1], u[0]])
    jitter = min(rough, 0.1 * length)
    a2 = a + rng.uniform(-jitter, jitter, 2)
    b2 = b + rng.uniform(-jitter, jitter, 2)
    push = bow * length
    c1 = a + (b - a) * rng.uniform(0.2, 0.45) + n * rng.uniform(-push, push)
    c2 = a + (b - a) * rng.uniform(0.55, 0.8) + n * rng.uniform(-push, push)
    return _bezier(a2, c1, c2, b2)


def _arc_pass(arc: Arc, rough: float, rng: np.random.Generator) -> np.ndarray:
    """One loose pass over an arc: radius jittered smoothly, a full ellipse overlapping
    its start by 10-30 degrees."""
    a, b = arc.axes
    start, end = arc.start, arc.end
    if arc.end - arc.start >= 360.0 - 1e-9:
        start = rng.uniform(0.0, 360.0)
        end = start + 360.0 + rng.uniform(10.0, 30.0)
    else:
        start += rng.uniform(-3.0, 3.0)
        end += rng.uniform(-3.0, 3.0)
    span = math.radians(end - start)
    count = max(8, math.ceil(span * max(a, b) / 1.5) + 1)
    t = math.radians(start) + np.linspace(0.0, span, count)
    # a smooth radial jitter: a few random harmonics, at most ``rough`` px
    k = np.arange(1, 4)
    phase = rng.uniform(0, 2 * np.pi, 3)
    amp = rng.uniform(-1.0, 1.0, 3) * rough / 3.0
    dr = (amp[None, :] * np.sin(k[None, :] * t[:, None] + phase[None, :])).sum(axis=1)
    phi = math.radians(arc.angle)
    ca, sa = math.cos(phi), math.sin(phi)
    ex, ey = (a + dr) * np.cos(t), (b + dr) * np.sin(t)
    x = arc.center[0] + ex * ca - ey * sa
    y = arc.center[1] + ex * sa + ey * ca
    return np.column_stack([x, y])


def _breaks(length: float, width: float, rate: float, rng: np.random.Generator):
    """Intervals (shares of the stroke) where the pen is lifted."""
    out = []
    for _ in range(int(rng.poisson(rate * length / 100.0))):
        gap = rng.uniform(2.0, 5.0) * max(width, 1.0)
        at = rng.uniform(0.1, 0.9)
        out.append((at, at + gap / max(length, 1e-9)))
    return out


def _cut(points: np.ndarray, gaps) -> list[np.ndarray]:
    """A polyline with the share intervals ``gaps`` of its length removed."""
    if not gaps:
        return [points]
    steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(steps)])
    s /= max(float(s[-1]), 1e-9)
    keep = np.ones(len(points), dtype=bool)
    for lo, hi in gaps:
        keep &= ~((s >= lo) & (s <= hi))
    runs = np.split(np.flatnonzero(keep), np.flatnonzero(np.diff(np.flatnonzero(keep)) > 1) + 1)
    return [points[r] for r in runs if len(r) >= 2]


def _strokes(shape: ShapeGeometry, width: float, rough: float, bow: float, rate: float,
             rng: np.random.Generator) -> list[np.ndarray]:
    """Every pass of every edge and arc, broken where the pen lifts."""
    out = []
    for seg in shape.segments:
        length = float(np.hypot(seg.p2[0] - seg.p1[0], seg.p2[1] - seg.p1[1]))
        gaps = _breaks(length, width, rate, rng)
        for _ in range(2):
            out += _cut(_line_pass(seg, rough, bow, rng), gaps)
    for arc in shape.arcs:
        length = math.radians(arc.end - arc.start) * 0.5 * (arc.axes[0] + arc.axes[1])
        gaps = _breaks(length, width, rate, rng)
        for _ in range(2):
            out += _cut(_arc_pass(arc, rough, rng), gaps)
    return out


def _coverage(polylines: list[np.ndarray], width: float, shape: tuple[int, int]) -> np.ndarray:
    """Ink coverage ``float[h, w]`` in 0..1: anti-aliased lines at twice the resolution,
    area-averaged down."""
    h, w = shape
    big = np.zeros((h * _SCALE, w * _SCALE), np.uint8)
    thick = max(1, round(width * _SCALE))
    for line in polylines:
        pts = np.rint((line * _SCALE + (_SCALE - 1) / 2) * 16).astype(np.int32)
        cv2.polylines(big, [pts.reshape(-1, 1, 2)], False, 255, thick, cv2.LINE_AA, 4)
    return cv2.resize(big, (w, h), interpolation=cv2.INTER_AREA).astype(np.float64) / 255.0


def _colours(rng: np.random.Generator):
    ink = colorsys.hsv_to_rgb(rng.uniform(0, 1), rng.uniform(0, 1), rng.uniform(0.0, 0.35))
    paper = colorsys.hsv_to_rgb(rng.uniform(0, 1), rng.uniform(0, 0.2), rng.uniform(0.88, 1.0))
    return np.array(ink) * 255.0, np.array(paper) * 255.0


def _place(label: str, theta: float, spec: RoughSpec, placed: list, pad: float,
           rng: np.random.Generator) -> ShapeGeometry | None:
    """A sized, turned shape clear of the boxes in ``placed`` (appended), or ``None``."""
    width, height = spec.size
    small, large = spec.train_size_range if label == "train" else spec.size_range
    for _ in range(400):
        size = min(width, height) * rng.uniform(small, large)
        variant = {}
        if label == "cone":
            variant["cone_base"] = ("full", "front")[int(rng.integers(0, 2))]
        elif label == "train":
            variant["wheels"] = ("separate", "sectors")[int(rng.integers(0, 2))]
        shape = rotate_shape(make_shape(label, size, rng, **variant), theta)
        x0, y0, x1, y1 = shape_extent(shape)
        bw, bh = x1 - x0 + 2 * pad, y1 - y0 + 2 * pad
        m = spec.min_gap
        if bw + 2 * m > width or bh + 2 * m > height:
            continue
        left, top = rng.uniform(m, width - m - bw), rng.uniform(m, height - m - bh)
        box = (left, top, left + bw, top + bh)
        if any(not (box[2] + m <= o[0] or o[2] + m <= box[0] or box[3] + m <= o[1]
                    or o[3] + m <= box[1]) for o in placed):
            continue
        placed.append(box)
        return translate_shape(shape, left + pad - x0, top + pad - y0)
    return None


def draw_rough(spec: RoughSpec, rng: np.random.Generator, labels, rotations
               ) -> tuple[np.ndarray, tuple[TruthObject, ...]]:
    """One image (``uint8[h, w, 3]`` RGB) of the given objects, and their truth.

    Raises
    ------
    ConfigError
        The objects do not fit without overlapping.
    """
    width, height = spec.size
    for _ in range(20):
        ink, paper = _colours(rng)
        canvas = np.empty((height, width, 3))
        canvas[:] = paper
        placed: list = []
        objects = []
        for label, theta in zip(labels, rotations, strict=True):
            stroke = float(rng.uniform(*spec.width))
            rough = float(rng.uniform(*spec.roughness))
            bow = float(rng.uniform(*spec.bowing))
            rate = float(rng.uniform(*spec.gap_rate))
            shape = _place(label, float(theta), spec, placed, stroke + 2 * rough + 6.0, rng)
            if shape is None:
                break
            cover = _coverage(_strokes(shape, stroke, rough, bow, rate, rng), stroke,
                              (height, width))
            canvas = canvas * (1.0 - cover[..., None]) + ink * cover[..., None]
            ys, xs = np.nonzero(cover >= 0.25)
            objects.append(TruthObject(label, (float(xs.min()), float(ys.min()),
                                               float(xs.max() - xs.min() + 1),
                                               float(ys.max() - ys.min() + 1))))
        else:
            return np.rint(canvas).astype(np.uint8), tuple(objects)
    raise ConfigError(f"cannot place {len(labels)} rough-sketch objects in a "
                      f"{width}x{height} image")


def generate_rough_set(outdir: str | os.PathLike, n_images: int, rng: np.random.Generator,
                       spec: RoughSpec | None = None, *, prefix: str = "rough_",
                       progress: Callable[[int], None] | None = None) -> TruthSet:
    """Generate ``n_images`` rough sketches into ``outdir`` with ``truth.json``.

    Classes and rotations are balanced over the set (cycled, then shuffled).

    Returns
    -------
    TruthSet
        What ``outdir/truth.json`` holds.
    """
    spec = spec or RoughSpec()
    total = max(0, n_images) * spec.n_objects
    labels = balanced(spec.classes, total, rng)
    rotations = balanced(spec.rotations, total, rng)

    def draw(i: int, name: str) -> tuple[np.ndarray, TruthImage]:
        chunk = slice(i * spec.n_objects, (i + 1) * spec.n_objects)
        image, objects = draw_rough(spec, rng, labels[chunk], rotations[chunk])
        return image, TruthImage(name, objects)

    return write_image_set(outdir, n_images, draw, prefix=prefix, progress=progress)
