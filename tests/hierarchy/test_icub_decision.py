"""Per-region part caps and the final decision over competing cube readings (issue 6).

Hand-built probabilities and candidates: the cap must not let the first-grounded
object take every tied slot when regions are given, and two readings of a cube built on
one square of corners (or mostly on the same strokes) compete for one region whatever
their IoU.
"""

from __future__ import annotations

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.hierarchy.decision import DecisionRule, Detection, final_map
from hmlv.hierarchy.interface import InterfaceRule, region_labels, select


def _cube(box, prims, parts, p=0.646, label="cube"):
    return Detection(label, box, p, tuple(parts), frozenset(prims))


def test_tied_cap_without_regions_keeps_grounding_order():
    keep = select(np.full(6, 0.64), InterfaceRule(max_parts=2))
    assert keep.tolist() == [True, True, False, False, False, False]


def test_tied_cap_with_regions_keeps_the_cap_in_every_region():
    # outputs 0-2 in region 0, 3-5 in region 1; 4 is less probable than 3 and 5
    p = np.array([0.64, 0.64, 0.64, 0.64, 0.60, 0.64])
    keep = select(p, InterfaceRule(max_parts=2), regions=np.array([0, 0, 0, 1, 1, 1]))
    assert keep.tolist() == [True, True, False, True, False, True]


def test_regions_do_not_lift_the_threshold():
    # thresh 0.75 * (0.9 - 0.5) = 0.3 but 0.2 < 0.5 floor: dropped in both regions
    p = np.array([0.9, 0.2, 0.9, 0.2])
    keep = select(p, InterfaceRule(max_parts=5), regions=np.array([0, 0, 1, 1]))
    assert keep.tolist() == [True, False, True, False]


def test_region_labels_are_grid_cells_of_box_centres():
    boxes = [(0, 0, 10, 10), (60, 0, 10, 10), (5, 5, 2, 2), (0, 60, 40, 40)]
    labels = region_labels(boxes, 50).tolist()
    # centres (5,5) (65,5) (6,6) (20,80): cells (0,0) (0,1) (0,0) (1,0)
    assert labels[0] == labels[2]
    assert len(set(labels)) == 3
    assert region_labels([], 50).shape == (0,)
    with pytest.raises(ConfigError):
        region_labels(boxes, 0)


def test_two_readings_of_one_square_compete():
    a = _cube((227, 210, 94, 123), list("abcdefghij"), ["SC45", "LS6"], p=0.647)
    b = _cube((205, 263, 110, 70), list("abcdeklmno"), ["SC45", "LS3"], p=0.646)
    assert iou_of(a, b) < 0.5
    assert [d.parts for d in final_map([b, a])] == [("SC45", "LS6")]
    assert len(final_map([b, a], share=None)) == 2          # boxes alone: IoU < 0.5
    # no common part, 5 of 10 strokes shared: at the 0.5 fraction they compete
    d = _cube((205, 263, 110, 70), list("abcdeklmno"), ["SC46", "LS3"], p=0.646)
    assert len(final_map([d, a])) == 1
    assert len(final_map([d, a], share=0.6)) == 2
    # two cubes side by side sharing no part and one stroke both stay
    c = _cube((400, 210, 90, 100), list("pqrstuvwxa"), ["SC7", "LS9"], p=0.645)
    assert len(final_map([a, c])) == 2
    # a sphere on the same square's strokes is another label: not this rule's business
    s = _cube((227, 210, 94, 123), list("abcdefghij"), ["SC45"], p=0.9, label="sphere")
    assert len(final_map([a, s], region_iou=1.1)) == 2


def iou_of(a: Detection, b: Detection) -> float:
    from hmlv.hierarchy.parts import iou

    return iou(a.bbox, b.bbox)


def _graded(box, prims, parts, p, q, rule):
    return Detection("cube", box, p, tuple(parts), frozenset(prims), quality=q, rule=rule)


RULE = DecisionRule(tie=0.2, inside=0.6, min_quality=0.5)


