"""Parameter presets of the layer-0 front end and the routine tolerances, as data files.

``hmlv/vision/presets/<name>.json`` holds one dataset's values: section ``"initial"``
(initial processing, strict) and ``"active"`` (active vision, relaxed), each a mapping
``group -> {field: value}`` over the groups of :class:`VisionParams`, and section
``"tolerances"`` (the settable fields of
:class:`~hmlv.vision.routines.tolerances.Tolerances`, :data:`TOLERANCE_KEYS`).  Fields a
file leaves out keep the dataclass defaults.

Only what differs between datasets is a key; everything else is a constant of its
stage in :mod:`hmlv.vision.extract` or measured on the image
(:func:`hmlv.vision.operators.estimate.estimate_image`).  Every key is documented
in ``docs/presets.md``, written by ``python -m hmlv.vision.presets --doc docs/presets.md``.

Overrides use dotted keys: ``"canny.low"``, ``"hough_lines.min_length"``,
``"tolerances.perpendicular_deg"``, ``"zoom"``.
"""

from __future__ import annotations

import ast
import dataclasses
import inspect
import json
import sys
import textwrap
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from hmlv.errors import ConfigError, did_you_mean
from hmlv.vision.routines.tolerances import Tolerances

__all__ = [
    "SmoothingParams",
    "CannyParams",
    "HoughLineParams",
    "LineMergeParams",
    "EllipseParams",
    "HoughCircleParams",
    "CornerParams",
    "TextureParams",
    "VisionParams",
    "Preset",
    "PRESET_NAMES",
    "PIPELINES",
    "TOLERANCE_KEYS",
    "ALL_KEYS",
    "load_preset",
    "parse_overrides",
    "key_docs",
    "presets_markdown",
]

PRESET_NAMES = ("synthetic", "icub", "real")
#: the two line-and-edge stages of :mod:`hmlv.vision.extract`
PIPELINES = ("drawing", "scene")


@dataclass(frozen=True)
class SmoothingParams:
    """Smoothing before the edge operators."""

    #: side of the Gaussian kernel (``cv2.GaussianBlur``) smoothing the image before
    #: edges and corners are found; odd, 0 or 1 turns smoothing off
    ksize: int = 9


@dataclass(frozen=True)
class CannyParams:
    """Canny edges (``cv2.Canny``): of the grey image in drawings, of each colour
    channel (combined) in scenes."""

    #: Canny's lower hysteresis threshold (gradient magnitude)
    low: float = 10.0
    #: Canny's upper hysteresis threshold (gradient magnitude)
    high: float = 70.0
    #: Sobel aperture of Canny's gradient: 3, 5 or 7
    aperture: int = 3


@dataclass(frozen=True)
class HoughLineParams:
    """Straight segments: probabilistic Hough on the edge band (drawings) or polygon
    sides of the thin edge chains (scenes)."""

    #: drawings: accumulator threshold of the probabilistic Hough transform
    #: (``cv2.HoughLinesP``) on the dilated edge band
    threshold: int = 120
    #: shortest segment in pixels (drawings: Hough segments; scenes: polygon sides)
    min_length: float = 50.0
    #: drawings: largest gap in pixels the Hough transform bridges along a segment
    max_gap: float = 5.0


@dataclass(frozen=True)
class LineMergeParams:
    """Merging of collinear duplicate segments into one segment per edge."""

    #: largest angle in degrees between two segments merged into one
    angle_deg: float = 4.0
    #: largest distance in pixels of one segment's ends from the other's line, to merge
    distance_px: float = 5.0
    #: largest gap in pixels between the ends of two collinear segments, to merge
    gap_px: float = 12.0
    #: scenes: two polygon sides continuing each other end to end (directions within
    #: this many degrees) also give their union; 0 turns joining off
    join_angle_deg: float = 0.0


@dataclass(frozen=True)
class EllipseParams:
    """Ellipse fits (``cv2.fitEllipse``) on curved parts of the drawing: sectors."""

    #: fewest centre-line points of a curve fitted with an ellipse
    min_points: int = 25
    #: largest RMS distance in pixels of a curve's points from its fitted ellipse ...
    max_residual_px: float = 1.5
    #: ... plus this much times the ellipse's minor semi-axis
    max_residual_rel: float = 0.05
    #: shortest arc in degrees of the fitted ellipse that is a sector
    min_extent_deg: float = 60.0
    #: largest semi-axis in pixels of a sector
    max_axis_px: float = 1000.0
    #: side of the square kernel closing the edge band before curves are fitted (joins
    #: the two edges of one stroke)
    close_px: int = 5


