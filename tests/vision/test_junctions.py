"""Line junctions as corners, and joined polygon sides (the iCub preset's active look)."""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.vision.api import extract
from hmlv.vision.operators.corners import add_junctions, line_junctions
from hmlv.vision.operators.polylines import joined_segments


def test_joined_segments_adds_the_union_of_a_kinked_edge_only():
    kinked = [[100.0, 100, 100, 160], [100.2, 161, 102, 200]]      # 2.6 degrees, 1 px gap
    parallel = [[200.0, 100, 200, 160], [206.0, 161, 206, 200]]   # offset by 6 px
    corner = [[300.0, 100, 300, 160], [300.0, 161, 340, 161]]     # a right angle
    apart = [[400.0, 100, 400, 160], [400.0, 170, 400, 200]]      # a 10 px gap
    steep = [[500.0, 100, 500, 160], [500.0, 160, 510, 200]]      # 14 degrees apart
    segs = np.array(kinked + parallel + corner + apart + steep)
    out = joined_segments(segs, angle_deg=8, distance_px=3, gap_px=3)
    assert np.array_equal(out[:len(segs)], segs)              # the pieces are kept
    assert out[len(segs):].tolist() == [[100.0, 100.0, 102.0, 200.0]]
    assert len(joined_segments(segs[:2], angle_deg=2, distance_px=3, gap_px=3)) == 2
    assert len(joined_segments(segs[:2], angle_deg=8, distance_px=1.5, gap_px=3)) == 2


def test_line_junctions_are_where_two_sides_end_together():
    segs = np.array([
        [10.0, 10, 60, 10], [62.0, 12, 62, 60],        # corner at (62, 10), ends 2-3 px apart
        [62.0, 60, 20, 90],                             # a second vertex at (62, 60)
        [100.0, 10, 150, 10], [152.0, 10, 200, 11],     # collinear pieces: no vertex
        [120.0, 30, 120, 80],                           # starts 20 px below a side: no vertex
    ])
    found = line_junctions(segs, reach_px=4)
    assert found.round(1).tolist() == [[62.0, 10.0], [62.0, 60.0]]
    # the 20-degree floor: two sides 10 degrees apart that meet make no corner
    shallow = np.array([[0.0, 0, 50, 0], [50.0, 0, 99, 8.6]])
    assert len(line_junctions(shallow, reach_px=4)) == 0
    assert len(line_junctions(shallow, reach_px=4, min_angle_deg=5)) == 1


def test_add_junctions_replaces_the_detectors_nearby_corners():
    detected = np.array([[65.0, 14], [30.0, 50], [62.0, 66]])
    junctions = np.array([[62.0, 10.0], [62.0, 60.0]])
    out = add_junctions(detected, junctions, min_distance=7)
    assert out.tolist() == [[30.0, 50.0], [62.0, 10.0], [62.0, 60.0]]


def _cube_image() -> tuple[np.ndarray, np.ndarray]:
    """A shaded cube seen from above, turned 30 degrees: its outline's six vertices are
    obtuse (about 120 degrees), the inner Y-vertex joins three faces."""
    img = np.full((240, 320, 3), (150, 170, 190), np.uint8)
    hexagon = np.array([[160, 40], [235, 80], [235, 160], [160, 200], [85, 160], [85, 80]])
    centre = np.array([160, 120])
    cv2.fillPoly(img, [np.array([hexagon[5], hexagon[0], hexagon[1], centre])], (60, 120, 230))
    cv2.fillPoly(img, [np.array([hexagon[1], hexagon[2], hexagon[3], centre])], (40, 80, 170))
    cv2.fillPoly(img, [np.array([hexagon[3], hexagon[4], hexagon[5], centre])], (50, 100, 200))
    return img, np.vstack([hexagon, centre[None, :]]).astype(float)


def test_active_icub_look_puts_one_corner_on_every_vertex():
    img, vertices = _cube_image()
    layer0 = extract(img, "icub", relaxed=True, overrides={"corners.junction_px": 4})
    corners = np.array([np.asarray(g.points()).ravel() for g in layer0.constants.values()
                        if g.kind == "corner"])
    dist = np.hypot(vertices[:, None, 0] - corners[None, :, 0],
                    vertices[:, None, 1] - corners[None, :, 1])
    # every vertex of the outline and the Y-vertex: a corner within 1.5 px, and no
    # second one within the detector's min_distance
    assert dist.min(axis=1).max() <= 1.5, dist.min(axis=1).round(1).tolist()
    assert (dist <= 7).sum(axis=1).tolist() == [1] * len(vertices)
