"""Figure 4.2: precision and recall against salt-and-pepper noise, BP and MC-SAT, AV on/off.

One synthetic set per noise level (square, triangle, cone, cylinder; two objects per
image; five rotations), the same images for every configuration.  As in the thesis,
MC-SAT is not run at the largest level (7 %).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from .common import (
    ExperimentOptions,
    ExperimentResult,
    Progress,
    detect_set,
    finish,
    synthetic_set,
)
from .plots import line_plot, new_figure
from .report import fmt, markdown_table
from .thesis import FIGURE_4_2_CLAIMS

__all__ = ["NoiseSize", "run_noise", "SIZES"]

NAME = "noise"
TITLE = "Noise (thesis Figure 4.2)"


@dataclass(frozen=True)
class NoiseSize:
    """How big the noise experiment is.

    Parameters
    ----------
    levels : tuple of float
        Salt-and-pepper fractions.
    n_images : int
        Images per level (two objects each).
    methods : tuple of str
        Inference algorithms.
    mcsat_max_level : float
        Largest level MC-SAT is run at.
    """

    levels: tuple[float, ...]
    n_images: int
    methods: tuple[str, ...] = ("bp", "mcsat")
    mcsat_max_level: float = 0.05


SIZES = {
    "default": NoiseSize((0.0, 0.01, 0.02, 0.03, 0.05, 0.07), 10),
    "quick": NoiseSize((0.0, 0.02), 2),
}

#: active vision of this experiment: regions around every unexplained part and lone
#: primitive, median-filtered when noisy, looked at again at the first pass's thresholds,
#: then for curves with the lines found so far erased, then more sensitively, then with
#: the relaxed column (hmlv.hierarchy.active.look_harder)
LOOKS = ("initial", "curves", "sensitive", "relaxed")

HEADER = ["method", "active_vision", "noise", "images", "objects", "tp", "fp", "fn",
          "precision", "recall", "seconds_per_image", "failures"]


def _noise_name(level: float) -> str:
    return "none" if level == 0 else f"sp-{level:g}"


def run_noise(options: ExperimentOptions, size: NoiseSize | None = None) -> ExperimentResult:
    """Run the noise experiment into ``options.out``."""
    from hmlv.hierarchy.active import RoiOptions
    from hmlv.hierarchy.api import DetectOptions
    from hmlv.hierarchy.layermodel import load_model

    started = time.perf_counter()
    size = size or SIZES["quick" if options.quick else "default"]
    model = load_model("synthetic")
    configs = [(m, av, level) for level in size.levels for m in size.methods
               for av in (False, True) if m == "bp" or level <= size.mcsat_max_level]
    progress = Progress(len(configs) * size.n_images, options.progress)
    rows = []
    for level in size.levels:
        folder = options.out / "data" / f"noise-{_noise_name(level)}"
        truth = synthetic_set(folder, size.n_images, options.seed + 1000 * round(level * 1000),
                              _noise_name(level))
        for method, av, lv in configs:
            if lv != level:
                continue
            run = detect_set(folder, truth, model,
                             DetectOptions(active_vision=av, method=method, seed=options.seed,
                                           looks=LOOKS, rois=RoiOptions(primitives=True)),
                             progress, time_limit=options.image_time_limit,
                             jobs=options.jobs, scheduler=options.scheduler)
            ev = run.evaluate(truth)
            c = ev.overall
            rows.append([method, av, level, len(truth.images), c.n_truth, c.tp, c.fp, c.fn,
                         c.precision, c.recall, sum(run.seconds) / max(1, len(run.seconds)),
                         len(run.failures)])
    figure, axes = new_figure(2)
    for ax, metric in zip(axes, ("precision", "recall"), strict=True):
        series = {}
        for method in size.methods:
            for av in (False, True):
                pts = {r[2]: r[HEADER.index(metric)] for r in rows if r[0] == method and r[1] == av}
                series[f"{method.upper()} AV {'on' if av else 'off'}"] = [
                    pts.get(level) for level in size.levels]
        line_plot(ax, [100 * v for v in size.levels], series, "salt-and-pepper noise (%)",
                  metric, f"{metric} vs noise")
    table_rows = [[r[0].upper(), "on" if r[1] else "off", f"{100 * r[2]:g} %", r[4], r[8], r[9],
                   r[10]] for r in rows]
    md = [f"## {TITLE}", "",
          f"{size.n_images} synthetic images (two objects each) per noise level, seed "
          f"{options.seed}; IoU >= 0.5.  Active vision looks at regions around every "
          "unexplained part and lone primitive, median-filtered where the region holds "
          "impulse noise, first at the initial thresholds, then for ellipses with the lines "
          "found so far erased (a half-ellipse is otherwise fitted together with the ends "
          "of the lines touching it), then at more sensitive thresholds, then with the "
          "relaxed column.  The thesis's Figure 4.2 prints no numbers; its "
          "claims are listed under the table.", "",
          markdown_table(["method", "AV", "noise", "objects", "precision", "recall",
                          "s/image"], table_rows),
          "Thesis (Figure 4.2, 190 objects):", ""]
    md += [f"- {claim}" for claim in FIGURE_4_2_CLAIMS]
    md += ["", "hmlv against those claims:", ""] + _checks(rows) + ["", f"![{TITLE}]({NAME}.png)",
                                                                     ""]
    return finish(NAME, TITLE, options, HEADER, rows, "\n".join(md), figure, started)


def _checks(rows) -> list[str]:
    out = []
    for method in sorted({r[0] for r in rows}):
        pairs = [(r_off, r_on) for r_off in rows for r_on in rows
                 if r_off[0] == r_on[0] == method and r_off[2] == r_on[2]
                 and not r_off[1] and r_on[1]]
        if not pairs:
            continue
        gain = [on[9] - off[9] for off, on in pairs]
        drop = [on[8] - off[8] for off, on in pairs if on[8] == on[8] and off[8] == off[8]]
        out.append(f"- {method.upper()}: active vision changes recall by "
                   + ", ".join(f"{g:+.2f}" for g in gain) + " and precision by "
                   + (", ".join(f"{d:+.2f}" for d in drop) or "–")
                   + " (one value per noise level).")
    noisy = {(r[1], r[2]): r for r in rows if r[0] == "bp" and r[2] > 0}
    levels = sorted({lv for _, lv in noisy if (False, lv) in noisy and (True, lv) in noisy})
    if levels:
        gained = sum(noisy[(True, lv)][5] - noisy[(False, lv)][5] for lv in levels)
        out.append(f"- Issue 7 shape, active vision raises recall on noisy images (BP, true "
                   f"positives summed over the noisy levels): {gained:+d} objects, "
                   + ("met" if gained > 0 else "**not met**") + ".")
    target = [r for r in rows if r[0] == "bp" and r[1] and r[2] == 0.01]
    if target:
        p, r = target[0][8], target[0][9]
        met = p == p and p >= 0.95 and r >= 0.9
        out.append(f"- Issue 7 target, BP with AV at 1 % salt-and-pepper, P >= 0.95 and "
                   f"R >= 0.9: P {fmt(p)}, R {fmt(r)}, " + ("met" if met else "**not met**")
                   + " (thesis: P 1.0, R 0.42).")
    bp_off = [r for r in rows if r[0] == "bp" and not r[1]]
    if len(bp_off) >= 2:
        out.append("- BP without AV, recall from the lowest to the highest level: "
                   + " -> ".join(fmt(r[9]) for r in bp_off) + ".")
    return out
