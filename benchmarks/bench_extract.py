"""Median layer-0 extraction time per 640x480 image, initial and relaxed presets.

Usage::

    python benchmarks/bench_extract.py [--images 40] [--preset synthetic] [--seed 1]
                                       [--folder DIR]

Runs OpenCV on one thread (``cv2.setNumThreads(1)``) and prints the median and the
90th percentile wall time per image, and the median CPU time (less sensitive to other
load on the machine), for the initial and the relaxed (active-vision) parameters,
with the ratio of the median wall time to the 30 ms target of issue 5; then the median
CPU time of each stage of :func:`hmlv.vision.extract.extract_layer0` (initial column).
``--folder``: the PNG images of a folder instead of fresh synthetic drawings.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

import cv2
import numpy as np

from hmlv.vision.extract import extract_layer0
from hmlv.vision.presets import load_preset

TARGET_MS = 30.0


def images(n: int, seed: int) -> list[np.ndarray]:
    """Noise-free synthetic drawings from the dataset generator (two objects each)."""
    from hmlv.vision.datasets.synth import SyntheticSpec, draw_synthetic

    rng = np.random.default_rng(seed)
    spec = SyntheticSpec(classes=("square", "triangle", "cone", "cylinder", "train"))
    return [draw_synthetic(spec, rng).image for _ in range(n)]


def bench(imgs: list[np.ndarray], preset_name: str, relaxed: bool):
    """(median wall ms, p90 wall ms, median CPU ms, mean constants per image)."""
    preset = load_preset(preset_name, relaxed=relaxed)
    extract_layer0(imgs[0], preset)  # warm-up
    wall, cpu, counts = [], [], []
    for img in imgs:
        t0, c0 = time.perf_counter(), time.process_time()
        layer0 = extract_layer0(img, preset)
        cpu.append((time.process_time() - c0) * 1000.0)
        wall.append((time.perf_counter() - t0) * 1000.0)
        counts.append(len(layer0.constants))
    wall.sort()
    p90 = wall[int(0.9 * (len(wall) - 1))]
    return statistics.median(wall), p90, statistics.median(cpu), statistics.mean(counts)


def stage_times(imgs: list[np.ndarray], preset_name: str) -> dict[str, float]:
    """Median CPU ms per image of each layer-0 stage (initial column)."""
    from hmlv.vision import extract as x

    preset = load_preset(preset_name)
    p, tol = preset.params, preset.tolerances
    times: dict[str, list[float]] = {}

    def timed(name, fn, *args):
        c0 = time.process_time()
        out = fn(*args)
        times.setdefault(name, []).append((time.process_time() - c0) * 1000.0)
        return out

    for img in imgs:
        view = timed("crop_and_zoom", x.crop_and_zoom, img, None, p.zoom)
        est = timed("estimate_image", x.estimate_image, view.pixels)
        clean = timed("denoise", x.denoise, view.pixels, est, p.pipeline)
        colour = view.pixels if p.pipeline == "scene" and view.pixels.ndim == 3 else None
        maps = timed("edge_maps", x.edge_maps, clean, est, p, colour)
        if p.pipeline == "drawing":
            found = timed("primitives", x.drawing_primitives, maps, est, p, tol, view.zoom)
        else:
            found = timed("primitives", x.scene_primitives, maps, p, view.zoom)
        timed("circle_sectors", x.circle_sectors, maps, est, p, view.zoom)
        timed("corner_points", x.corner_points, maps, found, p, view.zoom)
        timed("textures_of", x.textures_of, clean, maps, found.band, p, view.zoom)
    return {name: statistics.median(v) for name, v in times.items()}


def folder_images(folder: str, n: int) -> list[np.ndarray]:
    """The first ``n`` PNG images of a folder (sorted by name)."""
    from pathlib import Path

    from hmlv.vision.io import load_image

    return [load_image(f) for f in sorted(Path(folder).glob("*.png"))[:n]]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--images", type=int, default=40)
    parser.add_argument("--preset", default="synthetic")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--folder", default=None)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    imgs = folder_images(args.folder, args.images) if args.folder else images(args.images,
                                                                               args.seed)
    print(f"layer-0 extraction, {len(imgs)} images 640x480, preset {args.preset}, 1 thread")
    for relaxed in (False, True):
        med, p90, cpu, n = bench(imgs, args.preset, relaxed)
        label = "relaxed" if relaxed else "initial"
        print(
            f"  {label:8s} median {med:6.1f} ms (CPU {cpu:6.1f} ms)  p90 {p90:6.1f} ms  "
            f"constants/image {n:5.1f}  median/target {med / TARGET_MS:4.2f}"
        )
    stages = stage_times(imgs, args.preset)
    print("  stages (initial, median CPU ms): "
          + ", ".join(f"{name} {ms:.1f}" for name, ms in stages.items()))
    load = os.getloadavg()[0]
    print(f"  load average {load:.1f} on {os.cpu_count()} cores (wall times grow with it)")


if __name__ == "__main__":
    main()
