"""Checked image loading: an ndarray or an :class:`~hmlv.errors.ImageReadError`, never ``None``.

OpenCV's ``cv2.imread`` returns ``None`` for a missing, empty or corrupt file and
gives images in BGR order; :func:`load_image` turns every failure into one clear
error and always returns RGB (or single-channel grey) ``uint8`` arrays.
"""

from __future__ import annotations

import os
from pathlib import Path

import cv2
import numpy as np

from hmlv.errors import ImageReadError

__all__ = ["load_image", "as_grey", "as_rgb"]


def load_image(source: str | os.PathLike | np.ndarray, *, grey: bool = False) -> np.ndarray:
    """Read an image file (or check an array) and return it as RGB or grey ``uint8``.

    Parameters
    ----------
    source : str, path-like or ndarray
        A file path, or an array of shape ``(h, w)``, ``(h, w, 3)`` (taken as RGB)
        or ``(h, w, 4)`` (RGBA, alpha dropped).
    grey : bool, optional
        Return a ``(h, w)`` grey image instead of ``(h, w, 3)`` RGB.

    Returns
    -------
    ndarray
        ``uint8`` array of shape ``(h, w, 3)`` in RGB order, or ``(h, w)`` when ``grey``.

    Raises
    ------
    ImageReadError
        The file is missing, a directory, empty, unreadable or not an image, or the
        array has an unusable shape.
    """
    if isinstance(source, np.ndarray):
        image = _check_array(source)
    else:
        image = _read_file(Path(source))
    return as_grey(image) if grey else as_rgb(image)


def _read_file(path: Path) -> np.ndarray:
    if not path.exists():
        raise ImageReadError(f"cannot read image '{path}': no such file")
    if path.is_dir():
        raise ImageReadError(f"cannot read image '{path}': it is a directory")
    try:
        data = path.read_bytes()
    except OSError as error:
        raise ImageReadError(f"cannot read image '{path}': {error.strerror or error}") from None
    if not data:
        raise ImageReadError(f"cannot read image '{path}': the file is empty")
    buffer = np.frombuffer(data, dtype=np.uint8)
    bgr = cv2.imdecode(buffer, cv2.IMREAD_COLOR)
    if bgr is None:
        raise ImageReadError(f"cannot read image '{path}': not an image or corrupt")
    return cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB)


def _check_array(array: np.ndarray) -> np.ndarray:
    if array.ndim not in (2, 3) or (array.ndim == 3 and array.shape[2] not in (1, 3, 4)):
        raise ImageReadError(
            f"an image array should have shape (h, w), (h, w, 3) or (h, w, 4); got {array.shape}"
        )
    if array.shape[0] == 0 or array.shape[1] == 0:
        raise ImageReadError(f"an image array should not be empty; got shape {array.shape}")
    if array.dtype != np.uint8:
        if (
            np.issubdtype(array.dtype, np.floating)
            and array.size
            and float(np.nanmax(array)) <= 1.0
        ):
            array = array * 255.0
        array = np.clip(np.nan_to_num(array), 0, 255).astype(np.uint8)
    if array.ndim == 3 and array.shape[2] == 1:
        array = array[:, :, 0]
    if array.ndim == 3 and array.shape[2] == 4:
        array = array[:, :, :3]
    return np.ascontiguousarray(array)


def as_grey(image: np.ndarray) -> np.ndarray:
    """Return a ``(h, w)`` grey copy of an RGB or grey ``uint8`` image."""
    if image.ndim == 2:
        return image
    return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)


def as_rgb(image: np.ndarray) -> np.ndarray:
    """Return a ``(h, w, 3)`` RGB version of an RGB or grey ``uint8`` image."""
    if image.ndim == 3:
        return image
    return cv2.cvtColor(image, cv2.COLOR_GRAY2RGB)
