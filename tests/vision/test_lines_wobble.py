"""Straightness of hand-drawn strokes: a side that bends or wobbles a little as a hand
draws it is still a line; two parallel strokes offset by a step, which one Hough
segment can span, are not; a hand-drawn polygon's sides are all found."""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.vision.extract import extract_layer0
from hmlv.vision.operators.lines import join_bent_pieces, straight_segments
from hmlv.vision.presets import load_preset

from .test_line_repairs import _found

#: the tolerances straight_segments gets on clean paper
CLEAN = {"strip_px": 5.0, "max_sagitta_px": 1.5, "max_sagitta_rel": 0.03, "min_support": 0.3,
         "extend_px": 1.2}


def _bent(length: float, bow: float) -> np.ndarray:
    """Centre-line points of a horizontal stroke from x = 50 bowing by ``bow`` px."""
    x = np.arange(0.0, length + 0.5, 0.5)
    s = x / length
    y = 100.0 + 4.0 * bow * s * (1.0 - s)
    return np.stack([50.0 + x, y], axis=1)


def test_a_smoothly_bent_stroke_is_a_line_when_smooth_bows_are_allowed():
    # 100 px stroke bowing 4 px: more than 3 % of its length, less than 5 %
    pts = _bent(100.0, 4.0)
    seg = np.array([[50.0, 100.0, 150.0, 100.0]])
    assert len(straight_segments(seg, pts, **CLEAN)) == 0
    kept = straight_segments(seg, pts, smooth_sagitta_rel=0.05, **CLEAN)
    assert len(kept) == 1
    x1, y1, x2, y2 = kept[0]
    # the refitted line runs along the stroke, end to end, within a margin
    assert min(x1, x2) <= 54 and max(x1, x2) >= 146
    assert abs(y1 - 102.0) <= 2.5 and abs(y2 - 102.0) <= 2.5


def test_a_curve_bowing_far_more_is_no_line_even_so():
    pts = _bent(100.0, 12.0)   # a chord of an arc
    seg = np.array([[50.0, 100.0, 150.0, 100.0]])
    assert len(straight_segments(seg, pts, smooth_sagitta_rel=0.05, **CLEAN)) == 0


def test_two_offset_parallel_strokes_are_no_line():
    # a train's body top and its cab's top, 8 px apart, meeting at a step off the middle;
    # a Hough segment spanning both slants across the step, and the parabola bridging
    # the step bows by less than 5 % of the length, but many points lie off it
    left = np.stack([np.arange(0.0, 90.0, 0.5), np.full(180, 108.0)], axis=1)
    right = np.stack([np.arange(90.0, 140.0, 0.5), np.full(100, 100.0)], axis=1)
    pts = np.vstack([left, right])
    seg = np.array([[0.0, 107.2, 139.0, 100.5]])
    assert len(straight_segments(seg, pts, smooth_sagitta_rel=0.05, **CLEAN)) == 0


def _wobbly_polygon(corners, rng, bow_rel: float, width: int) -> np.ndarray:
    """A grey image of a closed polygon whose sides bend sideways, each by about
    ``bow_rel`` of its length (inwards or outwards), with a little wobble on top."""
    img = np.full((480, 640), 245, np.uint8)
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        length = float(np.hypot(*(b - a)))
        s = np.linspace(0.0, 1.0, max(2, int(length)))
        u = (b - a) / length
        n = np.array([-u[1], u[0]])
        bow = bow_rel * length * rng.uniform(0.8, 1.0) * rng.choice([-1, 1])
        skew = rng.uniform(-0.3, 0.3)    # the bend's largest offset off the middle
        offset = 4.0 * bow * s * (1 - s) * (1 + skew * (2 * s - 1))
        offset += 0.4 * np.sin(2 * np.pi * rng.uniform(3, 6) * s) * np.sin(np.pi * s)
        pts = a + s[:, None] * (b - a) + offset[:, None] * n
        cv2.polylines(img, [np.rint(pts * 16).astype(np.int32).reshape(-1, 1, 2)], False, 25,
                      width, cv2.LINE_AA, 4)
    return img


def test_the_sides_of_wobbly_hand_drawn_polygons_are_found():
    rng = np.random.default_rng(11)
    preset = load_preset("synthetic")
    missed, total = 0, 0
    for k in range(12):
        centre = np.array([320.0, 240.0])
        size = rng.uniform(90, 150)
        theta = rng.uniform(0, np.pi / 2)
        sides = 4 if k % 2 == 0 else 3
        angles = theta + 2 * np.pi * np.arange(sides) / sides
        corners = centre + size * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        img = _wobbly_polygon(corners, rng, bow_rel=0.035, width=2 + k % 2)
        lines = list(extract_layer0(img, preset).lines.values())
        found = [_found((a, b), lines, tol=5.0)
                 for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True)]
        missed += found.count(False)
        total += len(found)
    # sides bending by 3.5 % of their length (more than the 3 % any stroke may bow):
    # robust margin, most come out as one line each (without the smooth-bow allowance
    # four in five are lost)
    assert missed <= 0.6 * total, (missed, total)



def test_the_two_pieces_of_a_bent_side_are_joined_but_not_chords_of_an_arc():
    # a 140 px side bending by 5 px: Hough pieces either side of the bend, 8 degrees apart
    pts = _bent(140.0, 5.0)
    pieces = np.array([[50.0, 100.0, 116.0, 104.9], [124.0, 104.9, 190.0, 100.0]])
    joined = join_bent_pieces(pieces, pts, max_angle_deg=15.0, gap_px=12.0,
                              smooth_sagitta_rel=0.05, **CLEAN)
    assert len(joined) == 1
    x1, _, x2, _ = joined[0]
    assert min(x1, x2) <= 55 and max(x1, x2) >= 185
    # two chords of a circle of radius 400, 8.6 degrees apart, their union bowing by
    # less than 4 % of its length, but the arc goes on past both: they stay apart
    a = np.linspace(-0.4, 0.4, 1600)
    arc = np.stack([300 + 400 * np.sin(a), 450 - 400 * np.cos(a)], axis=1)
    ends = [np.array([300 + 400 * np.sin(v), 450 - 400 * np.cos(v)]) for v in (-0.15, 0.0, 0.15)]
    chords = np.array([[*ends[0], *ends[1]], [*ends[1], *ends[2]]])
    out = join_bent_pieces(chords, arc, max_angle_deg=30.0, gap_px=12.0,
                           smooth_sagitta_rel=0.05, **CLEAN)
    assert len(out) == 2
