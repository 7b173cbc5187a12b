"""``hmlv detect --model icub`` on rendered iCub scenes (thesis Table A.2, §4.4).

The bundled ``examples/icub`` views (truth from the camera model) and a fresh POV-Ray
render (skipped without povray): labels and IoU >= 0.5 boxes.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.hierarchy.api import detect
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.parts import iou

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples" / "icub"


def _matches(detection, objects) -> bool:
    return any(detection.label == o["label"] and iou(detection.bbox, o["bbox"]) >= 0.5
               for o in objects)


def _found(obj, detections) -> bool:
    return any(d.label == obj["label"] and iou(d.bbox, obj["bbox"]) >= 0.5 for d in detections)


def _run(folder: Path):
    path = folder / "truth.json"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    model = load_model(REPO / "mln_files" / "icub")
    entries = json.loads(path.read_text())["images"]
    return [(e, detect(str(folder / e["image"]), model)) for e in entries]


@pytest.fixture(scope="module")
def bundled():
    return _run(EXAMPLES)


@pytest.fixture(scope="module")
def fresh(tmp_path_factory):
    if shutil.which("povray") is None:
        pytest.skip("povray is not installed: no fresh renders")
    out = tmp_path_factory.mktemp("icub") / "r"
    result = CliRunner().invoke(main, ["render", str(out), "--set", "icub", "-n", "3",
                                       "--seed", "4242"])
    assert result.exit_code == 0, result.output
    return _run(out)


def test_bundled_views_find_every_cube_and_sphere(bundled):
    for entry, result in bundled:
        for obj in entry["objects"]:
            assert _found(obj, result.detections), (entry["image"], obj)


def test_bundled_views_invent_nothing(bundled):
    for entry, result in bundled:
        for d in result.detections:
            assert _matches(d, entry["objects"]), (entry["image"], d.label, d.bbox)


def test_bundled_cube_is_whole_not_one_face(bundled):
    """The cube's box spans the square face and the translated L (7 of its corners):
    taller than a single face, so at least 0.7 of the true box's height and width."""
    for entry, result in bundled:
        truth = next(o["bbox"] for o in entry["objects"] if o["label"] == "cube")
        cube = next(d for d in result.detections if d.label == "cube")
        assert cube.bbox[2] >= 0.7 * truth[2] and cube.bbox[3] >= 0.7 * truth[3]
        assert cube.parts[0].startswith("SC") and cube.parts[1].startswith("LS")


def test_fresh_render_spheres_found_in_every_view_and_never_on_cubes(fresh):
    for entry, result in fresh:
        for obj in entry["objects"]:
            if obj["label"] == "sphere":
                assert _found(obj, result.detections), (entry["image"], obj)
        for d in result.detections:
            if d.label == "sphere":
                assert _matches(d, entry["objects"]), (entry["image"], d.bbox)


@pytest.mark.xfail(reason="issue 6: cube recall on fresh renders is 0.73-0.95 per view: "
                          "a cube whose face edges are not found as segments (low-contrast "
                          "faces) grades below the decision's min_quality, and a large cube's "
                          "oblique faces can miss the perpendicular tolerance", strict=False)
def test_fresh_render_every_cube_found_in_each_view(fresh):
    """Thesis Table 4.5's goal: every cube of every view (3 scenes x 3 views)."""
    missed = [(e["image"], o["bbox"]) for e, r in fresh for o in e["objects"]
              if o["label"] == "cube" and not _found(o, r.detections)]
    assert any(o["label"] == "cube" for e, _ in fresh for o in e["objects"])
    assert not missed


@pytest.mark.xfail(reason="issue 6: per-object cube accuracy is about 1.0 on fresh seeds "
                          "since parts are graded, but a cube missed in all three views "
                          "remains possible", strict=False)
def test_fresh_render_every_object_found_in_some_view(fresh):
    """Thesis Table 4.6: an object counts when any of the three views detects it."""
    n = len(fresh[0][0]["objects"])
    for k in range(n):
        assert any(_found(e["objects"][k], r.detections) for e, r in fresh), \
            fresh[0][0]["objects"][k]


def test_vectorised_cube_routines_agree_with_the_scalar_ones(bundled):
    """cpairLintersects and isTranslated on all pairs of one view's real parts."""
    import numpy as np

    from hmlv.vision import routines as vr
    from hmlv.vision.presets import load_preset
    from hmlv.vision.routines import composites as c

    tol = load_preset("icub").tolerances
    parts = bundled[0][1].passes[-1].parts
    cpl = [p.geometry for p in parts if p.kind == "cpairlstructure"][:60]
    ls = [p.geometry for p in parts if p.kind == "lstruct"]
    sq = [p.geometry for p in parts if p.kind == "squarecorners"][:60]
    assert cpl and ls and sq
    fast = vr.evaluate_pairs("cpairLintersects", cpl, cpl, tol)
    slow = np.array([[c.cpair_l_intersects(a, b, tol) for b in cpl] for a in cpl])
    assert fast.any() and (fast == slow).all()
    fast = vr.evaluate_pairs("isTranslated", sq, ls, tol)
    slow = np.array([[c.is_translated(a, b, tol) for b in ls] for a in sq])
    assert fast.any() and (fast == slow).all()


def test_cli_detect_on_a_bundled_view_writes_cube_and_spheres(tmp_path):
    path = EXAMPLES / "icub_0000_front.png"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    out = tmp_path / "det.json"
    result = CliRunner().invoke(main, ["detect", "--model", "icub", str(path), "--json", str(out),
                                       "--quiet"])
    assert result.exit_code == 0, result.output
    (image,) = json.loads(out.read_text())["images"]
    truth = next(e for e in json.loads((EXAMPLES / "truth.json").read_text())["images"]
                 if e["image"] == path.name)
    labels = sorted(d["label"] for d in image["detections"])
    assert labels == sorted(o["label"] for o in truth["objects"])
    for d in image["detections"]:
        assert any(o["label"] == d["label"] and iou(d["bbox"], o["bbox"]) >= 0.5
                   for o in truth["objects"])
