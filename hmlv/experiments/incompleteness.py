"""Figure 4.1: recall against the fraction of layer-0 evidence removed at random.

As in thesis §4.3.1, the *initial* image processing is bypassed: each synthetic
image (no noise, no rotation) is drawn by the generator, which also returns its
ideal primitives; those become the layer-0 evidence (segments as ``isLine``, arcs
as ``isSector``), and a fraction of them is removed at random (the same removal for
every configuration).  The hierarchy runs on what is left: :func:`hmlv.detect` with
``layer0=`` the reduced evidence, so active vision works exactly as on an image: regions
of interest around every partial hypothesis (:func:`hmlv.hierarchy.active.plan_rois`),
layer 0 *re-extracted from the image* there with the relaxed parameters, merged, and
the layers run again.
"""

from __future__ import annotations

import json
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .common import ExperimentOptions, ExperimentResult, Progress, detect_set, finish
from .plots import line_plot, new_figure
from .report import markdown_table, write_text
from .thesis import FIGURE_4_1_CLAIMS

__all__ = ["IncompletenessSize", "SIZES", "run_incompleteness", "primitive_layer0",
           "remove_evidence", "detect_with_evidence"]

NAME = "incompleteness"
TITLE = "Incomplete evidence (thesis Figure 4.1)"


@dataclass(frozen=True)
class IncompletenessSize:
    """Fractions of evidence removed, images (two objects each), methods."""

    removed: tuple[float, ...]
    n_images: int
    methods: tuple[str, ...] = ("bp", "mcsat")


SIZES = {
    "default": IncompletenessSize((0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7), 20),
    "quick": IncompletenessSize((0.0, 0.5), 3, ("bp",)),
}

#: active vision first looks at a region again as the first pass would have (the evidence
#: there was removed, not missed by the operators), then harder (the relaxed column);
#: lone primitives seed regions too (RoiOptions.primitives), as most objects leave no part
LOOKS = ("initial", "relaxed")

HEADER = ["method", "active_vision", "removed", "images", "objects", "primitives_kept", "tp",
          "fp", "fn", "precision", "recall", "seconds_per_image", "failures"]


def _sector(arc):
    """A generator arc as a :class:`~hmlv.vision.geometry.Sector` (``a >= b``, angle < 180)."""
    from hmlv.vision.geometry import Sector

    (cx, cy), (a, b), angle, start, end = arc
    if a < b:  # swap the axes: the parameter shifts by -90 degrees
        a, b, angle, start, end = b, a, angle + 90.0, start - 90.0, end - 90.0
    if angle % 360.0 >= 180.0:  # a half turn: the parameter shifts by 180 degrees
        start, end = start + 180.0, end + 180.0
    angle %= 180.0
    shift = (start % 360.0) - start
    extent = end - start
    return Sector((float(cx), float(cy)), (float(a), float(b)), float(angle),
                  start + shift, start + shift + extent, extent >= 300.0)


def primitive_layer0(drawn, name: str):
    """The ideal layer-0 evidence of a generated image (segments and arcs)."""
    from hmlv.vision.evidence import Layer0
    from hmlv.vision.geometry import Line

    height, width = drawn.image.shape[:2]
    lines = [Line((float(p[0]), float(p[1])), (float(q[0]), float(q[1])))
             for p, q in drawn.segments]
    sectors = [_sector(arc) for arc in drawn.arcs]
    return Layer0.from_primitives(name, (width, height), lines=lines, sectors=sectors)


def remove_evidence(layer0, fraction: float, rng: np.random.Generator):
    """``layer0`` with ``round(fraction * n)`` of its constants removed at random."""
    from hmlv.vision.evidence import Layer0

    names = list(layer0.constants)
    drop = set(rng.choice(len(names), size=int(round(fraction * len(names))), replace=False)
               .tolist()) if names else set()
    kept = {"line": [], "sector": [], "corner": [], "texture": []}
    for i, n in enumerate(names):
        if i not in drop:
            g = layer0.constants[n]
            kept[g.kind].append(g)
    return Layer0.from_primitives(layer0.image, layer0.size, lines=kept["line"],
                                  sectors=kept["sector"], corners=kept["corner"],
                                  textures=kept["texture"])


def detect_with_evidence(pixels: np.ndarray, layer0, model, options):
    """:func:`hmlv.detect` starting from given layer-0 evidence instead of image processing.

    The active-vision rounds re-extract the regions of interest from ``pixels``.

    Returns
    -------
    hmlv.hierarchy.api.ImageResult
    """
    from hmlv.hierarchy.api import detect

    return detect(pixels, model, options, layer0=layer0)


def _make_set(folder: Path, n_images: int, seed: int):
    """Draw the images (no noise, no rotation), write them and truth; keep the primitives."""
    from hmlv.vision.datasets.files import write_png
    from hmlv.vision.datasets.synth import SyntheticSpec, draw_synthetic
    from hmlv.vision.datasets.truth import TruthSet, write_truth

    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    spec = SyntheticSpec(rotations=(0.0,))
    classes = spec.classes
    entries, evidence = [], {}
    for k in range(n_images):
        labels = [classes[(2 * k + j) % len(classes)] for j in range(spec.n_objects)]
        drawn = draw_synthetic(spec, rng, labels=labels)
        name = f"incomplete_{k:04d}.png"
        write_png(folder / name, drawn.image)
        entries.append(drawn.truth_entry(name))
        evidence[name] = (drawn.image, primitive_layer0(drawn, name))
    truth = TruthSet(tuple(entries))
    write_truth(folder / "truth.json", truth)
    return truth, evidence


