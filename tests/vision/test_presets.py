"""Presets: Table 4.1 columns as data files, overrides, errors."""

from __future__ import annotations

import json
from importlib import resources

import pytest

from hmlv.errors import ConfigError
from hmlv.vision.presets import PRESET_NAMES, load_preset, parse_overrides


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_every_preset_loads_in_both_columns(name):
    for relaxed in (False, True):
        p = load_preset(name, relaxed=relaxed)
        assert p.name == name and p.relaxed is relaxed
        assert p.params.smoothing.ksize == 9 and p.params.dilation.iterations == 1
        assert p.params.zoom == 1.0


def test_table_4_1_values():
    syn_i, syn_a = load_preset("synthetic"), load_preset("synthetic", relaxed=True)
    assert (syn_i.params.canny.low, syn_i.params.canny.high, syn_i.params.canny.aperture) == (
        10,
        70,
        3,
    )
    assert (syn_a.params.canny.low, syn_a.params.canny.high, syn_a.params.canny.aperture) == (
        50,
        100,
        5,
    )
    icub_i, icub_a = load_preset("icub"), load_preset("icub", relaxed=True)
    assert (icub_i.params.canny.low, icub_i.params.canny.high) == (80, 200)
    assert icub_i.params.hough_lines.threshold == 10 and icub_i.params.hough_lines.min_length == 10
    assert (icub_i.params.hough_lines.max_gap, icub_a.params.hough_lines.max_gap) == (7, 25)
    assert not icub_i.params.corners.enabled and icub_a.params.corners.enabled
    assert icub_a.params.corners.quality == 0.007 and icub_a.params.corners.min_distance == 7
    real_a = load_preset("real", relaxed=True)
    assert real_a.params.corners.quality == 0.03 and real_a.params.texture.enabled


def test_synthetic_file_keeps_the_thesis_hough_values_for_reference():
    text = resources.files("hmlv.vision").joinpath("presets", "synthetic.json").read_text()
    data = json.loads(text)
    assert data["table_4_1"]["initial"]["hough_threshold"] == 120
    assert data["table_4_1"]["initial"]["hough_min_length"] == 50


def test_overrides_parse_and_apply():
    p = load_preset(
        "synthetic",
        overrides=parse_overrides(
            ["canny.low=20", "corners.enabled=true", "tolerances.parallel_deg=3.5"]
        ),
    )
    assert p.params.canny.low == 20.0 and p.params.corners.enabled is True
    assert p.tolerances.parallel_deg == 3.5
    assert (
        load_preset(
            "synthetic", overrides={"hough_lines.threshold": 99}
        ).params.hough_lines.threshold
        == 99
    )


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: load_preset("synthtic"), "unknown preset 'synthtic' (did you mean 'synthetic'?)"),
        (lambda: load_preset("synthetic", overrides={"canny.lw": 3}), "did you mean 'canny.low'"),
        (lambda: load_preset("synthetic", overrides={"canny.low": "abc"}), "should be a number"),
        (lambda: load_preset("synthetic", overrides={"hough_lines.threshold": 2.5}), "integer"),
        (lambda: load_preset("synthetic", overrides={"smoothing.ksize": 4}), "odd"),
        (lambda: load_preset("synthetic", overrides={"corners.enabled": "maybe"}), "true or false"),
        (lambda: parse_overrides(["canny.low"]), "key=value"),
    ],
)
def test_bad_configuration(call, message):
    with pytest.raises(ConfigError) as info:
        call()
    assert message in str(info.value)
    assert info.value.exit_status == 2
