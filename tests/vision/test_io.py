"""Checked image loading."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from hmlv.errors import ImageReadError
from hmlv.vision.io import load_image


def test_reads_png_as_rgb(tmp_path):
    bgr = np.zeros((10, 20, 3), np.uint8)
    bgr[:, :, 0] = 200  # blue in OpenCV's order
    path = tmp_path / "b.png"
    cv2.imwrite(str(path), bgr)
    rgb = load_image(path)
    assert rgb.shape == (10, 20, 3) and rgb.dtype == np.uint8
    assert (rgb[..., 2] == 200).all() and (rgb[..., 0] == 0).all()
    grey = load_image(str(path), grey=True)
    assert grey.shape == (10, 20) and int(grey[0, 0]) == round(0.114 * 200)


def _write(path, data):
    path.write_bytes(data)
    return path


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: p / "missing.png", "no such file"),
        (lambda p: p, "is a directory"),
        (lambda p: _write(p / "e.png", b""), "the file is empty"),
        (lambda p: _write(p / "c.png", b"\x89PNG garbage"), "corrupt"),
    ],
)
def test_bad_files_raise_one_line_errors(tmp_path, make, message):
    path = make(tmp_path)
    with pytest.raises(ImageReadError, match=message) as info:
        load_image(path)
    assert "\n" not in str(info.value) and info.value.exit_status == 2


def test_arrays_are_checked_and_converted():
    assert load_image(np.zeros((4, 5), np.uint8)).shape == (4, 5, 3)
    f = load_image(np.full((4, 5), 0.5), grey=True)
    assert f.dtype == np.uint8 and int(f[0, 0]) == 127
    assert load_image(np.zeros((4, 5, 4), np.uint8)).shape == (4, 5, 3)
    with pytest.raises(ImageReadError, match="shape"):
        load_image(np.zeros((4, 5, 2), np.uint8))
    with pytest.raises(ImageReadError, match="empty"):
        load_image(np.zeros((0, 5), np.uint8))