@dataclass(frozen=True)
class HoughCircleParams:
    """Hough circles (``cv2.HoughCircles``, on each colour channel, each refined onto
    the best-supported outline nearby) for round objects in scenes."""

    #: look for Hough circles (round objects)
    enabled: bool = False
    #: accumulator threshold of the circle centres (smaller finds more circles)
    param2: float = 40.0


@dataclass(frozen=True)
class CornerParams:
    """Eigenvalue corners (``cv2.goodFeaturesToTrack``) scored by contours (thesis §3.3.1)."""

    #: look for eigenvalue corners and line junctions
    enabled: bool = False
    #: corner quality level, relative to the strongest corner of the image
    quality: float = 0.01
    #: > 0: where two line segments end together (ends within this many pixels) is a
    #: corner too, replacing detected corners near it
    junction_px: float = 0.0


@dataclass(frozen=True)
class TextureParams:
    """Grey-level co-occurrence texture over contour regions (thesis §4.5.1)."""

    #: measure co-occurrence textures of contour regions
    enabled: bool = False
    #: smallest region area in square pixels
    min_area: float = 400.0
    #: grey levels of the co-occurrence matrix
    levels: int = 16
    #: pixel offset of the co-occurrence pairs
    distance: int = 1
    #: > 0 (colour images): regions are delimited by edges of the Lab image with its
    #: chroma scaled by this much (the object's colour, not its shadow, bounds it)
    chroma_gain: float = 0.0
    #: with ``chroma_gain``: the Lab image's lightness is scaled by this much
    lightness_gain: float = 1.0


@dataclass(frozen=True)
class VisionParams:
    """All layer-0 parameters of one column (initial or active) of a preset."""

    #: ``drawing`` (grey Canny, Hough segments with the stroke repairs, curves first)
    #: or ``scene`` (colour Canny, polygon sides of the thin edge chains, exact curves)
    pipeline: str = "drawing"
    #: scale factor applied to the image (region) before the operators run
    zoom: float = 1.0
    smoothing: SmoothingParams = field(default_factory=SmoothingParams)
    canny: CannyParams = field(default_factory=CannyParams)
    hough_lines: HoughLineParams = field(default_factory=HoughLineParams)
    line_merge: LineMergeParams = field(default_factory=LineMergeParams)
    ellipses: EllipseParams = field(default_factory=EllipseParams)
    hough_circles: HoughCircleParams = field(default_factory=HoughCircleParams)
    corners: CornerParams = field(default_factory=CornerParams)
    texture: TextureParams = field(default_factory=TextureParams)


@dataclass(frozen=True)
class Preset:
    """A loaded preset: operator parameters and routine tolerances."""

    name: str
    relaxed: bool
    params: VisionParams
    tolerances: Tolerances


#: The tolerances a preset may set (those the datasets need differently); the other
#: fields of :class:`Tolerances` keep their defaults.
TOLERANCE_KEYS = (
    "perpendicular_deg", "parallel_deg", "meet_px", "meet_rel", "duplicate_px",
    "min_line_px", "size_ratio_min", "length_ratio_min", "similar_length_rel",
    "line_dist_min_px", "line_dist_max_rel", "sector_parallel_deg", "round_ratio",
    "sector_max_axis_px", "full_curve_deg", "cyl_axes_rel", "cyl_sector_offaxis_deg",
    "gap_min_px", "gap_max_px", "square_side_rel", "square_angle_deg", "abut_px",
    "translate_min_rel", "translate_max_rel", "texture_min_area", "texture_contrast_max",
    "texture_homogeneity_min", "cube_cover_min",
)


def _scalar_keys(cls: type, prefix: str = "") -> dict[str, type]:
    """Dotted key -> field type for every scalar field under a dataclass."""
    keys: dict[str, type] = {}
    defaults = cls()
    for f in dataclasses.fields(cls):
        value = getattr(defaults, f.name)
        if dataclasses.is_dataclass(value):
            keys.update(_scalar_keys(type(value), f"{prefix}{f.name}."))
        else:
            keys[f"{prefix}{f.name}"] = type(value)
    return keys


_PARAM_KEYS = _scalar_keys(VisionParams)
_TOL_TYPES = _scalar_keys(Tolerances)
_TOL_KEYS = {f"tolerances.{k}": _TOL_TYPES[k] for k in TOLERANCE_KEYS}
#: every settable key: dotted name -> type
ALL_KEYS = {**_PARAM_KEYS, **_TOL_KEYS}


