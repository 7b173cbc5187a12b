"""Parameter presets of the layer-0 operators and the routine tolerances, as data files.

``hmlv/vision/presets/<name>.json`` holds Table 4.1 of the thesis for one dataset:
section ``"initial"`` (initial processing, strict) and ``"active"`` (active vision,
relaxed), each a mapping ``group -> {field: value}`` over the groups of
:class:`VisionParams`, and section ``"tolerances"`` (fields of
:class:`~hmlv.vision.routines.tolerances.Tolerances`).  Fields a file leaves out
keep the dataclass defaults.

Overrides use dotted keys: ``"canny.low"``, ``"hough_lines.min_length"``,
``"tolerances.perpendicular_deg"``, ``"zoom"``.
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from typing import Any

from hmlv.errors import ConfigError, did_you_mean
from hmlv.vision.routines.tolerances import Tolerances

__all__ = [
    "SmoothingParams",
    "CannyParams",
    "DilationParams",
    "HoughLineParams",
    "ColourEdgeParams",
    "PolygonLineParams",
    "LineMergeParams",
    "EllipseParams",
    "HoughCircleParams",
    "CornerParams",
    "TextureParams",
    "VisionParams",
    "Preset",
    "PRESET_NAMES",
    "load_preset",
    "parse_overrides",
]

PRESET_NAMES = ("synthetic", "icub", "real")


@dataclass(frozen=True)
class SmoothingParams:
    """Gaussian smoothing (``cv2.GaussianBlur``); ``ksize`` odd, 0 or 1 turns it off.

    ``impulse_threshold`` > 0: first, isolated pixels that differ from their 3 x 3
    median by more than this are replaced by it, and impulses stuck to strokes too
    when the image has many (:func:`hmlv.vision.operators.edges.despeckle`).
    """

    ksize: int = 9
    sigma: float = 0.0
    impulse_threshold: float = 0.0


@dataclass(frozen=True)
class CannyParams:
    """Canny edge detector (``cv2.Canny``); ``colour``: on each RGB channel, combined."""

    low: float = 10.0
    high: float = 70.0
    aperture: int = 3
    l2_gradient: bool = False
    colour: bool = False


@dataclass(frozen=True)
class ColourEdgeParams:
    """Colour-aware edges for rendered scenes, replacing ``canny`` when ``enabled``.

    Canny with thresholds ``low``/``high`` on the smoothed colour image: on each RGB
    channel, combined (``chroma_gain`` 0), or on the Lab image with its chroma scaled by
    ``chroma_gain`` (:mod:`hmlv.vision.operators.colour_edges`).  ``canny`` keeps the
    thesis's operator and values for reference.
    """

    enabled: bool = False
    low: float = 10.0
    high: float = 40.0
    chroma_gain: float = 0.0


@dataclass(frozen=True)
class DilationParams:
    """Dilation of the edge map (``cv2.dilate``) with a ``ksize`` square kernel."""

    iterations: int = 1
    ksize: int = 3


@dataclass(frozen=True)
class HoughLineParams:
    """Probabilistic Hough transform (``cv2.HoughLinesP``).

    ``threshold`` is the accumulator threshold, ``min_length`` the shortest segment
    and ``max_gap`` the link threshold (largest gap bridged along a segment).

    ``edge_threshold`` > 0: once lines and curves are found, a second transform runs on
    the thin (undilated) Canny edges of the strokes still unexplained, with that
    threshold, ``edge_min_length`` and ``edge_max_gap``; its straight segments are
    merged into the found ones.  On the dilated band a short stroke's votes spread over
    a few degrees (segments crossing the band diagonally win), so short edges come out
    at the wrong angle or not at all; the two thin edges of a stroke give it exactly,
    and merging joins them into the stroke's centre line (not used with
    ``polygon_lines``).
    """

    threshold: int = 120
    min_length: float = 50.0
    max_gap: float = 5.0
    rho: float = 1.0
    theta_deg: float = 1.0
    edge_threshold: int = 0
    edge_min_length: float = 20.0
    edge_max_gap: float = 3.0


@dataclass(frozen=True)
class PolygonLineParams:
    """Line segments as polygon sides of the thin edge chains, replacing the Hough
    transform when ``enabled`` (:mod:`hmlv.vision.operators.polylines`).

    Douglas-Peucker with tolerance ``epsilon_px``; sides of at least ``min_length`` whose
    points lie within ``max_rms_px`` (RMS) of their line and bow by at most
    ``max_sagitta_px`` are kept; duplicates are merged with ``line_merge``'s tolerances.
    With ``join_angle_deg`` > 0, two sides that continue each other end to end (ends
    within ``join_gap_px``, directions within ``join_angle_deg``, far ends within
    ``join_distance_px`` of the other's line) also give their union
    (:func:`hmlv.vision.operators.polylines.joined_segments`).
    """

    enabled: bool = False
    epsilon_px: float = 2.0
    min_length: float = 15.0
    max_rms_px: float = 1.0
    max_sagitta_px: float = 0.7
    join_angle_deg: float = 0.0
    join_gap_px: float = 3.0
    join_distance_px: float = 3.0


@dataclass(frozen=True)
class LineMergeParams:
    """Merging of collinear duplicate Hough segments into one segment per edge.

    Also the straightness check that drops chords of curves and refits and extends the
    kept segments (``strip_px``, ``max_sagitta_px``, ``min_support``, ``extend_px``; see
    :func:`hmlv.vision.operators.lines.straight_segments`).
    ``junction_split``: also give the pieces of a segment between the points where
    other segments' ends meet it (:func:`hmlv.vision.operators.lines.split_at_junctions`).
    ``corner_reach_px`` > 0: segment ends that stop short of another segment, with the
    gap drawn, are moved onto it, at most that far and half the segment's length
    (:func:`hmlv.vision.operators.lines.close_corners`).
    ``min_band_share`` > 0: each segment is cut to its longest unbroken run on the drawn
    band grown by ``band_grow_px`` and dropped when that run is less than this share of
    its span on the band (:func:`~hmlv.vision.operators.lines.longest_on_band`):
    merging can chain Hough pieces that cross nearby strokes at a small angle into one
    straight segment that leaves the drawing between them.
    """

    angle_deg: float = 4.0
    distance_px: float = 5.0
    gap_px: float = 12.0
    strip_px: float = 5.0
    max_sagitta_px: float = 1.5
    min_support: float = 0.3
    extend_px: float = 1.2
    junction_split: bool = False
    corner_reach_px: float = 0.0
    min_band_share: float = 0.0
    band_grow_px: float = 2.0


@dataclass(frozen=True)
class EllipseParams:
    """Contours with ellipse fitting (``cv2.findContours`` + ``cv2.fitEllipse``).

    The edge band is closed with a ``close_px`` square kernel (joining the two Canny
    edges of one stroke) and the found lines are erased with ``erase_px`` thick strokes
    (lengthened by ``erase_extend_px`` at both ends);
    a connected part with at least ``min_points`` centre-line points becomes a sector
    when the RMS distance of its points to the fitted ellipse is at most ``max_residual_px`` (plus
    ``max_residual_rel`` times the minor semi-axis); the semi-axes must lie in
    ``[min_axis_px, max_axis_px]``.  An arc covering at least ``full_min_deg`` is full;
    the arc's extent is measured on ``bin_deg`` wide bins of the parametric angle.
    ``support_px`` > 0: the extent also counts the stretches of the fitted ellipse
    that lie within that distance of the drawing's centre lines (where erased lines
    touch the curve).  ``snap_px`` > 0: line ends within that distance of a found arc's
    major-axis vertex (the vertex within ``2 support_px + 1`` of the line) are moved
    onto it (:func:`hmlv.vision.operators.ellipses.snap_to_sectors`).
    """

    enabled: bool = True
    min_points: int = 25
    max_residual_px: float = 1.5
    max_residual_rel: float = 0.05
    min_axis_px: float = 6.0
    max_axis_px: float = 1000.0
    min_extent_deg: float = 60.0
    full_min_deg: float = 300.0
    bin_deg: float = 10.0
    erase_px: int = 11
    erase_extend_px: float = 0.0
    close_px: int = 5
    support_px: float = 0.0
    snap_px: float = 0.0


@dataclass(frozen=True)
class HoughCircleParams:
    """Hough circles (``cv2.HoughCircles`` with ``HOUGH_GRADIENT``).

    ``refine``: each circle is moved to the best-supported circle of the Canny edges
    nearby (centre and radius within ``refine_search_rel`` of the radius) and refitted
    as an ellipse; circles supported over less than ``refine_min_cover`` of the turn are
    dropped (:mod:`hmlv.vision.operators.circle_refine`).  ``colour``: circles of each
    channel of the smoothed colour image, pooled (an orange ball on a tan table has
    hardly any grey-level outline).
    """

    enabled: bool = False
    dp: float = 1.0
    min_dist: float = 20.0
    param1: float = 100.0
    param2: float = 40.0
    min_radius: int = 5
    max_radius: int = 0
    refine: bool = False
    refine_search_rel: float = 0.25
    refine_min_cover: float = 0.6
    colour: bool = False


@dataclass(frozen=True)
class CornerParams:
    """Eigenvalue corners (``cv2.goodFeaturesToTrack``) with contour scoring (§3.3.1).

    Corners within ``radius_factor`` times the equivalent radius ``sqrt(area / pi)``
    of a contour's centre (contour area at least ``min_contour_area``) are selected
    for it; the contour's score is ``variance / n_selected`` (variance = sum of the
    variances of x and y of the selected corners); corners of contours whose score is
    at most ``max_score`` are kept.  ``edge_mask_px`` > 0: corners are looked for only
    within that many pixels of a Canny edge (fine texture away from every outline, as a
    rendered table's, then cannot crowd out the objects' corners).  ``colour``: corners of
    each RGB channel of the smoothed image, pooled (a vertex between colours of equal
    grey level has no grey-level corner).  ``junction_px`` > 0: where two line segments
    end together (ends within that many pixels, directions 20 degrees or more apart) is
    a corner too, and replaces the detected corners within ``min_distance`` of it
    (:func:`hmlv.vision.operators.corners.line_junctions`).
    """

    enabled: bool = False
    max_corners: int = 200
    quality: float = 0.01
    min_distance: float = 7.0
    block_size: int = 3
    use_harris: bool = False
    radius_factor: float = 1.6
    min_contour_area: float = 100.0
    max_score: float = 1.0e6
    edge_mask_px: int = 0
    colour: bool = False
    junction_px: float = 0.0


@dataclass(frozen=True)
class TextureParams:
    """Grey-level co-occurrence texture over contour regions (§4.5.1).

    ``chroma_gain`` > 0 (colour images): the regions are delimited by Canny edges
    (``colour_edges.low``/``high`` when those are enabled, else ``canny``'s) of the Lab
    image with chroma scaled by ``chroma_gain`` and
    lightness by ``lightness_gain`` (shadows then do not join a region), instead of the
    main edge band.
    """

    enabled: bool = False
    min_area: float = 400.0
    levels: int = 16
    distance: int = 1
    max_regions: int = 50
    chroma_gain: float = 0.0
    lightness_gain: float = 1.0


@dataclass(frozen=True)
class VisionParams:
    """All layer-0 operator parameters of one column of Table 4.1."""

    smoothing: SmoothingParams = field(default_factory=SmoothingParams)
    canny: CannyParams = field(default_factory=CannyParams)
    dilation: DilationParams = field(default_factory=DilationParams)
    hough_lines: HoughLineParams = field(default_factory=HoughLineParams)
    line_merge: LineMergeParams = field(default_factory=LineMergeParams)
    ellipses: EllipseParams = field(default_factory=EllipseParams)
    hough_circles: HoughCircleParams = field(default_factory=HoughCircleParams)
    corners: CornerParams = field(default_factory=CornerParams)
    texture: TextureParams = field(default_factory=TextureParams)
    zoom: float = 1.0
    colour_edges: ColourEdgeParams = field(default_factory=ColourEdgeParams)
    polygon_lines: PolygonLineParams = field(default_factory=PolygonLineParams)


@dataclass(frozen=True)
class Preset:
    """A loaded preset: operator parameters and routine tolerances."""

    name: str
    relaxed: bool
    params: VisionParams
    tolerances: Tolerances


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
_TOL_KEYS = {f"tolerances.{k}": t for k, t in _scalar_keys(Tolerances).items()}
ALL_KEYS = {**_PARAM_KEYS, **_TOL_KEYS}


def _coerce(key: str, value: Any, kind: type, where: str) -> Any:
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
        Use the "active vision" (relaxed) column of Table 4.1 instead of "initial".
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
    text = resources.files("hmlv.vision").joinpath("presets", f"{name}.json").read_text("utf-8")
    data = json.loads(text)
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
    if p.smoothing.ksize > 1 and p.smoothing.ksize % 2 == 0:
        raise ConfigError(f"'smoothing.ksize' should be odd; got {p.smoothing.ksize}")
    if p.canny.aperture not in (3, 5, 7):
        raise ConfigError(f"'canny.aperture' should be 3, 5 or 7; got {p.canny.aperture}")
    if p.zoom <= 0:
        raise ConfigError(f"'zoom' should be positive; got {p.zoom}")
    if p.texture.levels < 2 or p.texture.levels > 256:
        raise ConfigError(f"'texture.levels' should be in [2, 256]; got {p.texture.levels}")
