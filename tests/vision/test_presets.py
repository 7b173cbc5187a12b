"""Presets: Table 4.1 columns as data files, overrides, errors."""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path

import pytest

from hmlv.errors import ConfigError
from hmlv.vision.presets import (
    ALL_KEYS,
    PRESET_NAMES,
    key_docs,
    load_preset,
    parse_overrides,
    presets_markdown,
)


@pytest.mark.parametrize("name", PRESET_NAMES)
def test_every_preset_loads_in_both_columns(name):
    for relaxed in (False, True):
        p = load_preset(name, relaxed=relaxed)
        assert p.name == name and p.relaxed is relaxed
        assert p.params.smoothing.ksize == 9 and p.params.zoom == 1.0
        assert p.params.pipeline == ("drawing" if name == "synthetic" else "scene")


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
    # the scene pipeline's colour Canny thresholds (texture is dropped by the local
    # gradient test); Table 4.1's are kept for reference
    assert (icub_i.params.canny.low, icub_i.params.canny.high) == (8, 24)
    assert icub_i.params.hough_lines.min_length == 15 and icub_a.params.hough_lines.min_length == 12
    assert not icub_i.params.corners.enabled and icub_a.params.corners.enabled
    assert icub_a.params.corners.quality == 0.007
    real_a = load_preset("real", relaxed=True)
    assert real_a.params.corners.quality == 0.03 and real_a.params.texture.enabled
    text = resources.files("hmlv.vision").joinpath("presets", "icub.json").read_text()
    assert json.loads(text)["table_4_1"]["initial"]["canny"] == [80, 200, 3]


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
        (lambda: load_preset("synthetic", overrides={"pipeline": "drawn"}),
         "did you mean 'drawing'"),
        (lambda: load_preset("synthetic", overrides={"tolerances.support_px": 3}),
         "unknown preset key"),
    ],
)
def test_bad_configuration(call, message):
    with pytest.raises(ConfigError) as info:
        call()
    assert message in str(info.value)
    assert info.value.exit_status == 2


def test_presets_hold_at_most_sixty_keys_each_documented():
    docs = key_docs()
    assert set(docs) == set(ALL_KEYS) and len(ALL_KEYS) <= 60
    undocumented = [k for k, text in docs.items() if len(text.split()) < 3]
    assert not undocumented, undocumented
    # every key a preset file sets is one of them (load_preset would refuse it anyway)
    for name in PRESET_NAMES:
        data = json.loads(resources.files("hmlv.vision").joinpath("presets", f"{name}.json")
                          .read_text())
        for column in ("initial", "active"):
            for group, fields in data[column].items():
                keys = [f"{group}.{f}" for f in fields] if isinstance(fields, dict) else [group]
                assert set(keys) <= set(ALL_KEYS), (name, column, keys)


def test_docs_presets_md_is_current():
    path = Path(__file__).resolve().parents[2] / "docs" / "presets.md"
    if not path.exists():
        pytest.skip("docs/presets.md is not in this tree (an installed package)")
    assert path.read_text(encoding="utf-8") == presets_markdown(), (
        "docs/presets.md is stale: python -m hmlv.vision.presets --doc docs/presets.md")
