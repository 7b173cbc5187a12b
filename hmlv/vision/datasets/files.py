"""Atomic file output for the dataset generators (temp file in the same folder, then rename)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import cv2
import numpy as np

from hmlv.errors import VisionError

__all__ = ["write_png", "atomic_write_bytes"]


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temp file in the same folder and a rename."""
    path = Path(path)
    handle, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(handle, "wb") as out:
            out.write(data)
        os.chmod(tmp, 0o644)  # mkstemp makes it private; outputs are ordinary files
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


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
