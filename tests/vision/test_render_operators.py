"""The layer-0 operators added for rendered scenes, on drawn images with known answers
(no povray needed): polygon sides of edge chains, Lab-chroma Canny, circle refinement,
corners near edges, corners pooled over colour channels, and the ``icub`` preset on a
drawn cube and ball."""

from __future__ import annotations

import math

import cv2
import numpy as np

from hmlv.vision.extract import extract_layer0
from hmlv.vision.operators.circle_refine import refine_circle, refine_circles, supported_circles
from hmlv.vision.operators.colour_corners import colour_corners
from hmlv.vision.operators.colour_edges import canny_lab, lab_chroma_image
from hmlv.vision.operators.corners import eigen_corners
from hmlv.vision.operators.edges import canny
from hmlv.vision.operators.lines import merge_segments
from hmlv.vision.operators.polylines import drop_contained, polygon_segments
from hmlv.vision.presets import load_preset

from .test_render_truth import segment_matches

TRIANGLE = np.array([[60, 200], [180, 40], [260, 210]], dtype=np.int32)


def _filled(poly: np.ndarray, size=(240, 320)) -> np.ndarray:
    img = np.full(size, 200, np.uint8)
    cv2.fillPoly(img, [poly], 60)
    return img


def test_polygon_segments_are_the_sides_of_a_filled_triangle():
    edges = canny(cv2.GaussianBlur(_filled(TRIANGLE), (5, 5), 0), low=20, high=60)
    segs = merge_segments(polygon_segments(edges, min_length=15), angle_deg=3, distance_px=2)
    segs = drop_contained(segs, distance_px=2)
    assert len(segs) == 3
    sides = [(TRIANGLE[k], TRIANGLE[(k + 1) % 3]) for k in range(3)]
    for side in sides:
        # the Canny chain lies within a pixel of the drawn side; corners are rounded
        assert (
            sum(segment_matches((s[:2], s[2:]), side, px=1.5, deg=1.5, cover=0.85) for s in segs)
            == 1
        )


def test_polygon_segments_drop_chords_of_a_circle():
    img = np.full((200, 200), 200, np.uint8)
    cv2.circle(img, (100, 100), 40, 60, -1)
    edges = canny(cv2.GaussianBlur(img, (5, 5), 0), low=20, high=60)
    # without the sagitta test the chain gives chords of about 2 sqrt(2 r eps) px; with
    # it, only a few where pixelation flattens the circle (near the diagonals) survive
    chords = polygon_segments(edges, min_length=15, max_sagitta_px=50.0, max_rms_px=5.0)
    assert len(chords) >= 8
    assert len(polygon_segments(edges, min_length=15, max_sagitta_px=0.7)) <= len(chords) // 4
    lengths = np.hypot(chords[:, 2] - chords[:, 0], chords[:, 3] - chords[:, 1])
    assert np.all(lengths < 2 * math.sqrt(2 * 40 * 2.0) + 6)


def test_canny_lab_finds_a_colour_boundary_of_equal_grey():
    img = np.zeros((60, 80, 3), np.uint8)
    img[:, :40] = (200, 60, 60)  # red
    img[:, 40:] = (50, 135, 70)  # green of the same grey level
    grey = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    assert abs(int(grey[0, 0]) - int(grey[0, 79])) <= 2
    assert canny(grey, low=20, high=60).sum() == 0
    edges = canny_lab(img, low=20, high=60, chroma_gain=3.0)
    cols = np.flatnonzero(edges.any(axis=0))
    assert set(cols) <= {38, 39, 40, 41} and len(cols) > 0
    assert edges[:, 38:42].any(axis=1).all()  # the whole boundary


def test_lightness_gain_drops_a_shadow_but_keeps_a_colour_edge():
    img = np.full((60, 90, 3), (180, 140, 100), np.uint8)  # tan table
    img[:, 30:60] = (110, 85, 60)  # the same tan in shadow
    img[:, 60:] = (40, 110, 60)  # a green object
    lab = lab_chroma_image(img, chroma_gain=3.0, lightness_gain=0.3)
    assert abs(int(lab[0, 0, 0]) - int(lab[0, 45, 0])) < 20
    edges = canny_lab(img, low=30, high=100, chroma_gain=3.0, lightness_gain=0.3)
    cols = set(np.flatnonzero(edges.any(axis=0)))
    assert not cols & {28, 29, 30, 31}  # no shadow boundary
    assert cols & {58, 59, 60, 61}  # the object's outline
    plain = canny_lab(img, low=30, high=100, chroma_gain=3.0, lightness_gain=1.0)
    assert set(np.flatnonzero(plain.any(axis=0))) & {28, 29, 30, 31}


def _ring_edges() -> np.ndarray:
    img = np.zeros((200, 200), np.uint8)
    cv2.circle(img, (100, 100), 30, 255, 1)  # the outline
    cv2.circle(img, (104, 96), 12, 255, 1)  # a highlight ring inside
    cv2.line(img, (20, 170), (180, 150), 255, 1)  # a shadow edge
    return img


def test_refine_circle_moves_a_poor_hough_circle_onto_the_outline():
    edges = _ring_edges()
    ys, xs = np.nonzero(edges)
    pts = np.column_stack([xs, ys]).astype(float)
    centre, (a, b), _, cover = refine_circle(pts, (104.0, 97.0, 25.0))
    assert math.dist(centre, (100, 100)) <= 0.5
    assert abs(a - 30) <= 0.8 and abs(b - 30) <= 0.8
    assert cover >= 0.95


