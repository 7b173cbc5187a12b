"""Detection on fresh POV-Ray renders: iCub cubes and spheres, the Kinect cube.

Renders new data sets (never the bundled examples) with ``hmlv render`` and runs
``hmlv detect`` with active vision:

* ``--set icub`` (``--scenes`` scenes x front / left / right, model ``icub``): precision
  and recall per view for cube and sphere (thesis Table 4.5), and per-object accuracy,
  an object counting when any of its three views detects it (thesis Table 4.6).  The
  default 108 scenes hold about 108 objects of each class (a scene has 1-3 objects, each
  a cube or a sphere with equal odds), the size of the thesis's test set ("108 objects
  per class, with each object having three views"); on 20 scenes (~20 cubes a view) one
  cube moves a view's figure by 0.05;
* ``--set kinect`` (``--kinect-scenes`` scenes x 11 views, model ``real``): cube P / R.

A detection is a true positive when it has the label of a not yet matched truth object
and box IoU >= 0.5 (most probable detections matched first).  Prints median seconds per
image.  Needs povray.

Usage::

    python benchmarks/bench_detect_render.py [--scenes 108] [--kinect-scenes 3]
        [--seed 9001] [--keep DIR] [--images DIR] [--set icub|kinect|all]

``--keep DIR`` renders into ``DIR/icub`` and ``DIR/kinect`` (each only when its
``truth.json`` is absent, so a second run reuses the set); ``--images DIR`` reuses an
already rendered ``DIR`` and never renders (the render is slow).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

from hmlv.hierarchy.api import detect  # noqa: E402
from hmlv.hierarchy.layermodel import load_model  # noqa: E402
from hmlv.hierarchy.parts import iou  # noqa: E402

HMLV = [sys.executable, "-m", "hmlv.cli"]


def match(objects: list[dict], detections) -> tuple[list[bool], list[bool]]:
    """Greedy matching: (detection is a true positive, truth object is found)."""
    used = [False] * len(objects)
    hit = []
    for d in sorted(detections, key=lambda d: -d.probability):
        best, best_iou = None, 0.5
        for k, o in enumerate(objects):
            if not used[k] and o["label"] == d.label:
                v = iou(d.bbox, o["bbox"])
                if v >= best_iou:
                    best, best_iou = k, v
        if best is not None:
            used[best] = True
        hit.append((d.label, best is not None))
    return hit, used


def _pr(tp: int, nd: int, nt: int) -> str:
    p = f"{tp / nd:.2f}" if nd else "  - "
    r = f"{tp / nt:.2f}" if nt else "  - "
    return f"P {p}  R {r}  ({tp}/{nd} det, {nt} true)"


def run(folder: Path, model_name: str):
    """Detections and seconds per image of every view listed in ``truth.json``."""
    model = load_model(model_name)
    entries = json.loads((folder / "truth.json").read_text())["images"]
    detect(str(folder / entries[0]["image"]), model)          # warm caches once
    out = []
    for e in entries:
        t0 = time.perf_counter()
        result = detect(str(folder / e["image"]), model)
        out.append((e, result.detections, time.perf_counter() - t0))
    return out


def per_view_table(runs, labels) -> list[str]:
    lines = []
    views = sorted({e["view"] for e, _, _ in runs})
    for view in views:
        for label in labels:
            tp = nd = nt = 0
            for e, dets, _ in runs:
                if e["view"] != view:
                    continue
                hit, used = match(e["objects"], dets)
                tp += sum(1 for lab, ok in hit if lab == label and ok)
                nd += sum(1 for lab, _ in hit if lab == label)
                nt += sum(1 for o in e["objects"] if o["label"] == label)
            lines.append(f"  {view:<8} {label:<7} {_pr(tp, nd, nt)}")
    return lines


def per_object_accuracy(runs, labels) -> list[str]:
    """Thesis Table 4.6: a scene's object counts when any of its views finds it."""
    scenes: dict[str, list] = {}
    for e, dets, _ in runs:
        scenes.setdefault(e["image"].rsplit("_", 1)[0], []).append((e, dets))
    lines = []
    for label in labels:
        found = total = 0
        for views in scenes.values():
            n = len(views[0][0]["objects"])
            for k in range(n):
                if views[0][0]["objects"][k]["label"] != label:
                    continue
                total += 1
                found += any(match(e["objects"], d)[1][k] for e, d in views)
        acc = f"{found / total:.2f}" if total else "  - "
        lines.append(f"  per object {label:<7} {acc}  ({found}/{total})")
    return lines


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", type=int, default=108,
                        help="iCub scenes (3 views each; 108 ~ the thesis's 108 objects per class)")
    parser.add_argument("--kinect-scenes", type=int, default=3, help="Kinect scenes (11 views)")
    parser.add_argument("--seed", type=int, default=9001)
    parser.add_argument("--keep", help="render into (or reuse) this directory and keep it")
    parser.add_argument("--images", help="reuse this already rendered directory (no render)")
    parser.add_argument("--set", dest="which", choices=("icub", "kinect", "all"),
                        default="all", help="which data set to run")
    args = parser.parse_args()
    sets = ("icub", "kinect") if args.which == "all" else (args.which,)
    if args.images:
        work = Path(args.images)
        for name in sets:
            if not (work / name / "truth.json").is_file():
                print(f"error: {work / name / 'truth.json'} is absent", file=sys.stderr)
                return 2
    elif shutil.which("povray") is None:
        print("skipped: povray is not installed")
        return 0
    else:
        work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="hmlv-bench-render-"))
    try:
        for name in sets:
            n = args.scenes if name == "icub" else args.kinect_scenes
            if not (work / name / "truth.json").is_file():
                subprocess.run(HMLV + ["render", str(work / name), "--set", name, "-n", str(n),
                                       "--seed", str(args.seed)], check=True,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        if "icub" in sets:
            report_icub(work / "icub")
        if "kinect" in sets:
            report_kinect(work / "kinect")
    finally:
        if not args.keep and not args.images:
            shutil.rmtree(work, ignore_errors=True)
    return 0


def _describe(folder: Path, entries) -> str:
    """Scene count and origin of a rendered set (its seed when truth.json records one)."""
    truth = json.loads((folder / "truth.json").read_text())
    scenes = len({e["image"].rsplit("_", 1)[0] for e, _, _ in entries})
    origin = f"seed {truth['seed']}" if "seed" in truth else str(folder)
    return f"{scenes} scenes, {origin}"


def report_icub(folder: Path) -> None:
    """Per-view and per-object table of an iCub set."""
    icub = run(folder, "icub")
    print(f"icub: {_describe(folder, icub)}, x 3 views, model icub, with AV")
    print("\n".join(per_view_table(icub, ("cube", "sphere"))))
    print("\n".join(per_object_accuracy(icub, ("cube", "sphere"))))
    times = [t for _, _, t in icub]
    print(f"  seconds per image: median {statistics.median(times):.3f}, "
          f"mean {statistics.mean(times):.3f}, max {max(times):.3f}")


def report_kinect(folder: Path) -> None:
    """Cube precision and recall over every view of a Kinect set."""
    kinect = run(folder, "real")
    tp = nd = nt = 0
    for e, dets, _ in kinect:
        hit, used = match(e["objects"], dets)
        tp += sum(ok for _, ok in hit)
        nd += len(hit)
        nt += len(e["objects"])
    times = [t for _, _, t in kinect]
    print(f"kinect: {_describe(folder, kinect)}, x 11 views, model real")
    print(f"  all views cube    {_pr(tp, nd, nt)}")
    print(f"  seconds per image: median {statistics.median(times):.3f}")


if __name__ == "__main__":
    sys.exit(main())
