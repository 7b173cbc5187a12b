"""Matching and precision/recall on hand-made truth and detection sets."""

from __future__ import annotations

import json
import math

import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.errors import ConfigError, InputError
from hmlv.experiments import evaluate, evaluate_files, iou, match_image
from hmlv.experiments.detections import DetectedObject, detections_from_json, read_detections
from hmlv.experiments.metrics import scene_of
from hmlv.vision.datasets.truth import TruthImage, TruthObject, TruthSet


def T(label, box):
    return TruthObject(label, tuple(float(v) for v in box))


def D(label, box, p=0.9):
    return DetectedObject(label, tuple(float(v) for v in box), p)


def dets(*images):
    return detections_from_json({"images": [
        {"image": name, "detections": [
            {"label": d[0], "bbox": list(d[1]), "probability": d[2]} for d in found]}
        for name, found in images]})


def test_iou_values():
    assert iou((0, 0, 10, 10), (0, 0, 10, 10)) == 1.0
    assert iou((0, 0, 10, 10), (5, 0, 10, 10)) == pytest.approx(50 / 150)
    assert iou((0, 0, 10, 10), (20, 20, 5, 5)) == 0.0
    assert iou((0, 0, 10, 10), (0, 0, 10, 5)) == 0.5


def test_iou_exactly_at_threshold_matches_and_just_below_does_not():
    truth = [T("square", (0, 0, 10, 10))]
    assert match_image(truth, (D("square", (0, 0, 10, 5)),), 0.5).matched == (0,)
    assert match_image(truth, (D("square", (0, 0, 10, 4.99)),), 0.5).matched == (None,)


def test_higher_probability_claims_the_object_first():
    # both overlap the one square enough; the more probable one wins, the other is an FP
    truth = [T("square", (0, 0, 10, 10))]
    found = (D("square", (0, 0, 10, 10), 0.6), D("square", (1, 0, 10, 10), 0.9))
    match = match_image(truth, found, 0.5)
    assert match.matched == (1,)
    assert match.false_positives == (0,)


def test_greedy_picks_best_iou_among_unmatched():
    truth = [T("square", (0, 0, 10, 10)), T("square", (4, 0, 10, 10))]
    # the first detection overlaps object 1 better (IoU 1) than object 0 (IoU 6/14)
    found = (D("square", (4, 0, 10, 10), 0.9), D("square", (0, 0, 10, 10), 0.8))
    assert match_image(truth, found, 0.4).matched == (1, 0)


def test_duplicates_and_label_mismatch_counts():
    truth = TruthSet((
        TruthImage("a.png", (T("square", (0, 0, 10, 10)), T("triangle", (50, 50, 20, 20)))),
        TruthImage("b.png", (T("cone", (0, 0, 30, 30)),), noise="sp-0.01"),
    ))
    detected = dets(
        ("a.png", [("square", (0, 0, 10, 10), 0.9), ("square", (0, 0, 10, 10), 0.8),
                   ("square", (50, 50, 20, 20), 0.7)]),
        ("b.png", [("cone", (2, 2, 30, 30), 0.5)]),
    )
    result = evaluate(truth, detected)
    # a: 1 TP square, duplicate square FP, square-on-triangle FP, triangle FN; b: 1 TP cone
    assert (result.overall.tp, result.overall.fp, result.overall.fn) == (2, 2, 1)
    assert result.overall.precision == 0.5
    assert result.overall.recall == pytest.approx(2 / 3)
    sq = result.by_class["square"]
    assert (sq.tp, sq.fp, sq.fn) == (1, 2, 0)
    assert math.isnan(result.by_class["triangle"].precision)
    assert result.by_class["triangle"].recall == 0.0
    assert result.by_noise["none"].precision == pytest.approx(1 / 3)
    assert result.by_noise["sp-0.01"].recall == 1.0


def test_missing_image_counts_as_nothing_detected():
    truth = TruthSet((TruthImage("a.png", (T("square", (0, 0, 10, 10)),)),
                      TruthImage("b.png", (T("square", (0, 0, 10, 10)),))))
    result = evaluate(truth, dets(("a.png", [("square", (0, 0, 10, 10), 1.0)])))
    assert result.overall.recall == 0.5
    assert result.images_missing == ["b.png"]


def test_detection_paths_pair_by_file_name():
    truth = TruthSet((TruthImage("a.png", (T("square", (0, 0, 10, 10)),)),))
    result = evaluate(truth, dets(("some/dir/a.png", [("square", (0, 0, 10, 10), 1.0)])))
    assert result.overall.tp == 1 and not result.images_missing


def test_detections_of_images_absent_from_the_truth_are_ignored_and_listed():
    truth = TruthSet((TruthImage("a.png", (T("square", (0, 0, 10, 10)),)),
                      TruthImage("x/b.png", ()), TruthImage("y/b.png", ())))
    detected = dets(("other/c.png", [("square", (0, 0, 10, 10), 1.0)]),
                    ("a.png", [("square", (0, 0, 10, 10), 0.9)]),
                    ("b.png", [("cone", (0, 0, 5, 5), 0.9)]))   # ambiguous: x/ or y/
    result = evaluate(truth, detected)
    assert result.images_ignored == ["other/c.png", "b.png"]
    assert (result.overall.tp, result.overall.fp, result.overall.fn) == (1, 0, 0)
    assert result.to_json()["images_ignored"] == ["other/c.png", "b.png"]


def test_bad_threshold_and_duplicate_entries_are_errors():
    truth = TruthSet((TruthImage("a.png", ()),))
    with pytest.raises(ConfigError):
        evaluate(truth, dets(), threshold=0.0)
    with pytest.raises(InputError, match="two detection entries for image 'a.png'"):
        evaluate(truth, dets(("a.png", []), ("d/a.png", [])))


