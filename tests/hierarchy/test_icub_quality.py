"""Part quality (issue 6): graded edge support orders tied parts under the cap and the
cube readings of the final decision.

Hand-built segments and boxes with hand-computed scores; the bundled iCub view checks
that the runner's corner-pair cap keeps the best supported pairs.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from model_copies import copy_model, edit_manifest

from hmlv.errors import ConfigError, ModelError
from hmlv.hierarchy.interface import InterfaceRule, select
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.manifest import load_manifest
from hmlv.vision.routines.quality import (
    box_aspect,
    box_edges,
    box_quality,
    corner_pair_quality,
    edge_support,
    face_angle_deviation,
    face_side_ratio,
    get_quality,
    hidden_corner_depth,
    junction_score,
)
from hmlv.vision.routines.tolerances import Tolerances

REPO = Path(__file__).resolve().parents[2]
TOL = Tolerances(support_px=3.0, support_deg=10.0, meet_px=10.0)


def test_edge_support_counts_overlapping_lines_once_and_ignores_crossing_ones():
    seg = np.array([[0.0, 0.0, 100.0, 0.0], [0.0, 0.0, 0.0, 50.0]])
    lines = np.array([[10.0, 1.0, 50.0, 1.0],      # 10..50 on the first
                      [40.0, -1.0, 70.0, 0.0],     # 40..70: 10 px overlap counted once
                      [90.0, 0.0, 130.0, 0.0],     # 90..100 inside, the rest clipped off
                      [0.0, 60.0, 0.0, 80.0],      # beyond the second segment's end
                      [20.0, 5.0, 60.0, 5.0]])     # parallel but 5 px off: not along it
    assert edge_support(seg, lines, 3.0, 10.0).round(6).tolist() == [0.7, 0.0]
    # 12 degrees off: not along it at a 10 degree tolerance, along it at 15
    tilted = np.array([[0.0, 0.0, 10 * np.cos(np.radians(12)), 10 * np.sin(np.radians(12))]])
    assert edge_support(seg[:1], tilted, 3.0, 10.0)[0] == 0.0
    assert edge_support(seg[:1], tilted, 3.0, 15.0)[0] > 0.0


def test_junction_score_falls_linearly_with_the_distance_to_a_segment_end():
    pts = np.array([[0.0, 0.0], [3.0, 4.0], [20.0, 0.0]])
    lines = np.array([[0.0, 0.0, 40.0, 0.0]])
    # distances 0, 5, 20 to the nearest end (0,0) / (40,0), radius 10
    assert junction_score(pts, lines, 10.0).tolist() == [1.0, 0.5, 0.0]


def test_corner_pair_quality_prefers_an_edge_between_segment_ends():
    lines = np.array([[0.0, 0.0, 60.0, 0.0], [60.0, 0.0, 60.0, 60.0]])
    c1 = np.array([[0.0, 0.0], [20.0, 0.0], [0.0, 0.0]])
    c2 = np.array([[60.0, 0.0], [40.0, 0.0], [60.0, 60.0]])
    q = corner_pair_quality([c1, c2], lines, TOL)
    # a whole edge from end to end; two corners halfway along it (20 px from the ends);
    # the diagonal, whose corners are segment ends but which no segment runs along
    assert q.round(6).tolist() == [1.0, 0.0, 0.0]


def _cube():
    """A box seen from above right: front face, and the back face shifted by (20, -15)."""
    square = np.array([[100.0, 100, 160, 100, 160, 160, 100, 160]])
    ell = np.array([[120.0, 85, 180, 85, 180, 145]])     # back corners of p0, p1, p2
    return square, ell


def _wireframe(square, ell):
    return box_edges(square, ell).reshape(-1, 4)


def test_box_edges_are_the_nine_visible_edges_of_the_box():
    square, ell = _cube()
    edges = {tuple(e) for e in _wireframe(square, ell).round(0).astype(int).tolist()}
    assert len(edges) == 9
    assert (100, 100, 120, 85) in edges and (160, 100, 180, 85) in edges
    assert (160, 160, 180, 145) in edges                 # the three depth edges
    assert (120, 85, 180, 85) in edges and (180, 85, 180, 145) in edges   # the L's arms
    # the hidden eighth corner (100, 160) + (20, -15) lies inside the hull of the seven
    depth = hidden_corner_depth(np.vstack([square, square]), np.vstack([ell, ell]))
    assert depth[0] == pytest.approx(15.0)


def test_box_quality_is_the_supported_share_of_the_nine_edges():
    square, ell = _cube()
    lines = _wireframe(square, ell)
    assert box_quality([square, ell], lines, TOL).tolist() == [1.0]
    # the three depth edges missing (a square and an L of two objects): 6 of 9
    assert box_quality([square, ell], lines[:6], TOL)[0] == pytest.approx(6 / 9)
    # the same L turned so that the eighth corner falls outside the seven: no box
    wrong = np.array([[120.0, 85, 120, 145, 180, 145]])
    assert hidden_corner_depth(np.vstack([square, square]), np.vstack([wrong, wrong]))[0] < -10
    assert box_quality([square, wrong], _wireframe(square, wrong), TOL).tolist() == [0.0]
    # a flat reading: the L is the face's own corners moved by 2 px (< 0.1 * 60 px side)
    flat = np.array([[102.0, 100, 162, 100, 162, 160]])
    assert box_quality([square, flat], _wireframe(square, flat), TOL).tolist() == [0.0]
    # a trapezoid of four corners (opposite sides 100 and 40 px, angles 53 and 127) is no
    # face of a box
    kite = np.array([[100.0, 100, 200, 100, 170, 140, 130, 140]])
    assert face_side_ratio(kite)[0] == pytest.approx(0.4)
    assert face_angle_deviation(kite)[0] < 45
    ell_k = kite.reshape(4, 2)[:3].ravel()[None, :] + np.array([[15.0, -10] * 3])
    assert box_quality([kite, ell_k], _wireframe(kite, ell_k), TOL).tolist() == [0.0]
    # ... and only the face ratio makes it so (its box, 115 x 50 px, is also too wide)
    loose = Tolerances(support_px=3.0, support_deg=10.0, meet_px=10.0, box_face_ratio_min=0.0,
                       box_aspect_max=2.5)
    assert box_aspect(kite, ell_k)[0] == pytest.approx(115 / 50)
    assert box_quality([kite, ell_k], _wireframe(kite, ell_k), loose).tolist() == [1.0]
    assert box_quality([kite, ell_k], _wireframe(kite, ell_k),
                       replace(loose, box_aspect_max=2.2)).tolist() == [0.0]
    # a dart: opposite sides alike enough (ratio 0.67) but a corner 72 degrees off square
    dart = np.array([[100.0, 100, 150, 90, 200, 140, 140, 125]])
    assert face_angle_deviation(dart)[0] > 45
    assert face_side_ratio(dart)[0] >= 0.5
    ell_d = dart.reshape(4, 2)[:3].ravel()[None, :] + np.array([[10.0, -12] * 3])
    assert box_quality([dart, ell_d], _wireframe(dart, ell_d), TOL).tolist() == [0.0]
    wide = Tolerances(support_px=3.0, support_deg=10.0, meet_px=10.0, box_face_angle_deg=90.0)
    assert box_quality([dart, ell_d], _wireframe(dart, ell_d), wide)[0] > 0.5


def test_box_aspect_rejects_readings_no_view_of_a_cube_has():
    # the unit cube's silhouette, orthographic, over many views: never more than
    # sqrt(2) times as wide as high (reached looking along a face diagonal), the bound
    # box_aspect_max leaves a third above for perspective
    rng = np.random.default_rng(5)
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    worst = 0.0
    for _ in range(2000):
        q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        xy = corners @ q[:, :2]
        w, h = np.ptp(xy, axis=0)
        worst = max(worst, w / h, h / w)
    assert 1.3 < worst <= np.sqrt(2) + 1e-9
    face_diagonal = np.array([[1, 1, 0], [0, 0, np.sqrt(2)]]) / np.sqrt(2)
    w, h = np.ptp(corners @ face_diagonal.T, axis=0)
    assert w / h == pytest.approx(np.sqrt(2))
    assert TOL.box_aspect_max == pytest.approx(1.9)
    # a cube read on a tall thin strip (a side face and its shadow): 30 x 80 px
    square = np.array([[100.0, 100, 120, 100, 120, 170, 100, 170]])
    ell = np.array([[110.0, 92, 130, 92, 130, 162]])
    assert box_aspect(square, ell)[0] == pytest.approx(78 / 30)
    lines = _wireframe(square, ell)
    assert box_quality([square, ell], lines, TOL).tolist() == [0.0]
    assert box_quality([square, ell], lines, replace(TOL, box_aspect_max=3.0))[0] == 1.0


def test_icub_preset_takes_an_l_shifted_by_under_a_fifth_of_the_side_for_a_flat_reading():
    from hmlv.vision.presets import load_preset

    icub = load_preset("icub").tolerances
    assert icub.translate_min_rel == pytest.approx(0.2)
    square, _ = _cube()                                  # 60 px sides
    for shift, icub_box in ((9.0, False), (13.0, True)):  # 0.15 and 0.22 of the side
        move = np.array([[shift * 0.8, -shift * 0.6] * 3])
        ell = square.reshape(4, 2)[:3].ravel()[None, :] + move
        lines = _wireframe(square, ell)
        tol = replace(icub, support_px=3.0, support_deg=10.0, meet_px=10.0)
        assert bool(box_quality([square, ell], lines, tol)[0] > 0) is icub_box
        assert box_quality([square, ell], lines, replace(tol, translate_min_rel=0.1))[0] > 0


def test_quality_names_are_checked():
    assert get_quality("edgeSupport").arg_kinds == ("corner", "corner")
    with pytest.raises(ConfigError, match="did you mean 'edgeSupport'"):
        get_quality("edgeSuport")


def test_cap_keeps_the_best_supported_of_tied_parts():
    p = np.full(6, 0.64)
    quality = np.array([0.1, 0.9, 0.0, 0.8, 0.5, 0.85])
    rule = InterfaceRule(max_parts=3, tie=0.05)
    assert select(p, rule, quality=quality).tolist() == [False, True, False, True, False, True]
    # without a tie weight the quality is ignored: grounding order
    assert select(p, InterfaceRule(max_parts=3), quality=quality).tolist() == [
        True, True, True, False, False, False]
    # a probability lead larger than tie * quality gap still wins
    p2 = np.array([0.70, 0.64, 0.64])
    assert select(p2, InterfaceRule(max_parts=1, tie=0.05),
                  quality=np.array([0.0, 1.0, 1.0])).tolist() == [True, False, False]
    # quality never lifts an atom over the threshold: 0.3 < 0.5
    assert select(np.array([0.9, 0.3]), InterfaceRule(tie=1.0),
                  quality=np.array([0.0, 1.0])).tolist() == [True, False]


def test_manifest_reads_quality_tie_and_decision_settings():
    manifest = load_manifest("icub")
    outputs = {o.predicate: o for layer in manifest.layers for o in layer.outputs}
    assert outputs["cornerpair"].quality == "edgeSupport"
    assert outputs["cube"].quality == "boxEdgeSupport"
    assert outputs["lstructure"].quality == ""
    assert manifest.interface.tie > 0
    assert manifest.decision.inside is not None and manifest.decision.min_quality > 0
    assert load_manifest("synthetic").decision.inside is None
    assert manifest.decision.inside_any_label is True
    assert load_manifest("synthetic").decision.inside_any_label is False


def test_a_decision_flag_that_is_no_boolean_fails_with_its_line(tmp_path):
    model = copy_model(tmp_path, "icub")

    def change(data):
        data["decision"]["inside_any_label"] = "false"

    edit_manifest(model, change)
    with pytest.raises(ModelError, match="inside_any_label must be true or false") as info:
        load_manifest(model)
    assert info.value.span is not None and "inside_any_label" in info.value.span.source_line


@pytest.mark.parametrize("where, key", [("interface", "max_part"), ("decision", "min_qualty"),
                                        ("top", "interfaces"),
                                        ("interface", "max_parts_per_regoin"),
                                        ("interface", "region_size"),
                                        ("interface", "region_min_qualty")])
def test_misspelt_manifest_key_fails_with_its_line(tmp_path, where, key):
    model = copy_model(tmp_path, "icub")

    def change(data):
        (data if where == "top" else data[where])[key] = 1

    edit_manifest(model, change)
    with pytest.raises(ModelError, match=f"unknown key '{key}'") as info:
        load_manifest(model)
    span = info.value.span
    assert span is not None and key in span.source_line


def test_unknown_quality_name_fails(tmp_path):
    model = copy_model(tmp_path, "icub")

    def change(data):
        data["layers"][0]["outputs"][1]["quality"] = "edgeSuport"

    edit_manifest(model, change)
    with pytest.raises(ModelError, match="unknown part quality 'edgeSuport'"):
        load_manifest(model)


def test_runner_cap_keeps_the_best_supported_corner_pairs():
    """Bundled view, pass after active vision: more tied corner pairs than the cap; the
    propagated ones are the best graded (none dropped is better than one kept)."""
    path = REPO / "examples" / "icub" / "icub_0000_front.png"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    from hmlv.hierarchy.api import detect
    from hmlv.hierarchy.runner import atom_quality, primitive_parts

    model = load_model("icub")
    # the global cap alone (the per-region cap is tested below)
    # and a cap under the view's number of corner pairs, so that the cap has to choose
    rule = replace(model.manifest.interface, region_cell=None, max_parts_per_region=None,
                   max_parts=80)
    model = replace(model, manifest=replace(model.manifest, interface=rule))
    result = detect(str(path), model)
    problem = result.passes[-1].problems[0]
    report = result.passes[-1].layers[0]
    pairs = problem.candidates["cornerpair"]
    assert len(pairs) > rule.max_parts
    quality = atom_quality(problem, primitive_parts(model, result.layer0), _tolerances())
    offset = 0
    for pred, tuples in problem.candidates.items():
        if pred == "cornerpair":
            break
        offset += len(tuples)
    q = quality[offset:offset + len(pairs)]
    p = np.array([report.marginals[f"cornerpair({','.join(a)})"] for a in pairs])
    score = rule.rank(p, q)
    kept = np.array([f"cornerpair({','.join(a)})" in set(report.kept) for a in pairs])
    assert kept.sum() == rule.max_parts
    passed = p >= rule.min_probability
    assert score[kept].min() >= score[passed & ~kept].max()
    # every supported pair gets through; the first max_parts in grounding order would
    # have cut some of them (the cube's edges found late)
    supported = passed & (q > 0)
    assert kept[supported].all()
    by_order = np.zeros(len(pairs), dtype=bool)
    by_order[np.flatnonzero(passed)[:rule.max_parts]] = True
    assert not by_order[supported].all()


def _tolerances():
    from hmlv.vision.presets import load_preset

    return load_preset("icub").tolerances



def test_manifest_reads_the_per_region_cap(tmp_path):
    rule = load_manifest("icub").interface
    assert rule.per_region and rule.region_cell > 0 and rule.max_parts_per_region >= 1
    assert not load_manifest("synthetic").interface.per_region
    model = copy_model(tmp_path, "icub")

    def change(data):
        data["interface"]["max_parts_per_region"] = 7
        data["interface"]["region_cell"] = 90
        data["interface"]["region_min_quality"] = 0.35
        data["layers"][1]["interface"] = {"max_parts_per_region": 3}

    edit_manifest(model, change)
    manifest = load_manifest(model)
    assert (manifest.interface.region_cell, manifest.interface.max_parts_per_region) == (90.0, 7)
    own = manifest.layers[1].interface
    assert (own.region_cell, own.max_parts_per_region, own.max_parts) == (
        90.0, 3, manifest.interface.max_parts)
    assert manifest.interface.region_min_quality == own.region_min_quality == 0.35

    def bad(data):
        data["interface"]["max_parts_per_region"] = 0

    edit_manifest(model, bad)
    with pytest.raises(ModelError, match="max_parts_per_region must be >= 1") as info:
        load_manifest(model)
    assert info.value.span is not None and "interface" in info.value.span.source_line


@pytest.mark.parametrize("floor", ["manifest", 0.0])
def test_runner_per_region_cap_keeps_each_regions_best_corner_pairs(floor):
    """Bundled view, pass after active vision: besides the image's max_parts best corner
    pairs, every grid cell's max_parts_per_region best of at least region_min_quality are
    propagated, and no other (with the manifest's quality floor and without one)."""
    path = REPO / "examples" / "icub" / "icub_0000_front.png"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    from hmlv.hierarchy.api import detect
    from hmlv.hierarchy.parts import bbox_of
    from hmlv.hierarchy.runner import atom_quality, atom_regions, primitive_parts

    model = load_model("icub")
    rule = model.manifest.interface
    assert rule.per_region and rule.region_min_quality > 0
    if floor != "manifest":
        # a tighter global cap and no floor: the cells' extras must show
        rule = replace(rule, max_parts=15, region_min_quality=floor)
        model = replace(model, manifest=replace(model.manifest, interface=rule))
    result = detect(str(path), model)
    problem = result.passes[-1].problems[0]
    report = result.passes[-1].layers[0]
    atoms = [(pred, args) for pred, tuples in problem.candidates.items() for args in tuples]
    pairs = np.array([pred == "cornerpair" for pred, _ in atoms])
    quality = atom_quality(problem, primitive_parts(model, result.layer0), _tolerances())[pairs]
    names = [f"{pred}({','.join(a)})" for pred, a in atoms if pred == "cornerpair"]
    p = np.array([report.marginals[n] for n in names])
    kept = np.array([n in set(report.kept) for n in names])
    score = rule.rank(p, quality)
    passed = p >= rule.min_probability
    # region of a pair: grid cell of the centre of its two corners' joint box, by hand
    cells = []
    pair_atoms = [x for x in atoms if x[0] == "cornerpair"]
    for _, (a, b) in pair_atoms:
        ax, ay, aw, ah = bbox_of(problem.parts[a].geometry)
        bx, by, bw, bh = bbox_of(problem.parts[b].geometry)
        x0, y0 = min(ax, bx), min(ay, by)
        x1, y1 = max(ax + aw, bx + bw), max(ay + ah, by + bh)
        cells.append((int((y0 + y1) / 2 // rule.region_cell),
                      int((x0 + x1) / 2 // rule.region_cell)))
    _, labels = np.unique(np.array(cells), axis=0, return_inverse=True)
    labels = labels.reshape(-1)
    assert np.array_equal(atom_regions(problem, pair_atoms, rule.region_cell), labels)

    def best(mask, n):
        idx = np.flatnonzero(mask)
        return set(idx[np.argsort(-score[idx], kind="stable")[:n]].tolist())

    expected = best(passed, rule.max_parts)
    supported = passed & (quality >= rule.region_min_quality)
    for cell in np.unique(labels):
        expected |= best(supported & (labels == cell), rule.max_parts_per_region)
    assert set(np.flatnonzero(kept).tolist()) == expected
    if floor == 0.0:
        # the per-region cap propagates pairs the global cap alone drops
        assert kept.sum() > rule.max_parts
    assert kept.sum() <= rule.max_parts + len(np.unique(labels)) * rule.max_parts_per_region
