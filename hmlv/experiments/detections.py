"""Reading detection files: the ``hmlv detect --json`` schema, validated with located errors.

The file looks like::

    {"images": [
      {"image": "f.png", "detections": [
        {"label": "square", "bbox": [x, y, w, h], "probability": 0.93, "parts": ["LS1"]}
      ]}
    ]}

``parts`` is optional (and ignored by evaluation); ``probability`` defaults to 1.
An image entry may say which ``model`` detected it (a string, ignored by
evaluation).  Unknown keys are errors, as in the truth schema.
"""

from __future__ import annotations

import json
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from hmlv.errors import InputError, SourceSpan, did_you_mean

__all__ = ["DetectedObject", "DetectionImage", "DetectionSet", "read_detections",
           "detections_from_json"]


@dataclass(frozen=True)
class DetectedObject:
    """One detection.

    Parameters
    ----------
    label : str
        The detected class.
    bbox : tuple of float
        ``(x, y, w, h)`` in full-image pixels.
    probability : float
        The system's confidence, used to order matching.
    """

    label: str
    bbox: tuple[float, float, float, float]
    probability: float = 1.0


@dataclass(frozen=True)
class DetectionImage:
    """The detections of one image.

    Parameters
    ----------
    image : str
        The image's name as the detector recorded it (a path or a bare file name).
    detections : tuple of DetectedObject
        In file order.
    span : SourceSpan, optional
        Where the entry's image name is in the source file (for error messages).
    """

    image: str
    detections: tuple[DetectedObject, ...]
    span: SourceSpan | None = field(default=None, compare=False)


@dataclass(frozen=True)
class DetectionSet:
    """Detections of an image set.

    Parameters
    ----------
    images : tuple of DetectionImage
        In file order.
    source : str
        Where they came from (a file name, for error messages).
    """

    images: tuple[DetectionImage, ...]
    source: str = "<detections>"


def read_detections(path: str | os.PathLike) -> DetectionSet:
    """Read and validate a detection file.

    Parameters
    ----------
    path : path-like
        A file in the ``hmlv detect --json`` schema.

    Returns
    -------
    DetectionSet

    Raises
    ------
    InputError
        Missing or unreadable file, invalid JSON, or a schema violation; the span points
        at the offending place.
    """
    name = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"cannot read detection file {name}: {error}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(f"not valid JSON: {error.msg}", span_at(name, text, error.pos)) from None
    return detections_from_json(data, name, text)


span_at = SourceSpan.at_offset


class _Where:
    """Locate the ``i``-th image entry (and a needle after it) in the source text."""

    def __init__(self, name: str, text: str | None) -> None:
        self.name = name
        self.text = text
        self.starts = [m.start() for m in re.finditer(r'"image"\s*:', text)] if text else []

    def span(self, index: int | None, needle: str | None = None) -> SourceSpan | None:
        if self.text is None:
            return None
        start = self.starts[index] if index is not None and index < len(self.starts) else 0
        if needle:
            found = self.text.find(needle, start)
            if found >= 0:
                return span_at(self.name, self.text, found, len(needle))
        return span_at(self.name, self.text, start)


def detections_from_json(data: object, name: str = "<detections>",
                         text: str | None = None) -> DetectionSet:
    """Validate an already-parsed detection document.

    Parameters
    ----------
    data : object
        The parsed JSON (``{"images": [...]}``).
    name : str
        Its source name, for messages.
    text : str, optional
        The source text, to locate errors by line and column.

    Returns
    -------
    DetectionSet

    Raises
    ------
    InputError
        A schema violation.
    """
    where = _Where(name, text)

    def fail(message: str, index: int | None, needle: str | None = None):
        span = where.span(index, needle)
        prefix = "" if span is not None else f"{name}: "
        raise InputError(prefix + message, span)

    if not isinstance(data, dict) or not isinstance(data.get("images"), list):
        fail('expected an object with an "images" list', None)
    for key in data:
        if key not in ("images", "failed"):  # "failed": the images hmlv detect could not do
            fail(f"unknown key '{key}'", None, f'"{key}"')
    images = []
    seen: set[str] = set()
    for i, raw in enumerate(data["images"]):
        if not isinstance(raw, dict):
            fail(f"images[{i}] must be an object", i)
        for key in raw:
            if key not in ("image", "model", "detections"):  # "model": chosen per image
                hint = did_you_mean(key, ["image", "model", "detections"])
                fail(f"images[{i}]: unknown key '{key}'{hint}", i, f'"{key}"')
        if not isinstance(raw.get("image"), str) or not raw["image"]:
            fail(f'images[{i}] needs a non-empty string "image"', i)
        if not isinstance(raw.get("model", ""), str):
            fail(f'images[{i}]: "model" must be a string', i, '"model"')
        if raw["image"] in seen:
            fail(f"images[{i}]: image '{raw['image']}' is listed twice", i,
                 json.dumps(raw["image"]))
        seen.add(raw["image"])
        found = raw.get("detections", [])
        if not isinstance(found, list):
            fail(f'images[{i}]: "detections" must be a list', i, '"detections"')
        objects = [_detection(obj, i, j, fail) for j, obj in enumerate(found)]
        images.append(DetectionImage(raw["image"], tuple(objects),
                                     where.span(i, json.dumps(raw["image"]))))
    return DetectionSet(tuple(images), name)


def _detection(obj: object, i: int, j: int, fail) -> DetectedObject:
    label = f"images[{i}].detections[{j}]"
    if not isinstance(obj, dict):
        fail(f"{label} must be an object", i, '"detections"')
    for key in obj:
        if key not in ("label", "bbox", "probability", "parts"):
            hint = did_you_mean(key, ["label", "bbox", "probability", "parts"])
            fail(f"{label}: unknown key '{key}'{hint}", i, f'"{key}"')
    if not isinstance(obj.get("label"), str) or not obj["label"]:
        fail(f'{label} needs a string "label"', i, '"detections"')
    needle = json.dumps(obj["label"])
    box = obj.get("bbox")
    if (not isinstance(box, list) or len(box) != 4
            or not all(_is_number(v) for v in box)):
        fail(f'{label}: "bbox" must be a list of 4 numbers [x, y, w, h]', i, needle)
    if box[2] < 0 or box[3] < 0:
        fail(f"{label}: bbox width and height must be non-negative, got {box}", i, needle)
    probability = obj.get("probability", 1.0)
    if not _is_number(probability) or not 0.0 <= probability <= 1.0:
        fail(f'{label}: "probability" must be a number in [0, 1]', i, needle)
    return DetectedObject(obj["label"], tuple(float(v) for v in box), float(probability))


def _is_number(value: object) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and value == value
