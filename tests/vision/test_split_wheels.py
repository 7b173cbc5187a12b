"""A wheel drawn as one circle split by a diameter: two sectors at layer 0 and a
``cylSectors`` pair / abutting wheels for the routines; line pieces across a junction."""

from __future__ import annotations

import numpy as np

from hmlv.vision.geometry import CylSectors, Line, LStruct, Sector, SquareFace
from hmlv.vision.operators.ellipses import split_at_diameters
from hmlv.vision.operators.lines import split_at_junctions
from hmlv.vision.routines import evaluate, evaluate_pairs


def _face(x0, y0, side):
    p0, p1, p2, p3 = (x0, y0), (x0 + side, y0), (x0 + side, y0 + side), (x0, y0 + side)
    return SquareFace(LStruct(Line(p0, p1), Line(p0, p3)), LStruct(Line(p2, p1), Line(p2, p3)))


def test_a_circle_cut_by_a_diameter_becomes_two_halves():
    wheel = Sector((100.0, 130.0), (30.0, 29.0), 10.0, 0.0, 360.0, True)
    other = Sector((300.0, 130.0), (30.0, 29.0), 0.0, 0.0, 360.0, True)
    diameter = np.array([[100.0, 101.0, 100.5, 159.0]])   # vertical, through the centre
    halves = split_at_diameters([wheel, other], diameter, tol_px=8.0)
    assert len(halves) == 3 and halves[2] is other
    a, b = halves[:2]
    assert abs(a.extent - 180.0) < 1e-6 and abs(b.extent - 180.0) < 1e-6
    assert not a.full and not b.full
    # the cut ends lie where the diameter meets the circle
    ends = np.vstack([a.arc_points(2), b.arc_points(2)])
    assert np.all(np.abs(ends[:, 0] - 100.0) <= 2.0)


def test_a_chord_off_the_centre_does_not_split():
    wheel = Sector((100.0, 130.0), (30.0, 30.0), 0.0, 0.0, 360.0, True)
    chord = np.array([[85.0, 104.0, 85.0, 156.0]])
    assert split_at_diameters([wheel], chord, tol_px=8.0) == [wheel]


def test_two_halves_are_cylinder_sectors_and_abut_the_body():
    left = Sector((50.0, 130.0), (30.0, 30.0), 0.0, 90.0, 270.0, False)
    right = Sector((50.0, 130.0), (30.0, 30.0), 0.0, -90.0, 90.0, False)
    for name in ("isParallelSectors", "isDifferentSectors", "suitableAsCylinderSectors",
                 "suitableDistBwSectors"):
        assert evaluate_pairs(name, [left], [right])[0, 0], name
    assert evaluate("abutsWheel", _face(0.0, 0.0, 100.0), CylSectors(left, right))
    # one half twice, or two overlapping arcs of one circle, stay one sector
    assert not evaluate_pairs("isDifferentSectors", [left], [left])[0, 0]
    wide = Sector((50.0, 130.0), (30.0, 30.0), 0.0, 0.0, 200.0, False)
    assert not evaluate_pairs("isDifferentSectors", [wide], [right])[0, 0]
    # a flat ellipse split in two is no wheel
    flat_l = Sector((50.0, 130.0), (30.0, 10.0), 0.0, 90.0, 270.0, False)
    flat_r = Sector((50.0, 130.0), (30.0, 10.0), 0.0, -90.0, 90.0, False)
    assert not evaluate_pairs("suitableDistBwSectors", [flat_l], [flat_r])[0, 0]


def test_pieces_span_a_junction_that_ends_no_edge():
    side = np.array([[0.0, 0.0, 0.0, 200.0]])
    # a corner at y=60 and a stroke ending on the side at y=130 (a wheel's diameter)
    others = np.array([[0.0, 60.0, 80.0, 60.0], [0.0, 130.0, 60.0, 130.0]])
    out = split_at_junctions(np.vstack([side, others]), tol_px=4.0, min_piece_px=8.0)
    spans = {tuple(np.round(r[[1, 3]]).astype(int)) for r in out if abs(r[0]) + abs(r[2]) < 1}
    assert (60, 200) in spans and (0, 130) in spans and (60, 130) in spans
