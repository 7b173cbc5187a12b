"""Render style families: scene text holds the textures and lights, cameras and truth fit."""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.vision.datasets.render import project_bbox, render_mask, scene_to_pov
from hmlv.vision.datasets.render_styles import PALETTES, RenderStyle, make_styled_scene
from hmlv.vision.datasets.styles import family


def _scene(name: str, seed: int, size=(640, 480)):
    return make_styled_scene(family(name).spec, np.random.default_rng(seed), size)


def test_tables_and_lights_are_in_the_scene_text():
    for seed in range(3):
        wood = scene_to_pov(_scene("wood", seed), "front")
        assert "pigment { wood" in wood and "granite" not in wood
        granite = scene_to_pov(_scene("granite", seed), "front")
        assert "granite" in granite and "area_light" not in granite
        plain = scene_to_pov(_scene("plain", seed), "left")
        assert "granite" not in plain and "wood" not in plain
        soft = scene_to_pov(_scene("soft-shadow", seed), "right")
        assert soft.count("area_light") == 1


def test_cameras_are_0_8_to_1_1_m_away_and_25_to_45_degrees_up():
    for seed in range(8):
        camera = _scene("all-colours", seed).camera("front")
        offset = np.subtract(camera.location, camera.look_at)
        distance = float(np.linalg.norm(offset))
        elevation = np.degrees(np.arcsin(offset[1] / distance))
        assert 0.8 <= distance <= 1.1 and 25 <= elevation <= 45


def test_every_colour_appears_including_white_and_yellow():
    seen = set()
    for seed in range(40):
        seen |= {obj.colour for obj in _scene("all-colours", seed).objects}
    assert (0.92, 0.92, 0.9) in seen and (0.95, 0.9, 0.2) in seen
    assert len(seen) >= len(PALETTES["all"]) - 2
    single = [len(_scene("single-large", seed).objects) for seed in range(5)]
    assert single == [1] * 5


def test_truth_boxes_are_inside_the_image_for_every_view():
    for seed in range(5):
        scene = _scene("wood", seed)
        for _view, camera in scene.views:
            for obj in scene.objects:
                box = project_bbox(obj, camera)
                assert box is not None and box[0] >= 0 and box[0] + box[2] <= 640


@pytest.mark.skipif(shutil.which("povray") is None, reason="povray is not installed")
def test_rendered_masks_match_the_truth_boxes():
    scene = _scene("soft-shadow", 4, size=(160, 120))
    camera = scene.camera("front")
    for index, obj in enumerate(scene.objects):
        mask = render_mask(scene, "front", index)
        ys, xs = np.nonzero(mask)
        x, y, w, h = project_bbox(obj, camera)
        ink = (xs.min(), ys.min(), xs.max() + 1 - xs.min(), ys.max() + 1 - ys.min())
        assert abs(ink[0] - x) <= 1.5 and abs(ink[1] - y) <= 1.5
        assert abs(ink[2] - w) <= 2 and abs(ink[3] - h) <= 2


def test_render_style_command_rejects_drawing_styles_and_set(tmp_path):
    bad = CliRunner().invoke(main, ["render", str(tmp_path / "o"), "--style", "thick"])
    assert bad.exit_code == 2 and "is a drawing family" in bad.output
    bad = CliRunner().invoke(main, ["render", str(tmp_path / "o"), "--style", "wood",
                                    "--set", "kinect"])
    assert bad.exit_code == 2 and "does not combine with --set" in bad.output
    assert not (tmp_path / "o" / "truth.json").exists()


def test_style_families_are_frozen_options():
    with pytest.raises(Exception, match="unknown table"):
        RenderStyle(table="marble")
