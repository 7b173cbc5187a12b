"""Detection benchmark: time per image and precision / recall of ``hmlv detect``.

Generates fresh data sets (never the bundled examples, never a tuning set):

* ``hmlv synth`` -n N (default 100) images at 1 % salt-and-pepper noise, all five
  synthetic classes, scored with and without active vision (thesis Table 4.3);
* ``hmlv render --set icub`` scenes, scored per view (front / left / right) for
  cube and sphere (thesis Table 4.5); skipped when povray is missing.

Prints the median and mean seconds per 640x480 image with active vision (target
<= 0.5 s on one core, aim 0.1 s), and P / R tables.  A detection is a true
positive when it has the label of an unmatched truth object and IoU >= 0.5.

Usage::

    python benchmarks/bench_detect.py [--n 100] [--scenes 20] [--seed 7001] [--keep DIR]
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

from hmlv.hierarchy.api import DetectOptions, detect  # noqa: E402
from hmlv.hierarchy.layermodel import load_model  # noqa: E402
from hmlv.hierarchy.parts import iou  # noqa: E402

HMLV = [sys.executable, "-m", "hmlv.cli"]


def _run(args: list[str]) -> None:
    subprocess.run(HMLV + args, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def score(truth: list[dict], found: list[list], labels=None) -> dict[str, tuple[int, int, int]]:
    """Per label ``(true positives, detections, truth objects)``."""
    counts: dict[str, list[int]] = {}
    for objects, detections in zip(truth, found, strict=True):
        used = [False] * len(objects)
        for d in sorted(detections, key=lambda d: -d.probability):
            c = counts.setdefault(d.label, [0, 0, 0])
            c[1] += 1
            best, best_iou = None, 0.5
            for k, o in enumerate(objects):
                if not used[k] and o["label"] == d.label:
                    v = iou(d.bbox, o["bbox"])
                    if v >= best_iou:
                        best, best_iou = k, v
            if best is not None:
                used[best] = True
                c[0] += 1
        for o in objects:
            counts.setdefault(o["label"], [0, 0, 0])[2] += 1
    if labels is not None:
        counts = {k: v for k, v in counts.items() if k in labels}
    return {k: tuple(v) for k, v in sorted(counts.items())}


def _pr(tp: int, nd: int, nt: int) -> str:
    p = f"{tp / nd:.2f}" if nd else "  - "
    r = f"{tp / nt:.2f}" if nt else "  - "
    return f"P {p}  R {r}  ({tp}/{nd} det, {nt} true)"


def _total(counts: dict) -> tuple[int, int, int]:
    return tuple(sum(v[i] for v in counts.values()) for i in range(3))


def run_set(folder: Path, model, options: DetectOptions):
    entries = json.loads((folder / "truth.json").read_text())["images"]
    found, times = [], []
    for e in entries:
        t0 = time.perf_counter()
        result = detect(str(folder / e["image"]), model, options)
        times.append(time.perf_counter() - t0)
        found.append(result.detections)
    return entries, found, times


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--n", type=int, default=100, help="synthetic images")
    parser.add_argument("--scenes", type=int, default=20, help="rendered iCub scenes")
    parser.add_argument("--seed", type=int, default=7001)
    parser.add_argument("--keep", help="keep the generated images here")
    args = parser.parse_args()
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="hmlv-bench-"))
    try:
        synth = work / "synth"
        if not (synth / "truth.json").is_file():
            _run(["synth", str(synth), "-n", str(args.n), "--seed", str(args.seed),
                  "--noise", "sp-0.01", "--classes", "square,triangle,cone,cylinder,train"])
        model = load_model("synthetic")
        detect(str(next(synth.glob("*.png"))), model)   # compile numba kernels once
        print(f"synthetic: {args.n} images, 1% salt-and-pepper, seed {args.seed}")
        rows = {}
        for av in (False, True):
            entries, found, times = run_set(synth, model, DetectOptions(active_vision=av))
            counts = score([e["objects"] for e in entries], found)
            rows[av] = counts
            name = "with AV" if av else "without AV"
            print(f"  {name:<11} all      {_pr(*_total(counts))}")
            for label, c in counts.items():
                print(f"  {'':<11} {label:<8} {_pr(*c)}")
            print(f"  {'':<11} time per image: median {statistics.median(times):.3f} s, "
                  f"mean {statistics.mean(times):.3f} s, max {max(times):.3f} s")
        r_av = _total(rows[True])
        r_no = _total(rows[False])
        print(f"  recall with AV {r_av[0] / max(1, r_av[2]):.3f} vs without "
              f"{r_no[0] / max(1, r_no[2]):.3f}")
        if args.scenes <= 0:
            print("icub: skipped (--scenes 0)")
            return 0
        if shutil.which("povray") is None:
            print("icub: skipped (povray is not installed)")
            return 0
        icub = work / "icub"
        if not (icub / "truth.json").is_file():
            _run(["render", str(icub), "--set", "icub", "-n", str(args.scenes),
                  "--seed", str(args.seed)])
        model = load_model("icub")
        entries, found, times = run_set(icub, model, DetectOptions())
        print(f"icub (rendered): {args.scenes} scenes x 3 views, with AV")
        for view in ("front", "left", "right"):
            picked = [k for k, e in enumerate(entries) if e.get("view") == view]
            counts = score([entries[k]["objects"] for k in picked], [found[k] for k in picked],
                           labels={"cube", "sphere"})
            for label, c in counts.items():
                print(f"  {view:<6} {label:<7} {_pr(*c)}")
        print(f"  time per image: median {statistics.median(times):.3f} s, "
              f"mean {statistics.mean(times):.3f} s")
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
