"""Noise descriptions and the ``hmlv synth`` command."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.errors import ConfigError
from hmlv.vision.datasets import NoiseTerm, apply_noise, format_noise, parse_noise, read_truth


def test_parse_and_format_noise():
    assert parse_noise("none") == ()
    assert parse_noise("sp-0.03+rgb-0.008") == (NoiseTerm("sp", 0.03), NoiseTerm("rgb", 0.008))
    assert format_noise(parse_noise("gauss-4.0")) == "gauss-4"
    assert format_noise(()) == "none"
    for bad, message in [
        ("sp", "needs a number after .sp-."),
        ("sp--0.1", "needs a non-negative number"),
        ("sp-1.5", "at most 1"),
        ("spp-0.1", "did you mean 'sp'"),
        ("gauss-abc", "needs a number"),
    ]:
        with pytest.raises(ConfigError, match=message):
            parse_noise(bad)


def test_apply_noise_leaves_the_input_alone():
    image = np.full((40, 50, 3), 128, np.uint8)
    noisy = apply_noise(image, "sp-0.5", np.random.default_rng(0))
    assert np.all(image == 128)
    assert np.any(noisy != image, axis=2).sum() == 1000


def test_synth_command_writes_images_and_truth(tmp_path):
    out = tmp_path / "set"
    args = ["synth", str(out), "-n", "3", "--seed", "4", "--classes", "train,cone"]
    result = CliRunner().invoke(main, [*args, "--noise", "sp-0.02", "--hand-drawn"])
    assert result.exit_code == 0, result.output
    truth = read_truth(out / "truth.json")
    assert [e.image for e in truth.images] == ["synth_0000.png", "synth_0001.png", "synth_0002.png"]
    assert sorted(o.label for e in truth.images for o in e.objects) == ["cone"] * 3 + ["train"] * 3
    assert {e.noise for e in truth.images} == {"sp-0.02"}
    again = tmp_path / "again"
    CliRunner().invoke(
        main,
        [
            "synth",
            str(again),
            "-n",
            "3",
            "--seed",
            "4",
            "--classes",
            "train,cone",
            "--noise",
            "sp-0.02",
            "--hand-drawn",
        ],
    )
    assert (again / "synth_0002.png").read_bytes() == (out / "synth_0002.png").read_bytes()


@pytest.mark.parametrize(
    ("flags", "message"),
    [
        (["--classes", "square,cirle"], "error: unknown synthetic class 'cirle'"),
        (["--size", "640"], "error: bad size '640'"),
        (["--rotations", "0,abc"], "error: 'abc' in '0,abc' is not a number"),
        (["--noise", "sp-3"], "error: noise 'sp-3': the pixel fraction must be at most 1"),
    ],
)
def test_synth_command_bad_flags_exit_2(tmp_path, flags, message):
    result = CliRunner().invoke(main, ["synth", str(tmp_path / "o"), "-n", "1", *flags])
    assert result.exit_code == 2
    assert message in result.output
    assert not (tmp_path / "o" / "truth.json").exists()


def test_jpeg_noise_is_parsed_checked_and_needs_no_randomness():
    assert parse_noise("gauss-3+jpeg-40") == (NoiseTerm("gauss", 3.0), NoiseTerm("jpeg", 40.0))
    for bad in ("jpeg-0", "jpeg-101", "jpeg-50.5"):
        with pytest.raises(ConfigError, match="JPEG quality"):
            parse_noise(bad)
    image = np.full((48, 64, 3), 240, np.uint8)
    image[10:30, 20:22] = (30, 60, 200)
    a = apply_noise(image, "jpeg-20", np.random.default_rng(0))
    b = apply_noise(image, "jpeg-20", np.random.default_rng(99))
    assert np.array_equal(a, b) and not np.array_equal(a, image)
    assert np.abs(a.astype(int) - image).max() > 10          # ringing around the stroke