def test_evaluate_command_warns_about_ignored_images(tmp_path):
    truth = tmp_path / "truth.json"
    truth.write_text(json.dumps({"images": [{"image": "a.png", "objects": [
        {"label": "square", "bbox": [0, 0, 10, 10]}]}]}))
    found = tmp_path / "det.json"
    found.write_text(json.dumps({"images": [
        {"image": "examples/icub/icub_0000_front.png", "detections": [
            {"label": "cube", "bbox": [1, 1, 5, 5], "probability": 0.9}]},
        {"image": "examples/synthetic/a.png", "detections": [
            {"label": "square", "bbox": [0, 0, 10, 10], "probability": 0.9}]}]}))
    result = CliRunner().invoke(
        main, ["evaluate", "--truth", str(truth), "--detections", str(found), "--json"])
    assert result.exit_code == 0, result.output
    assert "warning:" in result.stderr and "icub_0000_front.png" in result.stderr
    assert "1 image(s)" in result.stderr
    scored = json.loads(result.stdout)
    assert scored["overall"]["tp"] == 1 and scored["overall"]["fp"] == 0


def test_per_view_and_per_object_accuracy():
    cube, sphere = (0, 0, 10, 10), (50, 0, 10, 10)
    views = ("front", "left", "right")
    truth = TruthSet(tuple(
        TruthImage(f"icub_{s:04d}_{v}.png", (T("cube", cube), T("sphere", sphere)), view=v)
        for s in range(2) for v in views))
    # scene 0: cube seen in front only, sphere never; scene 1: both seen in left only
    detected = dets(
        ("icub_0000_front.png", [("cube", cube, 0.9)]),
        ("icub_0001_left.png", [("cube", cube, 0.9), ("sphere", sphere, 0.8)]),
    )
    result = evaluate(truth, detected)
    assert result.n_scenes == 2
    assert result.by_class["cube"].recall == pytest.approx(2 / 6)
    assert result.by_view["left"].recall == pytest.approx(2 / 4)
    assert result.by_view["right"].recall == 0.0
    assert result.by_object["cube"].accuracy == 1.0
    assert result.by_object["sphere"].accuracy == 0.5
    assert (result.objects.detected, result.objects.total) == (3, 4)


def test_scene_of_strips_only_the_view_suffix():
    assert scene_of("icub_0003_left.png", "left") == "icub_0003"
    assert scene_of("kinect_0001_view-05.png", "view-05") == "kinect_0001"
    assert scene_of("synth_0003.png", "front") == "synth_0003"


def test_malformed_json_is_located(tmp_path):
    path = tmp_path / "det.json"
    path.write_text('{"images": [\n  {"image": "a.png", "detections": [}\n]}\n')
    with pytest.raises(InputError) as info:
        read_detections(path)
    assert info.value.span.line == 2
    assert info.value.span.column == 37


def test_schema_errors_are_located(tmp_path):
    path = tmp_path / "det.json"
    path.write_text('{"images": [\n {"image": "a.png", "detections": []},\n'
                    ' {"image": "b.png", "detections": [{"label": "cube", "bbox": [1, 2]}]}\n]}\n')
    with pytest.raises(InputError, match="bbox") as info:
        read_detections(path)
    assert info.value.span.line == 3
    path.write_text('{"images": [{"image": "a.png", "detectoins": []}]}')
    with pytest.raises(InputError, match="did you mean 'detections'"):
        read_detections(path)


def _write(tmp_path, truth, detections):
    (tmp_path / "truth.json").write_text(json.dumps(truth))
    (tmp_path / "det.json").write_text(json.dumps(detections))
    return str(tmp_path / "truth.json"), str(tmp_path / "det.json")


def test_cli_table_json_and_errors(tmp_path):
    truth = {"images": [{"image": "a.png", "noise": "none", "view": "front", "objects": [
        {"label": "square", "bbox": [0, 0, 10, 10]}, {"label": "cone", "bbox": [40, 0, 10, 10]}]}]}
    found = {"images": [{"image": "a.png", "detections": [
        {"label": "square", "bbox": [0, 0, 10, 10], "probability": 0.9},
        {"label": "cone", "bbox": [0, 0, 10, 10], "probability": 0.9}]}]}
    t, d = _write(tmp_path, truth, found)
    runner = CliRunner()
    out = runner.invoke(main, ["evaluate", "--truth", t, "--detections", d, "--json"])
    assert out.exit_code == 0, out.output
    data = json.loads(out.output)
    assert data["overall"] == {"tp": 1, "fp": 1, "fn": 1, "precision": 0.5, "recall": 0.5}
    table = runner.invoke(main, ["evaluate", "--truth", t, "--detections", d])
    assert "class square" in table.output and "0.500" in table.output
    found["images"].append({"image": "sub/a.png", "detections": []})
    t, d = _write(tmp_path, truth, found)
    bad = runner.invoke(main, ["evaluate", "--truth", t, "--detections", d])
    assert bad.exit_code == 2
    assert "two detection entries for image 'a.png'" in bad.output
    assert "Traceback" not in bad.output and "det.json:1:" in bad.output


def test_evaluate_files_reads_both(tmp_path):
    truth = {"images": [{"image": "a.png", "objects": [{"label": "cube", "bbox": [0, 0, 4, 4]}]}]}
    found = {"images": [{"image": "a.png", "detections": [
        {"label": "cube", "bbox": [0, 0, 4, 2], "probability": 0.3}]}]}
    t, d = _write(tmp_path, truth, found)
    assert evaluate_files(t, d, 0.5).overall.tp == 1
    assert evaluate_files(t, d, 0.51).overall.tp == 0
