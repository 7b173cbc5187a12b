"""The vision front end: layer-0 operators, visual routines, evidence files, datasets.

* :func:`hmlv.vision.api.extract` (also ``hmlv.extract``): image -> :class:`Layer0`.
* :mod:`hmlv.vision.io`: checked image loading.
* :mod:`hmlv.vision.operators`: Gaussian smoothing, dilation, Canny, Hough segments
  and circles, ellipse fitting into sectors, eigenvalue corners, GLCM texture.
* :mod:`hmlv.vision.presets`: Table 4.1 parameters and routine tolerances by name.
* :mod:`hmlv.vision.geometry`: primitives and composite object parts.
* :mod:`hmlv.vision.routines`: the visual routines of Table 4.2 (``ROUTINES``).
* :mod:`hmlv.vision.evidence`: ``Layer0``, its ``.db`` and JSON sidecar, merging.
* :mod:`hmlv.vision.datasets`: the synthetic and rendered dataset generators.

Names are loaded lazily so that ``import hmlv.vision`` does not import OpenCV.
"""

from __future__ import annotations

import importlib

_API = {
    "extract": "hmlv.vision.api",
    "load_image": "hmlv.vision.io",
    "load_preset": "hmlv.vision.presets",
    "Preset": "hmlv.vision.presets",
    "Layer0": "hmlv.vision.evidence",
    "merge_layer0": "hmlv.vision.evidence",
    "read_layer0": "hmlv.vision.evidence",
    "ROUTINES": "hmlv.vision.routines",
    "Routine": "hmlv.vision.routines",
    "Tolerances": "hmlv.vision.routines.tolerances",
    "evaluate_pairs": "hmlv.vision.routines",
}

__all__ = sorted(_API)


def __getattr__(name: str):
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hmlv.vision' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
