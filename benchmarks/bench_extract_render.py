"""Layer-0 recall, spurious primitives and time per image on fresh POV-Ray renders.

Usage::

    python benchmarks/bench_extract_render.py [--scenes 20] [--kinect-scenes 4] [--seed 7]

Renders ``--scenes`` icub scenes (front, left, right views) and ``--kinect-scenes``
Rubik's-cube scenes (views 00, 05, 10), runs the ``icub`` / ``real`` presets, initial
and relaxed, and scores them against the ground truth projected with the scenes'
cameras (``tests/vision/test_render_truth.py``: cube edges as segments within 6 px /
6 degrees covering 60 %, cube vertices as corners within 6 px, spheres as one full
round sector centred within max(4 px, 0.15 r); Rubik faces as an ``isTexture`` region
covering 80 % of the cube's outline and lying 80 % on it).  OpenCV runs on one thread; times are
the median wall time of ``extract_layer0`` per 640x480 image.  Needs povray.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import cv2
import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from hmlv.vision.datasets.render import make_scene, render_view  # noqa: E402
from hmlv.vision.extract import extract_layer0  # noqa: E402
from hmlv.vision.presets import load_preset  # noqa: E402
from tests.vision.test_render_recall import _face_cover  # noqa: E402
from tests.vision.test_render_truth import Score, score_view, view_truth  # noqa: E402


def render_set(dataset: str, n: int, seed: int, views: tuple[str, ...]):
    """``[(scene, view, image)]`` for ``n`` fresh scenes."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        scene = make_scene(dataset, rng)
        for view in views:
            out.append((scene, view, render_view(scene, view)[0]))
    return out


def run(images, preset_name: str, relaxed: bool):
    """(Score, median ms, face covers) of one preset column over the images."""
    preset = load_preset(preset_name, relaxed=relaxed)
    extract_layer0(images[0][2], preset)  # warm-up
    total, times, covers = Score(), [], []
    for scene, view, image in images:
        t0 = time.perf_counter()
        layer0 = extract_layer0(image, preset)
        times.append((time.perf_counter() - t0) * 1000.0)
        truth = view_truth(scene, view)
        total.add(score_view(layer0, truth, preset.tolerances.round_ratio))
        if truth.cube_hulls and preset.params.texture.enabled:
            covers.append(_face_cover(layer0, truth.cube_hulls[0], preset.tolerances))
    return total, statistics.median(times), covers


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", type=int, default=20)
    parser.add_argument("--kinect-scenes", type=int, default=4)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    t0 = time.perf_counter()
    icub = render_set("icub", args.scenes, args.seed, ("front", "left", "right"))
    kinect = render_set(
        "kinect", args.kinect_scenes, args.seed + 1, ("view-00", "view-05", "view-10")
    )
    took = time.perf_counter() - t0
    print(f"rendered {len(icub)} icub + {len(kinect)} kinect images in {took:.0f} s")
    print(
        f"{'preset':<14}{'edges':>14}{'vertices':>14}{'spheres':>14}"
        f"{'spur/img':>10}{'max':>5}{'lines/img':>10}{'ms':>7}"
    )
    for relaxed in (False, True):
        s, ms, _ = run(icub, "icub", relaxed)
        name = "icub " + ("relaxed" if relaxed else "initial")
        spur = (s.spurious_lines + s.spurious_sectors) / s.views
        print(
            f"{name:<14}"
            f"{s.edges_found:>5}/{s.edges:<4}{s.ratio('edges_found', 'edges'):>5.3f}"
            f"{s.vertices_found:>5}/{s.vertices:<4}{s.ratio('vertices_found', 'vertices'):>5.3f}"
            f"{s.spheres_round:>5}/{s.spheres:<4}{s.ratio('spheres_round', 'spheres'):>5.3f}"
            f"{spur:>10.2f}{max(s.spurious_per_view):>5}{s.lines / s.views:>10.1f}{ms:>7.1f}"
        )
    if kinect:
        for relaxed in (False, True):
            s, ms, covers = run(kinect, "real", relaxed)
            name = "real " + ("relaxed" if relaxed else "initial")
            faces = sum(c >= 0.8 for c in covers)
            face_text = f"faces {faces}/{len(covers)}" if covers else "texture off"
            print(
                f"{name:<14}edges {s.edges_found}/{s.edges} "
                f"({s.ratio('edges_found', 'edges'):.3f})  vertices {s.vertices_found}/"
                f"{s.vertices} ({s.ratio('vertices_found', 'vertices'):.3f})  {face_text}  "
                f"lines/img {s.lines / s.views:.1f}  {ms:.1f} ms"
            )


if __name__ == "__main__":
    main()
