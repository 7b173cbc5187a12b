"""hmlv: Markov logic networks in Python, and a hierarchical MLN vision system.

Public API (loaded lazily, so ``import hmlv`` stays fast):

* :func:`load_mln`, :func:`load_db`: read Alchemy ``.mln`` / ``.db`` files.
* :func:`infer`: ground a model with evidence and run an inference algorithm.
* :func:`learn`: learn formula weights from training databases.
* :func:`extract`: layer-0 visual evidence of an image.
* :func:`detect`: the whole hierarchy on an image.
"""

from __future__ import annotations

import importlib

__version__ = "0.1.0"

_API = {
    "load_mln": "hmlv.lang.api",
    "load_db": "hmlv.lang.api",
    "infer": "hmlv.infer.api",
    "learn": "hmlv.learn.api",
    "extract": "hmlv.vision.api",
    "detect": "hmlv.hierarchy.api",
}

__all__ = sorted(_API) + ["__version__"]


def __getattr__(name: str):
    if name in _API:
        value = getattr(importlib.import_module(_API[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'hmlv' has no attribute '{name}'")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_API))