def run_incompleteness(options: ExperimentOptions,
                       size: IncompletenessSize | None = None) -> ExperimentResult:
    """Run the incompleteness experiment into ``options.out``."""
    from hmlv.hierarchy.active import RoiOptions
    from hmlv.hierarchy.api import DetectOptions
    from hmlv.hierarchy.layermodel import load_model

    started = time.perf_counter()
    size = size or SIZES["quick" if options.quick else "default"]
    folder = options.out / "data" / "incomplete"
    truth, evidence = _make_set(folder, size.n_images, options.seed)
    model = load_model("synthetic")
    progress = Progress(len(size.removed) * len(size.methods) * 2 * len(truth.images),
                        options.progress)
    rows = []
    kept_log = {}
    for fraction in size.removed:
        rng = np.random.default_rng([options.seed, round(1000 * fraction)])
        reduced = {name: (pixels, remove_evidence(l0, fraction, rng))
                   for name, (pixels, l0) in evidence.items()}
        kept = sum(len(l0.constants) for _, l0 in reduced.values())
        kept_log[f"{fraction:g}"] = {n: list(l0.constants) for n, (_, l0) in reduced.items()}
        for method in size.methods:
            for av in (False, True):
                opts = DetectOptions(active_vision=av, method=method, seed=options.seed,
                                     looks=LOOKS, rois=RoiOptions(primitives=True))

                def one(path, entry, opts=opts, reduced=reduced):
                    pixels, l0 = reduced[entry.image]
                    return detect_with_evidence(pixels, l0, model, opts)

                run = detect_set(folder, truth, model, opts, progress, detect_one=one,
                                 time_limit=options.image_time_limit,
                                 jobs=options.jobs, scheduler=options.scheduler)
                c = run.evaluate(truth).overall
                rows.append([method, av, fraction, len(truth.images), c.n_truth, kept, c.tp,
                             c.fp, c.fn, c.precision, c.recall,
                             sum(run.seconds) / max(1, len(run.seconds)), len(run.failures)])
    write_text(folder / "kept_primitives.json", json.dumps(kept_log, indent=1) + "\n")
    figure, axes = new_figure(1, width=6.0)
    series = {}
    for method in size.methods:
        for av in (False, True):
            series[f"{method.upper()} AV {'on' if av else 'off'}"] = [
                r[10] for r in rows if r[0] == method and r[1] == av]
    line_plot(axes[0], [100 * f for f in size.removed], series,
              "layer-0 evidence removed (%)", "recall", "recall vs missing evidence")
    table = [[r[0].upper(), "on" if r[1] else "off", f"{100 * r[2]:g} %", r[4], r[5], r[9],
              r[10]] for r in rows]
    md = [f"## {TITLE}", "",
          f"{size.n_images} synthetic images (two objects each, no noise, no rotation), seed "
          f"{options.seed}; layer-0 evidence from the generator's primitives, a fraction "
          "removed at random (`hmlv.detect(..., layer0=...)`).  Active vision (one round) "
          "re-extracts from the image the regions around every partial hypothesis (each "
          "unexplained part and lone primitive, grown to the size of the object it could "
          "belong to), first at the initial thresholds, then with the relaxed column.  "
          "Figure 4.1 prints no numbers; its claims are listed under the table.", "",
          markdown_table(["method", "AV", "removed", "objects", "primitives kept",
                          "precision", "recall"], table),
          "Thesis (Figure 4.1, 190 objects):", ""]
    md += [f"- {claim}" for claim in FIGURE_4_1_CLAIMS]
    md += ["", "hmlv against those claims:", ""] + _checks(rows)
    md += ["", f"![{TITLE}]({NAME}.png)", ""]
    return finish(NAME, TITLE, options, HEADER, rows, "\n".join(md), figure, started)


def _checks(rows) -> list[str]:
    """Bullets comparing the configurations the way Figure 4.1's text does."""
    recall = {(r[0], r[1], r[2]): r[10] for r in rows}
    levels = sorted({r[2] for r in rows})
    methods = sorted({r[0] for r in rows})
    out = []
    for method in methods:
        gains = [recall[(method, True, f)] - recall[(method, False, f)] for f in levels]
        out.append(f"- {method.upper()}: active vision changes recall by "
                   + ", ".join(f"{g:+.2f}" for g in gains)
                   + " (removed " + ", ".join(f"{100 * f:g}" for f in levels) + " %).")
        off = [recall[(method, False, f)] for f in levels]
        falling = all(a >= b for a, b in zip(off, off[1:], strict=False))
        out.append(f"- {method.upper()} without AV: recall "
                   + ("never rises" if falling else "**does not fall monotonically**")
                   + " as evidence is removed.")
    if "bp" in methods and "mcsat" in methods:
        for av in (False, True):
            diff = [recall[("bp", av, f)] - recall[("mcsat", av, f)] for f in levels]
            out.append(f"- BP minus MC-SAT recall, AV {'on' if av else 'off'}: "
                       + ", ".join(f"{d:+.2f}" for d in diff) + " (thesis: BP consistently "
                       "higher).")
    if 0.5 in levels:
        best = recall[("bp", True, 0.5)] if ("bp", True, 0.5) in recall else None
        if best is not None:
            out.append(f"- Issue 7 target, recall >= 0.8 at 50 % removed with AV (BP): "
                       f"{best:.2f}, " + ("met" if best >= 0.8 else "**not met**") + ".")
    return out
