"""The texture-only baseline (thesis §4.5.2): texture regions alone, one MLN layer."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from hmlv.experiments.baseline import detect_texture_baseline, texture_evidence


def _scene() -> np.ndarray:
    """A flat red square (a face-like texture) and a pixel checkerboard (GLCM contrast
    far above any face's) on a grey table."""
    img = np.full((240, 320, 3), 200, np.uint8)
    cv2.rectangle(img, (30, 40), (130, 140), (200, 40, 40), -1)
    board = (np.indices((100, 100)).sum(0) % 2 * 255).astype(np.uint8)
    img[60:160, 180:280] = np.stack([board, board // 2, 255 - board], -1)
    return img


@pytest.mark.parametrize("preset", ["real", "icub"])
def test_baseline_evidence_is_texture_regions_only(preset):
    layer0 = texture_evidence(_scene(), preset)
    assert {g.kind for g in layer0.constants.values()} == {"texture"}
    boxes = sorted(tuple(round(v) for v in g.bbox()) for g in layer0.constants.values())
    assert len(boxes) == 2
    assert abs(boxes[0][0] - 30) <= 2 and abs(boxes[0][2] - 100) <= 3   # the square
    assert abs(boxes[1][0] - 180) <= 2 and abs(boxes[1][2] - 100) <= 3  # the board


@pytest.mark.parametrize("preset", ["real", "icub"])
def test_baseline_takes_the_face_like_region_for_a_cube(preset):
    result = detect_texture_baseline(_scene(), preset)
    assert len(result.passes) == 1 and result.rois == []      # no active vision
    (cube,) = result.detections
    assert cube.label == "cube"
    x, y, w, h = cube.bbox
    assert abs(x - 30) <= 2 and abs(y - 40) <= 2 and abs(w - 100) <= 3 and abs(h - 100) <= 3
    # both rules weigh 0.7 and the body holds: P = e^0.7 / (1 + e^0.7)
    assert cube.probability == pytest.approx(math.exp(0.7) / (1 + math.exp(0.7)), abs=0.01)
