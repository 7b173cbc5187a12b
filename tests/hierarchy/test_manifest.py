"""Manifest loading and validation: every bundled model loads; bad models give located errors."""

from __future__ import annotations

import pytest
from click.testing import CliRunner
from model_copies import copy_model, edit_manifest

from hmlv.cli import main
from hmlv.errors import ModelError
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.manifest import load_manifest


def test_bundled_models_chain_the_thesis_tables():
    synth = load_model("synthetic").manifest
    assert [layer.queries for layer in synth.layers] == [
        ("lstructure", "triangletwosides", "cylLines", "cylSectors"),
        ("square", "triangle", "cone", "cylinder"), ("trainBody",), ("trainBodyFront",),
        ("train",)]
    assert [o.label for o in synth.objects] == ["square", "triangle", "cone", "cylinder", "train"]
    icub = load_model("icub").manifest
    assert [o.label for o in icub.objects] == ["cube", "sphere"]
    real = load_model("real").manifest
    assert real.object_of("textureCube").label == "cube"
    assert synth.interface.factor == 0.75 and synth.interface.min_probability == 0.5
    assert synth.weight_bound == 16.0


def test_rule_bodies_are_read_from_the_layer_files():
    layer1 = load_model("synthetic").layers[0]
    assert layer1.info.bodies["lstructure"] == [[
        ("isLine", (0,)), ("isLine", (1,)), ("isPerpendicular", (0, 1)),
        ("intersectsOrdered", (0, 1)), ("suitableSize", (0, 1))]]
    layer4 = load_model("synthetic").layers[3]
    # trainBodyFront(tb, f): cubeface/isSquare bind the second argument
    assert ("isSquare", (1,)) in layer4.info.bodies["trainBodyFront"][0]


def test_missing_directory_and_manifest(tmp_path):
    with pytest.raises(ModelError, match="does not exist"):
        load_manifest(tmp_path / "nowhere")
    (tmp_path / "empty").mkdir()
    with pytest.raises(ModelError, match="has no manifest.json"):
        load_manifest(tmp_path / "empty")


def test_missing_layer_file_is_located(tmp_path):
    model = copy_model(tmp_path, "synthetic")
    (model / "layer3.mln").unlink()
    with pytest.raises(ModelError) as info:
        load_manifest(model)
    assert "layer file 'layer3.mln' does not exist" in info.value.message
    span = info.value.span
    line = (model / "manifest.json").read_text().splitlines()[span.line - 1]
    assert line[span.column - 1:].startswith('"layer3.mln"')


def test_undeclared_predicate_is_an_error(tmp_path):
    model = copy_model(tmp_path, "synthetic")
    edit_manifest(model, lambda d: d["layers"][0]["evidence"].append(
        {"predicate": "isPerpendiculr"}))
    with pytest.raises(ModelError, match="layer1.mln does not declare.*did you mean "
                                         "'isPerpendicular'"):
        load_model(model)


def test_unknown_kind_and_cast(tmp_path):
    model = copy_model(tmp_path, "synthetic")
    edit_manifest(model, lambda d: d["layers"][1]["outputs"][0].update(cast="cubefce"))
    with pytest.raises(ModelError, match="unknown kind 'cubefce'.*'cubeface'"):
        load_manifest(model)
    model2 = copy_model(tmp_path / "b", "synthetic")
    edit_manifest(model2, lambda d: d["layers"][0]["inputs"].append("lstruct"))
    with pytest.raises(ModelError, match="no earlier layer produces"):
        load_manifest(model2)


def test_kind_type_must_match_declaration(tmp_path):
    model = copy_model(tmp_path, "synthetic")
    edit_manifest(model, lambda d: d["kinds"]["lstruct"].update(type="lstructs"))
    with pytest.raises(ModelError, match="kind 'lstruct' has type 'lstructs'"):
        load_model(model)


def test_bad_json_is_located(tmp_path):
    model = copy_model(tmp_path, "synthetic")
    text = (model / "manifest.json").read_text().replace('"layers": [', '"layers": [,', 1)
    (model / "manifest.json").write_text(text)
    with pytest.raises(ModelError) as info:
        load_manifest(model)
    assert info.value.span.line > 1 and "not valid JSON" in info.value.message


def test_cli_reports_model_errors_with_exit_two(tmp_path):
    (tmp_path / "empty").mkdir()
    result = CliRunner().invoke(main, ["detect", "x.png", "--model", str(tmp_path / "empty")])
    assert result.exit_code == 2
    assert "error: model directory" in result.output and "has no manifest.json" in result.output


def test_unknown_routine_is_an_error(tmp_path):
    model = copy_model(tmp_path, "synthetic")
    edit_manifest(model, lambda d: d["layers"][0]["evidence"][0].update(routine="isPerpendiclar"))
    with pytest.raises(ModelError, match="unknown visual routine 'isPerpendiclar'"):
        load_model(model)


def test_decision_looks_are_the_models_and_checked(tmp_path):
    assert load_manifest("synthetic").looks == ("relaxed", "initial", "closer")
    assert load_manifest("icub").looks == ("relaxed",)
    model = copy_model(tmp_path, "synthetic")
    edit_manifest(model, lambda d: d["decision"].update(looks=["relaxed", "harder"]))
    with pytest.raises(ModelError, match="decision looks must be a list of"):
        load_manifest(model)