def _coerce(key: str, value: Any, kind: type, where: str) -> Any:
    if kind is str:
        if not isinstance(value, str):
            raise ConfigError(f"{where}'{key}' should be a name; got {value!r}")
        return value.strip()
    if isinstance(value, str):
        text = value.strip()
        if kind is bool:
            low = text.lower()
            if low in ("true", "1", "yes", "on"):
                return True
            if low in ("false", "0", "no", "off"):
                return False
            raise ConfigError(f"{where}'{key}' should be true or false; got '{value}'")
        try:
            value = float(text) if kind is float else int(text)
        except ValueError:
            raise ConfigError(f"{where}'{key}' should be a number; got '{value}'") from None
        return value
    if kind is bool:
        if not isinstance(value, bool):
            raise ConfigError(f"{where}'{key}' should be true or false; got {value!r}")
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where}'{key}' should be a number; got {value!r}")
    if kind is int:
        if float(value) != int(value):
            raise ConfigError(f"{where}'{key}' should be an integer; got {value!r}")
        return int(value)
    return float(value)


def _flatten(section: Mapping[str, Any], prefix: str, where: str) -> dict[str, Any]:
    flat: dict[str, Any] = {}
    for key, value in section.items():
        if isinstance(value, Mapping):
            flat.update(_flatten(value, f"{prefix}{key}.", where))
        else:
            flat[f"{prefix}{key}"] = value
    return flat


def _check_keys(flat: Mapping[str, Any], allowed: Mapping[str, type], where: str) -> dict:
    out = {}
    for key, value in flat.items():
        if key not in allowed:
            raise ConfigError(f"{where}unknown preset key '{key}'{did_you_mean(key, allowed)}")
        out[key] = _coerce(key, value, allowed[key], where)
    return out


def _build(cls: type, flat: Mapping[str, Any], prefix: str = ""):
    kwargs = {}
    defaults = cls()
    for f in dataclasses.fields(cls):
        value = getattr(defaults, f.name)
        if dataclasses.is_dataclass(value):
            kwargs[f.name] = _build(type(value), flat, f"{prefix}{f.name}.")
        elif f"{prefix}{f.name}" in flat:
            kwargs[f.name] = flat[f"{prefix}{f.name}"]
    return cls(**kwargs)


def parse_overrides(items: list[str] | tuple[str, ...]) -> dict[str, str]:
    """Turn ``["canny.low=20", ...]`` (the CLI's ``--set``) into a mapping.

    Raises
    ------
    ConfigError
        An item has no ``=`` or an empty key.
    """
    out: dict[str, str] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"--set expects key=value; got '{item}'")
        out[key.strip()] = value.strip()
    return out


def _preset_data(name: str) -> dict:
    text = resources.files("hmlv.vision").joinpath("presets", f"{name}.json").read_text("utf-8")
    return json.loads(text)


def load_preset(
    name: str = "synthetic",
    *,
    relaxed: bool = False,
    overrides: Mapping[str, Any] | None = None,
) -> Preset:
    """Load a preset by name, pick its initial or relaxed column, apply overrides.

    Parameters
    ----------
    name : str
        ``"synthetic"``, ``"icub"`` or ``"real"``.
    relaxed : bool, optional
        Use the "active vision" (relaxed) column instead of "initial".
    overrides : mapping, optional
        Dotted keys (``"canny.low"``, ``"tolerances.parallel_deg"``) to values; string
        values are parsed (the CLI's ``--set``).

    Returns
    -------
    Preset

    Raises
    ------
    ConfigError
        Unknown preset name, unknown key (with a did-you-mean), or a bad value.
    """
    if name not in PRESET_NAMES:
        raise ConfigError(
            f"unknown preset '{name}'{did_you_mean(name, PRESET_NAMES)}; "
            f"choose one of {', '.join(PRESET_NAMES)}"
        )
    data = _preset_data(name)
    where = f"preset '{name}': "
    column = "active" if relaxed else "initial"
    params = _check_keys(_flatten(data.get(column, {}), "", where), _PARAM_KEYS, where)
    tols = _check_keys(_flatten(data.get("tolerances", {}), "tolerances.", where), _TOL_KEYS, where)
    if overrides:
        extra = _check_keys(dict(overrides), ALL_KEYS, "")
        params.update({k: v for k, v in extra.items() if k in _PARAM_KEYS})
        tols.update({k: v for k, v in extra.items() if k in _TOL_KEYS})
    vision = _build(VisionParams, params)
    tolerances = _build(Tolerances, {k[len("tolerances.") :]: v for k, v in tols.items()})
    _validate(vision)
    return Preset(name=name, relaxed=relaxed, params=vision, tolerances=tolerances)


