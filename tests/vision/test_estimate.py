"""Image estimates (polarity, stroke width, noise) and the front end on drawings of other
styles: filled shapes, light ink on dark paper."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from hmlv.vision.extract import extract_layer0
from hmlv.vision.operators.estimate import (
    estimate_image,
    gradient_noise_gain,
    gradient_step_gain,
    stroke_width,
)
from hmlv.vision.presets import load_preset

SQUARE = [(80, 80), (240, 80), (240, 240), (80, 240)]
TRIANGLE = [(340, 300), (560, 300), (430, 110)]


def _sides(poly):
    return [(poly[k], poly[(k + 1) % len(poly)]) for k in range(len(poly))]


def _covered(side, lines, tol=3.5) -> bool:
    """A line within ``tol`` px of the side's line covering 80 % of it."""
    p, q = np.asarray(side[0], float), np.asarray(side[1], float)
    length = float(np.linalg.norm(q - p))
    u = (q - p) / length
    n = np.array([-u[1], u[0]])
    for line in lines:
        a, b = np.asarray(line.p1) - p, np.asarray(line.p2) - p
        if max(abs(a @ n), abs(b @ n)) <= tol:
            lo, hi = sorted((float(a @ u), float(b @ u)))
            if min(hi, length) - max(lo, 0.0) >= 0.8 * length:
                return True
    return False


def _drawing(ink, paper, width, filled=False):
    img = np.full((480, 640, 3), paper, np.uint8)
    for poly in (SQUARE, TRIANGLE):
        pts = np.array(poly, np.int32).reshape(-1, 1, 2)
        if filled:
            cv2.fillPoly(img, [pts], ink, cv2.LINE_AA)
        else:
            cv2.polylines(img, [pts], True, ink, width, cv2.LINE_AA)
    return img


def test_estimates_follow_the_drawing():
    thin = estimate_image(_drawing((20, 20, 20), (245, 245, 245), 2))
    thick = estimate_image(_drawing((20, 20, 20), (245, 245, 245), 7))
    assert thin.dark_ink and not thin.filled
    assert 1.0 <= thin.stroke_px <= 3.5 and 5.5 <= thick.stroke_px <= 9.0
    assert thin.impulse_share < 1e-4 and thin.sigma < 1.0
    inverted = estimate_image(_drawing((235, 235, 235), (30, 40, 60), 3))
    assert not inverted.dark_ink
    filled = estimate_image(_drawing((20, 20, 20), (245, 245, 245), 0, filled=True))
    assert filled.filled
    rng = np.random.default_rng(5)
    # grey noise of sigma 8 on grey paper (no clipping): Immerkaer's estimate
    noisy = _drawing((20, 20, 20), (200, 200, 200), 3).astype(float)
    noisy = np.clip(noisy + rng.normal(0, 8, (*noisy.shape[:2], 1)), 0, 255).astype(np.uint8)
    assert 6.5 <= estimate_image(noisy).sigma <= 9.5
    salted = _drawing((20, 20, 20), (245, 245, 245), 3)
    spots = rng.random(salted.shape[:2]) < 0.01
    salted[spots] = 0
    assert 0.005 <= estimate_image(salted).impulse_share <= 0.012


def test_sides_of_filled_light_on_dark_and_thick_shapes_are_found():
    preset = load_preset("synthetic")
    for img in (_drawing((20, 20, 20), (245, 245, 245), 0, filled=True),
                _drawing((235, 235, 235), (30, 40, 60), 2),
                _drawing((20, 20, 20), (245, 245, 245), 8),
                _drawing((30, 60, 150), (250, 235, 215), 1)):
        lines = list(extract_layer0(img, preset).lines.values())
        missed = [s for s in _sides(SQUARE) + _sides(TRIANGLE) if not _covered(s, lines)]
        assert not missed, missed
        assert math.isfinite(len(lines)) and len(lines) <= 14


def test_gradient_noise_gain_is_the_sobel_noise_of_smoothed_white_noise():
    rng = np.random.default_rng(11)
    noise = rng.normal(0.0, 10.0, (400, 400)).astype(np.float32)
    for ksize, aperture in ((9, 3), (9, 5), (5, 7), (0, 3)):
        smooth = cv2.GaussianBlur(noise, (ksize, ksize), 0) if ksize > 1 else noise
        measured = float(cv2.Sobel(smooth, cv2.CV_32F, 1, 0, ksize=aperture)[20:-20, 20:-20].std())
        assert measured == pytest.approx(10.0 * gradient_noise_gain(ksize, aperture), rel=0.08)
    # a wider aperture sees far more noise; smoothing sees less
    assert gradient_noise_gain(9, 5) > 10 * gradient_noise_gain(9, 3)
    assert gradient_noise_gain(9, 3) < gradient_noise_gain(0, 3) / 4


