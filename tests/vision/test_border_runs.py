"""An object the image frame cuts: its cut side along the frame is an edge (border_runs)."""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.vision.extract import extract_layer0
from hmlv.vision.operators.colour_edges import border_runs
from hmlv.vision.presets import load_preset

ALL = (True, True, True, True)


def _table(rng: np.random.Generator, shape=(240, 320)) -> np.ndarray:
    """A grainy grey table, smoothed as the scene pipeline smooths."""
    grain = rng.normal(140, 8, (*shape, 3))
    return np.clip(grain, 0, 255).astype(np.uint8)


def test_a_face_cut_by_the_left_side_is_closed_along_it():
    img = _table(np.random.default_rng(1))
    cv2.fillPoly(img, [np.array([[-10, 80], [60, 70], [70, 150], [-10, 160]], np.int32)],
                 (40, 150, 160))
    marked = border_runs(cv2.GaussianBlur(img, (9, 9), 0), ALL)
    ys, xs = np.nonzero(marked)
    assert set(xs.tolist()) == {1}
    # the cut side runs from about row 80 to row 160, nothing on the table beyond it
    assert ys.min() >= 74 and ys.max() <= 166 and len(ys) >= 70


def test_a_side_that_is_no_image_side_stays_open():
    img = _table(np.random.default_rng(2))
    img[100:150, :40] = (200, 60, 60)
    smooth = cv2.GaussianBlur(img, (9, 9), 0)
    assert border_runs(smooth, ALL)[:, 1].any()
    assert not border_runs(smooth, (False, True, True, True)).any()


def test_a_grainy_table_alone_gives_nothing():
    rng = np.random.default_rng(3)
    coarse = cv2.resize(rng.normal(140, 25, (24, 32, 3)).clip(0, 255).astype(np.uint8),
                        (320, 240), interpolation=cv2.INTER_NEAREST)
    assert not border_runs(cv2.GaussianBlur(coarse, (9, 9), 0), ALL).any()


def test_extract_gives_the_cut_side_of_a_box_as_a_segment():
    # a box of two faces whose left face the frame cuts: without the frame's side the
    # left face has three sides only
    img = np.full((240, 320, 3), (150, 140, 130), np.uint8)
    cv2.fillPoly(img, [np.array([[-20, 90], [90, 100], [90, 190], [-20, 170]], np.int32)],
                 (40, 120, 170))
    cv2.fillPoly(img, [np.array([[90, 100], [150, 80], [150, 160], [90, 190]], np.int32)],
                 (25, 80, 120))
    layer0 = extract_layer0(img, load_preset("icub", relaxed=True))
    lines = [c for c in layer0.constants.values() if c.kind == "line"]
    on_frame = [ln for ln in lines if max(ln.p1[0], ln.p2[0]) <= 3
                and abs(ln.p1[1] - ln.p2[1]) >= 60]
    assert on_frame, [(ln.p1, ln.p2) for ln in lines]
    # and only there: the table's own frame gives no segment
    assert all(min(ln.p1[1], ln.p2[1]) >= 80 and max(ln.p1[1], ln.p2[1]) <= 185
               for ln in on_frame)
