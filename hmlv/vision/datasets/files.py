"""PNG output for the dataset generators, through hmlv's one atomic writer (:mod:`hmlv._io`)."""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from hmlv._io import write_bytes
from hmlv.errors import VisionError

__all__ = ["write_png", "atomic_write_bytes"]


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically (:func:`hmlv._io.write_bytes`); return the path."""
    write_bytes(path, data, what="image file")
    return Path(path)


def write_png(path: str | os.PathLike, rgb: np.ndarray, compression: int = 6) -> Path:
    """Write an ``H x W x 3`` RGB uint8 image as PNG, atomically.

    Parameters
    ----------
    path : path-like
        Destination ``.png``.
    rgb : ndarray
        The image, channels in RGB order.
    compression : int
        PNG compression level 0..9.

    Returns
    -------
    Path
        The path written.
    """
    ok, encoded = cv2.imencode(
        ".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_PNG_COMPRESSION, compression]
    )
    if not ok:
        raise VisionError(f"cannot encode {path} as PNG")
    return atomic_write_bytes(path, encoded.tobytes())
