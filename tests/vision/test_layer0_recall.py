"""Layer-0 recall on noise-free ``hmlv synth`` images (issue 5, first Done-when bullet).

For each drawn straight edge: a detected segment within 3 degrees whose line passes
within 3 px of both of the edge's ends (collinear edges drawn end to end are one
straight stroke, so one segment may cover both).  For each drawn arc: a sector whose
centre is within 4 px of the arc's centre.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from hmlv.vision.api import extract
from hmlv.vision.presets import load_preset

synth = pytest.importorskip("hmlv.vision.datasets.synth")

N_IMAGES = 50


def _covers(line, seg, px=3.0, deg=3.0) -> bool:
    d = np.subtract(seg.p2, seg.p1)
    angle = math.degrees(math.atan2(d[1], d[0])) % 180.0
    diff = abs(angle - line.angle) % 180.0
    if min(diff, 180.0 - diff) > deg:
        return False
    q1, q2 = np.asarray(line.p1), np.asarray(line.p2)
    length = float(np.linalg.norm(q2 - q1))
    u = (q2 - q1) / length

    def dist(p):
        t = np.clip((np.asarray(p) - q1) @ u, 0.0, length)
        return float(np.linalg.norm(q1 + t * u - p))

    return dist(seg.p1) <= px and dist(seg.p2) <= px


@pytest.fixture(scope="module")
def recall():
    rng = np.random.default_rng(2024)
    spec = synth.SyntheticSpec()  # hmlv synth's defaults, noise "none"
    preset = load_preset("synthetic")
    seg_hits = seg_total = arc_hits = arc_total = 0
    for _ in range(N_IMAGES):
        drawn = synth.draw_synthetic(spec, rng)
        layer0 = extract(drawn.image, preset=preset)
        lines = list(layer0.lines.values())
        centres = [s.center for s in layer0.sectors.values()]
        for seg in drawn.segments:
            seg_total += 1
            seg_hits += any(_covers(ln, seg) for ln in lines)
        for arc in drawn.arcs:
            arc_total += 1
            arc_hits += any(math.dist(arc.center, c) <= 4.0 for c in centres)
    return seg_hits / seg_total, arc_hits / arc_total, seg_total, arc_total


def test_straight_edge_recall(recall):
    seg_recall, _, seg_total, _ = recall
    assert seg_total > 150
    assert seg_recall >= 0.95


def test_arc_recall(recall):
    _, arc_recall, _, arc_total = recall
    assert arc_total > 40
    assert arc_recall >= 0.95


def test_train_recall_regression_guard():
    # trains (not in hmlv synth's default classes): wheels tangent to the body and to
    # each other, shared edges; measured about 0.91 (edges) and 0.90 (wheels)
    rng = np.random.default_rng(11)
    spec = synth.SyntheticSpec(classes=("train",), n_objects=1)
    preset = load_preset("synthetic")
    seg_hits = seg_total = arc_hits = arc_total = 0
    for _ in range(20):
        drawn = synth.draw_synthetic(spec, rng)
        layer0 = extract(drawn.image, preset=preset)
        lines = list(layer0.lines.values())
        centres = [s.center for s in layer0.sectors.values()]
        seg_total += len(drawn.segments)
        seg_hits += sum(any(_covers(ln, seg) for ln in lines) for seg in drawn.segments)
        arc_total += len(drawn.arcs)
        arc_hits += sum(any(math.dist(a.center, c) <= 4.0 for c in centres) for a in drawn.arcs)
    assert seg_hits / seg_total >= 0.85
    assert arc_hits / arc_total >= 0.80
