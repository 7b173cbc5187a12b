"""A second, independent image generator: matplotlib patches rasterised by Agg.

It shares nothing with :mod:`~hmlv.vision.datasets.synth` but the truth schema and
the noise module: its own geometry (drawn from the thesis's descriptions of the
seven classes, with its own proportions), its own rasteriser (matplotlib's Agg, not
OpenCV), its own hand-drawn look (matplotlib's sketch filter for wobble, dash
patterns for gaps, extended end points for overshoots), so that no artefact of one
generator can carry a detector's score.

Line drawings (pixel coordinates, ``y`` down, ``s`` the size):

* **square**: a square of side ``s``.
* **triangle**: base ``s``, apex 0.75-1.05 ``s`` above it, shifted up to 0.3 ``s``
  sideways.
* **cone**: base ellipse of semi-axes ``s/2`` and 0.15-0.3 ``s``, apex 0.9-1.4 ``s``
  above its centre; the sides run from the apex to the points where they *touch* the
  ellipse (true tangents, not the ends of its axis); the base drawn full, or its
  front half (below the tangent points) only.
* **cylinder**: ends of semi-axes ``s/2`` and 0.15-0.3 ``s``, 0.8-1.5 ``s`` apart; the
  top ellipse full, the bottom one its front half only.
* **train**: body square of side ``s``; a front square of side 0.55-0.75 ``s`` against
  its right side, bottoms aligned; a cab square of side 0.4-0.55 ``s`` standing on
  the front's top, centred on it (its top kept at least 0.06 ``s`` off the body's
  top); under the body two wheel circles (radius 0.16-0.22 ``s``, touching the body
  from below) or one wheel drawn as two semicircular wedges (a circle split by its
  diameter, the thesis's ``cylinderSectors``).

Rendered-looking solids (on a table: a matte colour with smooth blotches):

* **cube**: an oblique view of a cube of side ``s``: its front face, top face and one
  side face as three parallelograms in three shades of the cube's colour.
* **sphere**: a disc of diameter ``s`` shaded by a Lambertian light from the upper
  left (an image clipped to the disc) with a soft shadow ellipse on the table.

Each object is turned about its centre by one of the rotations (line drawings
only; solids stand upright) and placed with at least ``min_gap`` px between
boxes.  The truth box of an object is the extent of the pixels it darkens by at
least 40 grey levels when drawn alone in black on white (found by rendering it
so); the object is then moved by whole pixels to its place, which moves its
raster exactly.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from matplotlib import patches as mpatches
from matplotlib import transforms
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.image import AxesImage
from matplotlib.lines import Line2D

from hmlv.errors import ConfigError, did_you_mean

from .image_sets import balanced, write_image_set
from .noise import apply_noise, format_noise, parse_noise
from .truth import TruthImage, TruthObject, TruthSet

__all__ = ["MplSpec", "MPL_LABELS", "draw_mpl_image", "generate_mpl_set"]

#: the classes the second generator draws
MPL_LABELS: tuple[str, ...] = ("square", "triangle", "cone", "cylinder", "train", "cube", "sphere")
_SOLIDS = ("cube", "sphere")
_MASK_LEVEL = 40


class _DiscImage(AxesImage):
    """A sphere's shading: an image clipped to ``disc`` (placed with the image)."""

    def __init__(self, axes, disc: mpatches.Circle, **kwargs) -> None:
        super().__init__(axes, **kwargs)
        self.disc = disc


