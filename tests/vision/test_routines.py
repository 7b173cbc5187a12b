"""Visual routines: each at, just inside and just outside its tolerance, on hand-made geometry."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.vision.geometry import (
    Corner,
    CornerPair,
    CpairLStruct,
    CylLines,
    CylSectors,
    Line,
    LStruct,
    Sector,
    SquareCorners,
    SquareFace,
    Texture,
    TrainBody,
    TrainBodyFront,
    TriangleTwoSides,
)
from hmlv.vision.routines import (
    ROUTINES,
    SIGNATURES,
    Routine,
    evaluate,
    evaluate_pairs,
    evaluate_unary,
    get_routine,
)
from hmlv.vision.routines.tolerances import Tolerances

TOL = Tolerances()
A = Line((0.0, 0.0), (100.0, 0.0))


def polar(p, angle_deg, length):
    r = math.radians(angle_deg)
    return Line(p, (p[0] + length * math.cos(r), p[1] + length * math.sin(r)))


def ev(name, *geoms, tol=TOL):
    return evaluate(name, *geoms, tol=tol)


TABLE_4_2 = (
    "isPerpendicular intersectsOrdered isDiff positiveIntersection suitableLength suitableSize "
    "angleGtThanFive isParallelLines similarLength suitableDistBwLines isParallelSectors "
    "isDifferentSectors isRound fullCurve suitableAsCylinderSectors suitableDistBwSectors "
    "sufficientGap intersects closedThreeSides closedObj formsCylinder isDiffCpairs "
    "isPerpendicularCpairs suitablelengthCpairs intersectsOrderedCpairs cpairLintersects "
    "isSquare abutsWheel abutsFront abutsTop isTranslated formsCube isTexture"
).split()


def test_registry_has_every_routine_of_table_4_2_and_appendix_a():
    assert sorted(ROUTINES) == sorted(TABLE_4_2)
    for name, routine in ROUTINES.items():
        assert isinstance(routine, Routine) and routine.name == name
        assert SIGNATURES[(name, routine.arg_kinds)] is routine
    with pytest.raises(dataclasses.FrozenInstanceError):
        ROUTINES["isRound"].name = "x"
    assert ("suitableSize", ("line", "line")) in SIGNATURES
    assert ("closedObj", ("triangletwosides", "line")) in SIGNATURES


def test_unknown_routine_and_signature():
    with pytest.raises(ConfigError, match="did you mean 'isPerpendicular'"):
        get_routine("isPerpendiculr")
    with pytest.raises(ConfigError, match="no arguments of kinds"):
        get_routine("isRound", ["line"])


@pytest.mark.parametrize("dev, expected", [(9.5, True), (10.0, True), (10.5, False)])
def test_is_perpendicular(dev, expected):
    for sign in (1, -1):
        assert ev("isPerpendicular", A, polar((50, 20), 90 + sign * dev, 80)) is expected


@pytest.mark.parametrize("angle, expected", [(5.5, True), (6.0, True), (6.5, False), (174.0, True)])
def test_is_parallel_lines(angle, expected):
    assert ev("isParallelLines", A, polar((0, 30), angle, 100)) is expected


@pytest.mark.parametrize("angle, expected", [(4.5, False), (5.5, True), (175.5, False)])
def test_angle_gt_than_five(angle, expected):
    assert ev("angleGtThanFive", A, polar((0, 30), angle, 100)) is expected


@pytest.mark.parametrize("gap, expected", [(0.0, True), (17.0, True), (19.0, False)])
def test_intersects_ordered_radius_and_order(gap, expected):
    # meeting radius 8 + 0.1 * 100 = 18 px; B goes up from near A's right end
    up = Line((100.0 + gap, 0.0), (100.0 + gap, -100.0))
    down = Line((100.0 + gap, 0.0), (100.0 + gap, 100.0))
    assert ev("intersectsOrdered", A, up) is expected
    assert ev("intersectsOrdered", up, A) is False  # exactly one order holds
    assert ev("intersectsOrdered", down, A) is expected
    # a T junction (B meets A's middle) is not an end-to-end meeting
    assert ev("intersectsOrdered", A, Line((50.0, 0.0), (50.0, -100.0))) is False


@pytest.mark.parametrize("d, expected", [(-50.0, True), (17.0, True), (19.0, False)])
def test_positive_intersection(d, expected):
    # B is vertical at x = 50 starting d below A; tolerance r / len = 0.18
    assert ev("positiveIntersection", A, Line((50.0, d), (50.0, d + 100.0))) is expected
    assert ev("positiveIntersection", A, Line((0.0, 10.0), (100.0, 10.0))) is False


@pytest.mark.parametrize("shift, expected", [(5.0, False), (6.0, False), (7.0, True)])
def test_is_diff(shift, expected):
    assert ev("isDiff", A, Line((shift, 0.0), (100.0 + shift, 0.0))) is expected
    assert ev("isDiff", A, Line((100.0, 0.0), (0.0, 0.0))) is False  # reversed copy


@pytest.mark.parametrize("l2, expected", [(51.0, True), (50.0, True), (49.0, False)])
def test_suitable_size_lines(l2, expected):
    assert ev("suitableSize", A, polar((100, 0), 90, l2)) is expected
    assert ev("suitableSize", polar((0, 0), 0, 19), polar((0, 0), 90, 19)) is False


@pytest.mark.parametrize("l2, expected", [(26.0, True), (24.0, False)])
def test_suitable_length(l2, expected):
    assert ev("suitableLength", A, polar((100, 0), 90, l2)) is expected


@pytest.mark.parametrize("l2, expected", [(76.0, True), (75.0, True), (74.0, False)])
def test_similar_length(l2, expected):
    assert ev("similarLength", A, polar((0, 50), 0, l2)) is expected


@pytest.mark.parametrize(
    "d, slide, expected",
    [
        (9.0, 0, False),
        (11.0, 0, True),
        (249.0, 0, True),
        (251.0, 0, False),
        (50.0, 40, True),
        (50.0, 60, False),
    ],
)
def test_suitable_dist_bw_lines(d, slide, expected):
    assert ev("suitableDistBwLines", A, Line((slide, d), (100.0 + slide, d))) is expected


def S(cx=0.0, cy=0.0, a=40.0, b=15.0, angle=0.0, start=0.0, end=360.0):
    return Sector((cx, cy), (a, b), angle, start, end, end - start >= 300)


@pytest.mark.parametrize("angle, expected", [(14.0, True), (16.0, False), (179.0, True)])
def test_is_parallel_sectors(angle, expected):
    assert ev("isParallelSectors", S(), S(cx=100, angle=angle)) is expected
    # round sectors have no orientation
    assert ev("isParallelSectors", S(b=36), S(cx=100, b=36, angle=60)) is True


@pytest.mark.parametrize("dc, expected", [(5.0, False), (7.0, True)])
def test_is_different_sectors(dc, expected):
    assert ev("isDifferentSectors", S(), S(cx=dc)) is expected
    assert ev("isDifferentSectors", S(), S(a=40 * 1.3, b=15)) is True


@pytest.mark.parametrize("b, expected", [(32.4, True), (31.6, False)])
def test_is_round(b, expected):
    assert ev("isRound", S(b=b)) is expected


@pytest.mark.parametrize("a, expected", [(7.5, False), (8.5, True), (399.0, True), (401.0, False)])
def test_suitable_size_sector(a, expected):
    assert ev("suitableSize", S(a=a, b=a / 2)) is expected


@pytest.mark.parametrize("end, expected", [(301.0, True), (299.0, False)])
def test_full_curve(end, expected):
    assert ev("fullCurve", S(start=0.0, end=end)) is expected
    assert ev("fullCurve", S(start=200.0, end=200.0 + end)) is expected


@pytest.mark.parametrize("a2, expected", [(71.0, True), (69.0, False)])
def test_suitable_as_cylinder_sectors(a2, expected):
    assert ev("suitableAsCylinderSectors", S(a=100), S(cx=50, a=a2)) is expected


@pytest.mark.parametrize(
    "dist, off_deg, expected",
    [
        (21.0, 0, True),
        (19.0, 0, False),
        (319.0, 0, True),
        (321.0, 0, False),
        (100.0, 19, True),
        (100.0, 21, False),
    ],
)
def test_suitable_dist_bw_sectors(dist, off_deg, expected):
    r = math.radians(off_deg)
    other = S(cx=dist * math.sin(r), cy=dist * math.cos(r))  # minor axis of S() is +y
    assert ev("suitableDistBwSectors", S(), other) is expected


@pytest.mark.parametrize(
    "b, off_deg, expected",
    [
        (33.0, 90, True),    # round (b >= 0.8 a): wheels side by side, any direction
        (31.0, 90, False),   # just not round: the displacement must follow the minor axis
        (31.0, 19, True),
    ],
)
def test_suitable_dist_bw_sectors_round_first_sector_has_no_axis(b, off_deg, expected):
    r = math.radians(off_deg)
    other = S(cx=100 * math.sin(r), cy=100 * math.cos(r), a=40.0, b=b)
    assert ev("suitableDistBwSectors", S(a=40.0, b=b), other) is expected


@pytest.mark.parametrize(
    "d, expected", [(14.0, False), (16.0, True), (399.0, True), (401.0, False)]
)
def test_sufficient_gap(d, expected):
    assert ev("sufficientGap", Corner((0.0, 0.0)), Corner((0.0, d))) is expected


def cp(p, q):
    return CornerPair(Corner(p), Corner(q))


def test_cpair_routines_read_corner_pairs_as_segments():
    a = cp((0.0, 0.0), (100.0, 0.0))
    up = cp((100.0, 0.0), (100.0, -100.0))
    assert ev("isPerpendicularCpairs", a, up) is True
    assert ev("intersectsOrderedCpairs", a, up) is True
    assert ev("intersectsOrderedCpairs", up, a) is False
    assert ev("isDiffCpairs", a, cp((100.0, 0.0), (0.0, 0.0))) is False
    assert ev("suitablelengthCpairs", a, cp((100.0, 0.0), (100.0, -24.0))) is False
    assert ev("suitablelengthCpairs", a, cp((100.0, 0.0), (100.0, -26.0))) is True


def lstruct(v, e1, e2):
    return LStruct(Line(v, e1), Line(v, e2))


def face(p0, p1, p2, p3):
    return SquareFace(lstruct(p0, p1, p3), lstruct(p2, p1, p3))


SQUARE = face((0.0, 0.0), (100.0, 0.0), (100.0, 100.0), (0.0, 100.0))


@pytest.mark.parametrize("shift, expected", [(0.0, True), (17.0, True), (19.0, False)])
def test_intersects_two_ls_forming_a_square(shift, expected):
    ls1 = lstruct((0.0, 0.0), (100.0, 0.0), (0.0, 100.0))
    ls2 = lstruct((100.0 + shift, 100.0), (shift, 100.0), (100.0 + shift, 0.0))
    assert ev("intersects", ls1, ls2) is expected
    assert ev("intersects", ls1, ls1) is False  # same vertex


def test_cpair_l_intersects():
    c1 = CpairLStruct(cp((0.0, 0.0), (100.0, 0.0)), cp((0.0, 0.0), (0.0, 100.0)))
    c2 = CpairLStruct(cp((100.0, 100.0), (0.0, 100.0)), cp((100.0, 100.0), (100.0, 0.0)))
    far = CpairLStruct(cp((100.0, 130.0), (0.0, 130.0)), cp((100.0, 130.0), (100.0, 30.0)))
    assert ev("cpairLintersects", c1, c2) is True
    assert ev("cpairLintersects", c1, far) is False


APEX = (50.0, -80.0)
TTS = TriangleTwoSides(Line(APEX, (0.0, 0.0)), Line(APEX, (100.0, 0.0)))


@pytest.mark.parametrize("shift, expected", [(0.0, True), (17.0, True), (18.0, False)])
def test_closed_three_sides(shift, expected):
    # radius 8 + 0.1 * min(100, 94.3) = 17.4
    base = Line((shift, 0.0), (100.0 + shift, 0.0))
    assert ev("closedThreeSides", TTS, base) is expected


@pytest.mark.parametrize("height, expected", [(19.0, False), (21.0, True)])
def test_closed_obj_line_needs_area(height, expected):
    tts = TriangleTwoSides(Line((50.0, -height), (0.0, 0.0)), Line((50.0, -height), (100.0, 0.0)))
    assert ev("closedObj", tts, Line((0.0, 0.0), (100.0, 0.0))) is expected


@pytest.mark.parametrize("shift, expected", [(0.0, True), (12.0, True), (14.0, False)])
def test_closed_obj_sector_cone(shift, expected):
    # radius 8 + 0.1 * 50 = 13
    base = S(cx=50.0 + shift, a=50.0, b=15.0)
    assert ev("closedObj", TTS, base) is expected


def test_closed_obj_sector_apex_inside_is_not_a_cone():
    tts = TriangleTwoSides(Line((50.0, -10.0), (0.0, 0.0)), Line((50.0, -10.0), (100.0, 0.0)))
    assert ev("closedObj", tts, S(cx=50.0, a=50.0, b=15.0)) is False


@pytest.mark.parametrize("shift, expected", [(0.0, True), (10.0, True), (12.0, False)])
def test_forms_cylinder(shift, expected):
    cyl = CylLines(Line((0.0, 0.0), (0.0, 100.0)), Line((60.0, 100.0), (60.0, 0.0)))
    cys = CylSectors(
        S(cx=30.0, a=30.0, b=10.0),
        S(cx=30.0 + shift, cy=100.0, a=30.0, b=10.0, start=0.0, end=180.0),
    )
    assert ev("formsCylinder", cyl, cys) is expected
    both_top = CylSectors(S(cx=30.0, a=30.0, b=10.0), S(cx=30.0, a=30.0, b=10.0))
    assert ev("formsCylinder", cyl, both_top) is False


@pytest.mark.parametrize("h, expected", [(100.0, True), (68.0, True), (65.0, False)])
def test_is_square_sides(h, expected):
    assert ev("isSquare", face((0.0, 0.0), (100.0, 0.0), (100.0, h), (0.0, h))) is expected


@pytest.mark.parametrize("skew, expected", [(11.0, True), (13.0, False)])
def test_is_square_angles(skew, expected):
    r = math.radians(90 - skew)
    d = (100 * math.cos(r), 100 * math.sin(r))
    rhombus = face((0.0, 0.0), (100.0, 0.0), (100.0 + d[0], d[1]), d)
    assert ev("isSquare", rhombus) is expected


def wheels(dy=20.0, r=20.0):
    return CylSectors(S(cx=27.0, cy=100.0 + dy, a=r, b=r), S(cx=73.0, cy=100.0 + dy, a=r, b=r))


@pytest.mark.parametrize(
    "dy, expected", [(20.0, True), (29.0, True), (31.0, False), (-11.0, False)]
)
def test_abuts_wheel(dy, expected):
    # centre between -10 and a + 10 = 30 px outside the lower side
    assert ev("abutsWheel", SQUARE, wheels(dy)) is expected


def test_abuts_wheel_needs_one_side_and_two_wheels():
    split = CylSectors(S(cx=50.0, cy=120.0, a=20, b=20), S(cx=120.0, cy=50.0, a=20, b=20))
    assert ev("abutsWheel", SQUARE, split) is False
    same = CylSectors(S(cx=50.0, cy=120.0, a=20, b=20), S(cx=50.0, cy=120.0, a=20, b=20))
    assert ev("abutsWheel", SQUARE, same) is False


BODY = TrainBody(SQUARE, wheels())


def square_at(x, y, s):
    return face((x, y), (x + s, y), (x + s, y + s), (x, y + s))


@pytest.mark.parametrize("gap, expected", [(0.0, True), (9.0, True), (11.0, False)])
def test_abuts_front(gap, expected):
    assert ev("abutsFront", BODY, square_at(100.0 + gap, 40.0, 60.0)) is expected


def test_abuts_front_not_on_the_wheel_side_nor_inside():
    assert ev("abutsFront", BODY, square_at(20.0, 100.0, 60.0)) is False
    assert ev("abutsFront", BODY, square_at(40.0, 40.0, 60.0)) is False


def test_abuts_top():
    front = square_at(100.0, 40.0, 60.0)
    tbf = TrainBodyFront(BODY, front)
    assert ev("abutsTop", tbf, square_at(112.0, 4.0, 36.0)) is True
    assert ev("abutsTop", tbf, square_at(112.0, 4.0 - 11.0, 36.0)) is False  # gap > 10 px
    assert ev("abutsTop", tbf, square_at(160.0, 52.0, 36.0)) is False  # on the front's side


SQC = SquareCorners(
    CpairLStruct(cp((0.0, 0.0), (100.0, 0.0)), cp((0.0, 0.0), (0.0, 100.0))),
    CpairLStruct(cp((100.0, 100.0), (0.0, 100.0)), cp((100.0, 100.0), (100.0, 0.0))),
)


@pytest.mark.parametrize(
    "t, expected",
    [((30.0, -30.0), True), ((8.0, -8.0), True), ((5.0, -5.0), False), ((72.0, -72.0), False)],
)
def test_is_translated(t, expected):
    # shift between 0.1 and 1.0 times the side (100 px)
    ls = lstruct((t[0], t[1]), (100.0 + t[0], t[1]), (t[0], 100.0 + t[1]))
    assert ev("isTranslated", SQC, ls) is expected


def test_is_translated_rejects_a_scaled_copy():
    ls = lstruct((30.0, -30.0), (160.0, -30.0), (30.0, 100.0))
    assert ev("isTranslated", SQC, ls) is False


#: a cube's top face seen from above at a slant: 100 px wide, foreshortened to 50 deep
SQC_SLANT = SquareCorners(
    CpairLStruct(cp((0.0, 0.0), (100.0, 0.0)), cp((0.0, 0.0), (0.0, 50.0))),
    CpairLStruct(cp((100.0, 50.0), (0.0, 50.0)), cp((100.0, 50.0), (100.0, 0.0))),
)


@pytest.mark.parametrize("depth, expected", [(85.0, True), (98.0, True), (110.0, False)])
def test_is_translated_bounds_the_shift_by_the_longest_side(depth, expected):
    # the depth edges (85 px) outgrow the mean side (75 px) of a foreshortened face,
    # never its width (100 px), the cube's edge
    from hmlv.vision.routines.composites_vec import k_is_translated

    ls = lstruct((0.0, depth), (100.0, depth), (0.0, 50.0 + depth))
    assert ev("isTranslated", SQC_SLANT, ls) is expected
    rows = np.asarray(ls.points()).reshape(1, 6)
    fast = k_is_translated(np.asarray(SQC_SLANT.points()).reshape(1, 8), rows, TOL)
    assert bool(fast[0, 0]) is expected


def tex(contrast=10.0, homogeneity=0.5, side=100.0):
    contour = ((0.0, 0.0), (side, 0.0), (side, side), (0.0, side))
    return Texture(contour, {"contrast": contrast, "homogeneity": homogeneity})


def test_forms_cube():
    big = CpairLStruct(cp((5.0, 5.0), (95.0, 5.0)), cp((5.0, 5.0), (5.0, 95.0)))
    small = CpairLStruct(cp((5.0, 5.0), (40.0, 5.0)), cp((5.0, 5.0), (5.0, 40.0)))
    outside = CpairLStruct(cp((5.0, -20.0), (95.0, -20.0)), cp((5.0, -20.0), (5.0, 95.0)))
    assert ev("formsCube", tex(), big) is True
    assert ev("formsCube", big, tex()) is True
    assert ev("formsCube", tex(), small) is False  # 1225 < 0.3 * 10000
    assert ev("formsCube", tex(), outside) is False


@pytest.mark.parametrize(
    "kw, expected",
    [
        ({}, True),
        ({"contrast": 21.0}, False),
        ({"homogeneity": 0.29}, False),
        ({"side": 19.0}, False),
        ({"side": 21.0}, True),
    ],
)
def test_is_texture(kw, expected):
    assert ev("isTexture", tex(**kw)) is expected


def random_lines(rng, n):
    p = rng.uniform(0, 640, size=(n, 2))
    ang = rng.uniform(0, 2 * np.pi, n)
    length = rng.uniform(5, 200, n)
    q = p + length[:, None] * np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return [Line(tuple(a), tuple(b)) for a, b in zip(p, q, strict=True)]


@pytest.mark.parametrize(
    "name", [r.name for r in ROUTINES.values() if r.arg_kinds == ("line", "line")]
)
def test_evaluate_pairs_matches_the_scalar_routine(name):
    rng = np.random.default_rng(7)
    lines = random_lines(rng, 30)
    # add structured pairs so that every routine has true and false cases
    lines += [A, polar((100, 0), -90, 100), polar((0, 30), 2, 100), Line((3, 0), (103, 0))]
    out = evaluate_pairs(name, lines, lines, TOL)
    expect = np.array([[ROUTINES[name].func(a, b, tol=TOL) for b in lines] for a in lines])
    assert out.shape == (34, 34)
    assert np.array_equal(out, expect)
    assert out.any() and not out.all()


def test_evaluate_pairs_loops_composites_and_unary():
    sq2 = square_at(0.0, 0.0, 100.0)
    out = evaluate_pairs(
        "abutsWheel", [SQUARE, sq2, square_at(300.0, 300.0, 50.0)], [wheels()], TOL
    )
    assert out.tolist() == [[True], [True], [False]]
    sec = [S(b=39), S(b=10)]
    assert evaluate_unary("isRound", sec, TOL).tolist() == [True, False]
    assert evaluate_pairs("isParallelSectors", [], sec, TOL).shape == (0, 2)


def test_tolerances_come_from_the_argument():
    loose = dataclasses.replace(TOL, perpendicular_deg=20.0)
    b = polar((50, 20), 75, 80)
    assert ev("isPerpendicular", A, b) is False
    assert ev("isPerpendicular", A, b, tol=loose) is True
    assert evaluate_pairs("isPerpendicular", [A], [b], loose).tolist() == [[True]]
