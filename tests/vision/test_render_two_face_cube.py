"""A box seen with two faces (front and top, the side face out of sight) and the faint
edge between two evenly lit faces: the cube readings and edges rendered scenes need."""

from __future__ import annotations

import cv2
import numpy as np

from hmlv.vision.geometry import Corner, CornerPair, CpairLStruct, Line, LStruct, SquareCorners
from hmlv.vision.operators.colour_edges import flat_steps
from hmlv.vision.routines import composites as c
from hmlv.vision.routines import composites_vec as v
from hmlv.vision.routines.quality import box_edges, box_quality, hidden_corner_depth
from hmlv.vision.routines.tolerances import Tolerances

TOL = Tolerances(support_px=3.0, support_deg=10.0, meet_px=8.0, meet_rel=0.1,
                 translate_min_rel=0.2, translate_max_rel=1.2)
# front face corners (ordered) and the shift of the depth edges (up and a little right)
FRONT = np.array([[100.0, 100], [180.0, 104], [178.0, 184], [98.0, 180]])
DEPTH = np.array([12.0, -30.0])


def _square(p: np.ndarray) -> SquareCorners:
    k = [Corner(tuple(map(float, q))) for q in p]
    cp = CornerPair
    return SquareCorners(CpairLStruct(cp(k[0], k[1]), cp(k[0], k[3])),
                         CpairLStruct(cp(k[2], k[3]), cp(k[2], k[1])))


def _ell(e1, vertex, e2) -> LStruct:
    return LStruct(Line(tuple(map(float, e1)), tuple(map(float, vertex))),
                   Line(tuple(map(float, vertex)), tuple(map(float, e2))))


def _two_face_ell() -> LStruct:
    """The back edge of the top face and its left depth edge: (TRb, TLb, TLf)."""
    return _ell(FRONT[1] + DEPTH, FRONT[0] + DEPTH, FRONT[0])


def test_the_l_of_a_two_face_box_is_translated():
    sq = _square(FRONT)
    ls = _two_face_ell()
    assert np.allclose(ls.points(), [FRONT[1] + DEPTH, FRONT[0] + DEPTH, FRONT[0]])
    assert c.is_translated(sq, ls, TOL)
    fast = v.k_is_translated(np.asarray(sq.points()).reshape(1, 8),
                             np.asarray(ls.points()).reshape(1, 6), TOL)
    assert fast.tolist() == [[True]]


def test_the_faces_own_edges_are_no_two_face_reading():
    sq = _square(FRONT)
    # the L of the face's own top side and its left side: its "depth edge" is a side
    own = _ell(FRONT[1], FRONT[0], FRONT[3])
    assert not c.is_translated(sq, own, TOL)
    # the back edge moved inside the face (by a fifth of the side, but not beyond it)
    inside = _ell(FRONT[1] + (0.0, 20.0), FRONT[0] + (0.0, 20.0), FRONT[0])
    assert not c.is_translated(sq, inside, TOL)
    # scalar and vectorised answers agree on both
    rows = np.asarray([np.asarray(x.points()).ravel() for x in (own, inside)])
    assert not v.k_is_translated(np.asarray(sq.points()).reshape(1, 8), rows, TOL).any()


def _rows(ls: LStruct) -> tuple[np.ndarray, np.ndarray]:
    return FRONT.reshape(1, 8), np.asarray(ls.points()).reshape(1, 6)


