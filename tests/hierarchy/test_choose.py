"""``--model auto``: the picture style from the pixels (hmlv.vision.style) picks the bundled model;
model names, and the bundled examples found with no options at all."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.hierarchy.parts import iou
from hmlv.vision.io import load_image
from hmlv.vision.style import estimate_style

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"


def _styles(folder: Path) -> list[str]:
    return [estimate_style(load_image(str(p))).style for p in sorted(folder.glob("*.png"))]


@pytest.mark.parametrize("options", [
    [],
    ["--noise", "sp-0.05"],
    ["--noise", "gauss-20"],
    ["--noise", "rgb-0.05+sp-0.02"],
    ["--hand-drawn"],
    ["--classes", "train,cone", "--rotations", "0,45", "--size", "800x600"],
])
def test_generated_line_drawings_are_drawings(tmp_path, options):
    result = CliRunner().invoke(main, ["synth", str(tmp_path / "s"), "-n", "4", "--seed", "3",
                                       *options])
    assert result.exit_code == 0, result.output
    assert _styles(tmp_path / "s") == ["drawing"] * 4


def _matplotlib_drawing(filled: bool) -> np.ndarray:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(6.4, 4.8), dpi=100)
    ax = fig.add_axes([0, 0, 1, 1])
    ax.set_xlim(0, 640)
    ax.set_ylim(480, 0)
    ax.axis("off")
    ax.add_patch(plt.Rectangle((100, 100), 150, 150, fill=filled, fc="tab:orange", lw=2,
                               ec="tab:blue"))
    ax.add_patch(plt.Polygon([(350, 300), (500, 300), (425, 170)], fill=filled, fc="tab:green",
                             lw=3, ec="k"))
    ax.add_patch(plt.Circle((530, 120), 50, fill=False, lw=1.5, ec="purple"))
    fig.canvas.draw()
    rgb = np.asarray(fig.canvas.buffer_rgba())[..., :3].copy()
    plt.close(fig)
    return rgb


def _cv2_drawing() -> np.ndarray:
    img = np.full((600, 900, 3), (235, 240, 250), np.uint8)          # a tinted sheet
    cv2.rectangle(img, (80, 90), (260, 270), (30, 30, 160), 3, cv2.LINE_AA)
    cv2.ellipse(img, (520, 380), (90, 35), 0, 0, 360, (20, 90, 20), 2)
    cv2.line(img, (430, 380), (520, 150), (20, 90, 20), 2)
    cv2.line(img, (610, 380), (520, 150), (20, 90, 20), 2)
    return img


def _cv2_scene() -> np.ndarray:
    """A photo-like scene: a shaded floor with texture, a lit ball and its soft shadow."""
    rng = np.random.default_rng(5)
    h, w = 480, 640
    y, x = np.mgrid[0:h, 0:w].astype(np.float64)
    floor = 90 + 90 * y / h + rng.normal(0, 6, (h, w))
    img = np.stack([floor * 0.9, floor * 0.8, floor * 0.6], axis=2)
    shade = np.exp(-((x - 330) ** 2 + (y - 330) ** 2) / (2 * 45.0 ** 2))
    img *= (1 - 0.5 * shade)[..., None]
    d = np.hypot(x - 320, y - 250)
    ball = d < 60
    light = np.clip(1.2 - np.hypot(x - 300, y - 230) / 70, 0.2, 1)
    img[ball] = np.stack([40 * light, 90 * light, 220 * light], axis=2)[ball]
    return np.clip(img, 0, 255).astype(np.uint8)


def _cv2_patchwork() -> np.ndarray:
    """A plain scene with one object made of a 3x3 grid of stickers of several hues."""
    img = _cv2_scene()
    colours = [(200, 30, 30), (30, 160, 40), (30, 60, 200), (230, 200, 20), (240, 120, 20)]
    for r in range(3):
        for c in range(3):
            x0, y0 = 420 + 26 * c, 300 + 26 * r
            img[y0:y0 + 22, x0:x0 + 22] = colours[(r * 3 + c) % len(colours)]
    return img


def test_drawings_made_by_other_libraries_are_drawings():
    for pixels in (_matplotlib_drawing(False), _matplotlib_drawing(True), _cv2_drawing(),
                   cv2.cvtColor(_cv2_drawing(), cv2.COLOR_RGB2GRAY)):
        assert estimate_style(pixels).style == "drawing"


def test_a_shaded_scene_is_a_render_and_a_sticker_grid_is_textured():
    scene = estimate_style(_cv2_scene())
    assert scene.style == "render" and scene.off_palette > 0.05
    patchwork = estimate_style(_cv2_patchwork())
    assert patchwork.style == "textured" and patchwork.patches >= 6


@pytest.mark.parametrize("dataset,style", [("icub", "render"), ("kinect", "textured")])
def test_fresh_renders_of_both_sets(tmp_path, dataset, style):
    if shutil.which("povray") is None:
        pytest.skip("povray is not installed: no fresh renders")
    views = {"icub": "front,left", "kinect": "view-00,view-07"}[dataset]
    result = CliRunner().invoke(main, ["render", str(tmp_path / "r"), "--set", dataset, "-n", "1",
                                       "--seed", "8", "--views", views])
    assert result.exit_code == 0, result.output
    assert _styles(tmp_path / "r") == [style] * 2


def test_bundled_example_folders_get_their_models():
    if not (EXAMPLES / "kinect").is_dir():
        pytest.skip("the bundled examples are absent")
    assert set(_styles(EXAMPLES / "synthetic")) == {"drawing"}
    assert set(_styles(EXAMPLES / "icub")) == {"render"}
    assert set(_styles(EXAMPLES / "kinect")) == {"textured"}


def test_an_unknown_model_name_lists_the_bundled_models():
    result = CliRunner().invoke(main, ["detect", "x.png", "--model", "kinect"])
    assert result.exit_code == 2
    assert "unknown model 'kinect'" in result.output
    for name in ("icub", "real", "synthetic"):
        assert name in result.output


def test_a_local_folder_with_a_bundled_name_is_a_warning(tmp_path, monkeypatch):
    image = EXAMPLES / "icub" / "icub_0000_front.png"
    if not image.is_file():
        pytest.skip("the bundled examples are absent")
    (tmp_path / "icub").mkdir()                      # not a model: using it would fail
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(main, ["detect", str(image), "--model", "icub", "--quiet",
                                       "-j", "1"])
    assert result.exit_code == 0, result.output
    assert "warning: the folder 'icub'" in result.output
    result = CliRunner().invoke(main, ["detect", str(image), "--model", "./icub", "-j", "1"])
    assert result.exit_code == 2 and "has no manifest.json" in result.output


def _examples_run(out: Path):
    folders = [EXAMPLES / n for n in ("synthetic", "icub", "kinect")]
    if not all((f / "truth.json").is_file() for f in folders):
        pytest.skip("the bundled examples are absent")
    result = CliRunner().invoke(main, ["detect", *map(str, folders), "--json", str(out)])
    assert result.exit_code == 0, result.output
    found = {Path(e["image"]).name: e for e in json.loads(out.read_text())["images"]}
    truth = {e["image"]: (f.name, e["objects"]) for f in folders
             for e in json.loads((f / "truth.json").read_text())["images"]}
    return found, truth


@pytest.fixture(scope="module")
def examples_run(tmp_path_factory):
    return _examples_run(tmp_path_factory.mktemp("examples") / "detections.json")


def _cases():
    cases = []
    for folder in ("synthetic", "icub", "kinect"):
        path = EXAMPLES / folder / "truth.json"
        if not path.is_file():
            continue
        for entry in json.loads(path.read_text())["images"]:
            cases.append(pytest.param(entry["image"], id=entry["image"]))
    return cases


@pytest.mark.parametrize("image", _cases())
def test_no_options_find_every_bundled_object_and_nothing_else(examples_run, image):
    found, truth = examples_run
    folder, objects = truth[image]
    entry = found[image]
    assert entry["model"] == {"synthetic": "synthetic", "icub": "icub", "kinect": "real"}[folder]
    detections = entry["detections"]
    for obj in objects:
        assert any(d["label"] == obj["label"] and iou(d["bbox"], obj["bbox"]) >= 0.5
                   for d in detections), (obj, detections)
    for d in detections:
        assert any(d["label"] == o["label"] and iou(d["bbox"], o["bbox"]) >= 0.5
                   for o in objects), (d, objects)
    assert len(detections) == len(objects)
