"""The matplotlib generator: all seven classes, truth boxes match the drawn pixels."""

from __future__ import annotations

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.vision.datasets.mpl_drawings import MPL_LABELS, MplSpec, draw_mpl_image


def _changed(image: np.ndarray, paper) -> np.ndarray:
    return np.abs(image.astype(int) - np.asarray(paper)).max(axis=2) > 40


def _ink_box(mask):
    ys, xs = np.nonzero(mask)
    return xs.min(), ys.min(), xs.max() + 1, ys.max() + 1


@pytest.mark.parametrize("options", [
    {},
    {"fill": (200, 150, 90)},
    {"sketch": 1.5, "gaps": True, "overshoot": 5.0},
    {"antialias": False, "line_width": (1.0, 1.5), "half_bases": 1.0},
])
def test_line_drawings_ink_lies_in_the_boxes_and_fills_them(options):
    spec = MplSpec(n_objects=3, **options)
    for seed in range(2):
        labels = ["train", "cone", "cylinder"] if seed == 0 else ["square", "triangle", "cone"]
        image, objects, noise = draw_mpl_image(spec, np.random.default_rng(seed), labels)
        assert noise == "none" and [o.label for o in objects] == labels
        changed = _changed(image, spec.paper)
        covered = np.zeros_like(changed)
        for obj in objects:
            x, y, w, h = (int(v) for v in obj.bbox)
            covered[y:y + h, x:x + w] = True
            x0, y0, x1, y1 = _ink_box(changed[y:y + h, x:x + w])
            assert (x0, y0) == (0, 0) and (x1, y1) == (w, h), (obj.label, options)
        assert not (changed & ~covered).any()


def test_solids_are_drawn_within_their_boxes():
    spec = MplSpec(classes=("cube", "sphere"), n_objects=2)
    image, objects, _ = draw_mpl_image(spec, np.random.default_rng(3), ["cube", "sphere"])
    for obj in objects:
        x, y, w, h = (int(v) for v in obj.bbox)
        patch = image[y:y + h, x:x + w].astype(int)
        outside = image[max(0, y - 3):y, x:x + w].astype(int)        # table just above it
        assert w > 40 and h > 40
        assert np.abs(patch.mean(axis=(0, 1)) - outside.mean(axis=(0, 1))).max() > 5 or \
            patch.std() > 10
    sphere = objects[1]
    x, y, w, h = sphere.bbox
    assert abs(w - h) <= 2                                      # a disc


def test_same_seed_same_image_and_every_class_is_known():
    spec = MplSpec(classes=MPL_LABELS, n_objects=2, sketch=1.0, noise="gauss-5")
    a = draw_mpl_image(spec, np.random.default_rng(9), ["train", "sphere"])
    b = draw_mpl_image(spec, np.random.default_rng(9), ["train", "sphere"])
    c = draw_mpl_image(spec, np.random.default_rng(10), ["train", "sphere"])
    assert np.array_equal(a[0], b[0]) and a[1] == b[1]
    assert not np.array_equal(a[0], c[0])
    with pytest.raises(ConfigError, match="did you mean 'cone'"):
        MplSpec(classes=("cnoe",))
