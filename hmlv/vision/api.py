"""``hmlv.extract``: layer-0 evidence of an image in one call."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

import numpy as np

from hmlv.vision.evidence import Layer0
from hmlv.vision.extract import extract_layer0
from hmlv.vision.io import load_image
from hmlv.vision.presets import Preset, load_preset

__all__ = ["extract"]


def extract(
    image_or_path: str | os.PathLike | np.ndarray,
    preset: str | Preset = "synthetic",
    relaxed: bool = False,
    roi: tuple[int, int, int, int] | None = None,
    overrides: Mapping[str, Any] | None = None,
) -> Layer0:
    """Extract layer-0 evidence (lines, sectors, corners, textures) from an image.

    Parameters
    ----------
    image_or_path : str, path-like or ndarray
        An image file, or an RGB / grey ``uint8`` array.
    preset : str or Preset
        ``"synthetic"``, ``"icub"``, ``"real"``, or a loaded :class:`Preset`.
    relaxed : bool
        Use the preset's active-vision (relaxed) parameters.
    roi : (int, int, int, int), optional
        ``(x, y, w, h)`` region to process; coordinates stay full-image.
    overrides : mapping, optional
        Dotted preset keys to values, e.g. ``{"canny.low": 20}``.

    Returns
    -------
    Layer0
        Call ``.write("layer0.db")`` to write the evidence and its JSON sidecar.

    Raises
    ------
    ImageReadError
        The image cannot be read.
    ConfigError
        Unknown preset or key, bad value, or a region outside the image.

    Examples
    --------
    >>> import numpy as np, cv2
    >>> img = np.full((480, 640), 245, np.uint8)
    >>> _ = cv2.rectangle(img, (100, 100), (300, 300), 20, 2)
    >>> sorted(g.kind for g in extract(img).constants.values())
    ['line', 'line', 'line', 'line']
    """
    if isinstance(preset, Preset):
        if overrides or relaxed != preset.relaxed:
            preset = load_preset(preset.name, relaxed=relaxed, overrides=overrides)
    else:
        preset = load_preset(preset, relaxed=relaxed, overrides=overrides)
    image = load_image(image_or_path)
    name = "<array>" if isinstance(image_or_path, np.ndarray) else os.fspath(image_or_path)
    return extract_layer0(image, preset, roi=roi, image_name=name)
