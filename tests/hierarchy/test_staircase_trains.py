"""Small rotated trains drawn with thick strokes: the cab's side runs a few pixels beside
the body's, and the Hough segments merged across both strokes are split at the step
(hmlv.vision.extract._split_steps), so the body, front and cab squares are found."""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.hierarchy.api import detect
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.parts import iou

#: rotations (degrees), front square sides (share of the body's) and body sides (pixels)
ANGLES = (25.0, 30.0, 35.0, 40.0, 45.0)
FRONTS = (0.62, 0.66, 0.70)
SIDES = (70.0, 90.0)
#: where the trains' middles lie (two placements on the pixel grid)
CENTRES = ((320.0, 240.0), (300.0, 230.5))
#: the cab's side (share of the body's) and the wheel radius (share of the body's side)
CAB_REL, WHEEL_REL = 0.48, 0.19
#: stroke width (pixels)
WIDTH = 3
#: share of the trains to find (about 0.55-0.6 are; without the split about a third)
MIN_FOUND = 0.5


def _rotation(angle_deg: float) -> np.ndarray:
    a = np.radians(angle_deg)
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def train_image(angle_deg: float, side: float, front_rel: float,
                centre: tuple[float, float] = (320.0, 240.0)
                ) -> tuple[np.ndarray, tuple[float, float, float, float]]:
    """A train as ``hmlv synth`` lays it out (body, front square beside it, cab on the
    front, two wheels under the body), rotated about its middle, placed at ``centre``,
    drawn anti-aliased on a 640 x 480 page; returns the image and the train's box
    ``(x, y, w, h)``."""
    s, front, cab = side, side * front_rel, side * CAB_REL
    left, top, r = s + (front - cab) / 2, s - front - cab, WHEEL_REL * s
    squares = [[(0, 0), (s, 0), (s, s), (0, s)],
               [(s, s - front), (s + front, s - front), (s + front, s), (s, s)],
               [(left, top), (left + cab, top), (left + cab, top + cab), (left, top + cab)]]
    rot, mid = _rotation(angle_deg), np.array([(s + front) / 2, (top + s + 2 * r) / 2])

    def place(p) -> np.ndarray:
        return rot @ (np.asarray(p, dtype=float) - mid) + np.asarray(centre)

    img = np.full((480, 640, 3), 250, np.uint8)
    extent = []
    for square in squares:
        q = np.array([place(p) for p in square])
        extent.append(q)
        cv2.polylines(img, [np.round(q * 16).astype(np.int32)], True, (30, 30, 30), WIDTH,
                      cv2.LINE_AA, shift=4)
    for x in (0.25 * s, 0.75 * s):
        c = place((x, s + r))
        extent.append(np.array([c - r, c + r]))
        cv2.circle(img, tuple(int(v) for v in np.round(c * 16)), int(round(r * 16)),
                   (30, 30, 30), WIDTH, cv2.LINE_AA, shift=4)
    pts = np.vstack(extent)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    return img, (float(lo[0]), float(lo[1]), float(hi[0] - lo[0]), float(hi[1] - lo[1]))


def test_small_rotated_trains_with_a_stepped_cab_side_are_found():
    model = load_model("synthetic")
    found, missed = 0, []
    cases = [(c, s, a, f) for c in CENTRES for s in SIDES for a in ANGLES for f in FRONTS]
    for centre, side, angle, front in cases:
        img, box = train_image(angle, side, front, centre)
        result = detect(img, model)
        if any(d.label == "train" and iou(d.bbox, box) >= 0.5 for d in result.detections):
            found += 1
        else:
            missed.append((centre, side, angle, front))
    total = len(cases)
    assert found >= MIN_FOUND * total, missed
