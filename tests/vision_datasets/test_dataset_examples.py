"""The committed samples under examples/ match what their documented commands generate."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from hmlv.vision.datasets import SYNTHETIC_LABELS, SyntheticSpec, generate_synthetic_set, read_truth
from hmlv.vision.datasets.render import make_scene, project_bbox

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def _truth(name):
    path = EXAMPLES / name / "truth.json"
    if not path.exists():
        pytest.skip(f"{path} is absent")
    return read_truth(path)


def test_synthetic_examples_regenerate_exactly(tmp_path):
    committed = _truth("synthetic")
    spec = SyntheticSpec(classes=SYNTHETIC_LABELS)
    generate_synthetic_set(tmp_path, 6, np.random.default_rng(1), spec)
    noisy = SyntheticSpec(classes=SYNTHETIC_LABELS, noise="sp-0.03")
    generate_synthetic_set(tmp_path, 1, np.random.default_rng(2), noisy, append=True)
    hand = SyntheticSpec(classes=SYNTHETIC_LABELS, noise="rgb-0.008", wobble=1.5, gap_rate=0.5)
    fresh = generate_synthetic_set(tmp_path, 1, np.random.default_rng(3), hand, append=True)
    assert fresh == committed
    for entry in committed.images:
        old = cv2.imread(str(EXAMPLES / "synthetic" / entry.image))
        new = cv2.imread(str(tmp_path / entry.image))
        assert np.array_equal(old, new), entry.image
    labels = {o.label for e in committed.images if e.noise == "none" for o in e.objects}
    assert labels == set(SYNTHETIC_LABELS)


@pytest.mark.parametrize(("name", "seed"), [("icub", 5), ("kinect", 1)])
def test_rendered_examples_match_their_scenes(name, seed):
    committed = _truth(name)
    scene = make_scene(name, np.random.default_rng(seed))
    for entry in committed.images:
        image = cv2.imread(str(EXAMPLES / name / entry.image))
        assert image.shape == (480, 640, 3)
        boxes = [project_bbox(obj, scene.camera(entry.view)) for obj in scene.objects]
        assert [o.bbox for o in entry.objects] == [pytest.approx(b, abs=0.051) for b in boxes]
