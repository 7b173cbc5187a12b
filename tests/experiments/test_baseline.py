"""The texture-only baseline (thesis §4.5.2): texture regions alone, one MLN layer."""

from __future__ import annotations

import math
import shutil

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


def _row(dataset: str, system: str, precision: float) -> list:
    """A texture-experiment row with only the fields ``_baseline_checks`` reads."""
    return [dataset, system, "m", 3, 3, 0, 0, 0, precision, 1.0, 0.5, 0.5, 0]


def test_baseline_checks_explain_only_the_outcome_they_saw():
    from hmlv.experiments.texture import _baseline_checks

    rows = [_row("icub", "hierarchy, shape only", 1.0),
            _row("icub", "baseline, texture only", 0.16),
            _row("real", "hierarchy, texture + shape", 0.95),
            _row("real", "baseline, texture only", 0.95)]
    lines = _baseline_checks(rows)
    # each verdict is set beside the thesis's own pair (iCub: 1.00 against 0.98, not lower)
    assert lines[0] == ("- icub: baseline precision 0.16 against the hierarchy's 1.00: "
                        "lower (thesis 1.00 against 0.98: not lower).")
    assert "spheres" in lines[1]
    # equal precision is not lower: flagged, and explained from the thesis's description
    assert lines[2] == ("- real: baseline precision 0.95 against the hierarchy's 0.95: "
                        "**not lower** (thesis 0.59 against 0.85: lower).")
    assert "Rubik's cube and nothing else" in lines[3] and "Table A.3" in lines[3]
    assert len(lines) == 4
    rows[3] = _row("real", "baseline, texture only", 0.59)
    lines = _baseline_checks(rows)
    assert lines[-1].endswith(": lower (thesis 0.59 against 0.85: lower).") and len(lines) == 3


@pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed")
def test_kinect_stand_in_gives_texture_alone_one_region_the_cube():
    """The premise of the docs' explanation: a Kinect render holds one closed texture
    region, the cube, so the baseline finds it and nothing else."""
    from hmlv.hierarchy.parts import iou
    from hmlv.vision.datasets.render import make_scene, render_view

    scene = make_scene("kinect", np.random.default_rng(23))
    for view in ("view-00", "view-10"):
        image, truth = render_view(scene, view)
        (cube,) = truth.objects
        regions = list(texture_evidence(image, "real").constants.values())
        assert len(regions) == 1, view
        assert iou(regions[0].bbox(), cube.bbox) >= 0.5, view
        (found,) = detect_texture_baseline(image, "real").detections
        assert found.label == "cube" and iou(found.bbox, cube.bbox) >= 0.5
