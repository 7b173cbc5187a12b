"""The synthetic set of thesis §4.3: 2D line drawings with ground truth and drawn primitives.

Each image holds ``n_objects`` line drawings (square, triangle, cone, cylinder, train;
layouts in :mod:`hmlv.vision.datasets.shapes`), dark ink (2-3 px, no anti-aliasing) on
a light background, each rotated by one of the rotations (0/30/45/60/90 degrees by
default) about its own centre, at a random size and position with no two objects'
boxes closer than ``min_gap`` pixels.  Optional corruption: hand-drawn wobble (each
edge's centre line displaced sideways by a smooth random offset of at most ``wobble``
pixels), broken boundaries (gaps of 6-14 px, ``gap_rate`` per 100 px of edge on
average) and image noise (:mod:`hmlv.vision.datasets.noise`).

Further variation (all off by default, so the default output is unchanged): cone
bases drawn as their front half only and train wheels as one circle split into two
sectors (:mod:`~hmlv.vision.datasets.shapes`), overshooting stroke ends (each
stroke extended at both ends by up to ``overshoot`` px along its end direction),
anti-aliased strokes (``cv2.LINE_AA``, the ink blended over the background by its
coverage), and filled shapes (the region a closed outline encloses painted in a
fill colour, the outline drawn over it).  :mod:`~hmlv.vision.datasets.styles`
groups these into named style families.

The recorded primitives are the *ideal* edges (before wobble, overshoot and gaps);
the recorded box is the tight extent of the object's drawn pixels (with wobble and
overshoot, before noise; with anti-aliasing, the pixels at least a quarter covered).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from hmlv.errors import ConfigError, did_you_mean

from .files import write_png
from .image_sets import balanced
from .noise import apply_noise, format_noise, parse_noise
from .shapes import (
    CONE_BASES,
    SYNTHETIC_LABELS,
    WHEELS,
    Arc,
    Segment,
    ShapeGeometry,
    arc_points,
    make_shape,
    rotate_shape,
    segment_points,
    shape_extent,
    translate_shape,
)
from .truth import TruthImage, TruthObject, TruthSet, read_truth, write_truth

__all__ = [
    "SyntheticSpec",
    "SyntheticObject",
    "SyntheticImage",
    "draw_synthetic",
    "generate_synthetic_set",
    "HAND_DRAWN_WOBBLE",
    "HAND_DRAWN_GAP_RATE",
]

#: wobble amplitude (px) that ``hmlv synth --hand-drawn`` uses
HAND_DRAWN_WOBBLE = 1.5
#: gaps per 100 px of edge that ``hmlv synth --hand-drawn`` uses
HAND_DRAWN_GAP_RATE = 0.5


@dataclass(frozen=True)
class SyntheticSpec:
    """Options of the synthetic generator.

    Parameters
    ----------
    size : tuple of int
        Image ``(width, height)`` in pixels.
    n_objects : int
        Objects per image.
    classes : tuple of str
        Classes drawn from (subset of ``square, triangle, cone, cylinder, train``).
    rotations : tuple of float
        Rotations in degrees (counter-clockwise on screen).
    noise : str
        Noise description (``none``, ``sp-0.03``, ``rgb-0.008``, ``gauss-4``, joined by ``+``).
    wobble : float
        Hand-drawn wobble amplitude in pixels (0: straight).
    gap_rate : float
        Mean number of gaps per 100 px of edge (0: unbroken).
    thickness : tuple of int
        Inclusive range of OpenCV's stroke ``thickness`` (one value per object; OpenCV
        draws thickness 2 about 3 px wide and 3 or 4 about 5 px wide).
    width : tuple of float, optional
        Range of the true stroke width in pixels (one value per object), drawn by 4x
        supersampling (coverage averaged back to the image; without anti-aliasing a
        pixel is ink when at least half covered).  Overrides ``thickness``.
    size_range : tuple of float
        Range of the size parameter ``s`` as a fraction of ``min(width, height)``
        (the default keeps every edge of a square, triangle, cone or cylinder at
        least 50 px long in a 640 x 480 image, the Hough minimum of the thesis).
    train_size_range : tuple of float
        The same for trains (whose footprint is ``1.65 s x 1.5 s``; the default keeps
        the cab's sides at least 50 px).
    min_gap : int
        Minimum distance in pixels between two objects' boxes (and from the border).
    background, ink : tuple of int
        RGB colours of the background and the strokes.
    cone_base : {"full", "front", "mixed"}
        Cone bases as full ellipses, front halves only, or either with equal odds.
    wheels : {"separate", "sectors", "mixed"}
        Train wheels as two circles, one circle split into two sectors, or either.
    overshoot : float
        Largest overshoot in pixels of a stroke's ends (0: strokes end where edges meet).
    antialias : bool
        Draw anti-aliased strokes.
    fill : tuple of int, optional
        RGB colour painted inside each object's closed outline (None: outlines only).
    """

    size: tuple[int, int] = (640, 480)
    n_objects: int = 2
    classes: tuple[str, ...] = ("square", "triangle", "cone", "cylinder")
    rotations: tuple[float, ...] = (0.0, 30.0, 45.0, 60.0, 90.0)
    noise: str = "none"
    wobble: float = 0.0
    gap_rate: float = 0.0
    thickness: tuple[int, int] = (2, 3)
    width: tuple[float, float] | None = None
    size_range: tuple[float, float] = (0.16, 0.3)
    train_size_range: tuple[float, float] = (0.25, 0.4)
    min_gap: int = 10
    background: tuple[int, int, int] = (245, 245, 245)
    ink: tuple[int, int, int] = (20, 20, 20)
    cone_base: str = "full"
    wheels: str = "separate"
    overshoot: float = 0.0
    antialias: bool = False
    fill: tuple[int, int, int] | None = None

    def __post_init__(self) -> None:
        width, height = self.size
        if width < 64 or height < 64:
            raise ConfigError(f"image size {width}x{height} is too small (at least 64x64)")
        if self.n_objects < 0:
            raise ConfigError("the number of objects must be non-negative")
        if not self.classes:
            raise ConfigError("no classes given")
        for label in self.classes:
            if label not in SYNTHETIC_LABELS:
                hint = did_you_mean(label, SYNTHETIC_LABELS)
                raise ConfigError(f"unknown synthetic class '{label}'{hint}")
        if not self.rotations:
            raise ConfigError("no rotations given")
        parse_noise(self.noise)
        if self.wobble < 0 or self.gap_rate < 0 or self.overshoot < 0:
            raise ConfigError("wobble, gap rate and overshoot must be non-negative")
        for name, value, allowed in (("cone base", self.cone_base, CONE_BASES),
                                     ("wheels", self.wheels, WHEELS)):
            if value not in (*allowed, "mixed"):
                hint = did_you_mean(value, (*allowed, "mixed"))
                raise ConfigError(f"unknown {name} '{value}'{hint}")
        low, high = self.thickness
        if not 1 <= low <= high <= 10:
            raise ConfigError(f"bad thickness range {self.thickness}")
        if self.width is not None and not 0.5 <= self.width[0] <= self.width[1] <= 10:
            raise ConfigError(f"bad stroke width range {self.width}")
        for sizes in (self.size_range, self.train_size_range):
            small, large = sizes
            if not 0 < small <= large <= 1:
                raise ConfigError(f"bad size range {sizes} (fractions 0 < min <= max <= 1)")


@dataclass(frozen=True)
class SyntheticObject:
    """One drawn object.

    Attributes
    ----------
    label : str
        Its class.
    bbox : tuple of int
        ``(x, y, w, h)``: the tight extent of its drawn pixels.
    rotation : float
        Degrees, counter-clockwise on screen.
    thickness : int
        OpenCV's stroke thickness (with ``SyntheticSpec.width``: the width rounded).
    width : float or None
        The true stroke width in pixels when ``SyntheticSpec.width`` set it.
    segments : tuple of Segment
        Its straight edges ``((x1, y1), (x2, y2))``.
    arcs : tuple of Arc
        Its visible elliptical arcs ``(center, axes, angle, start, end)``.
    """

    label: str
    bbox: tuple[int, int, int, int]
    rotation: float
    thickness: int
    segments: tuple[Segment, ...]
    arcs: tuple[Arc, ...]
    width: float | None = None

    def truth(self) -> TruthObject:
        """Return the ground-truth record."""
        return TruthObject(self.label, tuple(float(v) for v in self.bbox))


@dataclass(frozen=True)
class SyntheticImage:
    """A generated image with its truth.

    Attributes
    ----------
    image : ndarray
        ``H x W x 3`` uint8 RGB, with noise.
    clean : ndarray
        The same before noise.
    objects : tuple of SyntheticObject
        The objects drawn.
    noise : str
        Canonical noise description.
    """

    image: np.ndarray
    clean: np.ndarray
    objects: tuple[SyntheticObject, ...]
    noise: str

    @property
    def segments(self) -> tuple[Segment, ...]:
        """Every object's straight edges."""
        return tuple(seg for obj in self.objects for seg in obj.segments)

    @property
    def arcs(self) -> tuple[Arc, ...]:
        """Every object's visible arcs."""
        return tuple(arc for obj in self.objects for arc in obj.arcs)

    def truth_entry(self, name: str, view: str = "front") -> TruthImage:
        """Return the ground-truth record of this image saved as ``name``."""
        return TruthImage(name, tuple(obj.truth() for obj in self.objects), self.noise, view)


def draw_synthetic(
    spec: SyntheticSpec,
    rng: np.random.Generator,
    labels: Sequence[str] | None = None,
    rotations: Sequence[float] | None = None,
) -> SyntheticImage:
    """Draw one synthetic image.

    Parameters
    ----------
    spec : SyntheticSpec
        The options.
    rng : numpy.random.Generator
        The only source of randomness (same state, same image).
    labels : sequence of str, optional
        The objects' classes (default: drawn uniformly from ``spec.classes``);
        its length overrides ``spec.n_objects``.
    rotations : sequence of float, optional
        The objects' rotations (default: drawn uniformly from ``spec.rotations``).

    Returns
    -------
    SyntheticImage
        The image, the noise-free image, and every object with its box and primitives.

    Raises
    ------
    ConfigError
        The objects do not fit into the image without overlapping.
    """
    width, height = spec.size
    if labels is None:
        labels = [spec.classes[int(i)] for i in rng.integers(0, len(spec.classes), spec.n_objects)]
    if rotations is None:
        picks = rng.integers(0, len(spec.rotations), len(labels))
        rotations = [spec.rotations[int(i)] for i in picks]
    if len(rotations) != len(labels):
        raise ConfigError("labels and rotations differ in length")

    for _ in range(_LAYOUT_RESTARTS):
        try:
            canvas, objects = _draw_objects(labels, rotations, spec, rng)
            break
        except _NoRoom as err:  # an unlucky early placement: lay the whole image out again
            failed = err.count
    else:
        raise ConfigError(
            f"cannot place {failed} objects without overlap in a {width}x{height} image"
            " (use fewer objects, a smaller size range or a larger image)"
        )
    terms = parse_noise(spec.noise)
    image = apply_noise(canvas, terms, rng)
    return SyntheticImage(image, canvas, objects, format_noise(terms))


_LAYOUT_RESTARTS = 20


class _NoRoom(Exception):
    """One object found no free place; ``count`` is how many objects were being placed."""

    def __init__(self, count: int) -> None:
        super().__init__(count)
        self.count = count


def _draw_objects(labels, rotations, spec: SyntheticSpec, rng: np.random.Generator):
    """Place and draw every object on a fresh canvas (:class:`_NoRoom` when one cannot fit)."""
    width, height = spec.size
    canvas = np.empty((height, width, 3), dtype=np.uint8)
    canvas[:] = np.asarray(spec.background, dtype=np.uint8)
    placed: list[tuple[float, float, float, float]] = []
    objects = []
    for label, theta in zip(labels, rotations, strict=True):
        stroke = None
        if spec.width is None:
            thickness = int(rng.integers(spec.thickness[0], spec.thickness[1] + 1))
        else:
            stroke = float(rng.uniform(*spec.width))
            thickness = max(1, int(round(stroke)))
        shape = _place(label, float(theta), thickness, spec, placed, rng)
        polylines = list(_strokes(shape, spec, rng))
        if stroke is None:
            mask = np.zeros((height, width), dtype=np.uint8)
            line_type = cv2.LINE_AA if spec.antialias else cv2.LINE_8
            for polyline in polylines:
                pts = np.rint(polyline * 16).astype(np.int32).reshape(-1, 1, 2)
                cv2.polylines(mask, [pts], False, 255, thickness, line_type, 4)
        else:
            mask = _supersampled(polylines, stroke, (height, width), spec.antialias)
        if spec.fill is not None:
            canvas[_enclosed(mask)] = np.asarray(spec.fill, dtype=np.uint8)
        if spec.antialias:
            ys, xs = np.nonzero(mask >= 64)
            alpha = mask[..., None].astype(np.float64) / 255.0
            ink = np.asarray(spec.ink, dtype=np.float64)
            canvas[:] = np.rint(canvas * (1.0 - alpha) + ink * alpha).astype(np.uint8)
        else:
            ys, xs = np.nonzero(mask)
            canvas[mask > 0] = np.asarray(spec.ink, dtype=np.uint8)
        bbox = (
            int(xs.min()),
            int(ys.min()),
            int(xs.max() - xs.min() + 1),
            int(ys.max() - ys.min() + 1),
        )
        objects.append(
            SyntheticObject(label, bbox, float(theta), thickness, shape.segments, shape.arcs,
                            stroke)
        )
    return canvas, tuple(objects)


def _place(
    label: str,
    theta: float,
    thickness: int,
    spec: SyntheticSpec,
    placed: list[tuple[float, float, float, float]],
    rng: np.random.Generator,
) -> ShapeGeometry:
    """Size, rotate and position one object clear of ``placed`` (appends its box)."""
    width, height = spec.size
    unit = min(width, height)
    small, large = spec.train_size_range if label == "train" else spec.size_range
    pad = thickness / 2 + spec.wobble + spec.overshoot + 1
    margin = spec.min_gap
    for attempt in range(600):
        shrink = 0.9 ** (attempt // 100)
        size = unit * rng.uniform(small, large) * shrink
        variant = {}
        if label == "cone":
            variant["cone_base"] = _variant(spec.cone_base, CONE_BASES, rng)
        elif label == "train":
            variant["wheels"] = _variant(spec.wheels, WHEELS, rng)
        shape = rotate_shape(make_shape(label, size, rng, **variant), theta)
        xmin, ymin, xmax, ymax = shape_extent(shape)
        w, h = xmax - xmin + 2 * pad, ymax - ymin + 2 * pad
        if w + 2 * margin > width or h + 2 * margin > height:
            continue
        left = rng.uniform(margin, width - margin - w)
        top = rng.uniform(margin, height - margin - h)
        box = (left, top, left + w, top + h)
        if any(_near(box, other, spec.min_gap) for other in placed):
            continue
        placed.append(box)
        return translate_shape(shape, left + pad - xmin, top + pad - ymin)
    raise _NoRoom(len(placed) + 1)


_SUPER = 4


def _supersampled(polylines, stroke: float, shape: tuple[int, int], antialias: bool):
    """Stroke coverage 0..255 of ``polylines`` at width ``stroke`` px (4x supersampled)."""
    height, width = shape
    points = np.vstack(polylines)
    pad = stroke + 2
    x0 = max(0, int(np.floor(points[:, 0].min() - pad)))
    y0 = max(0, int(np.floor(points[:, 1].min() - pad)))
    x1 = min(width, int(np.ceil(points[:, 0].max() + pad)) + 1)
    y1 = min(height, int(np.ceil(points[:, 1].max() + pad)) + 1)
    big = np.zeros(((y1 - y0) * _SUPER, (x1 - x0) * _SUPER), dtype=np.uint8)
    thick = max(1, int(round(stroke * _SUPER)))
    for polyline in polylines:
        # pixel centres sit at (i + 0.5) / SUPER in the big raster's pixel units
        local = (polyline - (x0, y0)) * _SUPER + (_SUPER - 1) / 2
        pts = np.rint(local * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(big, [pts], False, 255, thick, cv2.LINE_8, 4)
    small = cv2.resize(big, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
    if not antialias:
        small = np.where(small >= 128, 255, 0).astype(np.uint8)
    mask = np.zeros((height, width), dtype=np.uint8)
    mask[y0:y1, x0:x1] = small
    return mask


def _variant(choice: str, allowed: tuple[str, ...], rng: np.random.Generator) -> str:
    """``choice`` itself, or for ``mixed`` one of ``allowed`` with equal odds."""
    if choice != "mixed":
        return choice
    return allowed[int(rng.integers(0, len(allowed)))]


def _enclosed(mask: np.ndarray) -> np.ndarray:
    """Pixels that a stroke mask encloses (not reachable from the border, not ink)."""
    barrier = np.pad((mask > 0).astype(np.uint8), 1)
    flood = barrier.copy()
    seeds = np.zeros((flood.shape[0] + 2, flood.shape[1] + 2), dtype=np.uint8)
    cv2.floodFill(flood, seeds, (0, 0), 2, flags=4)
    return (flood == 0)[1:-1, 1:-1]


def _near(a: tuple[float, ...], b: tuple[float, ...], gap: float) -> bool:
    apart_x = a[2] + gap <= b[0] or b[2] + gap <= a[0]
    apart_y = a[3] + gap <= b[1] or b[3] + gap <= a[1]
    return not (apart_x or apart_y)


def _strokes(shape: ShapeGeometry, spec: SyntheticSpec, rng: np.random.Generator):
    """Yield the polylines to draw: each primitive, wobbled and broken as the spec says."""
    polylines = [segment_points(seg) for seg in shape.segments]
    polylines += [arc_points(arc) for arc in shape.arcs]
    for points in polylines:
        steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
        arclength = np.concatenate([[0.0], np.cumsum(steps)])
        if spec.wobble > 0:
            points = _wobble(points, arclength, spec.wobble, rng)
        if spec.overshoot > 0:
            points = _overshoot(points, spec.overshoot, rng)
            steps = np.linalg.norm(np.diff(points, axis=0), axis=1)
            arclength = np.concatenate([[0.0], np.cumsum(steps)])
        if spec.gap_rate > 0:
            yield from _break(points, arclength, spec.gap_rate, rng)
        else:
            yield points


def _wobble(
    points: np.ndarray, arclength: np.ndarray, amplitude: float, rng: np.random.Generator
) -> np.ndarray:
    """Displace a polyline sideways by a smooth offset with ``|offset| <= amplitude``."""
    tangent = np.gradient(points, axis=0)
    norm = np.linalg.norm(tangent, axis=1, keepdims=True)
    normal = np.column_stack([-tangent[:, 1], tangent[:, 0]]) / np.maximum(norm, 1e-12)
    terms = 3
    wavelengths = rng.uniform(30.0, 150.0, terms)
    phases = rng.uniform(0.0, 2 * np.pi, terms)
    offset = np.sin(2 * np.pi * arclength[:, None] / wavelengths + phases).sum(axis=1)
    offset *= amplitude / terms
    return points + normal * offset[:, None]


def _overshoot(points: np.ndarray, largest: float, rng: np.random.Generator) -> np.ndarray:
    """Extend a polyline at both ends by up to ``largest`` px along its end directions."""
    ends = []
    for tip, inner in ((points[0], points[min(2, len(points) - 1)]),
                       (points[-1], points[max(-3, -len(points))])):
        direction = tip - inner
        norm = float(np.linalg.norm(direction))
        length = rng.uniform(0.0, largest)
        ends.append(tip + direction / norm * length if norm > 1e-9 else tip)
    return np.vstack([ends[0], points, ends[1]])


def _break(
    points: np.ndarray, arclength: np.ndarray, rate: float, rng: np.random.Generator
) -> list[np.ndarray]:
    """Cut gaps of 6-14 px into a polyline (Poisson count, ``rate`` per 100 px)."""
    total = float(arclength[-1])
    keep = np.ones(len(points), dtype=bool)
    for _ in range(int(rng.poisson(rate * total / 100.0))):
        length = rng.uniform(6.0, 14.0)
        start = rng.uniform(0.0, max(total - length, 0.0))
        keep &= ~((arclength >= start) & (arclength <= start + length))
    runs = []
    index = np.flatnonzero(keep)
    if len(index) == 0:
        return runs
    splits = np.flatnonzero(np.diff(index) > 1) + 1
    for run in np.split(index, splits):
        if len(run) >= 2:
            runs.append(points[run])
    return runs


def generate_synthetic_set(
    outdir: str | os.PathLike,
    n_images: int,
    rng: np.random.Generator,
    spec: SyntheticSpec | None = None,
    *,
    prefix: str = "synth_",
    append: bool = False,
    progress: Callable[[int], None] | None = None,
    vary: Callable[[SyntheticSpec, np.random.Generator], SyntheticSpec] | None = None,
) -> TruthSet:
    """Generate ``n_images`` synthetic images into ``outdir`` with ``truth.json``.

    Classes and rotations are balanced over the set: the ``n_images * n_objects``
    objects cycle through ``spec.classes`` and (independently) ``spec.rotations``,
    then each sequence is shuffled, so every class and rotation appears about
    equally often.

    Parameters
    ----------
    outdir : path-like
        Output folder (created if missing).
    n_images : int
        How many images.
    rng : numpy.random.Generator
        The only source of randomness.
    spec : SyntheticSpec, optional
        Generator options (default :class:`SyntheticSpec()`).
    prefix : str
        Image names are ``{prefix}{index:04d}.png``.
    append : bool
        Keep an existing ``truth.json`` and its images, numbering new images after them.
    progress : callable, optional
        Called with 1 after each image (for a progress bar).
    vary : callable, optional
        ``vary(spec, rng)`` returns the spec of each image in turn (colours, noise,
        stroke options drawn per image; see :mod:`~hmlv.vision.datasets.styles`); it
        must keep ``n_objects``.  Default: every image uses ``spec``.

    Returns
    -------
    TruthSet
        The truth written to ``outdir/truth.json`` (old entries first when appending).
    """
    spec = spec or SyntheticSpec()
    if n_images < 0:
        raise ConfigError("the number of images must be non-negative")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    truth_path = outdir / "truth.json"
    entries: list[TruthImage] = []
    if append and truth_path.exists():
        entries = list(read_truth(truth_path).images)
    taken = {entry.image for entry in entries}
    total = n_images * spec.n_objects
    labels = balanced(spec.classes, total, rng)
    rotations = balanced(spec.rotations, total, rng)
    index = 0
    for i in range(n_images):
        while f"{prefix}{index:04d}.png" in taken:
            index += 1
        name = f"{prefix}{index:04d}.png"
        taken.add(name)
        chunk = slice(i * spec.n_objects, (i + 1) * spec.n_objects)
        image_spec = spec if vary is None else vary(spec, rng)
        drawn = draw_synthetic(image_spec, rng, labels[chunk], rotations[chunk])
        write_png(outdir / name, drawn.image)
        entries.append(drawn.truth_entry(name))
        if progress is not None:
            progress(1)
    truth = TruthSet(tuple(entries))
    write_truth(truth_path, truth)
    return truth
