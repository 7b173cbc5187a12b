"""The synthetic generator: primitives and boxes agree with the drawn pixels."""

from __future__ import annotations

import cv2
import numpy as np
import pytest
from scipy.spatial import cKDTree

from hmlv.errors import ConfigError
from hmlv.vision.datasets import (
    SYNTHETIC_LABELS,
    SyntheticSpec,
    arc_points,
    draw_synthetic,
    generate_synthetic_set,
    read_truth,
    segment_points,
)

ALL = SyntheticSpec(classes=SYNTHETIC_LABELS)


def _samples(obj, step=0.5):
    pts = [segment_points(s, step) for s in obj.segments] + [arc_points(a, step) for a in obj.arcs]
    return np.vstack(pts)


def _dark(image):
    return image.max(axis=2) < 128


def _images(count, spec=ALL, seed=0):
    rng = np.random.default_rng(seed)
    out = []
    for i in range(count):
        labels = [SYNTHETIC_LABELS[(2 * i) % 5], SYNTHETIC_LABELS[(2 * i + 1) % 5]]
        out.append(draw_synthetic(spec, rng, labels=labels))
    return out


def test_every_primitive_is_drawn_dark():
    for drawn in _images(15):
        dark = _dark(drawn.clean)
        for obj in drawn.objects:
            pts = np.rint(_samples(obj, 1.0)).astype(int)
            hits = dark[pts[:, 1], pts[:, 0]]
            assert hits.mean() > 0.99, (obj.label, hits.mean())


def test_every_dark_pixel_belongs_to_a_primitive():
    for drawn in _images(15):
        ys, xs = np.nonzero(_dark(drawn.clean))
        tree = cKDTree(np.vstack([_samples(o) for o in drawn.objects]))
        dist, _ = tree.query(np.column_stack([xs, ys]))
        thickest = max(o.thickness for o in drawn.objects)
        assert dist.max() <= thickest / 2 + 1.5  # half a stroke plus pixel rounding


def test_boxes_contain_their_pixels_and_are_tight():
    for drawn in _images(15):
        ys, xs = np.nonzero(_dark(drawn.clean))
        pixels = np.column_stack([xs, ys])
        trees = [cKDTree(_samples(o)) for o in drawn.objects]
        owner = np.argmin(np.column_stack([t.query(pixels)[0] for t in trees]), axis=1)
        for k, obj in enumerate(drawn.objects):
            x, y, w, h = obj.bbox
            mine = pixels[owner == k]
            assert mine[:, 0].min() >= x and mine[:, 0].max() <= x + w - 1
            assert mine[:, 1].min() >= y and mine[:, 1].max() <= y + h - 1
            pts = _samples(obj)
            assert abs(pts[:, 0].min() - x) <= 3 and abs(pts[:, 1].min() - y) <= 3
            assert abs(pts[:, 0].max() - (x + w - 1)) <= 3
            assert abs(pts[:, 1].max() - (y + h - 1)) <= 3


def test_objects_do_not_overlap_and_stay_inside():
    for drawn in _images(20, seed=3):
        (x1, y1, w1, h1), (x2, y2, w2, h2) = (o.bbox for o in drawn.objects)
        assert x1 + w1 <= x2 or x2 + w2 <= x1 or y1 + h1 <= y2 or y2 + h2 <= y1
        for x, y, w, h in (o.bbox for o in drawn.objects):
            assert x >= 0 and y >= 0 and x + w <= 640 and y + h <= 480


def test_rotation_turns_edges_and_ellipses():
    spec = SyntheticSpec(n_objects=1, classes=("cylinder",))
    drawn = draw_synthetic(spec, np.random.default_rng(5), labels=["cylinder"], rotations=[30])
    (obj,) = drawn.objects
    for seg in obj.segments:  # the sides were vertical; 30 deg CCW on screen (y down)
        dx, dy = np.subtract(seg.p2, seg.p1)
        angle = np.degrees(np.arctan2(-dy, dx)) % 180
        assert angle == pytest.approx(120.0, abs=1e-6)
    assert [a.angle for a in obj.arcs] == [pytest.approx(330.0), pytest.approx(330.0)]
    assert [(a.start, a.end) for a in obj.arcs] == [(0.0, 360.0), (0.0, 180.0)]
    top, bottom = obj.arcs  # the bottom (half) ellipse is below-left after the turn
    assert bottom.center[1] > top.center[1] and bottom.center[0] > top.center[0]


