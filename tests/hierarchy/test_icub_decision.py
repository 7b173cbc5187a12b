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
from hmlv.hierarchy.decision import Detection, final_map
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
