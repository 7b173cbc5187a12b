"""Stroke ends and bridged gaps (hmlv.vision.operators.stroke_gaps)."""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.vision.operators.ellipses import ridge_map
from hmlv.vision.operators.stroke_gaps import bridge_gaps, gap_links, gap_reach, stroke_ends


def _band(polylines, shape=(200, 260), thickness=5):
    band = np.zeros(shape, np.uint8)
    for line in polylines:
        cv2.polylines(band, [np.array(line, np.int32)], isClosed=False, color=255,
                      thickness=thickness)
    return band


def _width(band):
    """The band's width as the front end measures it: twice its median ridge distance."""
    dist = cv2.distanceTransform(band, cv2.DIST_L2, 3)
    return float(2.0 * np.median(dist[ridge_map(band)]))


def _bridge(band, most=40.0):
    (out,), count = bridge_gaps([band], band, ridge_map(band), width_px=_width(band),
                                least_px=8.0, most_px=most, thickness=4)
    return out, count


def test_closed_outline_has_no_ends_and_is_left_alone():
    band = _band([[(40, 40), (200, 40), (200, 160), (40, 160), (40, 40)]])
    points, _ = stroke_ends(band, ridge_map(band), width_px=_width(band))
    assert len(points) == 0
    out, count = _bridge(band)
    assert count == 0 and out is band


def test_broken_side_is_bridged_and_the_gap_filled():
    # a square whose top side is broken in the middle
    band = _band([[(120, 40), (40, 40), (40, 160), (200, 160), (200, 40), (132, 40)]])
    points, dirs = stroke_ends(band, ridge_map(band), width_px=_width(band))
    assert len(points) == 2
    assert abs(float(dirs[:, 0].sum())) < 0.2 and np.all(np.abs(dirs[:, 0]) > 0.9)
    out, count = _bridge(band)
    assert count == 1
    assert out[40, 126] > 0 and band[40, 126] == 0
    n, _ = cv2.connectedComponents(out)
    assert n == 2  # background and one outline


def test_dashes_are_joined_into_one_stroke():
    dashes = [[(x, 100), (x + 8, 100)] for x in range(20, 220, 16)]
    band = _band(dashes, thickness=3)
    out, count = _bridge(band)
    assert count >= len(dashes) - 1
    n, _ = cv2.connectedComponents(out)
    assert n == 2


def test_corner_drawn_with_a_gap_is_closed_through_the_corner():
    # two sides of a corner, each stopping 9 px short of it
    band = _band([[(40, 40), (151, 40)], [(160, 49), (160, 160)]])
    out, count = _bridge(band)
    assert count == 1
    assert out[40, 158] > 0 and out[42, 160] > 0   # the bridge runs through the corner
    assert out[50, 150] == 0                        # not across the diagonal


def test_far_apart_or_sideways_ends_are_not_bridged():
    # parallel strokes side by side: their ends point the same way, never at each other
    band = _band([[(40, 60), (200, 60)], [(40, 90), (200, 90)]])
    out, count = _bridge(band)
    assert count == 0
    # collinear strokes 60 px apart: beyond the reach
    band = _band([[(20, 100), (100, 100)], [(160, 100), (240, 100)]])
    _, count = _bridge(band, most=40.0)
    assert count == 0


def test_reach_follows_the_typical_gap():
    points = np.array([[0.0, 0], [10, 0], [50, 0], [56, 0]])
    dirs = np.array([[1.0, 0], [-1, 0], [1, 0], [-1, 0]])
    links = gap_links(points, dirs, reach_px=100.0)
    assert links[0][:3] == (6.0, 2, 3)
    # mutual-best links cost 6 and 10: twice their median
    assert gap_reach(links, least_px=4.0, most_px=100.0) == 16.0
    assert gap_reach(links, least_px=4.0, most_px=12.0) == 12.0
    assert gap_reach([], least_px=4.0, most_px=12.0) == 4.0


def test_dashed_square_gives_its_four_sides_whole():
    """Sides drawn as dashes shorter than the shortest Hough segment, with gaps wider
    than the Hough transform's, come out of the front end as four whole sides."""
    from hmlv.vision.extract import extract_layer0
    from hmlv.vision.presets import load_preset

    image = np.full((300, 400), 245, np.uint8)
    corners = [(100, 60), (300, 60), (300, 240), (100, 240)]
    for (x1, y1), (x2, y2) in zip(corners, corners[1:] + corners[:1], strict=True):
        n = int(np.hypot(x2 - x1, y2 - y1) // 24)
        for k in range(n):   # dashes of about 10 px, gaps of about 14 px
            a, b = k / n, (k + 0.4) / n
            cv2.line(image, (round(x1 + a * (x2 - x1)), round(y1 + a * (y2 - y1))),
                     (round(x1 + b * (x2 - x1)), round(y1 + b * (y2 - y1))), 20, 2)
    lines = list(extract_layer0(image, load_preset("synthetic")).lines.values())
    long = [ln for ln in lines if ln.length >= 150]
    assert len(long) >= 4
    horizontal = [ln for ln in long if abs(ln.p1[1] - ln.p2[1]) < 5]
    vertical = [ln for ln in long if abs(ln.p1[0] - ln.p2[0]) < 5]
    assert len(horizontal) >= 2 and len(vertical) >= 2
    assert {round(ln.p1[1] / 60) for ln in horizontal} == {1, 4}
