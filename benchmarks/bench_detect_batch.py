"""Detection over image sets: images per second serially, on -j 2 and on a two-worker Dask
LocalCluster, and the per-image time split into extraction / inference / active vision.

Generates (or reuses with ``--keep DIR``) 200 synthetic line drawings (``hmlv synth``) and 60
rendered iCub views (``hmlv render --set icub -n 20``; needs povray), then for each set:

* runs :func:`hmlv.hierarchy.batch.run_batch` serially (``-j 1``), on two worker processes
  (``-j 2``) and on a LocalCluster of two single-threaded worker processes started here,
  checks that the three give the same JSON, and prints images per second (wall) and the
  ratio to the serial run;
* prints the serial per-image split from the detector's timings: ``layer0`` (extraction),
  ``inference`` (every layer's routines, inference and interface function), ``active
  vision`` (the re-extraction of the regions) and the rest (decision), as the median and
  the mean in milliseconds, with the serial CPU time per image (``time.process_time``,
  less affected by other work on a shared machine than wall time).

The serial runs use the detector made once per batch; the pools and the cluster get it
once per worker.  Forking the pool's workers is included in its figure; the cluster is
started once and its workers first detect four images (compiling their kernels, which a
long-lived cluster does once), then the timed run sends the detector again.

Usage::

    python benchmarks/bench_detect_batch.py [--synthetic 200] [--rendered 20] [--keep DIR]
        [--only synthetic|rendered] [--no-cluster] [--model auto]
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
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from hmlv.hierarchy.batch import collect_images, run_batch  # noqa: E402
from hmlv.hierarchy.choose import make_detector  # noqa: E402
from hmlv.hierarchy.options import DetectOptions  # noqa: E402

HMLV = [sys.executable, "-m", "hmlv.cli"]


def make_sets(root: Path, n_synthetic: int, n_scenes: int, only: str | None) -> dict[str, Path]:
    """The data sets by name (generated when their truth.json is absent)."""
    sets = {}
    if only in (None, "synthetic"):
        folder = root / f"synthetic-{n_synthetic}"
        if not (folder / "truth.json").is_file():
            subprocess.run([*HMLV, "synth", str(folder), "-n", str(n_synthetic), "--seed", "515"],
                           check=True, stdout=subprocess.DEVNULL)
        sets["synthetic"] = folder
    if only in (None, "rendered"):
        if shutil.which("povray") is None:
            print("povray is not installed: no rendered set", file=sys.stderr)
        else:
            folder = root / f"rendered-{n_scenes}"
            if not (folder / "truth.json").is_file():
                subprocess.run([*HMLV, "render", str(folder), "--set", "icub", "-n",
                                str(n_scenes), "--seed", "616"], check=True,
                               stdout=subprocess.DEVNULL)
            sets["rendered"] = folder
    return sets


def split(records) -> dict[str, list[float]]:
    """Per-image seconds by stage from the records' timings."""
    out: dict[str, list[float]] = {"extraction": [], "inference": [], "active vision": [],
                                   "decision": [], "total": []}
    for r in records:
        t = r.timings
        out["extraction"].append(t.get("layer0", 0.0))
        out["inference"].append(t.get("layers", 0.0))
        out["active vision"].append(t.get("active_vision", 0.0))
        out["decision"].append(t.get("decision", 0.0))
        out["total"].append(t.get("total", 0.0))
    return out


def run(images: list[str], detector, **kwargs) -> tuple[float, float, object]:
    """(wall seconds, CPU seconds of this process, batch)."""
    c0, w0 = time.process_time(), time.perf_counter()
    batch = run_batch(images, detector, **kwargs)
    return time.perf_counter() - w0, time.process_time() - c0, batch


def bench_set(name: str, folder: Path, model: str, cluster) -> None:
    images = collect_images([str(folder)])
    detector = make_detector(model, DetectOptions())
    if hasattr(detector, "prepare"):
        detector.prepare()
    run(images[:1], detector)  # compile the kernels once, as a long-lived process has
    wall1, cpu1, serial = run(images, detector, jobs=1)
    reference = json.dumps(serial.to_json())
    n = len(images)
    print(f"\n{name}: {n} images ({folder})")
    print(f"  -j 1: {n / wall1:7.2f} images/s  (wall {1000 * wall1 / n:.0f} ms/image, "
          f"CPU {1000 * cpu1 / n:.0f} ms/image)")
    wall2, _, pooled = run(images, detector, jobs=2)
    same = json.dumps(pooled.to_json()) == reference
    print(f"  -j 2: {n / wall2:7.2f} images/s  x{wall1 / wall2:.2f} of -j 1"
          f"{'' if same else '  (JSON DIFFERS from -j 1)'}")
    if cluster is not None:
        # the workers compile their kernels on their first images, once per cluster
        run(images[:4], detector, scheduler=cluster.scheduler_address)
        wall3, _, clustered = run(images, detector, scheduler=cluster.scheduler_address)
        same = json.dumps(clustered.to_json()) == reference
        print(f"  LocalCluster (2 workers): {n / wall3:7.2f} images/s  x{wall1 / wall3:.2f} of "
              f"-j 1{'' if same else '  (JSON DIFFERS from -j 1)'}")
    stages = split(serial.records)
    print(f"  serial split per image (ms)   {'median':>8} {'mean':>8}")
    for stage, values in stages.items():
        print(f"    {stage:<26} {1000 * statistics.median(values):8.1f} "
              f"{1000 * statistics.fmean(values):8.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--synthetic", type=int, default=200, help="synthetic images")
    parser.add_argument("--rendered", type=int, default=20, help="rendered scenes (x3 views)")
    parser.add_argument("--keep", type=Path, default=None, help="reuse / keep the data sets")
    parser.add_argument("--only", choices=("synthetic", "rendered"), default=None)
    parser.add_argument("--no-cluster", action="store_true", help="skip the LocalCluster run")
    parser.add_argument("--model", default="auto", help="as hmlv detect --model")
    args = parser.parse_args()
    root = args.keep or Path(tempfile.mkdtemp(prefix="hmlv-bench-batch-"))
    sets = make_sets(root, args.synthetic, args.rendered, args.only)
    cluster = None
    if not args.no_cluster:
        try:
            from distributed import LocalCluster
        except ImportError:
            print("dask.distributed is not installed: no LocalCluster run", file=sys.stderr)
        else:
            cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                   dashboard_address=None)
    print(f"cores available: {len(os.sched_getaffinity(0))}; load average "
          f"{os.getloadavg()[0]:.1f}")
    try:
        for name, folder in sets.items():
            bench_set(name, folder, args.model, cluster)
    finally:
        if cluster is not None:
            cluster.close()
        if args.keep is None:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    main()
