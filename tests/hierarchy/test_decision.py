"""Final decision (MAP over labels of one region), priors and active-vision planning."""

from __future__ import annotations

import pytest

from hmlv.errors import ConfigError
from hmlv.hierarchy.decision import (
    Detection,
    Priors,
    expand_box,
    final_map,
    merge_boxes,
    parse_quadrant_prior,
    plan_active_vision,
    quadrant_box,
    quadrant_of,
)
from hmlv.hierarchy.parts import Part, iou
from hmlv.vision.geometry import Line


def det(label, box, p, prims):
    return Detection(label, box, p, tuple(sorted(prims)), frozenset(prims))


def test_iou():
    assert iou((0, 0, 10, 10), (0, 0, 10, 10)) == 1.0
    assert iou((0, 0, 10, 10), (5, 5, 10, 10)) == pytest.approx(25 / 175)
    assert iou((0, 0, 10, 10), (20, 20, 5, 5)) == 0.0


def test_overlapping_labels_compete_and_the_most_probable_wins():
    tri = det("triangle", (10, 10, 100, 90), 0.71, {"L1", "L2", "L3"})
    cone = det("cone", (10, 10, 100, 100), 0.64, {"L1", "L2", "S1"})
    far = det("square", (300, 300, 50, 50), 0.55, {"L7", "L8", "L9", "L10"})
    out = final_map([cone, far, tri])
    assert [d.label for d in out] == ["triangle", "square"]


def test_whole_object_explains_its_parts_even_when_less_probable():
    body = det("square", (0, 0, 100, 100), 0.80, {"L1", "L2", "L3", "L4"})
    front = det("square", (100, 0, 60, 100), 0.79, {"L5", "L6", "L7", "L8"})
    train = det("train", (0, -60, 160, 200), 0.52, {f"L{i}" for i in range(1, 13)} | {"S1"})
    out = final_map([body, front, train])
    assert [d.label for d in out] == ["train"]


def test_duplicate_atoms_of_one_square_give_one_detection():
    a = det("square", (50, 50, 100, 100), 0.74, {"L1", "L2", "L3", "L4"})
    b = det("square", (51, 50, 99, 101), 0.74, {"L1", "L2", "L3", "L4"})
    assert len(final_map([a, b])) == 1


def test_region_iou_parameter():
    a = det("square", (0, 0, 100, 100), 0.9, {"L1"})
    b = det("triangle", (40, 0, 100, 100), 0.8, {"L2"})   # IoU 60/140 = 0.43
    assert len(final_map([a, b], region_iou=0.5)) == 2
    assert len(final_map([a, b], region_iou=0.4)) == 1


def test_quadrant_prior_parsing():
    assert parse_quadrant_prior("tl=0.7, br=0.1") == {"tl": 0.7, "br": 0.1}
    probs = Priors(quadrants={"tl": 0.7, "br": 0.1}).quadrant_probabilities()
    assert probs["tr"] == pytest.approx(0.1) and probs["bl"] == pytest.approx(0.1)
    assert Priors(quadrants={"tl": 0.7}).favoured_quadrants() == ["tl"]
    for bad in ("xx=0.5", "tl", "tl=abc", "tl=1.5", "tl=0.7,tr=0.6"):
        with pytest.raises(ConfigError):
            parse_quadrant_prior(bad)


def test_quadrants():
    assert quadrant_box("br", (640, 480)) == (320, 240, 320, 240)
    assert quadrant_of((500, 10, 20, 20), (640, 480)) == "tr"


def test_expand_and_merge_boxes():
    assert expand_box((100, 100, 40, 20), 0.5, 10, (640, 480)) == (80, 80, 80, 60)
    assert expand_box((0, 0, 10, 10), 0.0, 48, (640, 480)) == (0, 0, 29, 29)
    # a union larger than both areas together stays two boxes
    assert merge_boxes([(0, 0, 10, 10), (5, 5, 10, 10)]) == [(0, 0, 10, 10), (5, 5, 10, 10)]
    assert merge_boxes([(0, 0, 10, 10), (2, 1, 10, 10), (50, 50, 5, 5)]) == [
        (0, 0, 12, 11), (50, 50, 5, 5)]


def _part(name, x, y):
    return Part(name, "lstruct", Line((x, y), (x + 40, y)), 0.7, (), frozenset([name]))


