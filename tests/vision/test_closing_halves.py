"""Half ellipses between two lines: the vertices slide back along sides that run on
into the curve, a lost bottom is found between two free line ends, a square's side
or a closed curve is no half; a curve's flat stretch taken for a line is given back;
ellipse fits do not depend on the fits before."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from hmlv.vision.geometry import Sector
from hmlv.vision.operators.ellipses import (
    closing_halves,
    extend_by_chords,
    fit_ellipse,
    halves_on_line_ends,
    ridge_map,
)

LIMITS = {"reach_px": 24.0, "max_residual_px": 1.5, "max_residual_rel": 0.05}


def _mask(draw, shape=(300, 320)):
    mask = np.zeros(shape, np.uint8)
    draw(mask)
    return mask


def _cylinder(m):
    # upright cylinder: top ellipse centred (160, 60), bottom half centred (160, 200),
    # semi-axes 50 and 22; sides x = 110 and x = 210
    cv2.ellipse(m, (160, 60), (50, 22), 0, 0, 360, 255, 3)
    cv2.line(m, (110, 60), (110, 200), 255, 3)
    cv2.line(m, (210, 60), (210, 200), 255, 3)
    cv2.ellipse(m, (160, 200), (50, 22), 0, 0, 180, 255, 3)


def test_the_vertices_slide_back_along_sides_that_run_on_into_the_bottom():
    # the side lines were found 14 px too long, down along the bottom arc (tangent to
    # the sides at its vertices); a free fit of what was left of the arc is far off
    drawing = _mask(_cylinder)
    lines = np.array([[110.0, 60.0, 110.0, 214.0], [210.0, 60.0, 210.0, 214.0]])
    bad = Sector((160.0, 175.0), (62.0, 48.0), 0.0, 20.0, 160.0, False)
    out = halves_on_line_ends([bad], lines, ridge=ridge_map(drawing), **LIMITS)
    assert len(out) == 1 and not out[0].full
    assert math.dist(out[0].center, (160.0, 200.0)) <= 2.5
    assert out[0].axes[0] == pytest.approx(50.0, abs=2.0)
    assert out[0].axes[1] == pytest.approx(22.0, abs=2.5)


def test_a_lost_bottom_is_found_between_the_two_side_ends():
    drawing = _mask(_cylinder)
    top = Sector((160.0, 60.0), (50.0, 22.0), 0.0, 0.0, 360.0, True)
    lines = np.array([[110.0, 60.0, 110.0, 210.0], [210.0, 60.0, 210.0, 210.0]])
    out = closing_halves([top], lines, ridge_map(drawing), min_axis_px=6.0, **LIMITS)
    assert len(out) == 1 and not out[0].full
    assert math.dist(out[0].center, (160.0, 200.0)) <= 2.5
    assert out[0].axes[1] == pytest.approx(22.0, abs=2.5)
    # found already: no second half
    assert closing_halves([top, *out], lines, ridge_map(drawing), min_axis_px=6.0,
                          **LIMITS) == []


def test_a_square_side_or_a_closed_curve_closes_no_lines():
    square = _mask(lambda m: cv2.rectangle(m, (100, 60), (220, 180), 255, 3))
    sides = np.array([[100.0, 60.0, 100.0, 180.0], [220.0, 60.0, 220.0, 180.0],
                      [100.0, 180.0, 220.0, 180.0], [100.0, 60.0, 220.0, 60.0]])
    assert closing_halves([], sides, ridge_map(square), min_axis_px=6.0, **LIMITS) == []
    # the bottom side missed by the line finder: still no curve there
    assert closing_halves([], sides[:2], ridge_map(square), min_axis_px=6.0, **LIMITS) == []
    # two lines touching a wheel drawn whole: its lower half is no half ellipse
    wheel = _mask(lambda m: (cv2.circle(m, (160, 150), 40, 255, 3),
                             cv2.line(m, (120, 40), (120, 150), 255, 3),
                             cv2.line(m, (200, 40), (200, 150), 255, 3)))
    lines = np.array([[120.0, 40.0, 120.0, 150.0], [200.0, 40.0, 200.0, 150.0]])
    assert closing_halves([], lines, ridge_map(wheel), min_axis_px=6.0, **LIMITS) == []


@pytest.mark.parametrize("method", [cv2.fitEllipse, cv2.fitEllipseAMS, cv2.fitEllipseDirect])
def test_an_ellipse_fit_of_nearly_straight_points_does_not_depend_on_earlier_draws(method):
    # pixels of a straight stroke: OpenCV's fits perturb such points with draws from
    # its generator, which earlier calls have advanced
    x = np.arange(36.0)
    pts = np.stack([x, np.round(1.014 * x + 7.0)], axis=1).astype(np.float32)
    results = []
    for seed in (1, 2, 99):
        cv2.setRNGSeed(seed)
        cv2.randu(np.zeros(17, np.float32), 0.0, 1.0)
        results.append(fit_ellipse(method, pts))
    assert results[0] == results[1] == results[2]


def test_a_flat_stretch_taken_for_a_line_is_given_back_to_its_curve():
    # the ellipse's flat bottom stretch was found as a line: the sector covers the rest
    drawing = _mask(lambda m: cv2.ellipse(m, (160, 120), (60, 25), 0, 0, 360, 255, 3))
    arc = Sector((160.0, 118.0), (62.0, 28.0), 0.0, 140.0, 400.0, False)
    flat = np.array([[130.0, 143.0, 190.0, 143.0]])
    out, taken = extend_by_chords([arc], flat, ridge_map(drawing), strip_px=5.0,
                                  max_residual_px=1.5, max_residual_rel=0.05)
    assert taken.tolist() == [True]
    assert out[0].full
    assert math.dist(out[0].center, (160.0, 120.0)) <= 1.5
    assert out[0].axes[1] == pytest.approx(25.0, abs=1.5)
    # a diameter across the curve is no stretch of it
    across = _mask(lambda m: (cv2.ellipse(m, (160, 120), (60, 25), 0, 0, 360, 255, 3),
                              cv2.line(m, (100, 120), (220, 120), 255, 3)))
    diameter = np.array([[102.0, 120.0, 218.0, 120.0]])
    out, taken = extend_by_chords([arc], diameter, ridge_map(across), strip_px=5.0,
                                  max_residual_px=1.5, max_residual_rel=0.05)
    assert taken.tolist() == [False] and out == [arc]


def test_a_short_arc_does_not_take_a_line_into_another_ellipse():
    # a short arc's ellipse is not held by its points: a line near it is no stretch of it
    drawing = _mask(lambda m: (cv2.ellipse(m, (160, 150), (90, 60), 0, 200, 260, 255, 3),
                               cv2.line(m, (90, 120), (140, 220), 255, 3)))
    arc = Sector((160.0, 150.0), (90.0, 60.0), 0.0, 200.0, 260.0, False)
    side = np.array([[90.0, 120.0, 140.0, 220.0]])
    out, taken = extend_by_chords([arc], side, ridge_map(drawing), strip_px=5.0,
                                  max_residual_px=1.5, max_residual_rel=0.05)
    assert taken.tolist() == [False] and out == [arc]