def test_train_layout_matches_the_docstring():
    spec = SyntheticSpec(n_objects=1, classes=("train",))
    drawn = draw_synthetic(spec, np.random.default_rng(2), labels=["train"], rotations=[0])
    (obj,) = drawn.objects
    assert len(obj.segments) == 12 and len(obj.arcs) == 2
    body, front, cab = (np.array(obj.segments[i : i + 4]).reshape(-1, 2) for i in (0, 4, 8))
    bx0, by0 = body.min(axis=0)
    bx1, by1 = body.max(axis=0)
    s = bx1 - bx0
    assert by1 - by0 == pytest.approx(s)
    for wheel in obj.arcs:  # tangent to the body's lower edge from below
        assert wheel.axes == (pytest.approx(0.2 * s), pytest.approx(0.2 * s))
        assert wheel.center[1] - wheel.axes[1] == pytest.approx(by1)
        assert bx0 < wheel.center[0] < bx1
    assert front[:, 0].min() == pytest.approx(bx1)  # front abuts the body's right side
    assert front[:, 1].max() == pytest.approx(by1)
    assert cab[:, 1].max() == pytest.approx(front[:, 1].min())  # cab sits on the front
    assert front[:, 0].min() < cab[:, 0].min() < cab[:, 0].max() < front[:, 0].max()
    # no accidental collinear edges: the cab clears the body's top and right side by 0.1 s
    assert by0 - cab[:, 1].min() == pytest.approx(0.1 * s)
    assert cab[:, 0].min() - bx1 == pytest.approx(0.1 * s)


def test_every_edge_is_long_enough_for_the_hough_minimum():
    rng = np.random.default_rng(9)
    for i in range(40):
        labels = [SYNTHETIC_LABELS[i % 5], SYNTHETIC_LABELS[(i + 2) % 5]]
        drawn = draw_synthetic(ALL, rng, labels=labels)
        lengths = [np.hypot(*np.subtract(seg.p2, seg.p1)) for seg in drawn.segments]
        assert min(lengths) >= 50.0


def test_same_seed_same_image_other_seed_other_image():
    spec = SyntheticSpec(classes=SYNTHETIC_LABELS, noise="sp-0.01", wobble=1.5, gap_rate=0.5)
    a = draw_synthetic(spec, np.random.default_rng(11))
    b = draw_synthetic(spec, np.random.default_rng(11))
    c = draw_synthetic(spec, np.random.default_rng(12))
    assert np.array_equal(a.image, b.image) and a.objects == b.objects
    assert not np.array_equal(a.image, c.image)


@pytest.mark.parametrize("fraction", [0.0, 0.01, 0.03, 0.07])
def test_salt_and_pepper_changes_the_stated_fraction(fraction):
    spec = SyntheticSpec(noise=f"sp-{fraction}")
    drawn = draw_synthetic(spec, np.random.default_rng(4))
    changed = np.any(drawn.image != drawn.clean, axis=2)
    assert changed.sum() == round(fraction * 640 * 480)
    values = drawn.image[changed]
    assert np.all((values == 0) | (values == 255))
    if fraction:
        assert 0.45 < (values[:, 0] == 0).mean() < 0.55


def test_rgb_noise_changes_the_stated_fraction():
    drawn = draw_synthetic(SyntheticSpec(noise="rgb-0.008"), np.random.default_rng(4))
    changed = np.any(drawn.image != drawn.clean, axis=2)
    assert abs(changed.sum() - round(0.008 * 640 * 480)) <= 2
    colours = drawn.image[changed].astype(int)
    assert np.mean(np.ptp(colours, axis=1) > 10) > 0.8  # coloured, not grey


def test_gaussian_noise_has_the_stated_deviation():
    drawn = draw_synthetic(SyntheticSpec(noise="gauss-6"), np.random.default_rng(4))
    diff = drawn.image.astype(float) - drawn.clean.astype(float)
    background = np.all(drawn.clean == 245, axis=2)
    # on the 245 background, clipping at 255 cuts only the top 5 % (1.7 sigma) of the noise
    below = diff[background][diff[background] < 0]
    assert np.sqrt(np.mean(below**2)) == pytest.approx(6.0, rel=0.05)
    ink = np.all(drawn.clean == 20, axis=2)
    assert diff[ink].std() == pytest.approx(6.0, rel=0.1)