@dataclass(frozen=True)
class MplSpec:
    """Options of the matplotlib generator.

    Parameters
    ----------
    size : tuple of int
        Image ``(width, height)``.
    n_objects : int
        Objects per image.
    classes : tuple of str
        Classes drawn from (:data:`MPL_LABELS`; cubes and spheres are solids).
    rotations : tuple of float
        Rotations in degrees (line drawings).
    line_width : tuple of float
        Range of the stroke width in pixels (one width per object).
    size_range : tuple of float
        Range of ``s`` as a fraction of ``min(width, height)`` (trains: 0.8 times it).
    ink, paper : tuple of int
        RGB of the strokes and of the background (line drawings).
    fill : tuple of int, optional
        RGB painted inside line drawings' outlines (None: outlines only).
    sketch : float
        Wobble amplitude in pixels (matplotlib's sketch filter; 0: straight).
    gaps : bool
        Break strokes with dash patterns (gaps of 5-12 px every 40-120 px).
    overshoot : float
        Largest overshoot of a straight edge's ends in pixels.
    half_bases : float
        Odds that a cone's base is only its front half (and that a train has one
        two-sector wheel).
    antialias : bool
        Anti-aliased strokes.
    noise : str
        Noise description (:func:`~hmlv.vision.datasets.noise.parse_noise`).
    min_gap : int
        Pixels between two objects' boxes and from the border.
    """

    size: tuple[int, int] = (640, 480)
    n_objects: int = 2
    classes: tuple[str, ...] = ("square", "triangle", "cone", "cylinder", "train")
    rotations: tuple[float, ...] = (0.0, 20.0, 45.0, 70.0, 90.0, 135.0)
    line_width: tuple[float, float] = (1.0, 4.0)
    size_range: tuple[float, float] = (0.16, 0.32)
    ink: tuple[int, int, int] = (25, 25, 30)
    paper: tuple[int, int, int] = (250, 250, 248)
    fill: tuple[int, int, int] | None = None
    sketch: float = 0.0
    gaps: bool = False
    overshoot: float = 0.0
    half_bases: float = 0.5
    antialias: bool = True
    noise: str = "none"
    min_gap: int = 10

    def __post_init__(self) -> None:
        for label in self.classes:
            if label not in MPL_LABELS:
                raise ConfigError(f"unknown class '{label}'{did_you_mean(label, MPL_LABELS)}")
        if not self.classes or not self.rotations or self.n_objects < 0:
            raise ConfigError("give at least one class and rotation, and n_objects >= 0")
        low, high = self.line_width
        if not 0.5 <= low <= high <= 10:
            raise ConfigError(f"bad line width range {self.line_width}")
        parse_noise(self.noise)


class _Canvas:
    """One Agg figure whose data coordinates are image pixels (``y`` down)."""

    def __init__(self, size: tuple[int, int]) -> None:
        width, height = size
        self.figure = Figure(figsize=(width / 100, height / 100), dpi=100)
        self.canvas = FigureCanvasAgg(self.figure)
        self.axes = self.figure.add_axes((0, 0, 1, 1))
        self.axes.set_xlim(0, width)
        self.axes.set_ylim(height, 0)
        self.axes.set_axis_off()
        self.size = size
        self.added: list = []

    def clear(self, colour) -> None:
        """Remove every artist added and paint the background ``colour`` (RGB 0..255)."""
        for artist in self.added:
            artist.remove()
        self.added = []
        self.figure.set_facecolor(_rgb(colour))
        self.axes.set_facecolor(_rgb(colour))

    def add(self, artists, transform) -> list:
        """Add ``artists`` (patches, lines, images) drawn through ``transform``."""
        placed = []
        for artist in artists:
            artist.set_transform(transform + self.axes.transData)
            if isinstance(artist, Line2D):
                self.axes.add_line(artist)
            elif isinstance(artist, AxesImage):
                self.axes.add_image(artist)
                if isinstance(artist, _DiscImage):
                    artist.disc.set_transform(transform + self.axes.transData)
                    artist.set_clip_path(artist.disc)
            else:
                self.axes.add_patch(artist)
            placed.append(artist)
        self.added += placed
        return placed

    def rgb(self) -> np.ndarray:
        """Render and return the ``H x W x 3`` uint8 image."""
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[..., :3].copy()


def _rgb(colour) -> tuple[float, float, float]:
    return tuple(float(c) / 255 for c in colour)


def _line(points, width: float, colour, spec: MplSpec, rng) -> Line2D:
    pts = np.asarray(points, dtype=float)
    line = Line2D(pts[:, 0], pts[:, 1], linewidth=width * 0.72, color=_rgb(colour),
                  solid_capstyle="round", solid_joinstyle="round",
                  antialiased=spec.antialias)
    _hand(line, spec, rng)
    return line


def _hand(artist, spec: MplSpec, rng) -> None:
    if spec.sketch > 0:
        artist.set_sketch_params(spec.sketch, float(rng.uniform(100, 200)), 3.0)
    if spec.gaps:
        dashes = []
        for _ in range(3):
            dashes += [float(rng.uniform(40, 120)) / 0.72, float(rng.uniform(5, 12)) / 0.72]
        width = artist.get_linewidth()
        artist.set_linestyle((float(rng.uniform(0, 50)), [d / max(width, 0.1) for d in dashes]))


