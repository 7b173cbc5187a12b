"""Active vision's ROI planner (every partial hypothesis seeds a region), the
``layer0=`` argument of detect, and the denoising and border rules of look_harder."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.hierarchy.active import (
    RoiOptions,
    _reaches_border,
    denoise_region,
    impulse_fraction,
    plan_rois,
    reachable_labels,
)
from hmlv.hierarchy.api import DetectOptions, detect
from hmlv.hierarchy.decision import Detection, Priors
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.parts import Part
from hmlv.vision.geometry import Line

SIZE = (640, 480)
ON = RoiOptions(primitives=True)


@pytest.fixture(scope="module")
def model():
    return load_model("synthetic")


def _line(name, p, q):
    return Part(name, "line", Line(p, q), 1.0, (), frozenset([name]))


def test_a_lone_line_seeds_a_region_its_length_around_it(model):
    manifest = model.manifest
    reach = reachable_labels(manifest)
    lone = [_line("L1", (200.0, 100.0), (200.0, 180.0))]   # 80 px vertical side
    rois = plan_rois([], lone, [], Priors(), SIZE, manifest, reach, ON)
    assert plan_rois([], lone, [], Priors(), SIZE, manifest, reach) == []  # off by default
    # grown by 1.0 x 80 px on every side: x 120..280, y 20..260
    assert rois == [(120, 20, 160, 240)]


def test_covered_and_tiny_primitives_seed_nothing(model):
    manifest = model.manifest
    reach = reachable_labels(manifest)
    lone = [_line("L1", (200.0, 100.0), (200.0, 180.0)),
            _line("L2", (400.0, 400.0), (405.0, 403.0))]       # a 6 px speck
    found = Detection("square", (190, 90, 90, 90), 0.9, ("LS1",), frozenset({"L1", "L9"}))
    assert plan_rois([], lone, [found], Priors(), SIZE, manifest, reach, ON) == []


def test_regions_are_bounded_in_number_and_area(model):
    manifest = model.manifest
    reach = reachable_labels(manifest)
    # ten 40 px lines spread over the image: each seeds a 120 x 120 region
    lone = [_line(f"L{k}", (30.0 + 60 * k, 30.0 + 40 * (k % 2) * 5), (30.0 + 60 * k,
                                                                      70.0 + 40 * (k % 2) * 5))
            for k in range(10)]
    every = plan_rois([], lone, [], Priors(), SIZE, manifest, reach,
                      RoiOptions(primitives=True, max_rois=50, max_area=1.0))
    assert len(every) == 10  # the lines' regions do not overlap: none is merged away
    few = plan_rois([], lone, [], Priors(), SIZE, manifest, reach,
                    RoiOptions(primitives=True, max_rois=2, max_area=1.0))
    assert len(few) == 2 and set(few) <= set(every)  # the cap binds and keeps whole regions
    small = plan_rois([], lone, [], Priors(), SIZE, manifest, reach,
                      RoiOptions(primitives=True, max_rois=50, max_area=0.1))
    covered = np.zeros((SIZE[1], SIZE[0]), bool)
    for x, y, w, h in small:
        covered[y:y + h, x:x + w] = True
    assert 0 < covered.sum() <= 0.1 * SIZE[0] * SIZE[1]
    with pytest.raises(ConfigError):
        RoiOptions(max_rois=0)


def test_a_class_prior_drops_seeds_that_cannot_become_it(model):
    manifest = model.manifest
    reach = reachable_labels(manifest)
    lone = [_line("L1", (200.0, 100.0), (200.0, 180.0))]
    assert "square" in reach["line"]
    # a class the model does not know leads nowhere: only §3.3.3's second case (whole image)
    rois = plan_rois([], lone, [], Priors(classes=("sphere",)), SIZE, manifest, reach, ON)
    assert rois == [(0, 0, 640, 480)]


def test_a_region_side_inside_the_image_cuts_a_primitive_the_image_edge_does_not():
    roi = (100, 100, 200, 200)
    assert _reaches_border(Line((101.0, 150.0), (180.0, 150.0)), roi, 640, 480, 3.0)
    assert not _reaches_border(Line((120.0, 150.0), (180.0, 150.0)), roi, 640, 480, 3.0)
    edge = (0, 0, 200, 200)   # left and top sides are the image's own edges
    assert not _reaches_border(Line((1.0, 1.0), (150.0, 1.0)), edge, 640, 480, 3.0)


def test_impulse_fraction_counts_the_visible_pepper_and_the_median_removes_it():
    rng = np.random.default_rng(5)
    img = np.full((200, 300), 255, np.uint8)
    cv2.rectangle(img, (50, 50), (250, 150), 0, 3)
    noisy = img.copy()
    where = rng.random(img.shape) < 0.02
    noisy[where] = np.where(rng.random(int(where.sum())) < 0.5, 0, 255).astype(np.uint8)
    # about half the impulses are pepper on white (salt on white is invisible)
    assert 0.006 < impulse_fraction(noisy) < 0.012
    assert impulse_fraction(img) < 0.002
    assert denoise_region(img, (0, 0, 300, 200)) is img          # clean: untouched
    clean = denoise_region(noisy, (0, 0, 150, 200))
    assert impulse_fraction(clean[:, :150]) < 0.001 < impulse_fraction(clean[:, 150:])
    assert (clean[:, 150:] == noisy[:, 150:]).all()


def test_detect_with_given_layer0_equals_detect_on_the_image(model):
    from hmlv.vision.api import extract

    img = np.full((480, 640), 245, np.uint8)
    cv2.rectangle(img, (100, 100), (260, 260), 20, 3)
    layer0 = extract(img, preset="synthetic")
    given = detect(img, model, DetectOptions(active_vision=False), layer0=layer0)
    own = detect(img, model, DetectOptions(active_vision=False))
    assert [d.to_json() for d in given.detections] == [d.to_json() for d in own.detections]
    assert [d.label for d in given.detections] == ["square"]
    with pytest.raises(ConfigError, match="size"):
        detect(img[:200], model, DetectOptions(), layer0=layer0)
    with pytest.raises(ConfigError, match="looks"):
        DetectOptions(looks=("harder",))


def test_active_vision_recovers_a_square_whose_evidence_was_removed(model):
    """Two sides of a square left: no L-structure forms, so no part; the lone lines
    seed a region, and looking there again finds the square."""
    from hmlv.vision.api import extract
    from hmlv.vision.evidence import Layer0

    img = np.full((480, 640), 245, np.uint8)
    cv2.rectangle(img, (300, 150), (420, 270), 20, 3)
    full = extract(img, preset="synthetic")
    lines = sorted((g for g in full.constants.values() if g.kind == "line"),
                   key=lambda g: (g.p1[1] + g.p2[1], g.p1[0] + g.p2[0]))
    assert len(lines) == 4
    parallel = [lines[0], lines[-1]]     # top and bottom: parallel, no corner between them
    reduced = Layer0.from_primitives("x", full.size, lines=parallel)
    off = detect(img, model, DetectOptions(active_vision=False), layer0=reduced)
    assert off.detections == []
    on = detect(img, model, DetectOptions(looks=("initial", "relaxed"), rois=ON), layer0=reduced)
    (roi,) = on.rois[0]
    assert roi[0] <= 300 and roi[1] <= 150 and roi[0] + roi[2] >= 420 and roi[1] + roi[3] >= 270
    assert [d.label for d in on.detections] == ["square"]


def test_the_curves_look_fits_the_half_ellipse_with_the_known_lines_erased():
    from hmlv.hierarchy.active import LookPresets, _look, erase_lines
    from hmlv.vision.evidence import Layer0

    img = np.full((480, 640), 245, np.uint8)
    cv2.ellipse(img, (300, 300), (60, 25), 0, 0, 180, 20, 3)     # a cylinder's bottom
    cv2.line(img, (240, 150), (240, 300), 20, 3)
    cv2.line(img, (360, 150), (360, 300), 20, 3)
    sides = [Line((240.0, 150.0), (240.0, 300.0)), Line((360.0, 150.0), (360.0, 300.0))]
    known = Layer0.from_primitives("x", (640, 480), lines=sides)
    roi = (180, 100, 240, 260)
    erased = erase_lines(img, roi, sides)
    assert erased[200, 240] == 245 and erased[200, 360] == 245   # the sides are gone
    assert erased[325, 300] == 20                                # the arc's bottom stays
    assert img[200, 240] == 20                                   # on a copy
    found = _look(img, LookPresets("synthetic"), "curves", roi, known)
    (arc,) = found.constants.values()
    assert arc.kind == "sector"
    assert abs(arc.center[0] - 300) <= 2 and abs(arc.center[1] - 300) <= 2
    assert abs(arc.axes[0] - 60) <= 2.5 and abs(arc.axes[1] - 25) <= 2.5


def test_the_closer_look_magnifies_small_regions_only_and_maps_back():
    from hmlv.hierarchy.active import LookPresets, _look, closer_zoom

    img = np.full((480, 640), 245, np.uint8)
    cv2.rectangle(img, (100, 100), (140, 140), 20, 2)        # a 40 px square
    presets = LookPresets("synthetic")
    assert closer_zoom((70, 70, 100, 100)) == 2.0
    found = _look(img, presets, "closer", (70, 70, 100, 100))
    lines = [g for g in found.constants.values() if g.kind == "line"]
    assert len(lines) == 4
    for g in lines:                        # full-image pixels, not the magnified view's
        for x, y in (g.p1, g.p2):
            assert min(abs(x - 100), abs(x - 140)) <= 4 or min(abs(y - 100), abs(y - 140)) <= 4
            assert 95 <= x <= 145 and 95 <= y <= 145
    # a region large enough already is not looked at again
    assert closer_zoom((0, 0, 640, 480)) is None
    assert _look(img, presets, "closer", (0, 0, 640, 480)) is None
