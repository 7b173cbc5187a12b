"""Precision and recall of detections against ground truth.

Matching (per image): detections are taken in order of descending probability
(file order among equal probabilities); each is matched to the still-unmatched
truth object *of the same label* with the largest IoU, provided that IoU is at
least the threshold (``>=``, so an IoU exactly at the threshold matches).  A
matched detection is a true positive; an unmatched one a false positive (so a
second detection of an already-matched object is a false positive); an
unmatched truth object a false negative.

Per-object accuracy (thesis Table 4.6) is for multi-view sets.  The views of one
scene are the images whose names differ only in a trailing ``_<view>`` before the
suffix, where ``<view>`` is the entry's ``view`` field (``icub_0003_left.png``,
``icub_0003_front.png`` -> scene ``icub_0003``); an image whose name does not end
so is a scene of its own.  Within a scene, the ``k``-th object of a label in one
view's truth list is the same physical object as the ``k``-th object of that label
in every other view (the renderer lists a scene's objects in the same order in
every view).  An object counts as detected when any of its views matched it.

Detection entries are tied to truth entries by the exact image name, or else by
the file name alone (``examples/icub/icub_0000_front.png`` -> ``icub_0000_front.png``)
when that is unambiguous.  A truth image without a detection entry counts as an
image where nothing was detected (and is reported in ``images_missing``).  A
detection entry for an image the truth file does not list (or whose file name
matches several truth images) is ignored, as common scorers do, and reported in
``images_ignored`` (``hmlv evaluate`` warns about them), so detections of several
folders can be scored against one folder's truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import PurePath

from hmlv.errors import ConfigError, InputError

from .detections import DetectedObject, DetectionSet

__all__ = ["Counts", "ObjectCounts", "Evaluation", "ImageMatch", "iou", "match_image",
           "evaluate", "scene_of"]


def iou(a, b) -> float:
    """Intersection over union of two ``(x, y, w, h)`` boxes (0 when both are empty)."""
    ax, ay, aw, ah = (float(v) for v in a)
    bx, by, bw, bh = (float(v) for v in b)
    iw = max(0.0, min(ax + aw, bx + bw) - max(ax, bx))
    ih = max(0.0, min(ay + ah, by + bh) - max(ay, by))
    inter = iw * ih
    union = aw * ah + bw * bh - inter
    return inter / union if union > 0 else 0.0


@dataclass
class Counts:
    """True positives, false positives and false negatives of some group."""

    tp: int = 0
    fp: int = 0
    fn: int = 0

    @property
    def n_truth(self) -> int:
        """Truth objects in the group."""
        return self.tp + self.fn

    @property
    def n_detections(self) -> int:
        """Detections in the group."""
        return self.tp + self.fp

    @property
    def precision(self) -> float:
        """``tp / (tp + fp)``; NaN when there are no detections."""
        return self.tp / self.n_detections if self.n_detections else math.nan

    @property
    def recall(self) -> float:
        """``tp / (tp + fn)``; NaN when there are no truth objects."""
        return self.tp / self.n_truth if self.n_truth else math.nan

    def add(self, other: Counts) -> None:
        """Add ``other``'s counts to these."""
        self.tp += other.tp
        self.fp += other.fp
        self.fn += other.fn

    def to_json(self) -> dict:
        """Counts, precision and recall (``null`` when undefined)."""
        return {"tp": self.tp, "fp": self.fp, "fn": self.fn,
                "precision": _finite(self.precision), "recall": _finite(self.recall)}


@dataclass
class ObjectCounts:
    """Per-object accuracy of a group: objects detected in at least one view."""

    detected: int = 0
    total: int = 0

    @property
    def accuracy(self) -> float:
        """``detected / total``; NaN for an empty group."""
        return self.detected / self.total if self.total else math.nan

    def to_json(self) -> dict:
        """Counts and accuracy."""
        return {"detected": self.detected, "total": self.total,
                "accuracy": _finite(self.accuracy)}


def _finite(value: float) -> float | None:
    return None if math.isnan(value) else round(value, 6)


@dataclass(frozen=True)
class ImageMatch:
    """The matching of one image.

    Attributes
    ----------
    matched : tuple of int or None
        For each truth object (truth order), the index of the detection matched to it.
    false_positives : tuple of int
        Indices of the unmatched detections.
    """

    matched: tuple[int | None, ...]
    false_positives: tuple[int, ...]


def match_image(truth_objects, detections: tuple[DetectedObject, ...],
                threshold: float = 0.5) -> ImageMatch:
    """Greedily match ``detections`` to ``truth_objects`` (rules in the module docstring).

    Parameters
    ----------
    truth_objects : sequence
        Objects with ``label`` and ``bbox``.
    detections : sequence of DetectedObject
    threshold : float
        Smallest IoU that matches.

    Returns
    -------
    ImageMatch
    """
    order = sorted(range(len(detections)), key=lambda k: -detections[k].probability)
    matched: list[int | None] = [None] * len(truth_objects)
    false_positives = []
    for k in order:
        det = detections[k]
        best, best_iou = None, -1.0
        for t, obj in enumerate(truth_objects):
            if matched[t] is not None or obj.label != det.label:
                continue
            overlap = iou(obj.bbox, det.bbox)
            if overlap >= threshold and overlap > best_iou:
                best, best_iou = t, overlap
        if best is None:
            false_positives.append(k)
        else:
            matched[best] = k
    return ImageMatch(tuple(matched), tuple(sorted(false_positives)))


