"""Table 4.8: hierarchical shape-only and texture-and-shape models against a texture-only
single-level baseline, on the synthetic, iCub-style and Rubik-style (real) sets.

hmlv runs the rows whose model exists in ``mln_files``: ``synthetic`` (shape only) on
synthetic images with 1 % salt-and-pepper noise, ``icub`` (shape only) on the iCub
renders, and ``real`` (corner L-structures and texture) on the Rubik-style Kinect
renders.  The other rows of the table need models hmlv does not ship (a texture
layer for the synthetic and iCub hierarchies, and the single-level texture-only
baseline); they are listed as not reproduced rather than estimated.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from hmlv.errors import ConfigError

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
from .thesis import TABLE_4_8

__all__ = ["TextureSize", "SIZES", "run_texture", "ROW_MODELS"]

NAME = "texture"
TITLE = "Texture and shape against the texture-only baseline (thesis Table 4.8)"

#: (dataset, system) -> bundled model that implements it (rows without one are not run)
ROW_MODELS = {
    ("synthetic", "hierarchy, shape only"): "synthetic",
    ("icub", "hierarchy, shape only"): "icub",
    ("real", "hierarchy, texture + shape"): "real",
}


@dataclass(frozen=True)
class TextureSize:
    """Synthetic images, iCub scenes (3 views), Kinect scenes (3 of 11 views)."""

    synthetic: int
    icub_scenes: int
    kinect_scenes: int


SIZES = {"default": TextureSize(16, 6, 6), "quick": TextureSize(2, 1, 1)}

HEADER = ["dataset", "system", "model", "images", "objects", "tp", "fp", "fn", "precision",
          "recall", "thesis_precision", "thesis_recall", "failures"]

_KINECT_VIEWS = ("view-00", "view-05", "view-10")


def run_texture(options: ExperimentOptions, size: TextureSize | None = None) -> ExperimentResult:
    """Run the texture experiment into ``options.out``."""
    from hmlv.hierarchy.api import DetectOptions
    from hmlv.hierarchy.layermodel import load_model
    from hmlv.hierarchy.manifest import resolve_model_dir

    started = time.perf_counter()
    size = size or SIZES["quick" if options.quick else "default"]
    available = {row: m for row, m in ROW_MODELS.items()
                 if (resolve_model_dir(m) / "manifest.json").is_file()}
    if not available:
        raise ConfigError("Table 4.8 needs the bundled synthetic, icub or real models "
                          "(mln_files/*/manifest.json); none was found")
    data = options.out / "data"
    sets = {}
    for dataset, _ in available:
        if dataset == "synthetic":
            sets[dataset] = (data / "synthetic-sp1",
                             synthetic_set(data / "synthetic-sp1", size.synthetic, options.seed,
                                           "sp-0.01"))
        elif dataset == "icub":
            sets[dataset] = (data / "icub", rendered_set(data / "icub", "icub", size.icub_scenes,
                                                         options.seed))
        else:
            sets[dataset] = (data / "kinect",
                             rendered_set(data / "kinect", "kinect", size.kinect_scenes,
                                          options.seed, _KINECT_VIEWS))
    progress = Progress(sum(len(sets[d][1].images) for d, _ in available), options.progress)
    rows = []
    for (dataset, system), model_name in available.items():
        folder, truth = sets[dataset]
        run = detect_set(folder, truth, load_model(model_name),
                         DetectOptions(seed=options.seed), progress,
                         time_limit=options.image_time_limit)
        c = run.evaluate(truth).overall
        tp_, tr_ = TABLE_4_8[(dataset, system)]
        rows.append([dataset, system, model_name, len(truth.images), c.n_truth, c.tp, c.fp,
                     c.fn, c.precision, c.recall, tp_, tr_, len(run.failures)])
    figure, axes = new_figure(1, width=8.0)
    keys = list(TABLE_4_8)
    mine = {(r[0], r[1]): r for r in rows}
    bar_plot(axes[0], [f"{d}\n{s}" for d, s in keys], {
        "thesis precision": [TABLE_4_8[k][0] for k in keys],
        "hmlv precision": [mine[k][8] if k in mine else None for k in keys],
        "thesis recall": [TABLE_4_8[k][1] for k in keys],
        "hmlv recall": [mine[k][9] if k in mine else None for k in keys],
    }, "fraction", "Table 4.8 (missing hmlv bars: not reproduced)")
    table = []
    for key in keys:
        tp_, tr_ = TABLE_4_8[key]
        if key in mine:
            r = mine[key]
            table.append([key[0], key[1], f"`{r[2]}`", r[4], tp_, r[8], tr_, r[9]])
        else:
            table.append([key[0], key[1], "not reproduced", "–", tp_, None, tr_, None])
    md = [f"## {TITLE}", "",
          f"BP with active vision, seed {options.seed}: {size.synthetic} synthetic images "
          f"(1 % salt-and-pepper), {size.icub_scenes} iCub scenes x 3 views, "
          f"{size.kinect_scenes} Kinect scenes x 3 views (the stand-in for the thesis's real "
          "images).", "",
          markdown_table(["dataset", "system", "hmlv model", "objects", "thesis precision",
                          "hmlv precision", "thesis recall", "hmlv recall"], table),
          "Not reproduced: the texture-only single-level baseline and texture layers for the "
          "synthetic and iCub hierarchies are not among hmlv's models (`mln_files/`), so the "
          "thesis's claim that the baseline is less precise than the hierarchy is not "
          "checked here.", "", "hmlv against the thesis:", ""]
    for r in rows:
        md += [versus(f"{r[0]}, {r[1]}, precision", r[10], r[8]),
               versus(f"{r[0]}, {r[1]}, recall", r[11], r[9])]
    md += ["", f"![{TITLE}]({NAME}.png)", ""]
    return finish(NAME, TITLE, options, HEADER, rows, "\n".join(md), figure, started)
