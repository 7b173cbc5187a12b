"""Segments merged across two offset parallel strokes are split at the step
(hmlv.vision.operators.lines.split_at_steps)."""

from __future__ import annotations

import numpy as np

from hmlv.vision.operators.lines import split_at_steps, stroke_wobble


def _stroke(x0: float, x1: float, y: float) -> np.ndarray:
    """Centre-line pixels of a ruled horizontal stroke."""
    x = np.arange(x0, x1 + 1.0)
    return np.stack([x, np.full_like(x, y)], axis=1)


def _offset(seg: np.ndarray, y: float) -> float:
    """Largest distance of the segment's ends from the horizontal line at ``y``."""
    return float(max(abs(seg[1] - y), abs(seg[3] - y)))


def test_two_offset_parallel_strokes_come_out_as_two_segments():
    pts = np.vstack([_stroke(0, 90, 50.0), _stroke(93, 160, 54.0)])
    merged = np.array([[0.0, 50.2, 160.0, 53.9]])   # the merge's tilted compromise
    out = split_at_steps(merged, pts, strip_px=5.0, min_step_px=2.0, min_piece_px=10.0)
    assert len(out) == 2
    left, right = sorted(out, key=lambda s: min(s[0], s[2]))
    assert _offset(left, 50.0) <= 0.5 and _offset(right, 54.0) <= 0.5
    assert min(left[0], left[2]) <= 1.0 and max(left[0], left[2]) <= 97.0
    assert max(right[0], right[2]) >= 159.0 and min(right[0], right[2]) >= 86.0


def test_a_single_wobbly_stroke_stays_one_segment():
    rng = np.random.default_rng(14007)
    x = np.arange(0.0, 160.0)
    for amplitude in (1.0, 2.0):
        y = 50 + amplitude * np.sin(x / 11.0 + rng.uniform(0, 6))
        pts = np.stack([x, np.rint(y)], axis=1)
        seg = np.array([[0.0, 50.0, 159.0, 50.0]])
        wobble = stroke_wobble(seg, pts, strip_px=5.0, min_length=40.0)
        out = split_at_steps(seg, pts, strip_px=5.0, min_step_px=max(1.5, 3.0 * wobble),
                             min_piece_px=10.0)
        assert np.array_equal(out, seg)


def test_a_segment_on_one_stroke_with_another_beside_it_stays():
    # the segment is the lower stroke's; the upper one runs beside its first half only
    # and has its own segment
    pts = np.vstack([_stroke(40, 160, 54.0), _stroke(0, 60, 50.0)])
    seg = np.array([[0.0, 54.0, 160.0, 54.0]])
    out = split_at_steps(seg, pts, strip_px=5.0, min_step_px=2.0, min_piece_px=10.0)
    assert np.array_equal(out, seg)


def test_a_ruled_line_and_a_tilted_line_are_not_split():
    x = np.arange(0.0, 200.0)
    pts = np.stack([x, np.rint(40 + 0.06 * x)], axis=1)   # a 3.4-degree line on the grid
    seg = np.array([[0.0, 40.0, 199.0, 52.0]])
    out = split_at_steps(seg, pts, strip_px=5.0, min_step_px=1.5, min_piece_px=10.0)
    assert np.array_equal(out, seg)

