"""Layer-0 recall on fresh POV-Ray renders, against the projected ground truth.

Scenes are made here with a fixed seed (never the committed samples, never the scenes
the presets were tuned on) and rendered with povray (skipped when it is absent).
Truth and scoring: ``test_render_truth.py``.  What is required:

* initial ``icub`` preset: a visible cube edge is found when one segment lies within
  6 degrees of it, both ends within 6 px of its line and at most 6 px past its ends,
  covering 60 % of it; a visible sphere is found when a *full* sector is centred within
  max(4 px, 0.15 r) of its silhouette's centre, semi-axes within 20 %, and round
  (minor / major >= the preset's ``round_ratio``);
* relaxed ``icub`` preset (active vision, corners on): a visible cube vertex has an
  ``isCorner`` point within 6 px;
* spurious primitives (lines along no cube edge and no sphere outline, sectors far
  from every sphere; cast shadows and the table's far border are the usual ones): at
  most 10 per image in the initial preset (measured at most 5), and the initial preset
  gives fewer lines than the relaxed one;
* ``real`` preset, relaxed (texture on) on the Rubik's-style cube: a texture region
  that passes ``isTexture`` covers 80 % of the cube's projected outline and lies 80 %
  on it (not joined with the cast shadow).

Measured on these renders: edges 15/18 (the misses: the edge between two side faces of
nearly the same shade, and a silhouette broken by a shadow), spheres 4/4, vertices
14/14, faces 0.96 and 0.97.  Over 60 fresh icub and 12 kinect views
(``benchmarks/bench_extract_render.py``): edges 0.91, spheres 0.98, vertices 0.97,
Rubik body edges 0.86, faces 12/12.  With 18 edges one miss moves recall by 0.06, so
the edge threshold here is 0.8.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from hmlv.vision.datasets.povray import find_povray
from hmlv.vision.datasets.render import make_scene, render_view
from hmlv.vision.datasets.scene import Cube, Sphere
from hmlv.vision.extract import extract_layer0
from hmlv.vision.presets import load_preset
from hmlv.vision.routines.composites import is_texture

from .test_render_truth import Score, score_view, view_truth

SEED = 90210
SPURIOUS_MAX = 10


def _povray_or_skip() -> None:
    try:
        find_povray()
    except Exception as error:  # PovrayNotFoundError
        pytest.skip(f"povray is not installed ({error})")


def _icub_views():
    """Front and right views of the first scene with a cube and the first with a sphere
    (4 renders; one scene may serve both, then 2)."""
    rng = np.random.default_rng(SEED)
    wanted = {Cube: None, Sphere: None}
    while any(v is None for v in wanted.values()):
        scene = make_scene("icub", rng)
        for kind in wanted:
            if wanted[kind] is None and any(isinstance(o, kind) for o in scene.objects):
                wanted[kind] = scene
    scenes = list(dict.fromkeys(wanted.values()))
    return [(s, v, render_view(s, v)[0]) for s in scenes for v in ("front", "right")]


@pytest.fixture(scope="module")
def icub_scores():
    _povray_or_skip()
    views = _icub_views()
    initial = load_preset("icub")
    relaxed = load_preset("icub", relaxed=True)
    first, second = Score(), Score()
    for scene, view, image in views:
        truth = view_truth(scene, view)
        first.add(score_view(extract_layer0(image, initial), truth, initial.tolerances.round_ratio))
        second.add(
            score_view(extract_layer0(image, relaxed), truth, relaxed.tolerances.round_ratio)
        )
    return first, second


def test_cube_edges_found_as_segments(icub_scores):
    initial, _ = icub_scores
    assert initial.edges >= 9  # at least one cube seen from two views
    assert initial.ratio("edges_found", "edges") >= 0.8


def test_spheres_found_as_one_full_round_sector(icub_scores):
    initial, _ = icub_scores
    assert initial.spheres >= 2
    assert initial.ratio("spheres_round", "spheres") >= 0.75


def test_cube_vertices_found_as_corners_in_the_relaxed_preset(icub_scores):
    initial, relaxed = icub_scores
    assert relaxed.vertices >= 6
    assert relaxed.ratio("vertices_found", "vertices") >= 0.75
    assert initial.vertices_found == 0  # corners are an active-vision operator only


def test_initial_preset_is_strict(icub_scores):
    initial, relaxed = icub_scores
    assert max(initial.spurious_per_view) <= SPURIOUS_MAX
    assert initial.lines <= relaxed.lines


def _face_cover(layer0, hull: np.ndarray, tolerances) -> float:
    """Best ``min(cover, on_cube)`` over the ``isTexture`` regions: ``cover`` is the share
    of the cube's projected outline the region covers, ``on_cube`` the share of the
    region inside the outline (a region that also takes in the cast shadow or the table
    scores low).  Areas are counted in pixels of the filled polygons."""
    width, height = layer0.size
    outline = np.zeros((height, width), np.uint8)
    cv2.fillPoly(outline, [np.rint(hull).astype(np.int32)], 1)
    best = 0.0
    for tx in layer0.textures.values():
        if not is_texture(tx, tolerances):
            continue
        region = np.zeros_like(outline)
        cv2.fillPoly(region, [np.rint(np.asarray(tx.contour)).astype(np.int32)], 1)
        inter = float(np.count_nonzero(region & outline))
        own = np.count_nonzero(region)
        if own:
            best = max(best, min(inter / np.count_nonzero(outline), inter / own))
    return best


def test_rubik_cube_faces_found_as_texture_regions():
    _povray_or_skip()
    rng = np.random.default_rng(SEED + 1)
    scene = make_scene("kinect", rng)
    preset = load_preset("real", relaxed=True)
    covers = []
    for view in ("view-02", "view-08"):
        image, _ = render_view(scene, view)
        truth = view_truth(scene, view)
        layer0 = extract_layer0(image, preset)
        covers.append(_face_cover(layer0, truth.cube_hulls[0], preset.tolerances))
    assert min(covers) >= 0.8, covers
