"""Tables 4.5 and 4.6: rendered iCub-style cubes and spheres, per view and per object.

Scenes of the iCub stand-in (:mod:`hmlv.vision.datasets.render`, one to three cubes
and spheres on a textured table) are rendered from the front, left and right; the
``icub`` model runs on every view with active vision and BP.  Per view: precision
and recall with each view an independent image.  Per object: an object counts as
detected when any of its three views detected it (:mod:`hmlv.experiments.metrics`).
"""

from __future__ import annotations

import time

from .common import ExperimentOptions, ExperimentResult, Progress, detect_set, finish
from .plots import bar_plot, new_figure
from .render_sets import rendered_set
from .report import markdown_table, versus
from .thesis import TABLE_4_5, TABLE_4_6

__all__ = ["run_views", "SIZES"]

NAME = "views"
TITLE = "Rendered cubes and spheres (thesis Tables 4.5 and 4.6)"

#: scenes per size (three views each)
SIZES = {"default": 24, "quick": 1}

HEADER = ["label", "objects_per_view", "objects", "tp", "fp", "fn", "precision", "recall",
          "per_object_detected", "per_object_accuracy", "thesis_precision", "thesis_recall",
          "thesis_per_view", "thesis_per_object"]


def run_views(options: ExperimentOptions, n_scenes: int | None = None) -> ExperimentResult:
    """Run the views experiment into ``options.out``."""
    from hmlv.hierarchy.api import DetectOptions
    from hmlv.hierarchy.layermodel import load_model

    started = time.perf_counter()
    n_scenes = n_scenes or SIZES["quick" if options.quick else "default"]
    folder = options.out / "data" / "icub"
    truth = rendered_set(folder, "icub", n_scenes, options.seed)
    model = load_model("icub")
    progress = Progress(len(truth.images), options.progress)
    run = detect_set(folder, truth, model, DetectOptions(method="bp", seed=options.seed),
                     progress, time_limit=options.image_time_limit,
                     jobs=options.jobs, scheduler=options.scheduler)
    ev = run.evaluate(truth)
    rows = []
    for label in ("cube", "sphere"):
        c = ev.by_class.get(label)
        oc = ev.by_object.get(label)
        if c is None:
            continue
        tp_, tr_ = TABLE_4_5[label]
        pv_, po_ = TABLE_4_6[label]
        rows.append([label, c.n_truth, oc.total if oc else 0, c.tp, c.fp, c.fn, c.precision,
                     c.recall, oc.detected if oc else 0, oc.accuracy if oc else float("nan"),
                     tp_, tr_, pv_, po_])
    figure, axes = new_figure(2)
    labels = [r[0] for r in rows]
    bar_plot(axes[0], labels, {"hmlv precision": [r[6] for r in rows],
                               "thesis precision": [r[10] for r in rows],
                               "hmlv recall": [r[7] for r in rows],
                               "thesis recall": [r[11] for r in rows]},
             "fraction", "per view (Table 4.5)")
    bar_plot(axes[1], labels, {"hmlv per view": [r[7] for r in rows],
                               "thesis per view": [r[12] for r in rows],
                               "hmlv per object": [r[9] for r in rows],
                               "thesis per object": [r[13] for r in rows]},
             "detection accuracy", "per view vs per object (Table 4.6)")
    t45 = [[r[0], r[10], r[6], r[11], r[7]] for r in rows]
    t46 = [[r[0], _pct(r[12]), _pct(r[7]), _pct(r[13]), _pct(r[9])] for r in rows]
    view_rows = [[v, c.n_truth, c.precision, c.recall] for v, c in ev.by_view.items()]
    md = [f"## {TITLE}", "",
          f"{n_scenes} rendered scenes x 3 views ({len(truth.images)} images), seed "
          f"{options.seed}, model `icub`, BP with active vision; thesis: 108 objects per class "
          "in the iCub simulator.  Per-view detection accuracy is the per-view recall.", "",
          "Table 4.5 (per view):", "",
          markdown_table(["class", "thesis precision", "hmlv precision", "thesis recall",
                          "hmlv recall"], t45),
          "Table 4.6 (detection accuracy):", "",
          markdown_table(["class", "thesis per view", "hmlv per view", "thesis per object",
                          "hmlv per object"], t46),
          "By view:", "",
          markdown_table(["view", "objects", "precision", "recall"], view_rows),
          "hmlv against the thesis:", ""]
    for r in rows:
        md += [versus(f"{r[0]} precision per view", r[10], r[6]),
               versus(f"{r[0]} recall per view", r[11], r[7]),
               versus(f"{r[0]} detection per object", r[13], r[9])]
    md += ["", "Issue 7 target: per view precision >= 0.95 and recall >= 0.85 for both "
           "classes: " + ("met" if rows and all(r[6] >= 0.95 and r[7] >= 0.85 for r in rows)
                          else "**not met**") + ".", "",
           _failures(run), f"![{TITLE}]({NAME}.png)", ""]
    return finish(NAME, TITLE, options, HEADER, rows, "\n".join(md), figure, started)


def _pct(value) -> str:
    return "–" if value is None or value != value else f"{100 * value:.2f} %"


def _failures(run) -> str:
    if not run.failures:
        return ""
    return (f"{len(run.failures)} image(s) failed and count as nothing detected: "
            + "; ".join(f"{n}: {m}" for n, m in run.failures[:3]) + "\n")
