"""Rendered sets: the camera model, and projected boxes against POV-Ray's pixels."""

from __future__ import annotations

import os
import shutil

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.errors import ConfigError
from hmlv.vision.datasets import read_truth
from hmlv.vision.datasets.camera import PinholeCamera
from hmlv.vision.datasets.render import (
    RenderSpec,
    make_scene,
    project_bbox,
    render_mask,
    render_view,
)
from hmlv.vision.datasets.scene import Sphere

needs_povray = pytest.mark.skipif(
    shutil.which("povray") is None, reason="povray is not installed (apt-get install povray)"
)


def test_projection_by_hand():
    cam = PinholeCamera((0, 0, 0), (0, 0, 1), 90.0, 640, 480)
    # |right| = 4/3, |direction| = 0.5 * (4/3) / tan(45) = 2/3
    pts = cam.project(np.array([[1.0, 0, 2], [0, 0.5, 2], [0, 0, 5], [0, 0, -1]]))
    assert pts[0] == pytest.approx([480.0, 240.0])  # (0.5 * 2/3) / (4/3) + 1/2 = 3/4
    assert pts[1] == pytest.approx([320.0, 160.0])  # 1/2 - 0.25 * 2/3 = 1/3
    assert pts[2] == pytest.approx([320.0, 240.0])
    assert np.isnan(pts[3]).all()  # behind the camera


def test_projection_follows_look_at_in_a_left_handed_frame():
    # looking along +x with sky +y: right = y x x = -z, so -z is on the right of the image
    cam = PinholeCamera((0, 0, 0), (1, 0, 0), 90.0, 640, 480)
    assert cam.project(np.array([[2.0, 0, -1]]))[0] == pytest.approx([480.0, 240.0])
    assert cam.project(np.array([[2.0, 1, 0]]))[0] == pytest.approx([320.0, 80.0])  # v = 1/3
    pov = cam.to_pov()
    assert "right x*1.33333333 up y angle 90.000000 look_at <1.000000" in pov


def test_sphere_box_matches_its_angular_radius():
    cam = PinholeCamera((0, 0, -2), (0, 0, 0), 60.0, 640, 480)
    sphere = Sphere((0.0, 0.0, 0.0), 0.3, (1, 0, 0))
    x, y, w, h = project_bbox(sphere, cam)
    focal = 320 / np.tan(np.deg2rad(30))  # pixels
    expected = 2 * focal * np.tan(np.arcsin(0.3 / 2))
    assert w == pytest.approx(expected, abs=0.15) and h == pytest.approx(expected, abs=0.15)
    assert x + w / 2 == pytest.approx(320, abs=0.1) and y + h / 2 == pytest.approx(240, abs=0.1)


def test_scenes_are_deterministic_and_checked():
    a = make_scene("icub", np.random.default_rng(5))
    b = make_scene("icub", np.random.default_rng(5))
    assert a == b and [v for v, _ in a.views] == ["front", "left", "right"]
    kinect = make_scene("kinect", np.random.default_rng(5))
    assert [v for v, _ in kinect.views] == [f"view-{k:02d}" for k in range(11)]
    azimuths = [np.degrees(np.arctan2(c.location[0], -c.location[2])) for _, c in kinect.views]
    assert np.diff(azimuths) == pytest.approx([5.0] * 10)
    with pytest.raises(ConfigError, match="did you mean 'kinect'"):
        RenderSpec("kinekt")


def _iou(a, b):
    return (a & b).sum() / (a | b).sum()


def _box_mask(box, shape):
    mask = np.zeros(shape, bool)
    x, y, w, h = (int(round(v)) for v in box)
    mask[y : y + h, x : x + w] = True
    return mask


HULL_IOU = {"cube": 0.96, "sphere": 0.93}


