"""The drawing's measured wobble (hmlv.vision.operators.lines.stroke_wobble)."""

from __future__ import annotations

import numpy as np

from hmlv.vision.operators.lines import stroke_wobble


def _stroke(amplitude: float, y: float, rng: np.random.Generator) -> np.ndarray:
    x = np.arange(0.0, 150.0)
    wave = amplitude * np.sin(x / 9.0 + rng.uniform(0, 6))
    return np.stack([x, np.rint(y + wave)], axis=1)   # centre-line pixels on the grid


def test_wobble_follows_the_amplitude_and_ruled_strokes_stay_near_zero():
    rng = np.random.default_rng(5)
    segs = np.array([[0.0, 40, 149, 40], [0.0, 120, 149, 120]])
    ruled = np.vstack([_stroke(0.0, 40, rng), _stroke(0.0, 120, rng)])
    wavy = np.vstack([_stroke(2.0, 40, rng), _stroke(2.0, 120, rng)])
    low = stroke_wobble(segs, ruled, strip_px=5.0, min_length=40.0)
    high = stroke_wobble(segs, wavy, strip_px=5.0, min_length=40.0)
    assert low <= 0.5
    assert 1.5 <= high <= 2.6


def test_a_parallel_stroke_close_by_does_not_count_as_wobble():
    rng = np.random.default_rng(6)
    segs = np.array([[0.0, 40, 149, 40]])
    alone = _stroke(0.0, 40, rng)
    beside = np.vstack([alone, _stroke(0.0, 44.5, rng)])   # a stroke 4.5 px away
    assert stroke_wobble(segs, beside, strip_px=5.0, min_length=40.0) <= 0.5


def test_short_segments_are_not_measured():
    rng = np.random.default_rng(7)
    segs = np.array([[0.0, 40, 30, 40]])
    assert stroke_wobble(segs, _stroke(2.0, 40, rng), strip_px=5.0, min_length=40.0) == 0.0