def _extend(p, q, spec: MplSpec, rng):
    """The segment ``p``-``q``, its ends pushed out by up to ``spec.overshoot`` px."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    if spec.overshoot <= 0:
        return [p, q]
    unit = (q - p) / max(float(np.linalg.norm(q - p)), 1e-9)
    return [p - unit * rng.uniform(0, spec.overshoot), q + unit * rng.uniform(0, spec.overshoot)]


def _polygon(points, width, spec: MplSpec, rng, ink):
    """A closed outline (filled when the spec fills) as artists."""
    pts = np.asarray(points, float)
    artists = []
    if spec.fill is not None:
        artists.append(mpatches.Polygon(pts, closed=True, facecolor=_rgb(spec.fill),
                                        edgecolor="none", antialiased=spec.antialias))
    for k in range(len(pts)):
        artists.append(_line(_extend(pts[k], pts[(k + 1) % len(pts)], spec, rng),
                             width, ink, spec, rng))
    return artists


def _ellipse(centre, a, b, width, spec, rng, ink, theta1=0.0, theta2=360.0, fill=False):
    artists = []
    if fill and spec.fill is not None:
        artists.append(mpatches.Ellipse(centre, 2 * a, 2 * b, facecolor=_rgb(spec.fill),
                                        edgecolor="none", antialiased=spec.antialias))
    arc = mpatches.Arc(centre, 2 * a, 2 * b, theta1=theta1, theta2=theta2,
                       linewidth=width * 0.72, edgecolor=_rgb(ink), antialiased=spec.antialias)
    _hand(arc, spec, rng)
    artists.append(arc)
    return artists


def _tangents(apex, centre, a, b):
    """Points where lines from ``apex`` touch the axis-aligned ellipse (left, right)."""
    px, py = (apex[0] - centre[0]) / a, (apex[1] - centre[1]) / b
    r2 = px * px + py * py
    root = np.sqrt(max(r2 - 1.0, 0.0))
    out = []
    for sign in (-1.0, 1.0):
        ux = (px + sign * py * root) / r2
        uy = (py - sign * px * root) / r2
        out.append((centre[0] + a * ux, centre[1] + b * uy))
    return sorted(out)


def _drawing(label: str, s: float, width: float, spec: MplSpec, rng, ink, half: bool):
    """Artists of one line drawing in a local frame (``y`` down, roughly at the origin)."""
    if label == "square":
        return _polygon([(0, 0), (s, 0), (s, s), (0, s)], width, spec, rng, ink)
    if label == "triangle":
        h = s * rng.uniform(0.75, 1.05)
        apex = s / 2 + s * rng.uniform(-0.3, 0.3)
        return _polygon([(0, h), (s, h), (apex, 0)], width, spec, rng, ink)
    if label == "cone":
        a, b = s / 2, s * rng.uniform(0.15, 0.3)
        h = s * rng.uniform(0.9, 1.4)
        centre, apex = (0.0, h), (0.0, 0.0)
        left, right = _tangents(apex, centre, a, b)
        artists = []
        if spec.fill is not None:
            outline = [apex, left, *_front_points(centre, a, b, left, right), right]
            artists.append(mpatches.Polygon(outline, closed=True, facecolor=_rgb(spec.fill),
                                            edgecolor="none", antialiased=spec.antialias))
        for end in (left, right):
            artists.append(_line(_extend(apex, end, spec, rng), width, ink, spec, rng))
        if half:
            start = np.degrees(np.arctan2((right[1] - h) / b, right[0] / a))
            stop = np.degrees(np.arctan2((left[1] - h) / b, left[0] / a))
            artists += _ellipse(centre, a, b, width, spec, rng, ink, start, stop % 360)
        else:
            artists += _ellipse(centre, a, b, width, spec, rng, ink)
        return artists
    if label == "cylinder":
        a, b = s / 2, s * rng.uniform(0.15, 0.3)
        h = s * rng.uniform(0.8, 1.5)
        artists = []
        if spec.fill is not None:
            artists.append(mpatches.Rectangle((-a, 0), s, h, facecolor=_rgb(spec.fill),
                                              edgecolor="none", antialiased=spec.antialias))
            artists.append(mpatches.Ellipse((0, h), s, 2 * b, facecolor=_rgb(spec.fill),
                                            edgecolor="none", antialiased=spec.antialias))
        artists += _ellipse((0.0, 0.0), a, b, width, spec, rng, ink, fill=True)
        for x in (-a, a):
            artists.append(_line(_extend((x, 0), (x, h), spec, rng), width, ink, spec, rng))
        artists += _ellipse((0.0, h), a, b, width, spec, rng, ink, 0.0, 180.0)
        return artists
    return _train(s, width, spec, rng, ink, half)


def _front_points(centre, a, b, left, right, count: int = 24):
    start = np.arctan2((left[1] - centre[1]) / b, (left[0] - centre[0]) / a)
    stop = np.arctan2((right[1] - centre[1]) / b, (right[0] - centre[0]) / a)
    t = np.linspace(start, stop if stop < start else stop - 2 * np.pi, count)
    return [(centre[0] + a * np.cos(v), centre[1] + b * np.sin(v)) for v in t]


def _train(s, width, spec, rng, ink, sectors: bool):
    front = s * rng.uniform(0.55, 0.75)
    cab = s * rng.uniform(0.4, 0.55)
    while abs(front + cab - s) < 0.06 * s:
        cab = s * rng.uniform(0.4, 0.55)
    artists = _polygon([(0, 0), (s, 0), (s, s), (0, s)], width, spec, rng, ink)
    artists += _polygon([(s, s - front), (s + front, s - front), (s + front, s), (s, s)],
                        width, spec, rng, ink)
    left = s + (front - cab) / 2
    top = s - front - cab
    artists += _polygon([(left, top), (left + cab, top), (left + cab, top + cab),
                         (left, top + cab)], width, spec, rng, ink)
    face = _rgb(spec.fill) if spec.fill is not None else "none"
    if sectors:
        radius = s * rng.uniform(0.25, 0.32)
        for theta1, theta2 in ((90.0, 270.0), (270.0, 90.0)):
            wedge = mpatches.Wedge((s / 2, s + radius), radius, theta1, theta2,
                                   linewidth=width * 0.72, edgecolor=_rgb(ink), facecolor=face,
                                   antialiased=spec.antialias)
            _hand(wedge, spec, rng)
            artists.append(wedge)
        return artists
    radius = s * rng.uniform(0.16, 0.22)
    for x in (s * rng.uniform(0.2, 0.3), s * rng.uniform(0.7, 0.8)):
        wheel = mpatches.Circle((x, s + radius), radius, linewidth=width * 0.72,
                                edgecolor=_rgb(ink), facecolor=face, antialiased=spec.antialias)
        _hand(wheel, spec, rng)
        artists.append(wheel)
    return artists


def _solid(label: str, s: float, colour, axes, rng):
    """Artists of a shaded cube or sphere in a local frame."""
    base = np.asarray(colour, float)
    if label == "cube":
        depth = s * rng.uniform(0.3, 0.5)
        lean = np.deg2rad(rng.uniform(25, 50)) * (1 if rng.random() < 0.5 else -1)
        dx, dy = depth * np.cos(lean), -depth * abs(np.sin(lean))
        front = [(0, 0), (s, 0), (s, s), (0, s)]
        top = [(0, 0), (s, 0), (s + dx, dy), (dx, dy)]
        side = [(s, 0), (s + dx, dy), (s + dx, s + dy), (s, s)] if dx > 0 else \
            [(0, 0), (dx, dy), (dx, s + dy), (0, s)]
        shades = (rng.uniform(0.75, 0.95), rng.uniform(1.0, 1.25), rng.uniform(0.45, 0.65))
        return [mpatches.Polygon(face, closed=True, facecolor=np.clip(base * k, 0, 1),
                                 edgecolor=np.clip(base * k * 0.85, 0, 1), linewidth=0.5)
                for face, k in zip((front, top, side), shades, strict=True)]
    radius = s / 2
    grid = np.linspace(-1, 1, 96)
    x, y = np.meshgrid(grid, grid)
    z = np.sqrt(np.clip(1 - x * x - y * y, 0, 1))
    light = np.array([-0.45, -0.55, 0.7])
    light /= np.linalg.norm(light)
    lambert = np.clip(x * light[0] + y * light[1] + z * light[2], 0, 1)
    shade = 0.18 + 0.82 * lambert + 0.35 * lambert ** 30
    image = np.clip(base[None, None, :] * shade[..., None], 0, 1)
    shown = _DiscImage(axes, mpatches.Circle((0, 0), radius), interpolation="bilinear",
                       origin="upper", extent=(-radius, radius, radius, -radius))
    shown.set_data(image)
    return [shown]


def _build(label, s, width, spec: MplSpec, seed: int, colour, axes, half):
    """The artists of one object, centred on its nominal centre (the rotation pivot)."""
    rng = np.random.default_rng(seed)
    if label in _SOLIDS:
        artists = _solid(label, s, colour, axes, rng)
    else:
        artists = _drawing(label, s, width, spec, rng, spec.ink, half)
    return artists


#: nominal centre of each class's local frame, as multiples of ``s``
_CENTRES = {"square": (0.5, 0.5), "triangle": (0.5, 0.5), "cone": (0.0, 0.6),
            "cylinder": (0.0, 0.6), "train": (0.8, 0.6), "cube": (0.6, 0.4), "sphere": (0.0, 0.0)}


def _placing(label: str, s: float, theta: float, x: float, y: float) -> transforms.Affine2D:
    cx, cy = _CENTRES[label]
    return transforms.Affine2D().translate(-cx * s, -cy * s).rotate_deg(-theta).translate(x, y)


def _mask_of(canvas: _Canvas, artists, transform) -> np.ndarray:
    """Boolean mask of the pixels an object darkens, drawn alone in black on white."""
    canvas.clear((255, 255, 255))
    for artist in canvas.add(artists, transform):
        _blacken(artist)
    image = canvas.rgb()
    return (255 - image.min(axis=2).astype(int)) >= _MASK_LEVEL


def _blacken(artist) -> None:
    if isinstance(artist, AxesImage):
        artist.set_data(np.zeros_like(np.asarray(artist.get_array(), dtype=float)))
    elif isinstance(artist, Line2D):
        artist.set_color("black")
    else:
        if artist.get_edgecolor()[3] > 0 and artist.get_linewidth() > 0:
            artist.set_edgecolor("black")
        if artist.get_facecolor()[3] > 0:
            artist.set_facecolor("black")


def draw_mpl_image(spec: MplSpec, rng: np.random.Generator, labels=None):
    """Draw one image; return ``(rgb, truth objects, noise)``.

    Parameters
    ----------
    spec : MplSpec
        The options.
    rng : numpy.random.Generator
        The only source of randomness.
    labels : sequence of str, optional
        The objects' classes (default drawn from ``spec.classes``).

    Returns
    -------
    tuple
        ``(image, objects, noise)``: ``H x W x 3`` uint8 RGB, the truth objects,
        the canonical noise description.

    Raises
    ------
    ConfigError
        The objects do not fit.
    """
    width, height = spec.size
    if labels is None:
        labels = [spec.classes[int(i)] for i in rng.integers(0, len(spec.classes), spec.n_objects)]
    canvas = _Canvas(spec.size)
    unit = min(width, height)
    placed: list[tuple[int, int, int, int]] = []
    plans = []
    for label in labels:
        for attempt in range(200):
            small, large = spec.size_range
            scale = 0.8 if label == "train" else 1.0
            s = unit * rng.uniform(small, large) * scale * 0.93 ** (attempt // 20)
            line_w = float(rng.uniform(*spec.line_width))
            theta = 0.0 if label in _SOLIDS else float(
                spec.rotations[int(rng.integers(0, len(spec.rotations)))])
            colour = _solid_colour(rng)
            half = bool(rng.random() < spec.half_bases)
            seed = int(rng.integers(0, 2**63))
            plan = (label, s, line_w, spec, seed, colour, canvas.axes, half)
            mask = _mask_of(canvas, _build(*plan), _placing(label, s, theta, width / 2,
                                                             height / 2))
            ys, xs = np.nonzero(mask)
            if len(xs) == 0 or xs.min() == 0 or ys.min() == 0 or \
                    xs.max() == width - 1 or ys.max() == height - 1:
                continue
            bw, bh = int(xs.max() - xs.min()) + 1, int(ys.max() - ys.min()) + 1
            gap = spec.min_gap
            if bw + 2 * gap >= width or bh + 2 * gap >= height:
                continue
            left = int(rng.integers(gap, width - gap - bw))
            top = int(rng.integers(gap, height - gap - bh))
            box = (left, top, left + bw, top + bh)
            if any(_near(box, other, gap) for other in placed):
                continue
            placed.append(box)
            where = _placing(label, s, theta, width / 2 + left - int(xs.min()),
                             height / 2 + top - int(ys.min()))
            plans.append((plan, where, box))
            break
        else:
            raise ConfigError(f"cannot place {len(labels)} objects in a {width}x{height} image")
    canvas.clear(spec.paper)
    if any(label in _SOLIDS for label in labels):
        _table(canvas, rng)
    objects = []
    for plan, where, box in plans:
        if plan[0] in _SOLIDS:
            _shadow(canvas, box)
        canvas.add(_build(*plan), where)
        x0, y0, x1, y1 = box
        objects.append(TruthObject(plan[0], (float(x0), float(y0), float(x1 - x0),
                                             float(y1 - y0))))
    image = canvas.rgb()
    terms = parse_noise(spec.noise)
    return apply_noise(image, terms, rng), tuple(objects), format_noise(terms)


def _solid_colour(rng) -> tuple[float, float, float]:
    hue = rng.uniform(0, 1)
    sat = rng.uniform(0.0, 1.0) if rng.random() < 0.8 else 0.0
    value = rng.uniform(0.55, 1.0)
    k = (np.array([5.0, 3.0, 1.0]) + hue * 6) % 6
    rgb = value - value * sat * np.clip(np.minimum(k, 4 - k), 0, 1)
    return tuple(float(c) for c in rgb)


def _table(canvas: _Canvas, rng) -> None:
    """A matte table top with smooth blotches behind the solids."""
    width, height = canvas.size
    coarse = rng.uniform(-1, 1, (6, 8))
    grey = rng.uniform(0.35, 0.75)
    tone = np.clip(grey * (1 + rng.uniform(-0.15, 0.15, 3)), 0, 1)
    image = np.clip(tone[None, None, :] * (1 + 0.12 * coarse[..., None]), 0, 1)
    table = AxesImage(canvas.axes, interpolation="bicubic", origin="upper",
                      extent=(0, width, height, 0))
    table.set_data(image)
    table.set_zorder(0)
    canvas.add([table], transforms.Affine2D())


def _shadow(canvas: _Canvas, box) -> None:
    """A soft dark ellipse on the table under a solid."""
    x0, y0, x1, y1 = box
    shadow = mpatches.Ellipse(((x0 + x1) / 2 + (x1 - x0) * 0.12, y1 - 2), (x1 - x0) * 1.05,
                              (y1 - y0) * 0.18, facecolor=(0, 0, 0, 0.25), edgecolor="none",
                              zorder=1)
    canvas.add([shadow], transforms.Affine2D())


def _near(a, b, gap) -> bool:
    apart_x = a[2] + gap <= b[0] or b[2] + gap <= a[0]
    apart_y = a[3] + gap <= b[1] or b[3] + gap <= a[1]
    return not (apart_x or apart_y)


def generate_mpl_set(
    outdir: str | os.PathLike,
    n_images: int,
    rng: np.random.Generator,
    spec: MplSpec | None = None,
    *,
    prefix: str = "mpl_",
    vary: Callable[[MplSpec, np.random.Generator], MplSpec] | None = None,
    progress: Callable[[int], None] | None = None,
) -> TruthSet:
    """Generate ``n_images`` images into ``outdir`` with ``truth.json``.

    Classes are balanced over the set (as in
    :func:`~hmlv.vision.datasets.synth.generate_synthetic_set`).

    Parameters
    ----------
    outdir : path-like
        Output folder (created if missing).
    n_images : int
        How many images.
    rng : numpy.random.Generator
        The only source of randomness.
    spec : MplSpec, optional
        Options (default :class:`MplSpec()`).
    prefix : str
        Image names are ``{prefix}{index:04d}.png``.
    vary : callable, optional
        ``vary(spec, rng)`` gives each image's spec (colours, noise drawn per image).
    progress : callable, optional
        Called with 1 after each image.

    Returns
    -------
    TruthSet
        What ``outdir/truth.json`` holds.
    """
    spec = spec or MplSpec()
    labels = balanced(spec.classes, max(0, n_images) * spec.n_objects, rng)

    def draw(i: int, name: str) -> tuple[np.ndarray, TruthImage]:
        image_spec = spec if vary is None else vary(spec, rng)
        chunk = labels[i * spec.n_objects:(i + 1) * spec.n_objects]
        image, objects, noise = draw_mpl_image(image_spec, rng, chunk)
        return image, TruthImage(name, objects, noise, "front")

    return write_image_set(outdir, n_images, draw, prefix=prefix, progress=progress)