def test_box_quality_of_a_two_face_reading_counts_its_seven_edges_of_nine():
    sq, ell = _rows(_two_face_ell())
    edges = box_edges(sq, ell).reshape(-1, 4)
    # the depth edge at the right top corner is an edge of the reading
    right = np.concatenate([FRONT[1], FRONT[1] + DEPTH])
    assert np.abs(edges - right).max(axis=1).min() < 1e-9
    drawn = np.vstack([np.concatenate([FRONT[k], FRONT[(k + 1) % 4]]) for k in range(4)]
                      + [np.concatenate([FRONT[0] + DEPTH, FRONT[1] + DEPTH]),
                         np.concatenate([FRONT[0], FRONT[0] + DEPTH]), right])
    assert abs(box_quality([sq, ell], drawn, TOL)[0] - 7 / 9) < 0.01
    # without the right depth edge 6 of the 7 edges are supported
    assert abs(box_quality([sq, ell], drawn[:-1], TOL)[0] - 6 / 9) < 0.02
    # its hidden corner (the left bottom corner moved) lies behind the front face
    assert hidden_corner_depth(sq, ell)[0] > 5


def test_a_three_face_box_read_with_two_faces_has_its_corner_in_sight():
    # the same front face seen from the right: the right face shows, so the corner the
    # two-face reading calls hidden (right bottom moved) is a visible silhouette corner
    # when the shift points right and up
    shift = np.array([30.0, -25.0])
    ell = _ell(FRONT[0] + shift, FRONT[1] + shift, FRONT[1])   # (TLb, TRb, TRf)
    sq, rows = _rows(ell)
    assert c.is_translated(_square(FRONT), ell, TOL)
    assert hidden_corner_depth(sq, rows)[0] < -TOL.meet_px
    assert box_quality([sq, rows], box_edges(sq, rows).reshape(-1, 4), TOL)[0] == 0.0


def _evenly_lit_box(rng: np.random.Generator, step: int) -> np.ndarray:
    """Two flat faces ``step`` grey levels apart on a grainy table, smoothed as scenes are."""
    table = rng.normal(150, 6, (200, 260, 3))
    img = np.clip(table, 0, 255).astype(np.uint8)
    left = np.array([[60, 50], [130, 70], [130, 170], [60, 150]], np.int32)
    right = np.array([[130, 70], [200, 50], [200, 150], [130, 170]], np.int32)
    cv2.fillPoly(img, [left], (160, 60, 60))
    cv2.fillPoly(img, [right], (160 + step, 60 + step // 3, 60 + step // 3))
    return cv2.GaussianBlur(img, (9, 9), 0)


def test_flat_steps_find_the_edge_between_two_evenly_lit_faces_only():
    rng = np.random.default_rng(3)
    img = _evenly_lit_box(rng, 3)
    steps = flat_steps(img, min_step=3.0, flat_ratio=0.5, flat_level=2.5, reach_px=6.0)
    ys, xs = np.nonzero(steps)
    on_edge = np.abs(xs - 130) <= 2
    assert on_edge.sum() >= 60                     # most of the 100 px shared edge
    # nothing on the grainy table, nor elsewhere on the faces
    assert (np.abs(xs[~on_edge] - 130) > 2).sum() <= 0.1 * len(xs)
    assert not steps[:, :50].any() and not steps[:, 210:].any()
    # one grey level is shading's quantisation, not an edge
    assert not flat_steps(_evenly_lit_box(rng, 1), min_step=3.0, flat_ratio=0.5, flat_level=2.5,
                          reach_px=6.0)[60:160, 100:160].any()


def test_flat_steps_find_faces_two_grey_levels_apart():
    # a cube's top and front faces lit alike differ by two grey levels; anti-aliased and
    # smoothed as a render is, the step peaks at about 3.3 Sobel units: it seeds an
    # edge (min_step 3), one level (1.6) does not
    for levels, found in ((2.0, True), (1.0, False)):
        img = np.full((120, 160), 100.0, np.float32)
        img[:, 80:] += levels
        img = cv2.GaussianBlur(img, (0, 0), 1.5)
        steps = flat_steps(img, min_step=3.0, flat_ratio=0.5, flat_level=2.5, reach_px=6.0)
        ys, xs = np.nonzero(steps)
        assert (len(xs) >= 100) is found
        assert (np.abs(xs - 79.5) <= 1).all()
