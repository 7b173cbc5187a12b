"""The style-family protocol shared by ``bench_detect.py`` and ``bench_detect_render.py``.

Selects families (``--families``, ``--split``, ``--holdout``), generates each into
its own folder with one seed, runs ``hmlv detect`` on every image, and scores the
detections with hmlv's evaluator (:func:`hmlv.experiments.metrics.evaluate`):
precision and recall per family and per class, and seconds per image (median and
max, wall clock and CPU).  The split and the rules are in
``docs/detection-protocol.md``.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np  # noqa: E402

from hmlv._io import write_text  # noqa: E402
from hmlv.experiments.detections import detections_from_json  # noqa: E402
from hmlv.experiments.metrics import Counts, evaluate  # noqa: E402
from hmlv.vision.datasets import styles  # noqa: E402
from hmlv.vision.datasets.truth import read_truth  # noqa: E402

#: the seed of dev runs unless --seed says otherwise; report runs must name theirs
DEV_SEED = 7001


def add_arguments(parser: argparse.ArgumentParser, per_family: int, model: str) -> None:
    """The protocol's command-line options."""
    parser.add_argument("--families", help="comma-separated families (default: the split's)")
    parser.add_argument("--split", choices=("dev", "report", "all"), default="dev",
                        help="which families when --families is not given [dev]")
    parser.add_argument("--holdout", default="",
                        help="comma-separated families to leave out of the selection")
    parser.add_argument("--n", type=int, default=per_family,
                        help=f"images (drawings) or scenes (renders) per family [{per_family}]")
    parser.add_argument("--seed", type=int, default=None,
                        help=f"generator seed [dev: {DEV_SEED}; report: required, pick a fresh "
                             "one after the last tuning decision]")
    parser.add_argument("--model", default=model,
                        help=f"auto (a model chosen per image), a bundled model or a model folder "
                             f"[{model}]; 'cli' runs "
                             "'hmlv detect DIR --json' with its own default model")
    parser.add_argument("--no-active-vision", action="store_true", help="detect without AV")
    parser.add_argument("--keep", help="generate into (or reuse) this folder and keep it")
    parser.add_argument("--json", dest="json_path", help="also write the figures as JSON here")


def select(args: argparse.Namespace, kind: str) -> tuple[list[str], int]:
    """The chosen family names and the seed (exits with status 2 on a bad selection)."""
    if args.families:
        names = [n.strip() for n in args.families.split(",") if n.strip()]
    else:
        split = None if args.split == "all" else args.split
        names = [f.name for f in styles.families(kind, split)]
    held = {n.strip() for n in args.holdout.split(",") if n.strip()}
    for name in [*names, *held]:
        if name not in styles.FAMILIES or styles.FAMILIES[name].kind != kind:
            sys.exit(f"error: '{name}' is not a {kind} family "
                     f"({', '.join(f.name for f in styles.families(kind))})")
    names = [n for n in names if n not in held]
    if not names:
        sys.exit("error: no family left to run")
    reported = [n for n in names if styles.FAMILIES[n].split == "report"]
    if args.seed is None:
        if reported:
            sys.exit(f"error: report families ({', '.join(reported)}) need --seed: pick a fresh "
                     "seed after the last tuning decision (docs/detection-protocol.md)")
        return names, DEV_SEED
    return names, args.seed


@dataclass
class FamilyRun:
    """The figures of one family."""

    name: str
    split: str
    images: int
    evaluation: object
    wall: list[float] = field(default_factory=list)
    cpu: list[float] = field(default_factory=list)
    models: dict[str, int] = field(default_factory=dict)


def generate(name: str, folder: Path, n: int, seed: int) -> None:
    """Generate ``n`` images or scenes of ``name`` into ``folder`` (reused when present).

    A render family by another generator than POV-Ray makes ``3 n`` single images, as
    many as ``n`` scenes of three views.
    """
    if (folder / "truth.json").is_file():
        return
    chosen = styles.FAMILIES[name]
    if chosen.kind == styles.RENDER and chosen.generator != "povray":
        n *= 3
    rng = np.random.default_rng([seed, _family_index(name)])
    styles.generate_family(name, folder, n, rng)


def _family_index(name: str) -> int:
    return list(styles.FAMILIES).index(name)


def run_family(name: str, folder: Path, model: str, active_vision: bool) -> FamilyRun:
    """Detect on every image of ``folder`` (writing ``folder/detections.json``) and
    evaluate against its ``truth.json``."""
    truth = read_truth(folder / "truth.json")
    family = styles.FAMILIES[name]
    if model == "cli":
        found, wall, cpu, models = _detect_cli(folder, truth, active_vision)
    else:
        found, wall, cpu, models = _detect_inprocess(folder, truth, model, active_vision)
    write_text(folder / "detections.json", json.dumps({"images": found}, indent=1) + "\n")
    evaluation = evaluate(truth, detections_from_json({"images": found}, str(folder)))
    return FamilyRun(name, family.split, len(truth.images), evaluation, wall, cpu, models)