def _check_views(scene, views):
    for view in views:
        camera = scene.camera(view)
        for index, obj in enumerate(scene.objects):
            pixels = render_mask(scene, view, index)
            ys, xs = np.nonzero(pixels)
            extent = (xs.min(), ys.min(), xs.max() + 1 - xs.min(), ys.max() + 1 - ys.min())
            box = project_bbox(obj, camera)
            assert _iou(_box_mask(box, pixels.shape), _box_mask(extent, pixels.shape)) >= 0.9
            # the projected silhouette itself (not just its box) covers the rendered pixels
            hull = cv2.convexHull(np.rint(camera.project(obj.points(camera))).astype(np.int32))
            drawn = np.zeros(pixels.shape, np.uint8)
            cv2.fillConvexPoly(drawn, hull, 1)
            # (a cube turned the wrong way scores 0.76-0.94 here; a one-pixel rim costs spheres 5 %)
            assert _iou(drawn > 0, pixels) >= HULL_IOU[obj.label], (view, obj.label)


@needs_povray
def test_icub_boxes_match_the_rendered_pixels():
    scene = make_scene("icub", np.random.default_rng(7))
    assert {o.label for o in scene.objects} <= {"cube", "sphere"}
    _check_views(scene, ["front", "left"])


@needs_povray
def test_kinect_box_matches_the_rendered_pixels():
    scene = make_scene("kinect", np.random.default_rng(2))
    _check_views(scene, ["view-00", "view-10"])


@needs_povray
def test_full_render_shows_the_objects_on_the_table():
    scene = make_scene("icub", np.random.default_rng(3), (320, 240))
    image, truth = render_view(scene, "front")
    assert image.shape == (240, 320, 3) and truth.view == "front"
    assert [o.label for o in truth.objects] == [o.label for o in scene.objects]
    for obj, record in zip(scene.objects, truth.objects, strict=True):
        x, y, w, h = record.bbox
        patch = image[int(y + h * 0.4) : int(y + h * 0.6), int(x + w * 0.4) : int(x + w * 0.6)]
        hue = np.asarray(obj.colour) / max(obj.colour)
        seen = patch.reshape(-1, 3).mean(axis=0)
        assert np.corrcoef(seen, hue)[0, 1] > 0.9  # the object's colour, not the table's


@needs_povray
def test_render_command_writes_views_and_truth(tmp_path):
    out = tmp_path / "icub"
    args = ["render", str(out), "-n", "1", "--seed", "3", "--size", "160x120"]
    result = CliRunner().invoke(main, args)
    assert result.exit_code == 0, result.output
    truth = read_truth(out / "truth.json")
    assert [e.view for e in truth.images] == ["front", "left", "right"]
    for entry in truth.images:
        assert cv2.imread(str(out / entry.image)).shape == (120, 160, 3)
        assert entry.objects and all(o.label in ("cube", "sphere") for o in entry.objects)


def test_render_command_without_povray_fails_cleanly(tmp_path, monkeypatch):
    monkeypatch.setenv("PATH", str(tmp_path / "empty"))
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["render", str(out), "-n", "1"])
    assert result.exit_code == 2
    assert "error: povray is not installed (not on PATH)" in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not out.exists()
    assert os.environ["PATH"] == str(tmp_path / "empty")


def test_kinect_views_get_their_exposure_gain(monkeypatch):
    from hmlv.vision.datasets import render

    scene = make_scene("kinect", np.random.default_rng(4), (64, 48))
    gains = [scene.exposure(view) for view, _ in scene.views]
    assert len(gains) == 11 and max(gains) - min(gains) > 0.1
    assert all(0.74 <= g <= 1.26 for g in gains)
    monkeypatch.setattr(render, "run_povray", lambda *a, **k: np.full((48, 64, 3), 200, np.uint8))
    for view, _ in scene.views[:3]:
        image, _ = render_view(scene, view)
        assert image[0, 0, 0] == min(255, round(200 * scene.exposure(view)))
    assert make_scene("icub", np.random.default_rng(4)).exposure("left") == 1.0
