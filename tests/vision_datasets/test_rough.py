"""The rough-sketch generator (hmlv.vision.datasets.rough)."""

from __future__ import annotations

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.vision.datasets.rough import RoughSpec, draw_rough, generate_rough_set
from hmlv.vision.datasets.styles import family, generate_family


def _ink(image: np.ndarray) -> np.ndarray:
    """Pixels clearly darker than the paper (the image's median colour)."""
    paper = np.median(image.reshape(-1, 3), axis=0)
    return (paper - image.astype(float)).max(axis=2) > 40


def test_truth_boxes_hold_the_ink():
    rng = np.random.default_rng(3)
    for labels in (["train", "cone"], ["cylinder", "square"], ["triangle", "train"]):
        image, objects = draw_rough(RoughSpec(), rng, labels, [0.0, 45.0])
        assert [o.label for o in objects] == labels
        ink = _ink(image)
        inside = np.zeros_like(ink)
        for obj in objects:
            x, y, w, h = (int(v) for v in obj.bbox)
            assert ink[y:y + h, x:x + w].sum() > 0.5 * (w + h)   # strokes along its outline
            inside[max(0, y - 1):y + h + 1, max(0, x - 1):x + w + 1] = True
        assert not (ink & ~inside).any()


def test_strokes_are_drawn_twice_and_broken():
    """A long edge's ink is wider than one stroke (two passes apart) and has pen lifts."""
    spec = RoughSpec(classes=("square",), width=(1.5, 1.5), roughness=(2.5, 2.5),
                     gap_rate=(2.0, 2.0), size_range=(0.5, 0.5))
    image, (square,) = draw_rough(spec, np.random.default_rng(4), ["square"], [0.0])
    ink = _ink(image)
    x, y, w, h = (int(v) for v in square.bbox)
    top = ink[y:y + 12, x + 10:x + w - 10]
    columns = top.any(axis=0)
    assert not columns.all()                       # a pen lift somewhere along the side
    widths = top.sum(axis=0)[columns]
    assert np.median(widths) >= 2 and widths.max() >= 3


def test_sets_are_deterministic_and_balanced(tmp_path):
    a = generate_rough_set(tmp_path / "a", 5, np.random.default_rng(8))
    b = generate_rough_set(tmp_path / "b", 5, np.random.default_rng(8))
    assert a == b
    assert (tmp_path / "a" / "rough_0003.png").read_bytes() == \
        (tmp_path / "b" / "rough_0003.png").read_bytes()
    labels = [o.label for e in a.images for o in e.objects]
    assert sorted(set(labels)) == ["cone", "cylinder", "square", "train", "triangle"]
    assert all(labels.count(k) == 2 for k in set(labels))


def test_the_family_is_a_dev_family_of_its_own_generator(tmp_path):
    fam = family("rough-sketch")
    assert (fam.kind, fam.split, fam.generator) == ("drawing", "dev", "rough")
    truth = generate_family("rough-sketch", tmp_path, 2, np.random.default_rng(1))
    assert [e.image for e in truth.images] == ["rough-sketch_0000.png", "rough-sketch_0001.png"]


def test_bad_options_are_config_errors():
    with pytest.raises(ConfigError, match="unknown rough-sketch class"):
        RoughSpec(classes=("cube",))
    with pytest.raises(ConfigError, match="bad width range"):
        RoughSpec(width=(3.0, 1.0))
