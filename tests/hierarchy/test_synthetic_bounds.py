"""Worst-case cost of the synthetic hierarchy: exact pruning of far pairs, row-vectorised
train routines, and the per-predicate part cap.

The pruned / vectorised routines are checked against the plain loop over every pair
of :func:`hmlv.vision.routines.evaluate_pairs`, on the parts of a grid of trains and of
bundled drawings; the cap is checked on a dense grid of touching squares with wheels,
which without it gives thousands of parts.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hmlv.hierarchy.api import DetectOptions, detect
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.routines import RoutineEvaluator, near_pairs, reach_box
from hmlv.hierarchy.runner import primitive_parts, run_hierarchy
from hmlv.vision import routines as vision_routines
from hmlv.vision.evidence import Layer0
from hmlv.vision.geometry import CylSectors, Line, Sector
from hmlv.vision.presets import load_preset

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "synthetic"

# (routine, first kind, second kind) of every looped contact routine of the synthetic model
CONTACT = [
    ("intersects", "lstruct", "lstruct"),
    ("closedThreeSides", "triangletwosides", "line"),
    ("closedObj", "triangletwosides", "line"),
    ("closedObj", "triangletwosides", "sector"),
    ("formsCylinder", "cylinderLines", "cylinderSectors"),
    ("abutsWheel", "cubeface", "cylinderSectors"),
    ("abutsFront", "tbody", "cubeface"),
    ("abutsTop", "tbfront", "cubeface"),
]


@pytest.fixture(scope="module")
def model():
    return load_model("synthetic")


@pytest.fixture(scope="module")
def tol():
    return load_preset("synthetic", relaxed=False).tolerances


def grid_of_trains(n: int, step: float, jitter: float = 0.0, seed: int = 0) -> Layer0:
    """``n x n`` touching squares (each side its own segment), two wheels under each;
    every coordinate moved by up to ``jitter`` px (uniform)."""
    rng = np.random.default_rng(seed)

    def j(*xy):
        return tuple(float(v) for v in np.asarray(xy) + rng.uniform(-jitter, jitter, 2))

    lines: dict = {}
    r = 0.18 * step
    for i in range(n):
        for k in range(n):
            x0, y0 = 40 + k * step, 40 + i * step
            lines[f"L{len(lines) + 1}"] = Line(j(x0, y0), j(x0 + step - 4, y0))
            lines[f"L{len(lines) + 1}"] = Line(j(x0, y0), j(x0, y0 + step - 4))
            for c in (x0 + 0.25 * step, x0 + 0.75 * step):
                lines[f"S{len(lines) + 1}"] = Sector(j(c, y0 + step + r), (r, r), 0.0)
    return Layer0("grid.png", (640, 480), lines)


def _parts_by_kind(model, layer0, result) -> dict:
    by_kind = primitive_parts(model, layer0)
    for p in result.parts:
        by_kind.setdefault(p.kind, []).append(p)
    return by_kind


def _plain(routine, a, b, tol) -> np.ndarray:
    """Every pair through the scalar routine, a part never paired with itself."""
    out = np.array(vision_routines.evaluate_pairs(routine, [p.geometry for p in a],
                                                  [p.geometry for p in b], tol), dtype=bool)
    for i, p in enumerate(a):
        for j, q in enumerate(b):
            if p is q:
                out[i, j] = False
    return out


def _check_exact(by_kind, tol) -> set:
    holding = set()
    for routine, ka, kb in CONTACT:
        a, b = by_kind.get(ka, [])[:60], by_kind.get(kb, [])[:60]
        if not a or not b:
            continue
        fast = RoutineEvaluator(tol)(routine, [a, b])
        np.testing.assert_array_equal(fast, _plain(routine, a, b, tol), err_msg=routine)
        if fast.any():
            holding.add(routine)
    return holding


@pytest.mark.parametrize("jitter, seed", [(0.0, 0), (3.0, 1), (8.0, 2)])
def test_pruned_routines_equal_the_plain_loop_on_a_grid_of_trains(model, tol, jitter, seed):
    layer0 = grid_of_trains(3, 60.0, jitter, seed)
    result = run_hierarchy(model, layer0, tol)
    holding = _check_exact(_parts_by_kind(model, layer0, result), tol)
    # the comparison is not vacuous: the train routines hold on some pairs (8 px of
    # jitter leaves squares and wheels, but no front squares within the tolerances)
    wanted = {"intersects", "abutsWheel"} | ({"abutsFront", "abutsTop"} if jitter < 5 else set())
    assert wanted <= holding


@pytest.mark.skipif(not EXAMPLES.is_dir(), reason="examples/synthetic is absent")
def test_pruned_routines_equal_the_plain_loop_on_bundled_drawings(model, tol):
    holding = set()
    for name in ("synth_0001.png", "synth_0003.png", "synth_0000.png", "synth_0005.png"):
        res = detect(str(EXAMPLES / name), model, DetectOptions(active_vision=False))
        layer0 = res.layer0
        holding |= _check_exact(_parts_by_kind(model, layer0, res.passes[-1]), tol)
    assert {"intersects", "abutsWheel", "abutsFront", "formsCylinder"} <= holding


def test_reach_box_holds_the_whole_wheel_ellipse():
    # a half arc on top of the circle: its points stay above y = 50, the ellipse does not
    arc = Sector((50.0, 50.0), (10.0, 10.0), 0.0, 180.0, 360.0, False)
    wheels = CylSectors(arc, Sector((80.0, 50.0), (10.0, 10.0), 0.0))
    assert reach_box(arc) == pytest.approx((40.0, 40.0, 60.0, 60.0))
    assert reach_box(wheels) == pytest.approx((40.0, 40.0, 90.0, 60.0))


def test_near_pairs_distance_is_meet_plus_two_abut_plus_relative_size(tol):
    # two 100 px horizontal lines, second one moved right: allowed gap
    # meet_px + 2 abut_px + meet_rel * 100 = 8 + 20 + 10 = 38 px (synthetic tolerances)
    a = [Line((0.0, 0.0), (100.0, 0.0))]
    b = [Line((138.0, 0.0), (238.0, 0.0)), Line((138.5, 0.0), (238.5, 0.0))]
    assert near_pairs(a, b, tol).tolist() == [[True, False]]


def test_dense_grid_of_trains_stays_bounded(model, tol):
    layer0 = grid_of_trains(10, 44.0)           # 200 segments, 200 wheels
    result = run_hierarchy(model, layer0, tol)
    cap = model.manifest.interface.max_parts
    assert cap is not None
    for report in result.layers:
        by_pred: dict[str, int] = {}
        for atom in report.kept:
            pred = atom.split("(")[0]
            by_pred[pred] = by_pred.get(pred, 0) + 1
        assert max(by_pred.values(), default=0) <= cap, report.layer
    # without the cap this grid gives ~4000 parts and ~10 s
    n_outputs = sum(len(layer.spec.outputs) for layer in model.layers)
    assert len(result.parts) <= cap * n_outputs
    kinds = [q.kind for q in result.parts]
    assert max(kinds.count(k) for k in set(kinds)) == cap   # the cap is what binds here
    assert sum(r.n_candidates for r in result.layers if r.layer != "layer1") < 2000


def test_drawn_grid_with_wheels_keeps_every_pass_bounded(model):
    # a 640 x 480 drawing: 21 x 16 crossing strokes and 88 circles, every cell a square
    cv2 = pytest.importorskip("cv2")
    img = np.full((480, 640), 255, np.uint8)
    for x in range(20, 640, 30):
        cv2.line(img, (x, 10), (x, 470), 0, 2)
    for y in range(20, 480, 30):
        cv2.line(img, (10, y), (630, y), 0, 2)
    for x in range(35, 640, 60):
        for y in range(35, 480, 60):
            cv2.circle(img, (x, y), 12, 0, 2)
    res = detect(img, model, DetectOptions(active_vision=True))
    cap = model.manifest.interface.max_parts
    n_outputs = sum(len(layer.spec.outputs) for layer in model.layers)
    assert len(res.layer0.constants) > 150
    for p in res.passes:
        kinds = [q.kind for q in p.parts]
        # each kind is cast from one query predicate of one layer: at most cap parts
        assert max(kinds.count(k) for k in set(kinds)) <= cap
        assert len(p.parts) <= cap * n_outputs