def test_hand_drawn_wobbles_and_breaks_but_boxes_stay_tight():
    spec = SyntheticSpec(classes=SYNTHETIC_LABELS, wobble=1.5, gap_rate=1.0)
    broken_fractions = []
    for drawn in _images(8, spec=spec, seed=7):
        dark = _dark(drawn.clean)
        ys, xs = np.nonzero(dark)
        tree = cKDTree(np.vstack([_samples(o) for o in drawn.objects]))
        assert tree.query(np.column_stack([xs, ys]))[0].max() <= 1.5 + 1.5 + 1.0
        for obj in drawn.objects:
            pts = np.rint(_samples(obj, 1.0)).astype(int)
            near = cv2.dilate(dark.astype(np.uint8), np.ones((5, 5), np.uint8)) > 0
            broken_fractions.append(1 - near[pts[:, 1], pts[:, 0]].mean())
            x, y, w, h = obj.bbox
            ideal = _samples(obj)
            slack = 3 + spec.wobble  # the box follows the wobbled strokes
            assert abs(ideal[:, 0].min() - x) <= slack and abs(ideal[:, 1].min() - y) <= slack
            assert abs(ideal[:, 0].max() - (x + w - 1)) <= slack
    # ~1 gap of 6-14 px per 100 px of edge -> a few per cent of the outline missing
    assert 0.01 < np.mean(broken_fractions) < 0.12


def test_generate_set_balances_classes_and_rotations(tmp_path):
    spec = SyntheticSpec(classes=SYNTHETIC_LABELS)
    truth = generate_synthetic_set(tmp_path, 10, np.random.default_rng(1), spec)
    labels = [o.label for e in truth.images for o in e.objects]
    assert sorted(labels) == sorted(list(SYNTHETIC_LABELS) * 4)
    assert read_truth(tmp_path / "truth.json") == truth
    first = cv2.imread(str(tmp_path / truth.images[0].image))
    assert first.shape == (480, 640, 3)
    more = generate_synthetic_set(
        tmp_path, 2, np.random.default_rng(2), SyntheticSpec(noise="sp-0.02"), append=True
    )
    assert len(more.images) == 12 and more.images[:10] == truth.images
    assert more.images[-1].image == "synth_0011.png" and more.images[-1].noise == "sp-0.02"
    assert sorted(p.name for p in tmp_path.glob("*.png"))[-1] == "synth_0011.png"


def test_bad_options_are_config_errors():
    with pytest.raises(ConfigError, match="did you mean 'square'"):
        SyntheticSpec(classes=("squares",))
    with pytest.raises(ConfigError, match="unknown noise kind 'salt'"):
        SyntheticSpec(noise="salt-0.1")
    with pytest.raises(ConfigError, match="cannot place"):
        draw_synthetic(SyntheticSpec(n_objects=40), np.random.default_rng(0))


def test_a_layout_that_runs_out_of_room_is_laid_out_again(monkeypatch):
    """An early placement that leaves no room for a later object restarts the whole image."""
    import hmlv.vision.datasets.synth as synth

    real_place = synth._place
    calls = {"n": 0}

    def place_failing_once(label, theta, thickness, spec, placed, rng):
        calls["n"] += 1
        if calls["n"] == 2:  # the second object of the first layout finds no room
            raise synth._NoRoom(len(placed) + 1)
        return real_place(label, theta, thickness, spec, placed, rng)

    monkeypatch.setattr(synth, "_place", place_failing_once)
    image = draw_synthetic(ALL, np.random.default_rng(3), labels=["train", "square"])
    assert [o.label for o in image.objects] == ["train", "square"]
    assert calls["n"] == 4  # two objects in the failed layout, two in the new one
    # the failed layout left nothing behind: every dark pixel lies in one of the two boxes
    ys, xs = np.nonzero(_dark(image.clean))
    inside = np.zeros(len(xs), dtype=bool)
    for obj in image.objects:
        x, y, w, h = obj.bbox
        inside |= (xs >= x) & (xs < x + w) & (ys >= y) & (ys < y + h)
    assert len(xs) > 0 and inside.all()

def test_a_crowded_seed_generates_a_whole_set(tmp_path):
    """Seed 8821 (100 images) once stopped at image 45 ("cannot place 2 objects")."""
    rng = np.random.default_rng(8821)
    classes = ("square", "triangle", "cone", "cylinder", "train")
    generate_synthetic_set(tmp_path, 100, rng, SyntheticSpec(classes=classes, noise="sp-0.01"))
    assert len(list(tmp_path.glob("*.png"))) == 100
