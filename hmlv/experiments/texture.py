"""Table 4.8: hierarchical shape-only and texture-and-shape models against a texture-only
single-level baseline, on the synthetic, iCub-style and Rubik-style (real) sets.

hmlv runs the rows whose model exists in ``mln_files``: ``synthetic`` (shape only) on
synthetic images with 1 % salt-and-pepper noise, ``icub`` (shape only) on the iCub
renders, ``real`` (corner L-structures and texture) on the Rubik-style Kinect
renders, and the texture-only single-level baseline (``texture``,
:mod:`hmlv.experiments.baseline`) on the iCub and Kinect renders.  As in the thesis,
the iCub rows count cubes only ("the class considered is cube alone").  The other
rows need models hmlv does not ship (texture layers for the synthetic and iCub
hierarchies); the synthetic baseline is not run either: hmlv's synthetic images are
line drawings with blank interiors, and the thesis does not say which synthetic
class its cube detector looked for.  Those rows are listed as not reproduced rather
than estimated.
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
from .report import fmt, markdown_table, versus
from .thesis import TABLE_4_8

__all__ = ["TextureSize", "SIZES", "run_texture", "ROW_MODELS"]

NAME = "texture"
TITLE = "Texture and shape against the texture-only baseline (thesis Table 4.8)"

#: (dataset, system) -> bundled model that implements it (rows without one are not run)
ROW_MODELS = {
    ("synthetic", "hierarchy, shape only"): "synthetic",
    ("icub", "hierarchy, shape only"): "icub",
    ("icub", "baseline, texture only"): "texture",
    ("real", "hierarchy, texture + shape"): "real",
    ("real", "baseline, texture only"): "texture",
}

#: dataset -> vision preset of the texture-only baseline
BASELINE_PRESETS = {"icub": "icub", "real": "real"}

#: dataset -> the only class counted (the thesis's iCub texture rows count cubes)
COUNTED = {"icub": "cube"}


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
    from .baseline import detect_texture_baseline
    from .metrics import Counts

    rows = []
    for (dataset, system), model_name in available.items():
        folder, truth = sets[dataset]
        model = load_model(model_name)
        one = None
        if system.startswith("baseline"):
            def one(path, entry, model=model, preset=BASELINE_PRESETS[dataset]):
                return detect_texture_baseline(path, preset, model, seed=options.seed)
        run = detect_set(folder, truth, model, DetectOptions(seed=options.seed), progress,
                         detect_one=one, time_limit=options.image_time_limit,
                         jobs=options.jobs, scheduler=options.scheduler)
        ev = run.evaluate(truth)
        c = ev.by_class.get(COUNTED[dataset], Counts()) if dataset in COUNTED else ev.overall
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
          "images).  The baseline is the thesis's single-level MLN on texture alone "
          "(`mln_files/texture`: texture regions extracted in the initial stage, no active "
          "vision); the iCub rows count cubes only, as the thesis's do.", "",
          markdown_table(["dataset", "system", "hmlv model", "objects", "thesis precision",
                          "hmlv precision", "thesis recall", "hmlv recall"], table),
          "Not reproduced: texture layers for the synthetic and iCub hierarchies are not "
          "among hmlv's models (`mln_files/`); the synthetic baseline is not run (hmlv's "
          "line drawings have blank interiors, and the thesis does not say which synthetic "
          "class its cube detector looked for).", "", "hmlv against the thesis:", ""]
    for r in rows:
        md += [versus(f"{r[0]}, {r[1]}, precision", r[10], r[8]),
               versus(f"{r[0]}, {r[1]}, recall", r[11], r[9])]
    md += _baseline_checks(rows)
    md += ["", f"![{TITLE}]({NAME}.png)", ""]
    return finish(NAME, TITLE, options, HEADER, rows, "\n".join(md), figure, started)


def _baseline_checks(rows) -> list[str]:
    """Bullets comparing the baseline with the hierarchy on each dataset (thesis: the
    baseline is less precise), each followed by why hmlv's set does or does not show it."""
    out = []
    by = {(r[0], r[1].split(",")[0]): r for r in rows}
    for dataset in ("icub", "real"):
        hier, base = by.get((dataset, "hierarchy")), by.get((dataset, "baseline"))
        if hier is None or base is None:
            continue
        lower = base[8] < hier[8]
        thesis_base = TABLE_4_8[(dataset, base[1])][0]
        thesis_hier = TABLE_4_8[(dataset, hier[1])][0]
        thesis = (f"thesis {fmt(thesis_base)} against {fmt(thesis_hier)}: "
                  + ("lower" if thesis_base < thesis_hier else "not lower"))
        verdict = "lower" if lower else "**not lower**"
        out.append(f"- {dataset}: baseline precision {fmt(base[8])} against the hierarchy's "
                   f"{fmt(hier[8])}: {verdict} ({thesis}).")
        if dataset == "icub" and lower:
            out.append("  Why: on the iCub renders the spheres are smooth, face-like texture "
                       "regions, which texture alone takes for cubes; the hierarchy also asks "
                       "for a cube's corners and lines.")
        elif dataset == "real" and not lower:
            out.append(f"  Why: {_REAL_NOT_LOWER}")
    return out


#: why the Kinect stand-in cannot show Table 4.8's baseline-versus-hierarchy gap
_REAL_NOT_LOWER = (
    "the thesis describes its real images as a Rubik's cube and nothing else (§4.1.1: "
    "\"images of a Rubik's cube obtained from Microsoft's Kinect Xbox\", made hard by "
    "non-uniformly coloured faces and \"significant variation in illumination\"; §4.5: \"55 "
    "images of cubes with different colored faces facing the camera\", 10-11 views each; "
    "Table A.3 has one class, Cube; Figure 4.9's caption names only the cube's box; §4.1.1 "
    "lists \"cubes and spheres\" as the categories \"for iCub and Kinect images\" together, "
    "but §4.5 and Table A.3 treat cubes only).  It names no other object, clutter or "
    "background, so hmlv's Kinect renders hold exactly that (one cube with jittered "
    "stickers, uneven light, drifting exposure, on a wood-grain table before a plain wall) "
    "and no distractors were invented.  In such a render every closed texture region above "
    "the area threshold is the cube (at times merged with its cast shadow) or a part of "
    "it, so texture alone finds the cube and nothing else; the hierarchy needs the same "
    "texture region and a corner L-structure overlapping it, so its extra corner evidence "
    "has nothing to reject, and where active vision re-extracts texture inside a region of "
    "interest a part of the cube (a face) can close a region of its own and add a box.  "
    "The thesis's baseline precision of 0.59 on its photographs implies textured regions "
    "the thesis does not describe (about 0.7 false detections per cube found); a stand-in "
    "holding only what the thesis describes cannot reproduce them.")
