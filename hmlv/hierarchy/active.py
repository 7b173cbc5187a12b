"""Active vision (thesis §3.3.4): look harder at regions of interest.

Layer 0 is rerun with the preset's relaxed (active-vision) parameters on each
region the decision module chose, and the new primitives are merged into the
old evidence (:func:`hmlv.vision.evidence.merge_layer0` drops a new primitive
that duplicates an old one, so a segment keeps one constant).  A relaxed line
that duplicates an old one but reaches further along it (the closer look found
the rest of a stroke, e.g. up to a junction that the first look had cut off)
is added beside it, and so is a piece of an old line that the closer look cut at
a new junction (:func:`extend_lines`); old constants never change.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError
from hmlv.vision.evidence import Layer0
from hmlv.vision.geometry import Line

__all__ = ["look_harder", "LookPresets", "extend_lines", "unexplained_parts", "reachable_labels",
           "RoiOptions", "plan_rois", "LOOKS", "impulse_fraction", "denoise_region",
           "erase_lines"]

_LINE_NAME = re.compile(r"^L(\d+)$")

#: the ``closer`` look magnifies a region until its shorter side has this many pixels ...
CLOSER_SIDE_PX = 400.0
#: ... by at most this factor, and skips a region it would magnify by less than
#: :data:`CLOSER_MIN_ZOOM` (it would see what the initial look saw)
CLOSER_MAX_ZOOM = 2.0
CLOSER_MIN_ZOOM = 1.25


@dataclass(frozen=True)
class RoiOptions:
    """Bounds of :func:`plan_rois`.

    Parameters
    ----------
    primitives : bool
        Lone layer-0 primitives seed regions too (not only propagated parts).  Right
        where evidence is known to be missing (the incompleteness experiment); on
        real and rendered images every stray edge of the background would seed one,
        so it is off by default.
    primitive_grow : float
        A lone primitive's box grows by this times its larger side on every side.
    min_seed_px : float
        Primitives and parts with a box side below this many pixels seed no region
        (specks of noise).
    max_rois : int
        Largest number of regions after merging.
    max_area : float
        Largest fraction of the image the regions may cover together.
    """

    primitives: bool = False
    primitive_grow: float = 1.0
    min_seed_px: float = 12.0
    max_rois: int = 6
    max_area: float = 0.75

    def __post_init__(self) -> None:
        if self.primitive_grow < 0 or self.min_seed_px < 0:
            raise ConfigError("primitive_grow and min_seed_px must be non-negative")
        if self.max_rois < 1:
            raise ConfigError(f"max_rois must be >= 1, not {self.max_rois}")
        if not 0 < self.max_area <= 1:
            raise ConfigError(f"max_area must be in (0, 1], not {self.max_area}")


#: the looks :func:`look_harder` knows
LOOKS = ("initial", "relaxed", "sensitive", "curves", "closer")


def impulse_fraction(pixels: np.ndarray, threshold: float = 60.0) -> float:
    """Fraction of pixels that differ from their 3x3 median by more than ``threshold``
    grey levels: the visible salt-and-pepper impulses of a region (about half the
    noise level on a drawing, whose white background hides the salt)."""
    import cv2

    grey = pixels if pixels.ndim == 2 else cv2.cvtColor(pixels, cv2.COLOR_RGB2GRAY)
    if grey.size == 0:
        return 0.0
    median = cv2.medianBlur(np.ascontiguousarray(grey), 3)
    return float(np.mean(np.abs(grey.astype(np.int16) - median) > threshold))


def denoise_region(pixels: np.ndarray, roi, min_fraction: float = 0.002) -> np.ndarray:
    """``pixels`` with ``roi`` median-filtered when it holds impulse noise.

    The median's size follows the noise: 3x3 below 4 % visible impulses, 5x5 above
    (a 3x3 median leaves pairs of touching impulses, which grow common as the noise
    rises).  A region with fewer than ``min_fraction`` impulses is left alone.
    Returns ``pixels`` itself when nothing was filtered, otherwise a copy.
    """
    import cv2

    x, y, w, h = (int(v) for v in roi)
    crop = pixels[y:y + h, x:x + w]
    fraction = impulse_fraction(crop)
    if fraction < min_fraction:
        return pixels
    out = pixels.copy()
    out[y:y + h, x:x + w] = cv2.medianBlur(np.ascontiguousarray(crop),
                                           3 if fraction < 0.04 else 5)
    return out


def erase_lines(pixels: np.ndarray, roi, lines, width_px: int = 7) -> np.ndarray:
    """A copy of ``pixels`` with ``lines`` painted over in the region's background grey
    (its median) ``width_px`` thick: the straight strokes already explained, so that
    an ellipse fit sees only the curve (a cylinder's bottom half-ellipse is otherwise
    fitted together with the ends of the side lines that touch it)."""
    import cv2

    out = pixels.copy()
    x, y, w, h = (int(v) for v in roi)
    background = np.median(out[y:y + h, x:x + w].reshape(-1, *out.shape[2:]), axis=0)
    colour = tuple(int(v) for v in np.atleast_1d(background))
    for line in lines:
        a = tuple(int(round(v)) for v in line.p1)
        b = tuple(int(round(v)) for v in line.p2)
        cv2.line(out, a, b, colour if out.ndim == 3 else colour[0], int(width_px))
    return out


class LookPresets:
    """The vision presets of the looks of :func:`look_harder`, each loaded once.

    ``"initial"`` and ``"curves"`` take the preset's initial column, ``"relaxed"`` its
    active-vision column, ``"sensitive"`` the initial column with the edge, line and
    ellipse thresholds times ``sensitivity``, ``"closer"`` the initial column with a
    zoom per region (:meth:`closer`).  A preset is loaded when first asked
    for, then kept: one detector (and so one batch worker) loads each column once.

    Parameters
    ----------
    name : str
        Vision preset name.
    sensitivity : float
        Threshold factor of the sensitive look.
    initial : Preset, optional
        The initial column, when it is loaded already.
    """

    def __init__(self, name: str, sensitivity: float = 0.6, initial=None) -> None:
        self.name = name
        self.sensitivity = sensitivity
        self._loaded: dict[str, object] = {}
        if initial is not None:
            self._loaded["initial"] = initial

    def closer(self, roi) -> object | None:
        """The initial column magnified for a region (:func:`closer_zoom`), or ``None``
        when the region is large enough as it is.  One copy of the initial column per
        zoom step of 1/4 (nothing is loaded again)."""
        from dataclasses import replace

        zoom = closer_zoom(roi)
        if zoom is None:
            return None
        key = f"closer-{zoom:g}"
        if key not in self._loaded:
            initial = self.get("initial")
            params = replace(initial.params, zoom=initial.params.zoom * zoom)
            self._loaded[key] = replace(initial, params=params)
        return self._loaded[key]

    def get(self, look: str = "initial"):
        """The :class:`~hmlv.vision.presets.Preset` of a look (``"initial"`` for layer 0)."""
        from hmlv.vision.presets import load_preset

        if look not in LOOKS:
            raise ConfigError(f"unknown look '{look}'; choose one of {', '.join(LOOKS)}")
        column = {"curves": "initial", "closer": "initial"}.get(look, look)
        if column not in self._loaded:
            if column == "sensitive":
                p = self.get("initial").params
                k = self.sensitivity
                overrides = {"canny.low": p.canny.low * k, "canny.high": p.canny.high * k,
                             "hough_lines.threshold": max(2, int(round(p.hough_lines.threshold
                                                                       * k))),
                             "hough_lines.min_length": p.hough_lines.min_length * k,
                             "ellipses.min_points": max(5, int(round(p.ellipses.min_points
                                                                     * k)))}
                self._loaded[column] = load_preset(self.name, relaxed=False,
                                                   overrides=overrides)
            else:
                self._loaded[column] = load_preset(self.name, relaxed=column == "relaxed")
        return self._loaded[column]


def closer_zoom(roi) -> float | None:
    """How much the ``closer`` look magnifies region ``roi = (x, y, w, h)``: enough to
    give its shorter side :data:`CLOSER_SIDE_PX` pixels, at most
    :data:`CLOSER_MAX_ZOOM`, rounded down to a quarter; ``None`` below
    :data:`CLOSER_MIN_ZOOM`.  Small objects then meet the look's pixel thresholds
    (Hough votes, shortest segment, smallest circle) as large ones do, and the pixels
    looked at stay bounded.

    Examples
    --------
    >>> closer_zoom((0, 0, 160, 250)), closer_zoom((0, 0, 300, 380)), closer_zoom((0, 0, 360, 400))
    (2.0, 1.25, None)
    """
    side = min(float(roi[2]), float(roi[3]))
    if side <= 0:
        return None
    zoom = min(CLOSER_MAX_ZOOM, CLOSER_SIDE_PX / side)
    zoom = float(np.floor(zoom * 4.0) / 4.0)
    return zoom if zoom >= CLOSER_MIN_ZOOM else None


def _look(pixels, presets: LookPresets, look: str, roi, known: Layer0 | None = None
          ) -> Layer0 | None:
    """One look at a region: the initial or relaxed column; the initial column with
    edge, line and ellipse thresholds scaled (more sensitive); (``curves``) the
    initial column's sectors on the region with the lines of ``known`` erased
    (:func:`erase_lines`); or (``closer``) the initial column on the region magnified,
    ``None`` when the region needs no magnifying."""
    from hmlv.vision.api import extract

    if look == "closer":
        preset = presets.closer(roi)
        if preset is None:
            return None
        return extract(pixels, preset=preset, relaxed=False, roi=roi)
    preset = presets.get(look)
    if look == "curves":
        lines = [g for g in (known.constants.values() if known is not None else ())
                 if isinstance(g, Line)]
        found = extract(erase_lines(pixels, roi, lines), preset=preset,
                        relaxed=preset.relaxed, roi=roi)
        sectors = {k: g for k, g in found.constants.items() if g.kind == "sector"}
        return Layer0(found.image, found.size, sectors)
    return extract(pixels, preset=preset, relaxed=preset.relaxed, roi=roi)


def look_harder(image: np.ndarray, layer0, preset: str | LookPresets, rois, tolerances,
                looks: tuple = ("relaxed",), border_px: float = 3.0,
                denoise: bool = True, sensitivity: float = 0.6):
    """Layer-0 evidence of ``image`` with every ROI re-extracted and merged.

    Every look at every region is taken first (on the region median-filtered when it
    holds salt-and-pepper noise, :func:`denoise_region`); then the primitives found
    are merged into the evidence (duplicates of what is there are dropped, see the
    module docstring), looks in the order given, and within a look the primitives
    lying wholly inside their region before those that reach its border: a region's
    border cuts a stroke that crosses it, and the cut piece would otherwise stand for
    the whole stroke another region sees entirely.

    Parameters
    ----------
    image : ndarray
        The full image.
    layer0 : Layer0
        The evidence so far.
    preset : str or LookPresets
        Vision preset name, or the looks' presets already loaded (a detector passes
        its own, so that nothing is loaded again per image).
    rois : list of (x, y, w, h)
    tolerances : Tolerances
        Tolerances deciding which new primitives duplicate old ones.
    looks : tuple of str
        The looks taken at each ROI (:data:`LOOKS`): ``"relaxed"`` the preset's
        active-vision column; ``"initial"`` its initial column (evidence the first look
        would have found there but that is missing, as when evidence was removed);
        ``"sensitive"`` the initial column with its Canny, Hough and ellipse
        thresholds times ``sensitivity``; ``"curves"`` the initial column's sectors
        with every line found so far erased (:func:`erase_lines`); ``"closer"`` the
        initial column on the region magnified (:func:`closer_zoom`; regions large
        enough already are skipped).  A later look adds
        only what the earlier ones did not.  (``True`` and ``False`` are read as
        relaxed and initial.)
    border_px : float
        A primitive within this many pixels of a region's side (one inside the image)
        reaches the border.
    denoise : bool
        Median-filter noisy regions before looking.
    sensitivity : float
        Threshold factor of the sensitive look (when ``preset`` is a name).
    """
    from hmlv.vision.evidence import merge_layer0

    presets = preset if isinstance(preset, LookPresets) else LookPresets(preset, sensitivity)
    width, height = (int(v) for v in layer0.size)
    rois = [tuple(int(v) for v in roi) for roi in rois if roi[2] >= 2 and roi[3] >= 2]
    names = [("relaxed" if look else "initial") if isinstance(look, bool) else look
             for look in looks]
    views = [denoise_region(image, roi) if denoise else image for roi in rois]
    merged = layer0
    for look in names:
        whole: dict = {}
        cut: dict = {}
        for roi, pixels in zip(rois, views, strict=True):
            found = _look(pixels, presets, look, roi, merged)
            if found is None:
                continue
            for name, g in found.constants.items():
                key = f"{name}@{roi}"
                (cut if _reaches_border(g, roi, width, height, border_px) else whole)[key] = g
        for group in (whole, cut):
            if group:
                found = Layer0(layer0.image, layer0.size, group)
                merged = merge_layer0(extend_lines(merged, found, tolerances), found,
                                      tolerances)
    return merged


def _reaches_border(geometry, roi, width: int, height: int, border_px: float) -> bool:
    """Whether a primitive comes within ``border_px`` of a side of ``roi`` that lies
    inside the image (a side on the image's edge cuts nothing)."""
    pts = np.asarray(geometry.points(), dtype=np.float64).reshape(-1, 2)
    x, y, w, h = roi
    sides = ((x > 0, np.abs(pts[:, 0] - x)), (x + w < width, np.abs(pts[:, 0] - (x + w))),
             (y > 0, np.abs(pts[:, 1] - y)), (y + h < height, np.abs(pts[:, 1] - (y + h))))
    return any(inside and bool((dist <= border_px).any()) for inside, dist in sides)


def extend_lines(old: Layer0, new: Layer0, tolerances, piece_iou: float = 0.95) -> Layer0:
    """``old`` plus the new lines that extend an old line or cut it at a new junction.

    A new line duplicates an old one when their directions differ by at most
    ``duplicate_angle_deg``, both new endpoints lie within ``duplicate_px`` of the old
    line's support line, and they overlap for half the shorter length (the rule of
    :func:`hmlv.vision.evidence.merge_layer0`).  It extends the old line when it
    reaches more than ``duplicate_px`` beyond one of the old ends (only the longest
    such line per old line, and a new line extends only the old line it overlaps
    best, so a whole line does not extend an old piece of itself).  A new line that
    is a piece of the old line it overlaps best (shorter by more than
    ``duplicate_px``, overlap below ``piece_iou`` of the union) is added when each
    of its ends inside the old line meets an end of a new line in another
    direction: a junction.  Both would otherwise be dropped by ``merge_layer0`` as
    duplicates.  Added lines are numbered after the highest old ``L`` number.

    Parameters
    ----------
    old, new : Layer0
        Evidence so far, and a relaxed re-extraction.
    tolerances : Tolerances
        ``duplicate_angle_deg`` and ``duplicate_px``.
    piece_iou : float
        Largest overlap over union of a piece with its old line.

    Returns
    -------
    Layer0
        ``old`` itself when nothing was added, otherwise a copy with the added lines.
    """
    new_lines = [g for g in new.constants.values() if isinstance(g, Line) and g.length > 0]
    old_names = [k for k, g in old.constants.items() if isinstance(g, Line) and g.length > 0]
    if not new_lines or not old_names:
        return old
    ends = np.array([[*g.p1, *g.p2] for g in new_lines], dtype=np.float64).reshape(-1, 2, 2)
    lengths = np.array([g.length for g in new_lines])
    angles = np.array([g.angle for g in new_lines])
    # per (old, new): duplicate?, 1-D overlap over union along the old line, gain
    match = np.full((len(old_names), len(new_lines)), -1.0)
    gain = np.zeros_like(match)
    for i, name in enumerate(old_names):
        g = old.constants[name]
        diff = np.abs(angles - g.angle) % 180.0
        near_dir = np.minimum(diff, 180.0 - diff) <= tolerances.duplicate_angle_deg
        a = np.asarray(g.p1, dtype=np.float64)
        u = (np.asarray(g.p2, dtype=np.float64) - a) / g.length
        n = np.array([-u[1], u[0]])
        rel = ends - a
        off = np.abs(rel @ n).max(axis=1)
        t = rel @ u
        lo, hi = t.min(axis=1), t.max(axis=1)
        overlap = np.minimum(g.length, hi) - np.maximum(0.0, lo)
        union = np.maximum(g.length, hi) - np.minimum(0.0, lo)
        dup = (near_dir & (off <= tolerances.duplicate_px)
               & (overlap >= 0.5 * np.minimum(g.length, lengths)))
        match[i] = np.where(dup, overlap / np.maximum(union, 1e-9), -1.0)
        gain[i] = np.maximum(-lo, hi - g.length)
    constants = dict(old.constants)
    best_new: dict[int, int] = {}
    for k in range(len(new_lines)):
        i = int(np.argmax(match[:, k]))
        if match[i, k] < 0 or gain[i, k] <= tolerances.duplicate_px:
            continue
        if lengths[k] <= old.constants[old_names[i]].length:
            continue
        if i not in best_new or lengths[k] > lengths[best_new[i]]:
            best_new[i] = k
    top = max((int(m.group(1)) for m in map(_LINE_NAME.match, constants) if m), default=0)
    for k in sorted(best_new.values()):
        top += 1
        constants[f"L{top}"] = new_lines[k]
    changed = bool(best_new)
    # pieces of an old line cut at a junction the first look had not seen (a train's
    # front foot on the body's top): duplicates of the whole line, matched by none
    used = set(best_new.values())
    for k in range(len(new_lines)):
        col = match[:, k]
        i = int(np.argmax(col))
        if k in used or col[i] < 0 or col[i] >= piece_iou:
            continue
        whole = old.constants[old_names[i]]
        dup_px = tolerances.duplicate_px
        if lengths[k] >= whole.length - dup_px or gain[i, k] > dup_px:
            continue
        if not _cut_at_junctions(k, whole, ends, angles, tolerances):
            continue
        top += 1
        constants[f"L{top}"] = new_lines[k]
        changed = True
    return Layer0(old.image, old.size, constants) if changed else old


def _cut_at_junctions(k: int, whole: Line, ends: np.ndarray, angles: np.ndarray,
                      tolerances) -> bool:
    """Whether every end of new line ``k`` inside ``whole`` (more than ``duplicate_px``
    from both of its ends) meets an end of a new line in another direction."""
    a = np.asarray(whole.p1, dtype=np.float64)
    u = (np.asarray(whole.p2, dtype=np.float64) - a) / whole.length
    diff = np.abs(angles - angles[k]) % 180.0
    across = np.minimum(diff, 180.0 - diff) > tolerances.duplicate_angle_deg
    others = ends[across].reshape(-1, 2)
    for p in ends[k]:
        t = float((p - a) @ u)
        if t <= tolerances.duplicate_px or t >= whole.length - tolerances.duplicate_px:
            continue
        if not len(others) or np.hypot(*(others - p).T).min() > tolerances.duplicate_px:
            return False
    return True


def unexplained_parts(parts, detections) -> list:
    """Propagated parts whose layer-0 support no detection covers."""
    covered = [d.primitives for d in detections]
    return [p for p in parts if not any(p.primitives <= c for c in covered)]


def reachable_labels(manifest) -> dict[str, set[str]]:
    """For each kind, the object labels it can become higher up the hierarchy."""
    # edges: kind -> outputs of layers taking it -> (object label, cast kind)
    reach: dict[str, set[str]] = {k: set() for k in manifest.kinds}
    changed = True
    while changed:
        changed = False
        for layer in manifest.layers:
            gained: set[str] = set()
            for out in layer.outputs:
                obj = manifest.object_of(out.predicate)
                if obj is not None:
                    gained.add(obj.label)
                if out.cast:
                    gained |= reach[out.cast]
            for kind in layer.inputs:
                if not gained <= reach[kind]:
                    reach[kind] |= gained
                    changed = True
    return reach


def _union_area(boxes, size: tuple[int, int]) -> int:
    """Pixels covered by the union of integer boxes inside an image of ``size``."""
    mask = np.zeros((size[1], size[0]), dtype=bool)
    for x, y, w, h in boxes:
        mask[y:y + h, x:x + w] = True
    return int(mask.sum())


def _inside_some(box, detections) -> bool:
    """Whether the centre of ``box`` lies in some detection's box."""
    cx, cy = box[0] + box[2] / 2.0, box[1] + box[3] / 2.0
    return any(d.bbox[0] <= cx <= d.bbox[0] + d.bbox[2] and d.bbox[1] <= cy <= d.bbox[1] + d.bbox[3]
               for d in detections)


def _covered(part, detections) -> bool:
    return any(part.primitives <= d.primitives for d in detections)


def plan_rois(parts, primitives, detections, priors, size: tuple[int, int], manifest,
              reach: dict[str, set[str]], options: RoiOptions | None = None
              ) -> list[tuple[int, int, int, int]]:
    """Regions of interest for active vision, from every hypothesis that could grow.

    The decision module's two cases (§3.3.3, :func:`hmlv.hierarchy.decision.
    plan_active_vision`) look at parts that no detection explains.  With much of the
    evidence missing, most objects leave no propagated part at all, only a lone
    primitive or two; so here every *partial hypothesis* may seed a region: each
    propagated part and (with ``options.primitives``) each layer-0 primitive that no
    detection covers (nor, for a primitive, holds in its box: it is most likely a
    stroke of that object) and, with a class prior, whose kind can become one of the
    prior's classes (``reach``).  Without a prior every part seeds: the
    L-structures of the real model lead to no object in its rules, yet the thesis
    uses them to say where to look (§4.5.1).

    A region is sized to the object the part could belong to: a propagated part's
    box grown by ``manifest.roi_margin`` of its larger side (the part spans most of
    its object), a primitive's box grown by ``options.primitive_grow`` of its larger
    side on every side (a side of a square leaves the rest of the square on either
    side of it), at least ``manifest.roi_min`` pixels a side.  Regions that overlap
    are merged (:func:`hmlv.hierarchy.decision.merge_boxes`); then they are kept,
    higher-layer and more probable seeds first (then longer ones), while there are at
    most ``options.max_rois`` and they cover at most ``options.max_area`` of the
    image, so the relaxed layer 0 looks at a bounded number of pixels.  A class
    prior that no detection satisfies adds the favoured quadrants (or the whole
    image), as in §3.3.3's second case.

    Parameters
    ----------
    parts : list of Part
        Propagated parts of the last pass.
    primitives : list of Part
        The layer-0 primitives as parts (:func:`hmlv.hierarchy.runner.primitive_parts`).
    detections : list of Detection
        The current final detections.
    priors : Priors
    size : (int, int)
        Image width and height.
    manifest : Manifest
        ``roi_margin`` and ``roi_min``.
    reach : dict
        :func:`reachable_labels` of the manifest.
    options : RoiOptions, optional

    Returns
    -------
    list of (x, y, w, h)
        Integer regions inside the image, sorted.
    """
    from hmlv.hierarchy.decision import expand_box, merge_boxes, quadrant_box, quadrant_of

    options = options or RoiOptions()
    favoured = priors.favoured_quadrants()
    wanted = set(priors.classes)
    seeds: list[tuple[tuple, tuple[int, int, int, int]]] = []
    lone = primitives if options.primitives else []
    for part, grow in [(p, manifest.roi_margin) for p in parts] + [
            (p, options.primitive_grow) for p in lone]:
        if wanted and not wanted & reach.get(part.kind, set()):
            continue
        if _covered(part, detections):
            continue
        box = part.bbox()
        if part.layer == 0 and _inside_some(box, detections):
            continue
        if max(box[2], box[3]) < options.min_seed_px:
            continue
        if favoured and quadrant_of(box, size) not in favoured:
            continue
        roi = expand_box(box, grow, manifest.roi_min, size)
        seeds.append(((-part.layer, -part.probability, -float(np.hypot(box[2], box[3]))),
                      roi))
    seeds.sort(key=lambda s: s[0])
    budget = options.max_area * size[0] * size[1]
    chosen: list[tuple[int, int, int, int]] = []
    for _, roi in seeds:
        trial = merge_boxes(chosen + [roi])
        if len(trial) > options.max_rois or _union_area(trial, size) > budget:
            continue
        chosen = trial
    found = {d.label for d in detections}
    if wanted and not wanted <= found:
        extra = ([quadrant_box(q, size) for q in favoured] if favoured
                 else [(0, 0, size[0], size[1])])
        chosen = merge_boxes(chosen + extra)
    elif favoured and not any(quadrant_of(d.bbox, size) in favoured for d in detections):
        chosen = merge_boxes(chosen + [quadrant_box(q, size) for q in favoured])
    return chosen