@pytest.mark.parametrize("relaxed", [False, True])
@pytest.mark.parametrize("impulses", [0.0, 0.02])
def test_gaussian_noise_gives_the_sides_and_few_noise_lines(relaxed, impulses):
    """Both columns (the relaxed one has a 5 x 5 Sobel aperture) keep their Canny
    thresholds above the gradient noise: the drawn sides, hardly any more; also when
    salt and pepper lie over the Gaussian noise (the sigma is measured with the
    impulses alone removed, not under a median that would hide the Gaussian part)."""
    rng = np.random.default_rng(3)
    img = _drawing((20, 20, 20), (200, 200, 200), 2).astype(float)
    img = np.clip(img + rng.normal(0, 12, (*img.shape[:2], 1)), 0, 255).astype(np.uint8)
    spots = rng.random(img.shape[:2])
    img[spots < impulses / 2] = 0
    img[spots > 1 - impulses / 2] = 255
    assert 9.0 <= estimate_image(img).sigma <= 14.0
    lines = list(extract_layer0(img, load_preset("synthetic", relaxed=relaxed)).lines.values())
    missed = [s for s in _sides(SQUARE) + _sides(TRIANGLE) if not _covered(s, lines)]
    assert not missed, missed
    assert len(lines) <= 14


def test_gradient_step_gain_is_what_canny_sees_of_an_edge():
    img = np.full((60, 80), 40, np.uint8)
    img[:, 40:] = 140                                   # a vertical step of contrast 100
    for ksize, aperture in ((9, 3), (9, 5)):
        smooth = cv2.GaussianBlur(img, (ksize, ksize), 0)
        edge = 100 * gradient_step_gain(ksize, aperture)
        assert cv2.Canny(smooth, 0.9 * edge, 0.95 * edge, apertureSize=aperture).any()
        assert not cv2.Canny(smooth, 1.05 * edge, 1.1 * edge, apertureSize=aperture).any()
    assert estimate_image(_drawing((20, 20, 20), (220, 220, 220), 4)).contrast == \
        pytest.approx(200, abs=25)


@pytest.mark.parametrize("damage", ["jpeg", "speckle"])
def test_relaxed_look_ignores_jpeg_ringing_and_colour_speckle(damage):
    """Artefacts far weaker than the ink's edges (JPEG ringing, colour speckle the
    impulse test does not see in grey) stay under the relaxed column's thresholds."""
    img = _drawing((30, 60, 150), (245, 240, 230), 3)
    if damage == "jpeg":
        _, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 20])
        img = cv2.imdecode(buf, cv2.IMREAD_COLOR)
    else:
        rng = np.random.default_rng(8)
        spots = rng.random(img.shape[:2]) < 0.04
        img[spots] = rng.integers(0, 256, (int(spots.sum()), 3))
    lines = list(extract_layer0(img, load_preset("synthetic", relaxed=True)).lines.values())
    missed = [s for s in _sides(SQUARE) + _sides(TRIANGLE) if not _covered(s, lines)]
    assert not missed, missed
    assert len(lines) <= 14


def _stroke_width_whole_image(ink):
    """The definition, on the whole image: twice the median ridge distance, less one."""
    dist = cv2.distanceTransform(ink.astype(np.uint8), cv2.DIST_L2, 3)
    ridge = (dist >= cv2.dilate(dist, np.ones((3, 3), np.uint8))) & (dist > 0)
    return max(1.0, 2.0 * float(np.median(dist[ridge])) - 1.0)


def test_stroke_width_on_the_ink_box_is_the_whole_image_value():
    rng = np.random.default_rng(2)
    for _ in range(20):
        ink = np.zeros((120, 160), np.uint8)
        for _ in range(3):   # bars of random width, some running off the image
            x, y = (int(v) for v in rng.integers(-20, 150, 2))
            cv2.line(ink, (x, y), (x + int(rng.integers(20, 90)), y + int(rng.integers(-40, 40))),
                     1, int(rng.integers(1, 9)))
        mask = ink > 0
        if mask.any():
            assert stroke_width(mask) == pytest.approx(_stroke_width_whole_image(mask), abs=1e-4)
    assert stroke_width(np.zeros((10, 10), bool)) == 0.0
