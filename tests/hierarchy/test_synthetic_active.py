"""Active vision on synthetic trains: relaxed lines extend or cut old ones, and the
final decision lets a train explain its re-extracted body square."""

from __future__ import annotations

import numpy as np

from hmlv.hierarchy.active import extend_lines
from hmlv.hierarchy.decision import Detection, final_map
from hmlv.vision.evidence import Layer0
from hmlv.vision.geometry import Line
from hmlv.vision.routines.tolerances import Tolerances

TOL = Tolerances(duplicate_angle_deg=4.0, duplicate_px=6.0)


def _layer0(**lines) -> Layer0:
    return Layer0("x.png", (640, 480), {k: Line(*v) for k, v in lines.items()})


def test_longer_duplicate_is_added_beside_the_old_line():
    old = _layer0(L1=((0.0, 0.0), (50.0, 0.0)), L2=((0.0, 10.0), (0.0, 90.0)))
    new = _layer0(L1=((-1.0, 1.0), (80.0, 1.0)), L2=((-1.0, 1.0), (70.0, 1.0)))
    out = extend_lines(old, new, TOL)
    # only the longest extension of L1; old constants unchanged
    assert dict(out.constants) == {**old.constants, "L3": Line((-1.0, 1.0), (80.0, 1.0))}


def test_extension_within_the_duplicate_tolerance_changes_nothing():
    old = _layer0(L1=((0.0, 0.0), (50.0, 0.0)))
    new = _layer0(L1=((-5.0, 0.0), (55.0, 0.0)))   # 5 px longer at each end: same stroke
    assert extend_lines(old, new, TOL) is old


def test_a_whole_line_does_not_swallow_an_old_piece_of_it():
    # L2 is the piece of L1 cut at a junction; the new whole line matches L1 best
    old = _layer0(L1=((0.0, 0.0), (100.0, 0.0)), L2=((0.0, 0.0), (40.0, 0.0)))
    new = _layer0(L1=((0.0, 0.5), (100.0, 0.5)))
    assert extend_lines(old, new, TOL) is old


def test_a_piece_cut_at_a_new_junction_is_added():
    old = _layer0(L1=((0.0, 0.0), (100.0, 0.0)), L7=((200.0, 0.0), (200.0, 50.0)))
    # the closer look sees a stroke ending on L1 at x = 60 and cuts L1 there
    new = _layer0(L1=((0.0, 0.0), (100.0, 0.0)), L2=((60.0, 0.0), (100.0, 0.0)),
                  L3=((60.0, -40.0), (60.0, -1.0)))
    out = extend_lines(old, new, TOL)
    added = {k: g for k, g in out.constants.items() if k not in old.constants}
    assert list(added) == ["L8"]  # numbered after the highest old line; L3 is no piece
    assert added["L8"] == Line((60.0, 0.0), (100.0, 0.0))


def test_a_shorter_duplicate_without_a_junction_is_not_a_piece():
    old = _layer0(L1=((0.0, 0.0), (100.0, 0.0)))
    new = _layer0(L1=((0.0, 0.0), (60.0, 0.0)))   # the relaxed look just lost the rest
    assert extend_lines(old, new, TOL) is old


def _det(label, bbox, p, prims):
    return Detection(label, bbox, p, (), frozenset(prims))


def test_train_explains_a_square_mostly_built_from_its_lines():
    train = _det("train", (30, 260, 190, 210), 0.53,
                 {"L1", "L2", "L3", "L4", "L5", "L6", "L7", "L8", "S1", "S2"})
    # body square: three of its lines are the train's, one is a re-extracted copy
    body = _det("square", (32, 330, 135, 138), 0.79, {"L1", "L2", "L3", "L20"})
    assert [d.label for d in final_map([body, train])] == ["train"]


def test_train_explains_a_triangle_inside_it_on_one_of_its_strokes():
    train = _det("train", (90, 35, 240, 245), 0.50, {"L5", "L6", "L7", "L9", "L16", "S2"})
    tri = _det("triangle", (200, 77, 27, 42), 0.74, {"L16", "L19", "L20"})
    assert [d.label for d in final_map([tri, train])] == ["train"]
    # the same triangle on none of the train's strokes is reported
    alone = _det("triangle", (200, 77, 27, 42), 0.74, {"L30", "L19", "L20"})
    assert [d.label for d in final_map([alone, train])] == ["triangle", "train"]


def test_square_outside_the_train_or_sharing_too_little_stays():
    train = _det("train", (30, 260, 190, 210), 0.53, {"L1", "L2", "L3", "L4", "L5", "L6"})
    beside = _det("square", (300, 300, 100, 100), 0.79, {"L1", "L2", "L3", "L9"})
    little = _det("square", (40, 270, 60, 60), 0.79, {"L1", "L10", "L11", "L12"})
    out = final_map([beside, little, train])
    assert sorted(d.label for d in out) == ["square", "square", "train"]


def test_train_found_with_active_vision_and_explains_its_parts(tmp_path):
    """A fresh noisy train drawing: with active vision the train is found and explains its
    body and front (no square reported there); where the first look missed it, the
    second pass is what recovered it."""
    from hmlv.hierarchy.api import DetectOptions, detect
    from hmlv.hierarchy.parts import iou
    from hmlv.vision.datasets.synth import SyntheticSpec, generate_synthetic_set

    truth = generate_synthetic_set(tmp_path, 6, np.random.default_rng(2),
                                   SyntheticSpec(classes=("train",), n_objects=1,
                                                 noise="sp-0.01"))
    entry = truth.images[3]
    box = entry.objects[0].bbox
    image = str(tmp_path / entry.image)
    first = detect(image, "synthetic", DetectOptions(active_vision=False))
    looked = detect(image, "synthetic", DetectOptions(active_vision=True))

    def trains(result):
        return [d for d in result.detections if d.label == "train" and iou(d.bbox, box) >= 0.5]

    assert trains(looked)
    assert not [d for d in looked.detections if d.label == "square" and iou(d.bbox, box) > 0.1]
    if not trains(first):
        assert len(looked.passes) == 2
