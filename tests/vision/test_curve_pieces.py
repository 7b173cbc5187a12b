"""Curves touching other strokes: pieces between junctions, small wheels side by side,
a small square's sides (no sector), and a wheel's diameter read off the drawing."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from hmlv.vision.geometry import Sector
from hmlv.vision.operators.ellipses import (
    cut_at_junctions,
    erase_segments,
    fit_sectors,
    halves_on_line_ends,
    junctions,
    ridge_map,
    split_at_diameters,
    thin,
)


def _mask(draw, shape=(240, 320)):
    mask = np.zeros(shape, np.uint8)
    draw(mask)
    return mask


def _fit(mask, split=True):
    return fit_sectors(mask, ridge=ridge_map(mask), split=split, support_px=2.0,
                       support_mask=mask, min_points=25, max_residual_px=1.5,
                       max_residual_rel=0.05, min_axis_px=6.0, min_extent_deg=60.0)


def test_the_skeleton_branches_where_a_stroke_ends_on_another():
    tee = _mask(lambda m: (cv2.line(m, (40, 100), (260, 100), 255, 5),
                           cv2.line(m, (150, 100), (150, 200), 255, 5)))
    skeleton = thin(tee)
    assert skeleton[100, 60:240].all() and not skeleton[96, 60:240].any()  # one pixel wide
    found = junctions(skeleton)
    assert len(found) >= 1
    assert np.hypot(found[:, 0] - 150, found[:, 1] - 100).max() <= 4.0
    ring = _mask(lambda m: cv2.circle(m, (150, 120), 50, 255, 5))
    assert len(junctions(thin(ring))) == 0


def test_a_wheel_and_its_diameter_fall_apart_at_the_junctions():
    wheel = _mask(lambda m: (cv2.circle(m, (150, 120), 50, 255, 5),
                             cv2.line(m, (100, 120), (200, 120), 255, 5)))
    n, labels = cv2.connectedComponents(cut_at_junctions(wheel), connectivity=8)
    assert n - 1 == 3   # upper arc, lower arc, diameter
    assert labels[70, 150] != labels[170, 150] and labels[120, 150] not in (
        labels[70, 150], labels[170, 150])


@pytest.mark.parametrize("r", [12, 16])
def test_small_wheels_side_by_side_under_an_erased_body_are_two_sectors(r):
    # a small train's wheels touch each other and the body's lower side; once that
    # side is found and erased, what is left of the two wheels is one part
    centres = [(130, 120), (130 + 2 * r + 2, 120)]
    body = np.array([[90.0, 120.0 - r, 230.0, 120.0 - r]])
    drawing = _mask(lambda m: ([cv2.circle(m, c, r, 255, 5) for c in centres],
                               cv2.line(m, (90, 120 - r), (230, 120 - r), 255, 5)))
    found = _fit(erase_segments(drawing, body, thickness=11))
    assert len(found) == 2
    for s in found:
        dist = min(math.dist(s.center, c) for c in centres)
        assert dist <= 0.25 * r and s.axes[0] == pytest.approx(r, rel=0.25)


def test_three_sides_of_a_small_thick_square_are_no_sector():
    sides = _mask(lambda m: cv2.polylines(
        m, [np.array([[120, 100], [146, 100], [146, 126], [120, 126]], np.int32)],
        False, 255, 5))
    assert _fit(sides) == []
    assert _fit(sides, split=False) == []


def _wheel_with_diameter(deg, thickness=3):
    def draw(m):
        cv2.circle(m, (160, 120), 30, 255, thickness)
        dx, dy = 30 * math.cos(math.radians(deg)), 30 * math.sin(math.radians(deg))
        cv2.line(m, (round(160 - dx), round(120 - dy)), (round(160 + dx), round(120 + dy)),
                 255, thickness)
    return _mask(draw)


def test_a_drawn_diameter_the_line_finder_missed_splits_the_wheel():
    wheel = Sector((160.0, 120.0), (30.0, 29.5), 0.0, 0.0, 360.0, True)
    none = np.zeros((0, 4))
    halves = split_at_diameters([wheel], none, tol_px=8.0,
                                support=_wheel_with_diameter(30))
    assert len(halves) == 2 and not any(h.full for h in halves)
    ends = np.vstack([h.arc_points(2) for h in halves]) - (160.0, 120.0)
    angles = np.degrees(np.arctan2(ends[:, 1], ends[:, 0])) % 180.0
    assert np.all(np.minimum(abs(angles - 30.0), 180.0 - abs(angles - 30.0)) <= 5.0)
    # without a diameter, or on a disc drawn solid, the wheel stays whole
    ring = _mask(lambda m: cv2.circle(m, (160, 120), 30, 255, 3))
    assert split_at_diameters([wheel], none, tol_px=8.0, support=ring) == [wheel]
    disc = _mask(lambda m: cv2.circle(m, (160, 120), 31, 255, -1))
    assert split_at_diameters([wheel], none, tol_px=8.0, support=disc) == [wheel]


def test_a_far_off_fit_of_a_flat_bulge_is_refitted_on_the_drawing():
    # a cylinder lying on its side: side lines y = 90 and y = 210 ending at x = 200, the
    # bottom's front half bulging 8 px to the right; with the arc's ends erased with the
    # lines, a free fit of the bulge came out far too wide and off centre
    drawing = _mask(lambda m: (cv2.line(m, (60, 90), (200, 90), 255, 5),
                               cv2.line(m, (60, 210), (200, 210), 255, 5),
                               cv2.ellipse(m, (200, 150), (60, 8), 90, 180, 360, 255, 5)),
                    shape=(260, 320))
    lines = np.array([[60.0, 90.0, 200.0, 90.0], [60.0, 210.0, 200.0, 210.0]])
    bad = Sector((178.0, 150.0), (72.0, 30.0), 90.0, 140.0, 400.0, False)
    out = halves_on_line_ends([bad], lines, reach_px=24.0, max_residual_px=1.5,
                              max_residual_rel=0.05, ridge=ridge_map(drawing))
    assert len(out) == 1 and not out[0].full
    assert math.dist(out[0].center, (200.0, 150.0)) <= 2.0
    assert out[0].axes[0] == pytest.approx(60.0, abs=3.0)
    assert out[0].axes[1] == pytest.approx(8.0, abs=2.5)
    # without the drawing, the fit's own arc is no guide to a half ellipse
    assert halves_on_line_ends([bad], lines, reach_px=24.0, max_residual_px=1.5,
                               max_residual_rel=0.05) == [bad]


def test_a_line_running_on_along_the_axis_is_no_side_of_a_half_ellipse():
    # a broken bottom arc: its left part drawn from the left side's end, its right part
    # taken for a line that leaves the left part's end nearly along the axis those two
    # ends would span; no half ellipse lies between them
    drawing = _mask(lambda m: (cv2.line(m, (60, 40), (60, 150), 255, 5),
                               cv2.ellipse(m, (100, 150), (40, 12), 0, 90, 180, 255, 5),
                               cv2.line(m, (100, 162), (170, 150), 255, 5)),
                    shape=(260, 320))
    lines = np.array([[60.0, 40.0, 60.0, 150.0], [100.0, 162.0, 170.0, 150.0]])
    arc = Sector((100.0, 150.0), (40.0, 12.0), 0.0, 90.0, 180.0, False)
    out = halves_on_line_ends([arc], lines, reach_px=24.0, max_residual_px=1.5,
                              max_residual_rel=0.05, ridge=ridge_map(drawing))
    assert out == [arc]
