"""Ground truth of an image set: the one JSON schema every evaluation reads.

The file (conventionally ``truth.json`` beside the images) looks like::

    {"images": [
      {"image": "synth_0000.png", "noise": "sp-0.03", "view": "front", "objects": [
        {"label": "square", "bbox": [12, 40, 101, 99]}
      ]}
    ]}

* ``image``: file name relative to the truth file's folder.
* ``objects``: every object in the image; ``label`` is one of :data:`LABELS`;
  ``bbox`` is ``[x, y, w, h]`` in pixels of the full image (``x``, ``y`` the
  top-left corner, ``w``, ``h`` > 0).
* ``noise``: how the image was corrupted, as :func:`hmlv.vision.datasets.noise.parse_noise`
  reads it (``none``, ``sp-0.03``, ``rgb-0.008``, ``gauss-4``, joined by ``+``).
* ``view``: ``front``, ``left``, ``right`` or ``view-NN`` (``view-00``, ``view-05``, ...).

Unknown keys are errors (a misspelt key fails loudly rather than being ignored).
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

from hmlv._io import write_text
from hmlv.errors import ConfigError, InputError, SourceSpan, did_you_mean

from .noise import parse_noise

__all__ = [
    "LABELS",
    "TruthObject",
    "TruthImage",
    "TruthSet",
    "read_truth",
    "write_truth",
    "truth_to_json",
]

#: every object label the datasets use
LABELS: tuple[str, ...] = ("square", "triangle", "cone", "cylinder", "train", "cube", "sphere")

_VIEW = re.compile(r"^(front|left|right|view-\d{2,3})$")


@dataclass(frozen=True)
class TruthObject:
    """One object in an image.

    Parameters
    ----------
    label : str
        One of :data:`LABELS`.
    bbox : tuple of float
        ``(x, y, w, h)`` in full-image pixels.
    """

    label: str
    bbox: tuple[float, float, float, float]

    def __post_init__(self) -> None:
        if self.label not in LABELS:
            raise InputError(f"unknown label '{self.label}'{did_you_mean(self.label, LABELS)}")
        if len(self.bbox) != 4 or self.bbox[2] <= 0 or self.bbox[3] <= 0:
            raise InputError(f"bbox must be [x, y, w, h] with w, h > 0, got {list(self.bbox)}")


@dataclass(frozen=True)
class TruthImage:
    """The truth of one image.

    Parameters
    ----------
    image : str
        File name relative to the truth file's folder.
    objects : tuple of TruthObject
        Every object in the image.
    noise : str
        Noise description (``none``, ``sp-0.03``, ...).
    view : str
        ``front``, ``left``, ``right`` or ``view-NN``.
    """

    image: str
    objects: tuple[TruthObject, ...]
    noise: str = "none"
    view: str = "front"

    def __post_init__(self) -> None:
        if not self.image:
            raise InputError("image name is empty")
        try:
            if not self.noise.strip():
                raise ConfigError("empty")
            parse_noise(self.noise)
        except ConfigError:
            raise InputError(
                f"bad noise '{self.noise}'"
                " (expected none, sp-P, rgb-P or gauss-SIGMA, joined by '+')"
            ) from None
        if not _VIEW.match(self.view):
            raise InputError(f"bad view '{self.view}' (expected front, left, right or view-NN)")


@dataclass(frozen=True)
class TruthSet:
    """The truth of a whole image set.

    Parameters
    ----------
    images : tuple of TruthImage
        One entry per image, in file order.
    """

    images: tuple[TruthImage, ...]

    def by_image(self) -> dict[str, TruthImage]:
        """Return the entries keyed by image name."""
        return {entry.image: entry for entry in self.images}


def truth_to_json(truth: TruthSet) -> str:
    """Serialise ``truth`` in the schema's layout (one object per line).

    Parameters
    ----------
    truth : TruthSet
        What to write.

    Returns
    -------
    str
        The JSON text, ending in a newline.
    """
    lines = ['{"images": [']
    for i, entry in enumerate(truth.images):
        head = (
            f'  {{"image": {json.dumps(entry.image)}, "noise": {json.dumps(entry.noise)}, '
            f'"view": {json.dumps(entry.view)}, "objects": ['
        )
        lines.append(head)
        for j, obj in enumerate(entry.objects):
            box = ", ".join(_number(v) for v in obj.bbox)
            comma = "," if j + 1 < len(entry.objects) else ""
            lines.append(f'    {{"label": {json.dumps(obj.label)}, "bbox": [{box}]}}{comma}')
        lines.append("  ]}" + ("," if i + 1 < len(truth.images) else ""))
    lines.append("]}")
    return "\n".join(lines) + "\n"


def _number(value: float) -> str:
    as_float = float(value)
    if as_float.is_integer():
        return str(int(as_float))
    return repr(round(as_float, 2))


def write_truth(path: str | os.PathLike, truth: TruthSet | Iterable[TruthImage]) -> Path:
    """Write ``truth`` to ``path`` atomically (:func:`hmlv._io.write_text`).

    Parameters
    ----------
    path : path-like
        Destination, usually ``OUTDIR/truth.json``.
    truth : TruthSet or iterable of TruthImage
        What to write.

    Returns
    -------
    Path
        The path written.
    """
    if not isinstance(truth, TruthSet):
        truth = TruthSet(tuple(truth))
    write_text(path, truth_to_json(truth), what="truth file")
    return Path(path)


def read_truth(path: str | os.PathLike) -> TruthSet:
    """Read and validate a truth file.

    Parameters
    ----------
    path : path-like
        A ``truth.json`` in the schema described in this module.

    Returns
    -------
    TruthSet
        The validated entries.

    Raises
    ------
    InputError
        The file is missing or unreadable, is not JSON, or breaks the schema; the
        error's span points at the offending line.
    """
    path = Path(path)
    name = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise InputError(f"cannot read truth file {name}: {error}") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(f"not valid JSON: {error.msg}", _span(name, text, error.pos)) from None
    return _parse(data, name, text)


_span = SourceSpan.at_offset


class _Locator:
    """Find the text position of a JSON value, for error spans."""

    def __init__(self, name: str, text: str) -> None:
        self.name = name
        self.text = text
        self.image_starts = [m.start() for m in re.finditer(r'\{\s*"image"|"image"\s*:', text)]

    def span(self, image_index: int | None, needle: str | None) -> SourceSpan:
        start = 0
        if image_index is not None and image_index < len(self.image_starts):
            start = self.image_starts[image_index]
        if needle:
            found = self.text.find(needle, start)
            if found >= 0:
                return _span(self.name, self.text, found, len(needle))
        return _span(self.name, self.text, start)


def _parse(data: object, name: str, text: str) -> TruthSet:
    where = _Locator(name, text)
    if not isinstance(data, dict) or "images" not in data:
        raise InputError('expected an object with an "images" list', where.span(None, None))
    _check_keys(data, {"images"}, where, None)
    if not isinstance(data["images"], list):
        raise InputError('"images" must be a list', where.span(None, '"images"'))
    entries = []
    for i, raw in enumerate(data["images"]):
        if not isinstance(raw, dict):
            raise InputError(f"images[{i}] must be an object", where.span(i, None))
        _check_keys(raw, {"image", "objects", "noise", "view"}, where, i)
        for key in ("image", "objects"):
            if key not in raw:
                raise InputError(f'images[{i}] has no "{key}"', where.span(i, None))
        for key in ("image", "noise", "view"):
            if key in raw and not isinstance(raw[key], str):
                message = f'images[{i}]: "{key}" must be a string'
                raise InputError(message, where.span(i, f'"{key}"'))
        if not isinstance(raw["objects"], list):
            raise InputError(f'images[{i}]: "objects" must be a list', where.span(i, '"objects"'))
        objects = []
        for j, obj in enumerate(raw["objects"]):
            objects.append(_parse_object(obj, i, j, where))
        try:
            entries.append(
                TruthImage(
                    raw["image"],
                    tuple(objects),
                    raw.get("noise", "none"),
                    raw.get("view", "front"),
                )
            )
        except InputError as error:
            needle = None
            for key in ("noise", "view", "image"):
                if f"'{raw.get(key)}'" in error.message or (key == "image" and not raw["image"]):
                    needle = json.dumps(raw.get(key))
                    break
            raise InputError(f"images[{i}]: {error.message}", where.span(i, needle)) from None
    return TruthSet(tuple(entries))


def _parse_object(obj: object, i: int, j: int, where: _Locator) -> TruthObject:
    label = f"images[{i}].objects[{j}]"
    if not isinstance(obj, dict):
        raise InputError(f"{label} must be an object", where.span(i, '"objects"'))
    _check_keys(obj, {"label", "bbox"}, where, i)
    if not isinstance(obj.get("label"), str):
        raise InputError(f'{label} needs a string "label"', where.span(i, '"objects"'))
    box = obj.get("bbox")
    if (
        not isinstance(box, list)
        or len(box) != 4
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in box)
    ):
        raise InputError(
            f'{label}: "bbox" must be a list of 4 numbers [x, y, w, h]',
            where.span(i, json.dumps(obj.get("label"))),
        )
    try:
        return TruthObject(obj["label"], tuple(float(v) for v in box))
    except InputError as error:
        raise InputError(
            f"{label}: {error.message}", where.span(i, json.dumps(obj["label"]))
        ) from None


def _check_keys(raw: dict, allowed: set[str], where: _Locator, index: int | None) -> None:
    for key in raw:
        if key not in allowed:
            hint = did_you_mean(key, sorted(allowed))
            prefix = f"images[{index}]: " if index is not None else ""
            raise InputError(f"{prefix}unknown key '{key}'{hint}", where.span(index, f'"{key}"'))