@dataclass
class Evaluation:
    """Precision and recall overall and by group, and per-object accuracy.

    Attributes
    ----------
    overall : Counts
    by_class, by_noise, by_view : dict of str to Counts
        Keyed by label, noise description and view name (sorted keys).
    by_object : dict of str to ObjectCounts
        Per-object accuracy by label (multi-view scenes).
    objects : ObjectCounts
        Per-object accuracy over every label.
    n_images : int
        Truth images evaluated.
    n_scenes : int
        Scenes (groups of views) among them.
    images_missing : list of str
        Truth images that had no entry in the detection file.
    images_ignored : list of str
        Detection entries (their image names, file order) for images the truth does
        not list, or lists ambiguously; they were not scored.
    threshold : float
        The IoU threshold used.
    """

    overall: Counts = field(default_factory=Counts)
    by_class: dict[str, Counts] = field(default_factory=dict)
    by_noise: dict[str, Counts] = field(default_factory=dict)
    by_view: dict[str, Counts] = field(default_factory=dict)
    by_object: dict[str, ObjectCounts] = field(default_factory=dict)
    objects: ObjectCounts = field(default_factory=ObjectCounts)
    n_images: int = 0
    n_scenes: int = 0
    images_missing: list[str] = field(default_factory=list)
    images_ignored: list[str] = field(default_factory=list)
    threshold: float = 0.5

    def to_json(self) -> dict:
        """Everything as a JSON-ready dict."""
        return {
            "iou_threshold": self.threshold,
            "images": self.n_images,
            "scenes": self.n_scenes,
            "images_missing": list(self.images_missing),
            "images_ignored": list(self.images_ignored),
            "overall": self.overall.to_json(),
            "by_class": {k: v.to_json() for k, v in self.by_class.items()},
            "by_noise": {k: v.to_json() for k, v in self.by_noise.items()},
            "by_view": {k: v.to_json() for k, v in self.by_view.items()},
            "per_object": {"overall": self.objects.to_json(),
                           **{k: v.to_json() for k, v in self.by_object.items()}},
        }


def scene_of(image: str, view: str) -> str:
    """The scene an image belongs to: its stem without a trailing ``_<view>``."""
    stem = PurePath(image).stem
    suffix = f"_{view}"
    if stem.endswith(suffix) and len(stem) > len(suffix):
        return str(PurePath(image).parent / stem[: -len(suffix)])
    return str(PurePath(image).parent / stem)


def _pair(truth, detections: DetectionSet) -> tuple[dict[str, tuple], list[str]]:
    """Truth image name -> its detections, and the detection images the truth lacks."""
    names = {entry.image for entry in truth.images}
    by_base: dict[str, list[str]] = {}
    for name in names:
        by_base.setdefault(PurePath(name).name, []).append(name)
    paired: dict[str, tuple] = {}
    ignored: list[str] = []
    for entry in detections.images:
        name = entry.image
        if name not in names:
            candidates = by_base.get(PurePath(name).name, [])
            if len(candidates) != 1:
                ignored.append(name)
                continue
            name = candidates[0]
        if name in paired:
            where = "" if entry.span is not None else f"{detections.source}: "
            raise InputError(f"{where}two detection entries for image '{name}'", entry.span)
        paired[name] = entry.detections
    return paired, ignored


def evaluate(truth, detections: DetectionSet, threshold: float = 0.5) -> Evaluation:
    """Evaluate ``detections`` against ``truth``.

    Parameters
    ----------
    truth : TruthSet
        Ground truth (:func:`hmlv.vision.datasets.truth.read_truth`).
    detections : DetectionSet
        Detections (:func:`hmlv.experiments.detections.read_detections`).
    threshold : float
        Smallest IoU that matches, in ``(0, 1]``.

    Returns
    -------
    Evaluation

    Raises
    ------
    ConfigError
        A threshold outside ``(0, 1]``.
    InputError
        Two detection entries for one truth image.
    """
    if not 0.0 < threshold <= 1.0:
        raise ConfigError(f"the IoU threshold must be in (0, 1], not {threshold}")
    paired, ignored = _pair(truth, detections)
    result = Evaluation(threshold=threshold, images_ignored=ignored)
    scenes: dict[str, dict[tuple[str, int], bool]] = {}
    for entry in truth.images:
        if entry.image not in paired:
            result.images_missing.append(entry.image)
        dets = paired.get(entry.image, ())
        match = match_image(entry.objects, dets, threshold)
        image_counts: dict[str, Counts] = {}
        for obj, k in zip(entry.objects, match.matched, strict=True):
            counts = image_counts.setdefault(obj.label, Counts())
            if k is None:
                counts.fn += 1
            else:
                counts.tp += 1
        for k in match.false_positives:
            image_counts.setdefault(dets[k].label, Counts()).fp += 1
        for label, counts in image_counts.items():
            result.overall.add(counts)
            result.by_class.setdefault(label, Counts()).add(counts)
            result.by_noise.setdefault(entry.noise, Counts()).add(counts)
            result.by_view.setdefault(entry.view, Counts()).add(counts)
        scene = scenes.setdefault(scene_of(entry.image, entry.view), {})
        ordinal: dict[str, int] = {}
        for obj, k in zip(entry.objects, match.matched, strict=True):
            index = ordinal.get(obj.label, 0)
            ordinal[obj.label] = index + 1
            key = (obj.label, index)
            scene[key] = scene.get(key, False) or k is not None
    result.n_images = len(truth.images)
    result.n_scenes = len(scenes)
    for scene in scenes.values():
        for (label, _), hit in scene.items():
            group = result.by_object.setdefault(label, ObjectCounts())
            group.total += 1
            group.detected += int(hit)
            result.objects.total += 1
            result.objects.detected += int(hit)
    for attr in ("by_class", "by_noise", "by_view", "by_object"):
        setattr(result, attr, dict(sorted(getattr(result, attr).items())))
    return result