def _detect_inprocess(folder, truth, model_name, active_vision):
    """Detect with one detector made once (``auto`` picks the model per image, as
    ``hmlv detect`` does by default); the time per image includes that choice."""
    from hmlv.hierarchy.choose import make_detector
    from hmlv.hierarchy.options import DetectOptions

    detector = make_detector(model_name, DetectOptions(active_vision=active_vision))
    if hasattr(detector, "prepare"):
        detector.prepare()
    detector(str(folder / truth.images[0].image))   # warm caches, compile once
    found, wall, cpu, models = [], [], [], {}
    for entry in truth.images:
        t0, c0 = time.perf_counter(), time.process_time()
        result = detector(str(folder / entry.image))
        wall.append(time.perf_counter() - t0)
        cpu.append(time.process_time() - c0)
        found.append({"image": entry.image, "detections": result.to_json()["detections"]})
        used = getattr(result, "model", None) or model_name
        models[str(used)] = models.get(str(used), 0) + 1
    return found, wall, cpu, models


def _detect_cli(folder, truth, active_vision):
    """One ``hmlv detect FOLDER --json`` run; time per image is the run's total / images."""
    out = folder / "detections.json"
    args = [sys.executable, "-m", "hmlv.cli", "detect", str(folder), "--json", str(out),
            "--quiet"]
    if not active_vision:
        args.append("--no-active-vision")
    t0 = time.perf_counter()
    before = os.times()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    after = os.times()
    per_image = (time.perf_counter() - t0) / len(truth.images)
    cpu = (after.children_user + after.children_system - before.children_user
           - before.children_system) / len(truth.images)
    records = json.loads(out.read_text())["images"]
    found = [{"image": Path(r["image"]).name, "detections": r["detections"]} for r in records]
    models: dict[str, int] = {}
    for record in records:
        used = str(record.get("model", "default"))
        models[used] = models.get(used, 0) + 1
    return found, [per_image] * len(truth.images), [cpu] * len(truth.images), models


def _pr(counts: Counts) -> str:
    p = f"{counts.precision:.2f}" if counts.n_detections else "  - "
    r = f"{counts.recall:.2f}" if counts.n_truth else "  - "
    return f"P {p} R {r}"


def report(runs: list[FamilyRun], labels: tuple[str, ...], header: str) -> dict:
    """Print the per-family and per-class tables; return the figures as a dict."""
    print(header)
    widths = max(len(r.name) for r in runs)
    head = " ".join(f"{label:>15}" for label in labels)
    print(f"  {'family':<{widths}} {'split':<6} {'img':>4} {'all':>15} {head}"
          f"   s/img median  max (wall; CPU median)")
    total = Counts()
    by_class = {label: Counts() for label in labels}
    figures = {"families": {}}
    for run in runs:
        ev = run.evaluation
        cells = " ".join(f"{_pr(ev.by_class[label]) if label in ev.by_class else '':>15}"
                         for label in labels)
        wall = statistics.median(run.wall)
        print(f"  {run.name:<{widths}} {run.split:<6} {run.images:>4} {_pr(ev.overall):>15} "
              f"{cells}   {wall:.3f} {max(run.wall):.3f} ({statistics.median(run.cpu):.3f})")
        total.add(ev.overall)
        for label in labels:
            if label in ev.by_class:
                by_class[label].add(ev.by_class[label])
        figures["families"][run.name] = {
            "split": run.split, "images": run.images, "overall": ev.overall.to_json(),
            "by_class": {k: v.to_json() for k, v in ev.by_class.items()},
            "seconds_median": wall, "seconds_max": max(run.wall),
            "cpu_seconds_median": statistics.median(run.cpu), "models": run.models}
    cells = " ".join(f"{_pr(by_class[label]):>15}" for label in labels)
    wall = [t for run in runs for t in run.wall]
    print(f"  {'ALL':<{widths}} {'':<6} {sum(r.images for r in runs):>4} {_pr(total):>15} "
          f"{cells}   {statistics.median(wall):.3f} {max(wall):.3f}")
    models = {}
    for run in runs:
        for name, count in run.models.items():
            models[name] = models.get(name, 0) + count
    if models:
        print("  models used: " + ", ".join(f"{k} x{v}" for k, v in sorted(models.items())))
    figures["overall"] = total.to_json()
    figures["by_class"] = {k: v.to_json() for k, v in by_class.items()}
    return figures


def main(kind: str, labels: tuple[str, ...], per_family: int, model: str, doc: str) -> int:
    """Run the protocol for drawing or render families."""
    import shutil
    import tempfile

    parser = argparse.ArgumentParser(description=doc.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_arguments(parser, per_family, model)
    args = parser.parse_args()
    names, seed = select(args, kind)
    if kind == styles.RENDER and shutil.which("povray") is None and any(
            styles.FAMILIES[n].generator == "povray" for n in names):
        print("skipped: povray is not installed")
        return 0
    work = Path(args.keep) if args.keep else Path(tempfile.mkdtemp(prefix="hmlv-bench-"))
    try:
        runs = []
        for name in names:
            folder = work / f"{name}-seed{seed}"
            generate(name, folder, args.n, seed)
            runs.append(run_family(name, folder, args.model, not args.no_active_vision))
        av = "without" if args.no_active_vision else "with"
        figures = report(runs, labels, f"{kind} families, seed {seed}, model {args.model}, "
                                       f"{av} active vision, IoU >= 0.5")
        if args.json_path:
            figures.update(seed=seed, model=args.model, active_vision=not args.no_active_vision)
            write_text(args.json_path, json.dumps(figures, indent=1) + "\n")
    finally:
        if not args.keep:
            shutil.rmtree(work, ignore_errors=True)
    return 0
