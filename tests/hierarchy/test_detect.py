"""``hmlv detect`` end to end on the bundled examples: labels, boxes, JSON, pictures, layers."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.hierarchy.api import detect
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.parts import iou
from hmlv.infer.api import infer

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"

def _truth(folder: str):
    path = EXAMPLES / folder / "truth.json"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    return json.loads(path.read_text())["images"]


def _synthetic_cases():
    path = EXAMPLES / "synthetic" / "truth.json"
    if not path.is_file():
        return []
    cases = []
    for entry in json.loads(path.read_text())["images"]:
        if entry.get("noise", "none") != "none":
            continue
        for k, obj in enumerate(entry["objects"]):
            cases.append(pytest.param(entry["image"], k, id=f"{entry['image']}-{obj['label']}"))
    return cases


@pytest.fixture(scope="module")
def synthetic_results():
    model = load_model("synthetic")
    cache = {}

    def get(image):
        if image not in cache:
            cache[image] = detect(str(EXAMPLES / "synthetic" / image), model)
        return cache[image]
    return get


@pytest.mark.parametrize("image,index", _synthetic_cases())
def test_noise_free_synthetic_object_is_found(image, index, synthetic_results):
    truth = next(e for e in _truth("synthetic") if e["image"] == image)["objects"][index]
    result = synthetic_results(image)
    matches = [d for d in result.detections
               if d.label == truth["label"] and iou(d.bbox, truth["bbox"]) >= 0.5]
    assert matches, (truth, [(d.label, d.bbox) for d in result.detections])


def test_noise_free_objects_are_not_invented(synthetic_results):
    for entry in _truth("synthetic"):
        if entry.get("noise", "none") != "none":
            continue
        for d in synthetic_results(entry["image"]).detections:
            assert any(d.label == o["label"] and iou(d.bbox, o["bbox"]) >= 0.5
                       for o in entry["objects"]), (entry["image"], d)


def test_cli_json_schema_annotation_and_failed_image(tmp_path):
    entries = [e for e in _truth("synthetic") if e.get("noise", "none") == "none"][:2]
    images = [str(EXAMPLES / "synthetic" / e["image"]) for e in entries]
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"not a png")
    out = tmp_path / "out.json"
    result = CliRunner().invoke(main, ["detect", images[0], str(broken), images[1],
                                       "--json", str(out), "--annotate", str(tmp_path / "ann"),
                                       "--quiet"])
    assert result.exit_code == 2   # the unreadable image is bad input; the batch went on
    assert "broken.png" in result.output
    data = json.loads(out.read_text())
    assert [e["image"] for e in data["images"]] == images
    # the failed image is listed with its error, not silently left out
    assert [f["image"] for f in data["failed"]] == [str(broken)]
    assert "broken.png" in data["failed"][0]["error"]
    manifest = load_model("synthetic").manifest
    floor = {}  # the interface floor of the layer that outputs each object (README: trains 0.4)
    for layer in manifest.layers:
        rule = layer.interface or manifest.interface
        for out in layer.outputs:
            obj = manifest.object_of(out.predicate)
            if obj is not None:
                floor[obj.label] = rule.min_probability
    for entry in data["images"]:
        # no --model: the model is chosen per image, and the JSON says which
        assert set(entry) == {"image", "model", "detections"}
        assert entry["model"] == "synthetic"
        for d in entry["detections"]:
            assert set(d) == {"label", "bbox", "probability", "parts"}
            assert len(d["bbox"]) == 4 and all(isinstance(v, int) for v in d["bbox"])
            assert floor[d["label"]] <= d["probability"] <= 1.0 and d["parts"]
    assert any(entry["detections"] for entry in data["images"])
    for path, entry in zip(images, data["images"], strict=True):
        picture = cv2.imread(str(tmp_path / "ann" / Path(path).name))
        original = cv2.imread(path)
        assert picture.shape == original.shape
        # boxes and parts are drawn exactly when something was detected
        assert np.any(picture != original) == bool(entry["detections"])
        for d in entry["detections"]:
            x, y, w, h = d["bbox"]
            assert np.any(picture[y, x:x + w] != original[y, x:x + w])   # the box's top edge


def test_kept_layers_rerun_by_hmlv_infer_give_the_runner_marginals(tmp_path):
    entry = next((e for e in _truth("synthetic")
                  if {o["label"] for o in e["objects"]} == {"square"}), None)
    if entry is None:
        pytest.skip("no two-square sample")
    keep = tmp_path / "layers"
    result = detect(str(EXAMPLES / "synthetic" / entry["image"]), "synthetic",
                    keep_layers=keep)
    assert result.detections
    runs = sorted(keep.glob("*.runner.result"))
    assert any("layer2" in p.name for p in runs)
    compared = 0
    for expected in runs:
        stem = expected.name[: -len(".runner.result")]
        wanted = dict(line.rsplit(" ", 1) for line in expected.read_text().splitlines())
        if not wanted:
            continue
        queries = ",".join(sorted({a.split("(")[0] for a in wanted}))
        got = infer(str(keep / f"{stem}.mln"), [str(keep / f"{stem}.db")], queries,
                    method="bp", query_evidence=True).marginal_map()
        for atom, p in wanted.items():
            assert got[atom] == pytest.approx(float(p), abs=1e-9)
            compared += 1
    assert compared >= 4


def test_python_api_result(synthetic_results):
    entry = _truth("synthetic")[0]
    result = synthetic_results(entry["image"])
    assert result.size == (640, 480)
    assert result.to_json()["image"].endswith(entry["image"])
    assert result.timings["total"] > 0 and "layer1.inference" in result.timings


def test_active_vision_looks_around_unexplained_parts():
    from hmlv.hierarchy.active import unexplained_parts

    model = load_model("synthetic")
    checked = 0
    for entry in _truth("synthetic"):
        path = str(EXAMPLES / "synthetic" / entry["image"])
        plain = detect(path, model, active_vision=False)
        loose = unexplained_parts(plain.passes[0].parts, plain.detections)
        looked = detect(path, model)
        assert len(plain.passes) == 1 and not plain.rois
        if not loose:
            assert looked.rois == [] and len(looked.passes) == 1
            continue
        checked += 1
        (rois,) = looked.rois
        for x, y, w, h in rois:
            assert 0 <= x and 0 <= y and x + w <= 640 and y + h <= 480
        # every unexplained part's centre lies in some region of interest
        for part in loose:
            bx, by, bw, bh = part.bbox()
            cx, cy = bx + bw / 2, by + bh / 2
            assert any(x <= cx <= x + w and y <= cy <= y + h for x, y, w, h in rois), part
        # old constants survive the merge unchanged; a second pass runs iff some were added
        first = dict(plain.layer0.constants)
        assert all(looked.layer0.constants[n] == g for n, g in first.items())
        grew = len(looked.layer0.constants) > len(first)
        assert len(looked.passes) == (2 if grew else 1)
    assert checked, "no sample has unexplained parts"


def test_no_active_vision_round_when_everything_is_explained():
    entry = next((e for e in _truth("synthetic")
                  if {o["label"] for o in e["objects"]} == {"square"}), None)
    if entry is None:
        pytest.skip("no two-square sample")
    result = detect(str(EXAMPLES / "synthetic" / entry["image"]), "synthetic")
    assert result.rois == [] and len(result.passes) == 1


def test_cli_profile_prints_stages(tmp_path):
    image = str(EXAMPLES / "synthetic" / _truth("synthetic")[0]["image"])
    result = CliRunner().invoke(main, ["detect", image, "--profile", "--quiet",
                                       "--json", str(tmp_path / "o.json")])
    assert result.exit_code == 0, result.output
    for stage in ("layer0", "layer1.inference", "layer2.routines", "total"):
        assert stage in result.output


def test_mcsat_on_request_finds_the_squares():
    entry = next((e for e in _truth("synthetic")
                  if {o["label"] for o in e["objects"]} == {"square"}), None)
    if entry is None:
        pytest.skip("no two-square sample")
    result = detect(str(EXAMPLES / "synthetic" / entry["image"]), "synthetic", method="mcsat",
                    seed=3)
    for obj in entry["objects"]:
        assert any(d.label == "square" and iou(d.bbox, obj["bbox"]) >= 0.5
                   for d in result.detections)


def _detections_of(folder: str, model: str):
    loaded = load_model(model)
    return [(e, detect(str(EXAMPLES / folder / e["image"]), loaded)) for e in _truth(folder)]


def test_rendered_detections_are_correct():
    for entry, result in _detections_of("icub", "icub"):
        for d in result.detections:
            assert any(d.label == o["label"] and iou(d.bbox, o["bbox"]) >= 0.5
                       for o in entry["objects"]), (entry["image"], d.label, d.bbox)


@pytest.mark.parametrize("label", ["cube", "sphere"])
def test_rendered_objects_found_in_some_view(label):
    """Thesis Table 4.6's detection-per-object: an object counts when a view finds it."""
    runs = _detections_of("icub", "icub")
    scenes: dict[str, list] = {}
    for entry, result in runs:
        scenes.setdefault(entry["image"].rsplit("_", 1)[0], []).append((entry, result))
    for views in scenes.values():
        n = len(views[0][0]["objects"])
        for k in range(n):
            if views[0][0]["objects"][k]["label"] != label:
                continue
            assert any(d.label == label and iou(d.bbox, e["objects"][k]["bbox"]) >= 0.5
                       for e, r in views for d in r.detections), (label, k)