def _validate(p: VisionParams) -> None:
    if p.pipeline not in PIPELINES:
        raise ConfigError(f"'pipeline' should be one of {', '.join(PIPELINES)}; "
                          f"got '{p.pipeline}'{did_you_mean(p.pipeline, PIPELINES)}")
    if p.smoothing.ksize > 1 and p.smoothing.ksize % 2 == 0:
        raise ConfigError(f"'smoothing.ksize' should be odd; got {p.smoothing.ksize}")
    if p.canny.aperture not in (3, 5, 7):
        raise ConfigError(f"'canny.aperture' should be 3, 5 or 7; got {p.canny.aperture}")
    if p.zoom <= 0:
        raise ConfigError(f"'zoom' should be positive; got {p.zoom}")
    if p.texture.levels < 2 or p.texture.levels > 256:
        raise ConfigError(f"'texture.levels' should be in [2, 256]; got {p.texture.levels}")


def _field_comments(cls: type) -> dict[str, str]:
    """Field name -> the ``#:`` comment lines above it in the class's source."""
    source = textwrap.dedent(inspect.getsource(cls))
    lines = source.splitlines()
    out: dict[str, str] = {}
    for node in ast.parse(source).body[0].body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            doc: list[str] = []
            k = node.lineno - 2
            while k >= 0 and lines[k].strip().startswith("#:"):
                doc.insert(0, lines[k].strip()[2:].strip())
                k -= 1
            out[node.target.id] = " ".join(doc).replace("``", "`")
    return out


def key_docs() -> dict[str, str]:
    """Every settable key (:data:`ALL_KEYS`) -> its one-paragraph description."""
    docs: dict[str, str] = {}

    def walk(cls: type, prefix: str) -> None:
        comments = _field_comments(cls)
        defaults = cls()
        for f in dataclasses.fields(cls):
            value = getattr(defaults, f.name)
            if dataclasses.is_dataclass(value):
                walk(type(value), f"{prefix}{f.name}.")
            else:
                docs[f"{prefix}{f.name}"] = comments.get(f.name, "")

    walk(VisionParams, "")
    tol = _field_comments(Tolerances)
    docs.update({f"tolerances.{k}": tol.get(k, "") for k in TOLERANCE_KEYS})
    return docs


def _show(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and value == int(value):
        return str(int(value))
    return str(value)


def presets_markdown() -> str:
    """The text of ``docs/presets.md``: every key, its meaning, default and values."""
    columns = [(n, r) for n in PRESET_NAMES for r in (False, True)]
    loaded = {c: load_preset(c[0], relaxed=c[1]) for c in columns}

    def value(preset: Preset, key: str) -> Any:
        obj: Any = preset.tolerances if key.startswith("tolerances.") else preset.params
        for part in key.removeprefix("tolerances.").split("."):
            obj = getattr(obj, part)
        return obj

    default = Preset("default", False, VisionParams(), Tolerances())
    head = " | ".join(f"{n} {'active' if r else 'initial'}" for n, r in columns)
    out = [
        "# Vision presets: every key",
        "",
        "<!-- generated by `python -m hmlv.vision.presets --doc docs/presets.md`; do not edit -->",
        "",
        f"A preset (`hmlv/vision/presets/NAME.json`) sets the {len(ALL_KEYS)} keys below, "
        "in an `initial` column (the first look) and an `active` column (active vision's "
        "relaxed look); tolerances are shared by both. `--set KEY=VALUE` overrides one. "
        "Everything else the front end needs is measured on the image (stroke width, "
        "noise, polarity: `hmlv.vision.operators.estimate`) or is a constant of its stage "
        "in `hmlv/vision/extract.py`.",
        "",
        f"| key | type | default | {head} | meaning |",
        "|---" * (4 + len(columns)) + "|",
    ]
    for key, doc in key_docs().items():
        kind = ALL_KEYS[key].__name__
        cells = " | ".join(_show(value(loaded[c], key)) for c in columns)
        out.append(f"| `{key}` | {kind} | {_show(value(default, key))} | {cells} | {doc} |")
    out.append("")
    return "\n".join(out)


def _main(argv: list[str]) -> None:
    """``python -m hmlv.vision.presets --doc PATH``: write docs/presets.md to PATH."""
    from hmlv._io import write_text

    if len(argv) != 2 or argv[0] != "--doc":
        raise ConfigError("usage: python -m hmlv.vision.presets --doc docs/presets.md")
    write_text(argv[1], presets_markdown())


if __name__ == "__main__":  # pragma: no cover - the generator of docs/presets.md
    _main(sys.argv[1:])