def test_second_reading_inside_an_accepted_cube_is_suppressed():
    whole = _graded((100, 100, 80, 90), "abcdefgh", ["SC1", "LS1"], 0.640, 0.95, RULE)
    # a face-only reading: IoU 40 / 90 < region_iou, no common part, 1 of 6 strokes
    # shared, but its box lies wholly inside the cube's
    face = _graded((100, 100, 80, 40), "aijklm", ["SC2", "LS2"], 0.646, 0.90, RULE)
    assert iou_of(whole, face) < 0.5
    assert [d.parts for d in final_map([face, whole])] == [("SC1", "LS1")]
    # the same two without the model's rule: both stay (boxes alone, no nesting test)
    plain = [Detection(d.label, d.bbox, d.probability, d.parts, d.primitives)
             for d in (face, whole)]
    assert len(final_map(plain)) == 2


def test_two_neighbouring_cubes_stay_two_and_a_box_over_both_loses():
    left = _graded((100, 100, 80, 90), "abcdefgh", ["SC1", "LS1"], 0.640, 0.95, RULE)
    right = _graded((175, 105, 80, 85), "ijklmnop", ["SC2", "LS2"], 0.641, 0.90, RULE)
    # touching boxes: 5 px of 80 overlap, far below the 0.6 nesting fraction
    assert [d.parts for d in final_map([left, right])] == [("SC2", "LS2"), ("SC1", "LS1")]
    # a reading spanning both (square of one, L of the other): its depth edges have no
    # segments, so it grades lower and the two cubes, each mostly inside it, beat it
    span = _graded((100, 100, 155, 90), "abcdmnop", ["SC3", "LS3"], 0.646, 0.55, RULE)
    assert sorted(d.parts for d in final_map([span, left, right])) == [
        ("SC1", "LS1"), ("SC2", "LS2")]


def test_ties_go_to_the_better_supported_reading_and_weak_ones_are_dropped():
    a = _graded((100, 100, 80, 90), "abcdefgh", ["SC1", "LS1"], 0.646, 0.60, RULE)
    b = _graded((104, 98, 78, 92), "abcdefgi", ["SC2", "LS1"], 0.641, 0.95, RULE)
    assert [d.parts for d in final_map([a, b])] == [("SC2", "LS1")]
    # a probability lead of 0.2 * (0.95 - 0.60) = 0.07 or more would win instead
    c = _graded((104, 98, 78, 92), "abcdefgi", ["SC3", "LS1"], 0.646 + 0.08, 0.60, RULE)
    assert [d.parts for d in final_map([b, c])] == [("SC3", "LS1")]
    weak = _graded((300, 100, 80, 90), "qrstuvwx", ["SC9", "LS9"], 0.70, 0.49, RULE)
    assert final_map([weak]) == []
    with pytest.raises(ConfigError):
        DecisionRule(inside=1.5)
    with pytest.raises(ConfigError):
        DecisionRule(min_quality=-0.1)


def test_a_cube_read_on_a_sphere_loses_to_the_sphere_only_with_inside_any_label():
    rule = DecisionRule(tie=0.2, inside=0.6, min_quality=0.5, inside_any_label=True)
    sphere = Detection("sphere", (361, 145, 73, 73), 0.615, ("S1",), frozenset(["S1"]),
                       quality=1.0, rule=rule)
    # a cube reading on the sphere's shading: IoU 0.45, 41 / 47 of its height and all
    # of its width inside the sphere's box (fraction 0.87), ranked 0.646 + 0.2 * 0.586
    shading = _graded((370, 177, 61, 47), "abcdefgh", ["SC8", "LS20"], 0.646, 0.586, rule)
    assert iou_of(sphere, shading) < 0.5
    assert [d.label for d in final_map([shading, sphere])] == ["sphere"]
    # by label alone (the default) the two are no competitors
    assert sorted(d.label for d in final_map([shading, _graded(
        (370, 177, 61, 47), "abcdefgh", ["SC8", "LS20"], 0.646, 0.586, RULE),
        Detection("sphere", (361, 145, 73, 73), 0.615, ("S1",), frozenset(["S1"]),
                  quality=1.0, rule=RULE)])) == ["cube", "sphere"]
    # a well supported cube ranks above the sphere (0.646 + 0.2 * 0.9 > 0.815) and wins
    solid = _graded((370, 177, 61, 47), "abcdefgh", ["SC8", "LS20"], 0.646, 0.9, rule)
    assert [d.label for d in final_map([sphere, solid])] == ["cube"]
    # a cube beside the sphere, 20 of its 61 px wide inside the sphere's box, stays
    beside = _graded((414, 160, 61, 60), "ijklmnop", ["SC9", "LS21"], 0.646, 0.586, rule)
    assert sorted(d.label for d in final_map([beside, sphere])) == ["cube", "sphere"]
