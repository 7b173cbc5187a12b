"""Tables 4.3 and 4.4: hand-coded weights (0.7) against SCG, DN and VP learned weights.

For every layer of the ``synthetic`` model, training databases are built as §4.1.3
describes (:mod:`hmlv.experiments.training`) and the weights are learned with
``hmlv learnwts`` (discriminative: ``-dCG``, ``-dNewton``, ``-dVP``;
``-multipleDatabases -noAddUnitClauses``, exact expectations as the examples are
tiny); the hand-coded model sets every rule to 0.7.  Each weight set becomes a model
directory (the bundled manifest beside the new layer files), and detection runs
with and without active vision at 1 % salt-and-pepper (Table 4.3) and at 0.8 % RGB
noise (Table 4.4).
"""

from __future__ import annotations

import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .common import (
    ExperimentOptions,
    ExperimentResult,
    Progress,
    detect_set,
    finish,
    synthetic_set,
)
from .plots import bar_plot, new_figure
from .report import markdown_table, versus, write_text
from .thesis import TABLE_4_3, TABLE_4_4, WEIGHT_METHODS
from .training import declarations, layer_rules, set_weights, strip_weights, training_databases

__all__ = ["WeightsSize", "SIZES", "run_weights", "build_models", "HAND_WEIGHT"]

NAME = "weights"
TITLE = "Hand-coded against learned weights (thesis Tables 4.3 and 4.4)"

#: the thesis's hand-coded weight
HAND_WEIGHT = 0.7

#: weight source -> learning method (learnwts -dCG, -dNewton, -dVP)
LEARN_METHODS = {"SCG": "cg", "DN": "dn", "VP": "vp"}

#: the two test sets: (table, noise)
NOISE_SETS = (("4.3", "sp-0.01"), ("4.4", "rgb-0.008"))


@dataclass(frozen=True)
class WeightsSize:
    """Positive examples per rule (negatives are twice as many) and test images per set."""

    n_positive: int
    n_images: int


SIZES = {"default": WeightsSize(4, 16), "quick": WeightsSize(1, 2)}

HEADER = ["table", "noise", "weights", "active_vision", "images", "objects", "tp", "fp", "fn",
          "precision", "recall", "thesis_precision", "thesis_recall", "failures"]


def build_models(out: Path, n_positive: int, seed: int,
                 methods: tuple[str, ...] = WEIGHT_METHODS) -> dict[str, Path]:
    """Write one model directory per weight source under ``out``; return them by name."""
    from hmlv.hierarchy.layermodel import load_model
    from hmlv.learn.api import LearnOptions, learn, write_learned_mln

    bundled = load_model("synthetic").manifest
    models = {}
    for method in methods:
        target = out / method
        target.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(bundled.directory / "manifest.json", target / "manifest.json")
        models[method] = target
    for layer in bundled.layers:
        text = layer.path.read_text(encoding="utf-8")
        file_name = layer.path.name
        if "hand" in methods:
            write_text(models["hand"] / file_name, set_weights(text, HAND_WEIGHT))
        learned = [m for m in methods if m in LEARN_METHODS]
        if not learned:
            continue
        rules = layer_rules(layer.path, layer.queries, tuple(e.predicate for e in layer.evidence))
        train_dir = out / "training" / layer.name
        dbs = training_databases(rules, train_dir, n_positive,
                                 np.random.default_rng([seed, layer.index]),
                                 declarations(layer.path))
        source = write_text(train_dir / f"{layer.name}-unweighted.mln", strip_weights(text))
        for method in learned:
            # learnwts -d (the method's flag) -ne QUERIES -multipleDatabases
            # -noAddUnitClauses -seed SEED --exact
            options = LearnOptions(method=LEARN_METHODS[method],
                                   non_evidence=tuple(layer.queries), multiple_databases=True,
                                   add_unit_clauses=False, inference="exact")
            result = learn(str(source), [str(p) for p in dbs], options.method, options,
                           seed=seed)
            write_learned_mln(models[method] / file_name, result.models[0], result)
    return models