def test_refine_circles_drops_unsupported_candidates():
    edges = _ring_edges()
    kept = refine_circles(edges, np.array([[100.0, 100.0, 31.0], [40.0, 40.0, 20.0]]))
    assert len(kept) == 1
    assert math.dist(kept[0][0], (100, 100)) <= 0.5


def test_supported_circles_keeps_drawn_wheels_that_touch():
    # two drawn wheels touching each other and a line above them; a candidate between
    # them and one of the wrong radius have no ring of edges
    img = np.full((160, 220), 245, np.uint8)
    for cx in (70, 110):
        cv2.circle(img, (cx, 90), 20, 20, 2, cv2.LINE_AA)
    cv2.line(img, (30, 70), (190, 70), 20, 2)
    edges = canny(cv2.GaussianBlur(img, (9, 9), 0), low=10, high=70)
    cands = np.array([[70.0, 90.0, 20.0], [110.0, 90.0, 20.0], [90.0, 90.0, 20.0],
                      [70.0, 90.0, 12.0]])
    kept = supported_circles(edges, cands, tol_px=2.5)
    assert kept[:, :2].tolist() == [[70.0, 90.0], [110.0, 90.0]]
    assert supported_circles(edges, np.zeros((0, 3))).shape == (0, 3)


def test_corners_only_near_edges():
    # a square and, away from it, a grid of smooth bumps: the bumps give eigenvalue
    # corners at quality 0.007 but hardly any Canny edge
    img = np.full((200, 300, 3), 170, np.float32)
    cv2.rectangle(img, (40, 50), (120, 130), (30, 120, 40), -1)
    bumps = np.zeros((200, 300), np.float32)
    bumps[20:190:16, 190:290:16] = 1.0
    bumps = cv2.GaussianBlur(bumps, (0, 0), 4)
    img = np.clip(img + (40 / bumps.max()) * bumps[:, :, None], 0, 255).astype(np.uint8)
    # the drawing pipeline looks for corners everywhere, the scene pipeline near edges
    over = {"hough_circles.enabled": False}
    free = load_preset("icub", relaxed=True, overrides={**over, "pipeline": "drawing"})
    masked = load_preset("icub", relaxed=True, overrides=over)
    assert masked.params.pipeline == "scene"
    free_pts = [c.p for c in extract_layer0(img, free).corners.values()]
    pts = [c.p for c in extract_layer0(img, masked).corners.values()]
    assert sum(p[0] > 180 for p in free_pts) > 20
    assert sum(p[0] > 180 for p in pts) <= 4
    for vertex in ((40, 50), (120, 50), (40, 130), (120, 130)):
        assert any(math.dist(p, vertex) <= 3 for p in pts)


def test_colour_corners_find_a_vertex_between_colours_of_equal_grey():
    img = np.zeros((120, 160, 3), np.uint8)
    img[:] = (200, 60, 60)  # red, grey level about 102
    img[40:, 60:] = (50, 135, 70)  # a green quadrant of the same grey level
    grey = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY)
    assert len(eigen_corners(grey, quality=0.01)) == 0
    found = colour_corners(cv2.GaussianBlur(img, (5, 5), 0), quality=0.01, min_distance=7)
    assert len(found) == 1  # the same vertex in the three channels, pooled
    assert math.dist(found[0], (60, 40)) <= 2


def test_icub_preset_on_a_drawn_cube_and_ball():
    rng = np.random.default_rng(8)
    img = np.clip(rng.normal(0, 6, (480, 640, 1)) + (176, 143, 100), 0, 255).astype(np.uint8)
    img = cv2.GaussianBlur(img, (3, 3), 0)  # a fine-grained tan table
    top = np.array([[200, 180], [260, 160], [320, 180], [260, 200]], np.int32)
    left = np.array([[200, 180], [260, 200], [260, 280], [200, 260]], np.int32)
    right = np.array([[260, 200], [320, 180], [320, 260], [260, 280]], np.int32)
    for poly, colour in ((top, (90, 210, 100)), (left, (60, 160, 70)), (right, (35, 100, 45))):
        cv2.fillPoly(img, [poly], colour, lineType=cv2.LINE_AA)
    cv2.circle(img, (470, 220), 40, (60, 90, 220), -1, lineType=cv2.LINE_AA)
    layer0 = extract_layer0(img, load_preset("icub"))
    lines = [(g.p1, g.p2) for g in layer0.lines.values()]
    edges = set()
    for poly in (top, left, right):
        for k in range(4):
            a, b = tuple(poly[k]), tuple(poly[(k + 1) % 4])
            edges.add((min(a, b), max(a, b)))
    assert len(edges) == 9
    for edge in edges:
        # 4 px: where three faces meet, a side may run a few pixels into the vertex
        assert any(segment_matches(ln, np.array(edge, float), px=4, deg=3) for ln in lines), edge
    assert len(lines) <= 12
    balls = [s for s in layer0.sectors.values() if s.full and math.dist(s.center, (470, 220)) <= 2]
    assert len(balls) == 1
    assert abs(balls[0].axes[0] - 40) <= 2 and abs(balls[0].axes[1] - 40) <= 2
    assert len(layer0.sectors) == 1
