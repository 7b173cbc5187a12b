"""The synthetic model's square grade: squareShape agrees with isSquare, and an oblong
closed by two L's is no square."""

from __future__ import annotations

import numpy as np

from hmlv.hierarchy.api import detect
from hmlv.hierarchy.manifest import load_manifest
from hmlv.hierarchy.parts import iou
from hmlv.vision.geometry import Line, LStruct, SquareFace
from hmlv.vision.presets import load_preset
from hmlv.vision.routines.composites import is_square
from hmlv.vision.routines.quality import face_corners, square_shape


def _face(rng: np.random.Generator) -> SquareFace:
    """Two L's at opposite corners of a random, jittered, rotated quadrilateral."""
    w, h = rng.uniform(40, 200), rng.uniform(40, 200)
    corners = np.array([[0, 0], [w, 0], [w, h], [0, h]]) + rng.normal(0, 6, (4, 2))
    t = rng.uniform(0, np.pi)
    rot = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    p = [tuple(v) for v in corners @ rot.T + 300]
    return SquareFace(LStruct(Line(p[1], p[0]), Line(p[0], p[3])),
                      LStruct(Line(p[1], p[2]), Line(p[2], p[3])))


def test_square_shape_grades_half_or_more_exactly_when_is_square_accepts():
    tol = load_preset("synthetic", relaxed=False).tolerances
    rng = np.random.default_rng(5)
    faces = [_face(rng) for _ in range(300)]
    rows = [np.array([np.ravel(f.ls1.points()) for f in faces]),
            np.array([np.ravel(f.ls2.points()) for f in faces])]
    assert np.allclose(face_corners(*rows), np.array([f.points() for f in faces]))
    grade = square_shape(rows, np.zeros((0, 4)), tol)
    accepted = np.array([is_square(f, tol) for f in faces])
    assert ((grade >= 0.5) == accepted).all()
    # both kinds occur among the random faces
    assert 20 < accepted.sum() < 280


def test_synthetic_model_drops_an_oblong_and_keeps_the_square():
    import cv2

    manifest = load_manifest("synthetic")
    assert manifest.decision.min_quality == 0.5
    image = np.full((480, 640, 3), 255, np.uint8)
    cv2.rectangle(image, (60, 100), (260, 210), (0, 0, 0), 3)   # 200 x 110
    cv2.rectangle(image, (380, 150), (530, 300), (0, 0, 0), 3)  # 150 x 150
    result = detect(image, "synthetic")
    # the oblong closes a square reading (two L's), graded below one half
    oblong = (60, 100, 200, 110)
    assert any(c.label == "square" and iou(c.bbox, oblong) > 0.5 and c.quality < 0.5
               for c in result.passes[-1].candidates)
    squares = [d.bbox for d in result.detections if d.label == "square"]
    assert len(squares) == 1 and iou(squares[0], (380, 150, 150, 150)) > 0.8
