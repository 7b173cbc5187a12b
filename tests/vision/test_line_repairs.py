"""Line repairs of the synthetic layer 0: corners closed along drawn gaps, chords that are
really parallel strokes, short strokes found on their thin edges (a train's cab)."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from hmlv.vision.datasets.shapes import (
    arc_points,
    make_shape,
    rotate_shape,
    segment_points,
    translate_shape,
)
from hmlv.vision.extract import extract_layer0
from hmlv.vision.geometry import Sector
from hmlv.vision.operators.ellipses import (
    chord_segments,
    fit_sectors,
    halves_on_line_ends,
    ridge_map,
)
from hmlv.vision.operators.lines import close_corners, longest_on_band
from hmlv.vision.presets import load_preset


def _band(lines, shape=(200, 300)):
    band = np.zeros(shape, np.uint8)
    for x1, y1, x2, y2 in lines:
        cv2.line(band, (x1, y1), (x2, y2), 255, 5)
    return band


def test_close_corners_moves_an_end_onto_the_segment_it_stops_short_of():
    band = _band([(20, 100, 200, 100), (200, 20, 200, 180)])
    segs = np.array([[20.0, 100.0, 180.0, 100.0],     # stops 20 px short of x = 200
                     [200.0, 20.0, 200.0, 180.0]])
    out = close_corners(segs, band, reach_px=24.0)
    np.testing.assert_allclose(out[0], [20, 100, 200, 100])
    np.testing.assert_allclose(out[1], segs[1])          # its ends meet nothing ahead
    # the first end, pointing away, is left alone; so is a gap of empty paper
    blank_gap = _band([(20, 100, 180, 100), (200, 20, 200, 180)])
    np.testing.assert_allclose(close_corners(segs, blank_gap, reach_px=24.0), segs)
    # too far: 20 px > reach, or > half the segment's length
    np.testing.assert_allclose(close_corners(segs, band, reach_px=15.0), segs)
    short = np.array([[165.0, 100.0, 180.0, 100.0], [200.0, 20.0, 200.0, 180.0]])
    np.testing.assert_allclose(close_corners(short, band, reach_px=24.0), short)


def test_close_corners_needs_the_crossing_on_the_other_segment_and_an_angle():
    band = _band([(20, 100, 260, 100), (200, 20, 200, 180), (230, 100, 290, 130)])
    # the other segment ends 30 px above the line: a crossing past its end + tol_px
    above = np.array([[20.0, 100.0, 180.0, 100.0], [200.0, 20.0, 200.0, 70.0]])
    np.testing.assert_allclose(close_corners(above, band, reach_px=24.0, tol_px=8.0), above)
    # at 26.6 degrees, below min_angle_deg = 30
    shallow = np.array([[20.0, 100.0, 215.0, 100.0], [230.0, 100.0, 290.0, 130.0]])
    np.testing.assert_allclose(close_corners(shallow, band, reach_px=24.0), shallow)
    # the nearer of two crossings wins
    two = np.array([[20.0, 100.0, 180.0, 100.0], [200.0, 20.0, 200.0, 180.0],
                    [190.0, 20.0, 190.0, 180.0]])
    band2 = band | _band([(190, 20, 190, 180)])
    np.testing.assert_allclose(close_corners(two, band2, reach_px=24.0)[0], [20, 100, 190, 100])


def test_longest_on_band_keeps_the_run_along_the_stroke_and_its_share():
    band = np.zeros((100, 200), np.uint8)
    band[50, 20:131] = 255     # drawn x = 20..130, then x = 134..150 after a 3 px gap
    band[50, 134:151] = 255
    band[70, 20:61] = 255      # drawn x = 20..60 and 101..140: 40 px of paper between
    band[70, 101:141] = 255
    segs = np.array([[10.0, 50.0, 160.0, 50.0],    # overshoots, runs on after the gap
                     [30.0, 50.0, 60.0, 50.0],     # on the band throughout
                     [20.0, 70.0, 140.0, 70.0],    # crosses the paper
                     [30.0, 90.0, 60.0, 90.0]])    # never on it
    runs, share = longest_on_band(segs, band)
    np.testing.assert_allclose(runs[0], [20, 50, 130, 50])
    np.testing.assert_allclose(share[0], 111 / 131)
    np.testing.assert_allclose(runs[1], segs[1])
    np.testing.assert_allclose(share[1], 1.0)
    np.testing.assert_allclose(runs[2], [20, 70, 60, 70])     # 41 samples against 40
    np.testing.assert_allclose(share[2], 41 / 121)
    np.testing.assert_allclose(runs[3], segs[3])
    assert share[3] == 0.0


def test_longest_on_band_bridges_short_gaps_of_a_broken_stroke_but_not_paper():
    band = np.zeros((100, 200), np.uint8)
    band[50, 20:61] = 255      # 41 px, a 10 px gap, 80 px: one broken stroke
    band[50, 71:151] = 255
    band[70, 20:61] = 255      # 40 px of paper between two strokes
    band[70, 101:141] = 255
    segs = np.array([[20.0, 50.0, 150.0, 50.0], [20.0, 70.0, 140.0, 70.0]])
    runs, share = longest_on_band(segs, band, max_gap_px=12.0, gap_rel=0.5)
    np.testing.assert_allclose(runs[0], segs[0])
    np.testing.assert_allclose(share[0], 1.0)
    np.testing.assert_allclose(runs[1], [20, 70, 60, 70])
    assert share[1] < 0.5
    # without bridging (the default) the broken stroke keeps its longest run only
    runs, share = longest_on_band(segs, band)
    np.testing.assert_allclose(runs[0], [71, 50, 150, 50])
    # a gap longer than half the shorter run beside it is not bridged
    runs, _ = longest_on_band(segs, band, max_gap_px=12.0, gap_rel=0.2)
    np.testing.assert_allclose(runs[0], [71, 50, 150, 50])


def _closed(draw, shape=(300, 400)):
    mask = np.zeros(shape, np.uint8)
    draw(mask)
    return mask


def _fit(mask):
    return fit_sectors(mask, ridge=ridge_map(mask), support_px=2.0, support_mask=mask,
                       min_points=20, max_residual_px=1.5, max_residual_rel=0.05,
                       min_axis_px=6.0, min_extent_deg=60.0)


def test_a_corner_of_two_strokes_is_no_sector_but_a_half_ellipse_is():
    corner = _closed(lambda m: cv2.polylines(
        m, [np.array([[150, 60], [100, 90], [130, 140]], np.int32)], False, 255, 5))
    assert _fit(corner) == []
    half = _closed(lambda m: cv2.ellipse(m, (200, 150), (70, 30), 20, 0, 180, 255, 5))
    found = _fit(half)
    assert len(found) == 1
    assert found[0].end - found[0].start == pytest.approx(180.0, abs=25.0)
    np.testing.assert_allclose(found[0].center, (200, 150), atol=4.0)


def test_a_half_sector_is_refitted_through_the_line_ends_at_its_vertices():
    # a cylinder's bottom half (centre 200, 150; a = 60, b = 25, axis vertical) fitted a
    # little too long and off centre, its arc short of the vertices (gaps at its ends);
    # its side lines end at the true vertices (200, 90), (200, 210)
    bad = Sector((201.0, 152.0), (63.0, 25.0), 90.0, 200.0, 340.0, False)
    lines = np.array([[80.0, 90.0, 200.0, 90.0], [80.0, 210.0, 200.0, 210.0]])
    out = halves_on_line_ends([bad], lines, reach_px=24.0, max_residual_px=1.5,
                              max_residual_rel=0.05)
    assert len(out) == 1 and not out[0].full
    np.testing.assert_allclose(out[0].center, (200, 150), atol=1e-6)
    np.testing.assert_allclose(sorted(map(tuple, out[0].vertices())), [(200, 90), (200, 210)],
                               atol=1e-6)
    assert out[0].end - out[0].start == pytest.approx(180.0, abs=2.0)
    # full sectors, and ends no line reaches, are left as they are
    full = Sector((194.0, 156.0), (70.0, 27.0), 90.0, 0.0, 360.0, True)
    far = lines + np.array([-60.0, 0.0, -60.0, 0.0])
    assert halves_on_line_ends([full], lines, reach_px=24.0, max_residual_px=1.5,
                               max_residual_rel=0.05) == [full]
    assert halves_on_line_ends([bad], far, reach_px=24.0, max_residual_px=1.5,
                               max_residual_rel=0.05) == [bad]


def test_a_line_beside_a_short_parallel_stroke_is_no_chord():
    # centre lines: a long side (y = 200) and a short stroke 7 px beside it, the piece
    # left once the side is erased (a train's cab side next to the body's side)
    support = np.stack([np.arange(40.0, 301.0), np.full(261, 200.0)], axis=1)
    piece = np.stack([np.arange(60.0, 111.0), np.full(51, 193.0)], axis=1)
    segs = np.array([[40.0, 200.0, 300.0, 200.0]])
    kw = {"reach_px": 8.5, "strip_px": 5.0, "max_residual_px": 1.5}
    # a needle-thin ellipse (minor semi-axis 3.5 px) fits both exactly; with the sector
    # fits' axis limits it is no curve for the side to be a chord of
    assert chord_segments(segs, [piece], support, **kw).tolist() == [True]
    assert chord_segments(segs, [piece], support, min_axis_px=6.0, **kw).tolist() == [False]
    assert chord_segments(segs, [piece], support, max_axis_px=400.0, **kw).tolist() == [False]


def _train(theta: float, size: float):
    shape = rotate_shape(make_shape("train", size, np.random.default_rng(3)), theta)
    pts = np.vstack([segment_points(g, 50.0) for g in shape.segments])
    shape = translate_shape(shape, 320 - pts[:, 0].mean(), 240 - pts[:, 1].mean())
    img = np.full((480, 640), 245, np.uint8)
    for poly in [segment_points(g) for g in shape.segments] + [arc_points(a) for a in shape.arcs]:
        pts16 = np.rint(poly * 16).astype(np.int32).reshape(-1, 1, 2)
        cv2.polylines(img, [pts16], False, 20, 3, cv2.LINE_8, 4)
    return img, shape


def _found(seg, lines, tol: float = 3.0) -> bool:
    """A line lies along ``seg`` (within ``tol``) and covers 80 % of it."""
    p, q = np.asarray(seg[0]), np.asarray(seg[1])
    length = float(np.linalg.norm(q - p))
    u = (q - p) / length
    n = np.array([-u[1], u[0]])
    for line in lines:
        a, b = np.asarray(line.p1) - p, np.asarray(line.p2) - p
        if max(abs(a @ n), abs(b @ n)) > tol:
            continue
        lo, hi = sorted((float(a @ u), float(b @ u)))
        if lo <= 0.1 * length and hi >= 0.9 * length and hi - lo <= length + 2 * tol + 8:
            return True
    return False


def test_train_sides_are_found_at_every_rotation_and_size():
    # sides 0-3 body, 4-7 front, 8-10 the cab's top, right and left (its bottom, on the
    # front's top, is a piece of that stroke); the cab is 0.45 of the body.  Robust
    # margins: nearly every side is found and every train keeps all but two of its sides
    # (short cab sides are the ones OpenCV's numeric detail can lose)
    missed_total, total = 0, 0
    for theta in (0, 30, 45, 60, 90):
        for size in (120, 150):
            img, shape = _train(theta, size)
            lines = list(extract_layer0(img, load_preset("synthetic")).lines.values())
            missed = sum(not _found(g, lines) for g in shape.segments[:11])
            assert missed <= 2, (theta, size, missed)
            missed_total += missed
            total += 11
    assert missed_total <= 0.06 * total, missed_total