def test_active_vision_plans():
    size = (640, 480)
    loose = [_part("LS1", 100, 100), _part("LS2", 500, 400)]
    # uniform prior: look around every unexplained part
    rois = plan_active_vision(loose, [], Priors(), size, 0.5, 48)
    assert len(rois) == 2
    # quadrant prior: only the part in the favoured quadrant
    rois = plan_active_vision(loose, [], Priors(quadrants={"tl": 0.7}), size, 0.5, 48)
    assert len(rois) == 1 and rois[0][0] < 320 and rois[0][1] < 240
    # class prior not yet found, no quadrant: the whole image
    rois = plan_active_vision([], [], Priors(classes=("cube",)), size, 0.5, 48)
    assert rois == [(0, 0, 640, 480)]
    # class prior already found and nothing unexplained: no active vision
    found = [det("cube", (0, 0, 50, 50), 0.9, {"L1"})]
    assert plan_active_vision([], found, Priors(classes=("cube",)), size, 0.5, 48) == []
    # a class prior filters parts that cannot become that class
    rois = plan_active_vision(loose, [], Priors(classes=("cube",)), size, 0.5, 48,
                              leads_to=lambda p: {"square"})
    assert rois == [(0, 0, 640, 480)]


def test_unknown_prior_class_is_a_config_error():
    from click.testing import CliRunner

    from hmlv.cli import main

    result = CliRunner().invoke(main, ["detect", "x.png", "--prior-class", "cubes",
                                       "--model", "icub"])
    assert result.exit_code == 2
    assert "prior class 'cubes'" in result.output and "did you mean 'cube'" in result.output


def test_a_square_read_as_a_train_body_is_no_square_even_without_the_train():
    body = det("square", (0, 0, 100, 100), 0.80, {"L1", "L2", "L3", "L4"})
    other = det("square", (300, 0, 100, 100), 0.80, {"L5", "L6", "L7", "L8"})
    # layer 3 read the body with its wheels; layers 4 and 5 found no front, no cab
    cast = Part("SQ1", "cubeface", Line((0.0, 0.0), (100.0, 100.0)), 0.8, ("LS1", "LS2"),
                frozenset(body.primitives), "square", 2)
    wheels = Part("TB1", "tbody", Line((0.0, 0.0), (100.0, 140.0)), 0.7, ("SQ1", "CS1"),
                  frozenset(body.primitives | {"S1", "S2"}), "trainBody", 3)
    assert [d.primitives for d in final_map([body, other], parts=[cast, wheels])] == [
        other.primitives]
    # the square's own cast explains nothing: without the body part both stay
    assert len(final_map([body, other], parts=[cast])) == 2


def test_a_worse_reading_of_one_label_on_more_strokes_does_not_explain_a_better_one():
    good = Detection("train", (0, 0, 160, 150), 0.6, ("TF1", "SQ3"),
                     frozenset({"L1", "L2", "L3", "S1", "S2"}), quality=0.9)
    worse = Detection("train", (0, 0, 240, 150), 0.6, ("TF2", "SQ9"),
                      frozenset({"L1", "L2", "L3", "L9", "S1", "S2"}), quality=0.4)
    assert [d.parts for d in final_map([worse, good])] == [("TF1", "SQ3")]
    # a better graded whole still explains its part
    better = Detection("train", (0, 0, 240, 150), 0.6, ("TF2", "SQ9"),
                       frozenset({"L1", "L2", "L3", "L9", "S1", "S2"}), quality=0.95)
    assert [d.parts for d in final_map([better, good])] == [("TF2", "SQ9")]


def _square_on_train_strokes():
    """A train (body and cab) and a false square read on its strokes: every side a
    re-extracted copy lying along its strokes (the top a segment drawn across two
    offset strokes, 2 px apart; the bottom one across two strokes end to end) but the
    left, which lies on none of them."""
    geometry = {
        "L1": Line((0, 100), (100, 100)), "L2": Line((100, 100), (100, 200)),
        "L3": Line((0, 200), (100, 200)), "L4": Line((0, 100), (0, 200)),
        "L5": Line((100, 100), (160, 100)), "L6": Line((160, 100), (160, 200)),
        "L7": Line((100, 200), (160, 200)),
        # re-extracted copies: the square (40..160) x (100..200) on the train's strokes
        "L8": Line((40, 98), (160, 102)), "L9": Line((160, 101), (160, 199)),
        "L10": Line((41, 100), (41, 200)), "L11": Line((40, 200), (160, 200)),
    }
    train = det("train", (0, 100, 160, 130), 0.49,
                {"L1", "L2", "L3", "L4", "L5", "L6", "L7", "S1", "S2"})
    square = det("square", (40, 98, 120, 102), 0.79, {"L8", "L9", "L11", "L10"})
    return geometry, train, square


