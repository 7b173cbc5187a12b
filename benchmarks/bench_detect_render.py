"""Detection on rendered style families (cubes and spheres), and the iCub / Kinect sets.

**Style families** (the default; ``docs/detection-protocol.md``): each chosen render
family is generated fresh (``hmlv render --style NAME``, POV-Ray scenes of three
views; ``mpl-solids`` by the matplotlib generator) into its own folder with one
seed, ``hmlv detect --model icub`` runs on every image and hmlv's evaluator scores
it.  Prints P / R per family and per class (cube, sphere), and seconds per
640x480 image (median, max; wall, and CPU in brackets).  ``--split``,
``--families``, ``--holdout``, ``--seed``, ``--model`` as in ``bench_detect.py``;
``--n`` counts scenes (3 images each).

**The iCub and Kinect sets** (``--set icub|kinect|all``): ``hmlv render`` sets scored
as the thesis does:

* ``--set icub`` (``--scenes`` scenes x front / left / right, model ``icub``): precision
  and recall per view for cube and sphere (thesis Table 4.5), and per-object accuracy,
  an object counting when any of its three views detects it (thesis Table 4.6).  The
  default 108 scenes hold about 108 objects of each class (a scene has 1-3 objects, each
  a cube or a sphere with equal odds), the size of the thesis's test set ("108 objects
  per class, with each object having three views"); on 20 scenes (~20 cubes a view) one
  cube moves a view's figure by 0.05;
* ``--set kinect`` (``--kinect-scenes`` scenes x 11 views, model ``real``): cube P / R.

Usage::

    python benchmarks/bench_detect_render.py [--split dev|report|all] [--families LIST]
        [--holdout LIST] [--n 7] [--seed S] [--model icub|cli|DIR] [--keep DIR]
    python benchmarks/bench_detect_render.py --set icub|kinect|all [--scenes 108]
        [--kinect-scenes 3] [--seed 9001] [--keep DIR] [--images DIR]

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

from hmlv.experiments.detections import detections_from_json  # noqa: E402
from hmlv.experiments.metrics import Counts, evaluate  # noqa: E402
from hmlv.hierarchy.api import detect  # noqa: E402
from hmlv.hierarchy.layermodel import load_model  # noqa: E402
from hmlv.vision.datasets.truth import TruthSet, read_truth  # noqa: E402

HMLV = [sys.executable, "-m", "hmlv.cli"]


def _pr(counts: Counts) -> str:
    p = f"{counts.precision:.2f}" if counts.n_detections else "  - "
    r = f"{counts.recall:.2f}" if counts.n_truth else "  - "
    return f"P {p}  R {r}  ({counts.tp}/{counts.n_detections} det, {counts.n_truth} true)"


def run(folder: Path, model_name: str):
    """Truth, detections (a DetectionSet) and seconds per image of every listed view."""
    model = load_model(model_name)
    truth = read_truth(folder / "truth.json")
    detect(str(folder / truth.images[0].image), model)          # warm caches once
    found, times = [], []
    for entry in truth.images:
        t0 = time.perf_counter()
        result = detect(str(folder / entry.image), model)
        times.append(time.perf_counter() - t0)
        found.append({"image": entry.image, "detections": result.to_json()["detections"]})
    return truth, detections_from_json({"images": found}, str(folder)), times


def per_view_table(truth, found, labels) -> list[str]:
    """Per view and class P / R, by hmlv's evaluator on each view's images."""
    lines = []
    for view in sorted({e.view for e in truth.images}):
        picked = TruthSet(tuple(e for e in truth.images if e.view == view))
        names = {e.image for e in picked.images}
        subset = type(found)(tuple(d for d in found.images if d.image in names), found.source)
        by_class = evaluate(picked, subset).by_class
        for label in labels:
            lines.append(f"  {view:<8} {label:<7} {_pr(by_class.get(label, Counts()))}")
    return lines


def per_object_accuracy(truth, found, labels) -> list[str]:
    """Thesis Table 4.6: a scene's object counts when any of its views finds it."""
    by_object = evaluate(truth, found).by_object
    lines = []
    for label in labels:
        group = by_object.get(label)
        if group is None or not group.total:
            lines.append(f"  per object {label:<7}   -   (0/0)")
        else:
            lines.append(f"  per object {label:<7} {group.accuracy:.2f}  "
                         f"({group.detected}/{group.total})")
    return lines


def main() -> int:
    """Run the style-family protocol, or the iCub / Kinect sets with ``--set``."""
    if not any(arg == "--set" or arg.startswith("--set=") for arg in sys.argv[1:]):
        sys.path.insert(0, str(Path(__file__).resolve().parent))
        from detect_protocol import main as protocol

        from hmlv.vision.datasets.styles import RENDER

        return protocol(RENDER, ("cube", "sphere"), 7, "auto", __doc__)
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", type=int, default=108,
                        help="iCub scenes (3 views each; 108 ~ the thesis's 108 objects per class)")
    parser.add_argument("--kinect-scenes", type=int, default=3, help="Kinect scenes (11 views)")
    parser.add_argument("--seed", type=int, default=9001)
    parser.add_argument("--keep", help="render into (or reuse) this directory and keep it")
    parser.add_argument("--images", help="reuse this already rendered directory (no render)")
    parser.add_argument("--set", dest="which", choices=("icub", "kinect", "all"),
                        required=True, help="which data set to run")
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


def _describe(folder: Path, truth) -> str:
    """Scene count and origin of a rendered set (its seed when truth.json records one)."""
    raw = json.loads((folder / "truth.json").read_text())
    scenes = len({e.image.rsplit("_", 1)[0] for e in truth.images})
    origin = f"seed {raw['seed']}" if "seed" in raw else str(folder)
    return f"{scenes} scenes, {origin}"


def report_icub(folder: Path) -> None:
    """Per-view and per-object table of an iCub set."""
    truth, found, times = run(folder, "icub")
    print(f"icub: {_describe(folder, truth)}, x 3 views, model icub, with AV")
    print("\n".join(per_view_table(truth, found, ("cube", "sphere"))))
    print("\n".join(per_object_accuracy(truth, found, ("cube", "sphere"))))
    print(f"  seconds per image: median {statistics.median(times):.3f}, "
          f"mean {statistics.mean(times):.3f}, max {max(times):.3f}")


def report_kinect(folder: Path) -> None:
    """Cube precision and recall over every view of a Kinect set."""
    truth, found, times = run(folder, "real")
    overall = evaluate(truth, found).overall
    print(f"kinect: {_describe(folder, truth)}, x 11 views, model real")
    print(f"  all views cube    {_pr(overall)}")
    print(f"  seconds per image: median {statistics.median(times):.3f}, "
          f"max {max(times):.3f}")


if __name__ == "__main__":
    sys.exit(main())
