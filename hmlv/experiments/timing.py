"""§4.2 timing: seconds per image for each data set, with and without active vision.

Synthetic images with 1 % salt-and-pepper noise (model ``synthetic``), iCub-style
renders (model ``icub``) and Rubik-style Kinect renders standing in for the real
images (model ``real``); BP.  Wall time of :func:`hmlv.detect` per image, after one
warm-up image per model so that numba compilation is not counted.
"""

from __future__ import annotations

import statistics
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
from .plots import bar_plot, new_figure
from .render_sets import rendered_set
from .report import markdown_table, versus
from .thesis import TIMING

__all__ = ["run_timing", "TimingSize", "SIZES"]

NAME = "timing"
TITLE = "Seconds per image (thesis §4.2)"


@dataclass(frozen=True)
class TimingSize:
    """Images per data set: synthetic images, iCub scenes (3 views), Kinect scenes."""

    synthetic: int
    icub_scenes: int
    kinect_scenes: int
    kinect_views: tuple[str, ...] | None = ("view-00", "view-05", "view-10")


SIZES = {"default": TimingSize(10, 3, 2), "quick": TimingSize(1, 1, 0)}

HEADER = ["dataset", "model", "active_vision", "images", "mean_seconds", "median_seconds",
          "max_seconds", "thesis_low", "thesis_high"]


def run_timing(options: ExperimentOptions, size: TimingSize | None = None) -> ExperimentResult:
    """Run the timing experiment into ``options.out``."""
    from hmlv.hierarchy.api import DetectOptions, detect
    from hmlv.hierarchy.layermodel import load_model

    started = time.perf_counter()
    size = size or SIZES["quick" if options.quick else "default"]
    sets = []
    data = options.out / "data"
    if size.synthetic:
        sets.append(("synthetic", "synthetic", data / "synthetic-sp1",
                     synthetic_set(data / "synthetic-sp1", size.synthetic, options.seed,
                                   "sp-0.01")))
    if size.icub_scenes:
        sets.append(("icub", "icub", data / "icub",
                     rendered_set(data / "icub", "icub", size.icub_scenes, options.seed)))
    if size.kinect_scenes:
        sets.append(("real", "real", data / "kinect",
                     rendered_set(data / "kinect", "kinect", size.kinect_scenes, options.seed,
                                  size.kinect_views)))
    progress = Progress(2 * sum(len(t.images) for *_, t in sets), options.progress)
    rows = []
    for dataset, model_name, folder, truth in sets:
        model = load_model(model_name)
        if truth.images:  # warm-up: compile the kernels outside the measurement
            detect(str(folder / truth.images[0].image), model, DetectOptions(seed=options.seed))
        for av in (False, True):
            run = detect_set(folder, truth, model,
                             DetectOptions(active_vision=av, method="bp", seed=options.seed),
                             progress, time_limit=None)
            low, high = TIMING[dataset]
            rows.append([dataset, model_name, av, len(run.seconds), statistics.fmean(run.seconds),
                         statistics.median(run.seconds), max(run.seconds), low, high])
    figure, axes = new_figure(1, width=6.0)
    groups = [r[0] for r in rows if not r[2]]
    bar_plot(axes[0], groups, {
        "hmlv, AV off": [r[4] for r in rows if not r[2]],
        "hmlv, AV on": [r[4] for r in rows if r[2]],
        "thesis (low end)": [r[7] for r in rows if not r[2]],
    }, "seconds per image", "time per image", ylim=None)
    axes[0].set_yscale("log")
    table = [[r[0], "on" if r[2] else "off", r[3], f"{r[7]:g}-{r[8]:g}", r[4], r[6]]
             for r in rows]
    md = [f"## {TITLE}", "",
          "Wall time of `hmlv.detect` per image (BP, one warm-up image per model not "
          "counted) on this machine; the thesis reports about 12-15 s per synthetic image "
          "(1 % salt-and-pepper) and 30-40 s per iCub or real image, with Alchemy.  The "
          "`real` row runs the `real` model on the Rubik-style Kinect renders, the stand-in "
          "for the thesis's real images.", "",
          markdown_table(["dataset", "AV", "images", "thesis s/image", "hmlv mean s/image",
                          "hmlv max s/image"], table, digits=3)]
    md += [versus(f"{r[0]}, AV {'on' if r[2] else 'off'}, seconds per image", r[7], r[4],
                  higher_is_better=False, digits=3) for r in rows]
    md += ["", f"![{TITLE}]({NAME}.png)", ""]
    return finish(NAME, TITLE, options, HEADER, rows, "\n".join(md), figure, started)