def test_a_square_traced_on_a_trains_strokes_is_explained_by_it():
    geometry, train, square = _square_on_train_strokes()
    # by constants alone the square shares no stroke: it beats the train
    assert [d.label for d in final_map([square, train])] == ["square"]
    # its strokes lie along the train's: it is a reading of the train's strokes
    assert [d.label for d in final_map([square, train], constants=geometry)] == ["train"]


def test_a_square_off_the_trains_strokes_is_not_explained_by_it():
    geometry, train, square = _square_on_train_strokes()
    # the square's left side 30 px inside the body, not on any of its strokes: two of
    # four strokes lie along the train's, fewer than three in four
    geometry = dict(geometry, L10=Line((70, 100), (70, 200)),
                    L9=Line((130, 100), (130, 200)))
    assert [d.label for d in final_map([square, train], constants=geometry)] == ["square"]


def test_a_traced_square_outside_the_trains_box_is_not_explained():
    geometry, train, square = _square_on_train_strokes()
    wide = det("square", (40, 98, 160, 102), 0.79, set(square.primitives))
    # 40 px out of the train's box: a reading of its own (here beside the train)
    assert [d.label for d in final_map([wide, train], constants=geometry)] == [
        "square", "train"]


def test_a_triangle_with_two_sides_on_a_trains_strokes_is_explained_by_it():
    geometry, train, _ = _square_on_train_strokes()
    # a sliver read between the body's right side and the cab's bottom, its third
    # side a stroke on none of the train's: two of its three sides are the train's
    geometry = dict(geometry, T1=Line((100, 110), (100, 198)), T2=Line((102, 200), (150, 200)),
                    T3=Line((100, 110), (150, 199)))
    sliver = det("triangle", (100, 110, 50, 90), 0.74, {"T1", "T2", "T3"})
    assert [d.label for d in final_map([sliver, train], constants=geometry)] == ["train"]
    # one side of three on the train's strokes is no majority
    geometry = dict(geometry, T2=Line((110, 190), (150, 190)))
    assert [d.label for d in final_map([sliver, train], constants=geometry)] == [
        "triangle", "train"]


def test_a_reading_on_a_wholes_own_strokes_reaching_past_its_box_is_explained_by_it():
    _, train, _ = _square_on_train_strokes()
    # a cone on one of the train's wheels and two strokes across both wheels, below
    # the train's box: one of its three constants the train's, five sixths of its box
    # inside the train's
    cone = det("cone", (0, 180, 60, 60), 0.65, {"S1", "M1", "M2"})
    assert [d.label for d in final_map([cone, train])] == ["train"]
    # the same reading mostly below the train is an object of its own beside it
    below = det("cone", (0, 215, 60, 60), 0.65, {"S1", "M1", "M2"})
    assert [d.label for d in final_map([below, train])] == ["cone", "train"]


def test_a_rival_on_one_of_a_wholes_strokes_is_explained_by_it():
    _, train, _ = _square_on_train_strokes()
    # a square on the body's left side closed by a line across the wheels: one stroke
    # in four is the train's, it competes for the train's region (IoU 0.7) and lies
    # mostly inside its box; without the rule it would beat the train
    square = det("square", (0, 110, 125, 125), 0.79, {"L4", "M1", "M2", "M3"})
    assert [d.label for d in final_map([square, train])] == ["train"]
    # sharing no stroke, it is the train's rival: the more probable wins
    apart = det("square", (0, 110, 125, 125), 0.79, {"M4", "M1", "M2", "M3"})
    assert [d.label for d in final_map([apart, train])] == ["square"]
    # one stroke in four and a small part of the train's region: an object of its own
    small = det("square", (0, 180, 60, 60), 0.79, {"L4", "M1", "M2", "M3"})
    assert [d.label for d in final_map([small, train])] == ["square", "train"]
