"""Style families of line drawings: truth matches the ink, and each family has its variation."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.errors import ConfigError
from hmlv.vision.datasets import arc_points, draw_synthetic, read_truth, segment_points
from hmlv.vision.datasets.styles import FAMILIES, families, family, generate_family

OPENCV = [f.name for f in families("drawing") if f.generator == "opencv"]


def _draw(name: str, seed: int, labels, rotations=None, clean=True, **changes):
    fam = family(name)
    rng = np.random.default_rng(seed)
    spec = replace(fam.spec, **changes)
    if fam.vary is not None:
        spec = fam.vary(spec, rng)
    drawn = draw_synthetic(spec, rng, labels=labels, rotations=rotations)
    return drawn, spec


def _marked(image: np.ndarray, background) -> np.ndarray:
    """Pixels that differ clearly from the background colour (ink or fill)."""
    return np.abs(image.astype(int) - np.asarray(background)).max(axis=2) > 40


def _iou(a, b) -> float:
    ax, ay, aw, ah = a
    bx, by, bw, bh = b
    iw = max(0.0, min(ax + aw, bx + bw) - max(ax, bx))
    ih = max(0.0, min(ay + ah, by + bh) - max(ay, by))
    return iw * ih / (aw * ah + bw * bh - iw * ih)


@pytest.mark.parametrize("name", OPENCV)
def test_truth_boxes_hold_exactly_the_drawn_pixels(name):
    for seed in range(3):
        drawn, spec = _draw(name, seed, ["train", "cone"] if seed % 2 else ["cylinder", "square"])
        marked = _marked(drawn.clean, spec.background)
        inside = np.zeros_like(marked)
        for obj in drawn.objects:
            x, y, w, h = obj.bbox
            region = marked[y:y + h, x:x + w]
            ys, xs = np.nonzero(region)
            ink_box = (x + xs.min(), y + ys.min(), xs.max() - xs.min() + 1, ys.max() - ys.min() + 1)
            assert _iou(ink_box, obj.bbox) > 0.9, (name, obj.label, ink_box, obj.bbox)
            inside[max(0, y - 1):y + h + 1, max(0, x - 1):x + w + 1] = True
        assert not (marked & ~inside).any(), name


def _darkness(drawn, spec) -> np.ndarray:
    """Ink coverage 0..1 per pixel (1 where the ink colour is, 0 on the background)."""
    ink = np.asarray(spec.ink, float)
    paper = np.asarray(spec.background, float)
    axis = int(np.argmax(np.abs(paper - ink)))
    return np.clip((paper[axis] - drawn.clean[..., axis]) / (paper[axis] - ink[axis]), 0, 1)


def _stroke_width(name: str) -> float:
    """Ink per pixel of centre line: the mean stroke width, over a few squares."""
    widths = []
    for seed in range(4):
        drawn, spec = _draw(name, seed, ["square"])
        length = sum(np.hypot(*np.subtract(s.p2, s.p1)) for s in drawn.objects[0].segments)
        widths.append(_darkness(drawn, spec).sum() / length)
    return float(np.mean(widths))


def test_stroke_widths_follow_the_families():
    thin, thick = _stroke_width("thin-aa"), _stroke_width("thick")
    assert 0.8 <= thin <= 2.4, thin
    assert 2.8 <= thick <= 4.8, thick


def test_thin_aa_strokes_are_anti_aliased_and_thick_ones_are_not():
    drawn, spec = _draw("thin-aa", 0, ["triangle"], rotations=[30.0])
    levels = _darkness(drawn, spec)
    assert ((levels > 0.1) & (levels < 0.9)).sum() > 50
    drawn, spec = _draw("thick", 0, ["triangle"], rotations=[30.0])
    levels = _darkness(drawn, spec)
    assert ((levels > 0.1) & (levels < 0.9)).sum() == 0


def _ellipse_ink(drawn, spec, obj, t_degrees) -> float:
    """Share of points at parameters ``t`` of obj's base ellipse that are inked."""
    arc = obj.arcs[0]
    whole = arc._replace(start=0.0, end=360.0)
    points = arc_points(whole, 1.0)
    t = np.linspace(0, 360, len(points))
    chosen = points[np.isin(np.round(t).astype(int) // 10, np.asarray(t_degrees) // 10)]
    dark = _darkness(drawn, spec) > 0.3
    xs, ys = np.rint(chosen).astype(int).T
    return float(dark[ys, xs].mean())


def test_front_bases_lack_the_back_half_and_full_bases_have_it():
    back, front = list(range(220, 330, 10)), list(range(30, 160, 10))
    for seed in range(3):
        drawn, spec = _draw("front-bases", seed, ["cone"], rotations=[float(30 * seed)])
        cone = drawn.objects[0]
        assert cone.arcs[0].end - cone.arcs[0].start == 180.0
        assert _ellipse_ink(drawn, spec, cone, front) > 0.9
        assert _ellipse_ink(drawn, spec, cone, back) < 0.1
        drawn, spec = _draw("front-bases", seed, ["cone"], rotations=[float(30 * seed)],
                            cone_base="full")
        assert _ellipse_ink(drawn, spec, drawn.objects[0], back) > 0.9


def test_sector_wheels_are_one_circle_split_by_a_diameter():
    drawn, spec = _draw("front-bases", 1, ["train"], rotations=[45.0])
    train = drawn.objects[0]
    assert len(train.arcs) == 2 and {a.end - a.start for a in train.arcs} == {180.0}
    assert train.arcs[0].center == train.arcs[1].center
    diameter = train.segments[-1]
    dark = _darkness(drawn, spec) > 0.3
    xs, ys = np.rint(segment_points(diameter, 1.0)).astype(int).T
    assert dark[ys, xs].mean() > 0.95
    drawn, _ = _draw("front-bases", 1, ["train"], rotations=[45.0], wheels="separate")
    wheels = drawn.objects[0].arcs
    assert len(wheels) == 2 and wheels[0].center != wheels[1].center


def test_coloured_ink_and_paper_vary_and_are_dark_on_light():
    inks, papers = set(), set()
    for seed in range(6):
        drawn, spec = _draw("coloured-ink", seed, ["square"])
        inks.add(spec.ink)
        papers.add(spec.background)
        assert max(spec.ink) <= 0.4 * 255 + 1 and min(spec.background) >= 0.85 * 0.75 * 255
        assert tuple(drawn.clean[0, 0]) == spec.background
    assert len(inks) == 6 and len(papers) == 6
    assert any(max(ink) - min(ink) > 30 for ink in inks)      # not only greys


def test_filled_shapes_are_painted_inside():
    drawn, spec = _draw("filled", 2, ["square"], rotations=[0.0])
    x, y, w, h = drawn.objects[0].bbox
    centre = drawn.clean[y + h // 2, x + w // 2]
    assert tuple(centre) == spec.fill and spec.fill != spec.background


def test_hand_drawn_strokes_wobble_break_and_overshoot():
    drawn, spec = _draw("hand-drawn", 3, ["square"], rotations=[0.0])
    square = drawn.objects[0]
    dark = _darkness(drawn, spec) > 0.5
    xs, ys = np.nonzero(dark.T)
    ideal = np.vstack([segment_points(s, 0.5) for s in square.segments])
    dist = np.min(np.hypot(xs[:, None] - ideal[None, :, 0], ys[:, None] - ideal[None, :, 1]),
                  axis=1)
    assert dist.max() > square.thickness / 2 + 0.8         # ink leaves the ideal edges
    xs, ys = np.rint(ideal).astype(int).T
    assert dark[ys, xs].mean() < 0.97                      # gaps along them


def test_noise_families_record_their_noise():
    for name, kind in (("jpeg", "jpeg-"), ("rgb", "rgb-"), ("gaussian", "gauss-"),
                       ("salt-pepper", "sp-")):
        drawn, _ = _draw(name, 0, ["square"])
        assert drawn.noise.startswith(kind)
        assert (drawn.image != drawn.clean).any()


def test_families_are_deterministic_under_the_seed(tmp_path):
    for name in ("mixed", "mpl-hand"):
        a = generate_family(name, tmp_path / f"{name}-a", 2, np.random.default_rng(5))
        b = generate_family(name, tmp_path / f"{name}-b", 2, np.random.default_rng(5))
        c = generate_family(name, tmp_path / f"{name}-c", 2, np.random.default_rng(6))
        assert a == b and a != c
        for entry in a.images:
            assert (tmp_path / f"{name}-a" / entry.image).read_bytes() == \
                (tmp_path / f"{name}-b" / entry.image).read_bytes()


def test_every_family_has_a_split_and_both_splits_each_kind():
    for kind in ("drawing", "render"):
        assert families(kind, "dev") and families(kind, "report")
    assert {f.split for f in FAMILIES.values()} == {"dev", "report"}
    assert {f.generator for f in families("drawing", "report")} == {"opencv", "matplotlib"}
    with pytest.raises(ConfigError, match="did you mean 'thick'"):
        family("thik")


def test_synth_style_command(tmp_path):
    out = tmp_path / "set"
    result = CliRunner().invoke(main, ["synth", str(out), "--style", "small", "-n", "2"])
    assert result.exit_code == 0, result.output
    truth = read_truth(out / "truth.json")
    assert [e.image for e in truth.images] == ["small_0000.png", "small_0001.png"]
    assert sum(len(e.objects) for e in truth.images) == 6
    assert min(min(o.bbox[2], o.bbox[3]) for e in truth.images for o in e.objects) >= 25
    for flags, message in ((["--noise", "sp-0.1"], "does not combine with --noise"),
                           (["--style", "wood"], "is a render family")):
        args = ["synth", str(tmp_path / "bad"), "--style", "thick", *flags]
        bad = CliRunner().invoke(main, args)
        assert bad.exit_code == 2 and message in bad.output
        assert not (tmp_path / "bad" / "truth.json").exists()


def test_help_texts_name_every_family():
    for command, kind in (("synth", "drawing"), ("render", "render")):
        text = " ".join(CliRunner().invoke(main, [command, "--help"]).output.split())
        for fam in families(kind):
            assert fam.name in text.replace("- ", "-"), (command, fam.name)
