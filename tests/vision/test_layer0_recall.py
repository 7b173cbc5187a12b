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


def _ends_match(line, seg, tol) -> bool:
    a, b = np.asarray(line.p1), np.asarray(line.p2)
    p, q = np.asarray(seg.p1), np.asarray(seg.p2)
    gap = min(max(np.linalg.norm(a - p), np.linalg.norm(b - q)),
              max(np.linalg.norm(a - q), np.linalg.norm(b - p)))
    return gap <= tol


def test_ellipses_touching_lines_at_one_percent_salt_and_pepper():
    # a cone's base and a cylinder's top ellipse touch straight sides; each drawn arc
    # needs a sector with its centre (4 px or 0.1 a), both semi-axes (20 %, minor 25 %
    # or 3 px) and the full flag right (thesis fullCurve: >= 300 degrees); measured 0.92
    # on this seed (before the sector work: no full ellipse at all)
    rng = np.random.default_rng(31)
    spec = synth.SyntheticSpec(classes=("cone", "cylinder"), n_objects=1, noise="sp-0.01")
    preset = load_preset("synthetic")
    hits = total = fulls = 0
    for _ in range(30):
        drawn = synth.draw_synthetic(spec, rng)
        sectors = list(extract(drawn.image, preset=preset).sectors.values())
        for arc in drawn.arcs:
            total += 1
            full = arc.end - arc.start >= 359
            fulls += full
            a, b = max(arc.axes), min(arc.axes)
            hits += any(
                math.dist(s.center, arc.center) <= max(4.0, 0.1 * a)
                and abs(max(s.axes) - a) <= 0.2 * a
                and abs(min(s.axes) - b) <= max(3.0, 0.25 * b)
                and s.full == full
                for s in sectors
            )
    assert total >= 40 and fulls >= 25
    assert hits / total >= 0.85


def test_train_sides_and_wheels_at_one_percent_salt_and_pepper():
    # adjacent squares share collinear edges drawn as one stroke: each square's own
    # side must exist as a segment (both ends within max(6 px, 12 %)), and each wheel,
    # tangent to the body, must be a full sector; measured 0.89 and 0.78 on this seed
    # (before junction splitting 4 sides of every train were missing: at most 0.67)
    rng = np.random.default_rng(31)
    spec = synth.SyntheticSpec(classes=("train",), n_objects=1, noise="sp-0.01")
    preset = load_preset("synthetic")
    sides = side_total = wheels = wheel_total = 0
    for _ in range(20):
        drawn = synth.draw_synthetic(spec, rng)
        layer0 = extract(drawn.image, preset=preset)
        lines = list(layer0.lines.values())
        for seg in drawn.segments:
            side_total += 1
            tol = max(6.0, 0.12 * math.dist(seg.p1, seg.p2))
            sides += any(_ends_match(ln, seg, tol) for ln in lines)
        for arc in drawn.arcs:
            wheel_total += 1
            wheels += any(math.dist(s.center, arc.center) <= 4.0 and s.full
                          for s in layer0.sectors.values())
    assert side_total == 240 and wheel_total == 40
    assert sides / side_total >= 0.85
    assert wheels / wheel_total >= 0.7