def run_weights(options: ExperimentOptions, size: WeightsSize | None = None) -> ExperimentResult:
    """Run the weights experiment into ``options.out``."""
    from hmlv.hierarchy.api import DetectOptions
    from hmlv.hierarchy.layermodel import load_model

    started = time.perf_counter()
    size = size or SIZES["quick" if options.quick else "default"]
    models = build_models(options.out / "models", size.n_positive, options.seed)
    sets = []
    for table, noise in NOISE_SETS:
        folder = options.out / "data" / noise
        sets.append((table, noise, folder,
                     synthetic_set(folder, size.n_images, options.seed, noise)))
    progress = Progress(len(models) * 2 * sum(len(t.images) for *_, t in sets), options.progress)
    rows = []
    for table, noise, folder, truth in sets:
        thesis = TABLE_4_3 if table == "4.3" else TABLE_4_4
        for method, directory in models.items():
            model = load_model(directory)
            for av in (False, True):
                run = detect_set(folder, truth, model,
                                 DetectOptions(active_vision=av, seed=options.seed), progress,
                                 time_limit=options.image_time_limit,
                                 jobs=options.jobs, scheduler=options.scheduler)
                c = run.evaluate(truth).overall
                tp_, tr_ = thesis[av][method]
                rows.append([table, noise, method, av, len(truth.images), c.n_truth, c.tp, c.fp,
                             c.fn, c.precision, c.recall, tp_, tr_, len(run.failures)])
    figure, axes = new_figure(2)
    for ax, (table, noise) in zip(axes, NOISE_SETS, strict=True):
        mine = [r for r in rows if r[0] == table]
        groups = [f"{r[2]} AV {'on' if r[3] else 'off'}" for r in mine]
        bar_plot(ax, groups, {"hmlv precision": [r[9] for r in mine],
                              "hmlv recall": [r[10] for r in mine],
                              "thesis recall": [r[12] for r in mine]},
                 "fraction", f"Table {table} ({noise})")
    md = [f"## {TITLE}", "",
          f"Training: {size.n_positive} positive and {2 * size.n_positive} negative examples "
          "per rule and layer, learned with `hmlv learnwts -d` (SCG `-dCG`, DN `-dNewton`, VP "
          "`-dVP`); hand-coded: every rule 0.7.  Test: "
          f"{size.n_images} synthetic images (two objects each) per noise set, BP, seed "
          f"{options.seed}; thesis: 95 images, 190 objects.", ""]
    for table, noise in NOISE_SETS:
        mine = [r for r in rows if r[0] == table]
        md += [f"Table {table} ({noise}):", "",
               markdown_table(["weights", "AV", "thesis precision", "hmlv precision",
                               "thesis recall", "hmlv recall"],
                              [[r[2], "on" if r[3] else "off", r[11], r[9], r[12], r[10]]
                               for r in mine])]
    md += ["hmlv against the thesis:", ""]
    for r in rows:
        md.append(versus(f"Table {r[0]}, {r[2]}, AV {'on' if r[3] else 'off'}, recall",
                         r[12], r[10]))
    for table, _ in NOISE_SETS:
        for av in (False, True):
            pick = {r[2]: r[10] for r in rows if r[0] == table and r[3] == av}
            ok = all(pick.get(m, -1) >= pick.get("hand", 2) for m in ("SCG", "DN"))
            md.append(f"- Table {table}, AV {'on' if av else 'off'}: SCG and DN recall "
                      + ("at least" if ok else "**below**") + " the hand-coded weights' "
                      "(thesis: learned weights as good as hand-coded).")
    md.append("")
    failed = [r for r in rows if r[13]]
    if failed:
        md += ["Images given up (over the per-image time limit or failed; counted as nothing "
               "detected): " + ", ".join(f"{r[2]} AV {'on' if r[3] else 'off'} {r[1]}: {r[13]}"
                                         for r in failed) + ".", ""]
    md += [f"![{TITLE}]({NAME}.png)", ""]
    return finish(NAME, TITLE, options, HEADER, rows, "\n".join(md), figure, started)
