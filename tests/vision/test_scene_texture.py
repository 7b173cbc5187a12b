"""Scene stage on a textured table: texture edges dropped, corners only at vertices."""

from __future__ import annotations

import math

import cv2
import numpy as np

from hmlv.vision.extract import extract_layer0
from hmlv.vision.operators.colour_edges import drop_short_chains
from hmlv.vision.operators.estimate import local_gradient
from hmlv.vision.presets import load_preset


def _cube_on_granite(seed: int = 3) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """A three-faced cube on a speckled table whose grain coarsens towards the bottom."""
    rng = np.random.default_rng(seed)
    h, w = 480, 640
    fine, coarse = (cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), s)
                    for s in (0.7, 2.5))
    ramp = np.linspace(0.0, 1.0, h, dtype=np.float32)[:, None]
    grain = (1 - ramp) * fine / fine.std() + ramp * coarse / coarse.std()
    img = np.clip(150.0 + 12.0 * np.repeat(grain[:, :, None], 3, axis=2), 0, 255).astype(np.uint8)
    top = np.array([[220, 200], [300, 170], [380, 200], [300, 230]], np.int32)
    left = np.array([[220, 200], [300, 230], [300, 330], [220, 300]], np.int32)
    right = np.array([[300, 230], [380, 200], [380, 300], [300, 330]], np.int32)
    for poly, colour in ((top, (230, 220, 90)), (left, (200, 190, 70)), (right, (170, 160, 60))):
        cv2.fillPoly(img, [poly], colour, lineType=cv2.LINE_AA)
    vertices = [(220, 200), (300, 170), (380, 200), (300, 230), (300, 330), (220, 300),
                (380, 300)]
    return img, vertices


def test_drop_short_chains_keeps_long_chains_only():
    edges = np.zeros((50, 80), np.uint8)
    edges[5, 2:6] = 255                       # 4 px fragment
    cv2.line(edges, (10, 20), (70, 40), 255)  # a long chain
    out = drop_short_chains(edges, 15)
    assert not out[5].any()
    assert np.count_nonzero(out) == np.count_nonzero(edges) - 4


def test_local_gradient_follows_coarser_texture():
    img, _ = _cube_on_granite()
    mag, local = local_gradient(cv2.GaussianBlur(img, (9, 9), 0), 41)
    assert mag.shape == local.shape == img.shape[:2]
    # the table's grain changes the local level; a flat face has almost none
    assert local[260:270, 335:345].mean() < 0.25 * local[440:470, 20:200].mean()
    assert local[40:70, 20:200].mean() < local[440:470, 20:200].mean()


def test_cube_on_granite_gives_its_sides_and_vertex_corners():
    img, vertices = _cube_on_granite()
    layer0 = extract_layer0(img, load_preset("icub", relaxed=True))
    lines = list(layer0.lines.values())
    long_lines = [g for g in lines if g.length >= 60]
    assert len(long_lines) >= 8, len(long_lines)
    corners = [g.p for g in layer0.corners.values()]
    near = [min(math.dist(c, v) for v in vertices) for c in corners]
    # at least six of the seven vertices are corners, and most corners are vertices
    assert sum(min(math.dist(c, v) for c in corners) <= 6 for v in vertices) >= 6
    assert sum(d <= 8 for d in near) >= 0.7 * len(corners)


def test_edge_stopping_short_of_a_side_gives_a_vertex():
    from hmlv.vision.extract import end_on_segments

    # a face edge fading 15 px before the cube's side it runs into, and one too far
    segs = np.array([[0.0, 0.0, 0.0, 120.0], [-60.0, 50.0, -15.0, 50.0],
                     [-90.0, 20.0, -40.0, 20.0]])
    tees = end_on_segments(segs, reach_px=20.0, min_angle_deg=30.0)
    assert tees.shape == (1, 2)
    assert math.dist(tuple(tees[0]), (0.0, 50.0)) < 1e-6
