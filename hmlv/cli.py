"""The ``hmlv`` command line: click only.

Each command parses its flags into option dataclasses, calls the library, and
turns :class:`hmlv.errors.HmlvError` into a message on stderr and an exit status
(2 for bad input).  Nothing else in hmlv prints or exits.

Alchemy's commands take single-dash long flags (``-bp``, ``-maxSteps``); those
commands accept them exactly as Alchemy spells them.
"""

from __future__ import annotations

import functools
import os
import sys

import click

from hmlv.errors import HmlvError

__all__ = ["main"]


def handle_errors(func):
    """Run a command body; report HmlvError as ``file:line:col: error: ...`` and exit."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except HmlvError as error:
            if os.environ.get("HMLV_DEBUG"):
                raise
            click.echo(str(error), err=True)
            sys.exit(error.exit_status)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(130)

    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="hmlv")
def main() -> None:
    """hmlv: Markov logic (Alchemy-compatible) and hierarchical MLN vision."""


# --- language commands (check) ---------------------------------------------


@main.command("check")
@click.argument("program", type=click.Path(dir_okay=False))
@click.option(
    "-e", "evidence", multiple=True, help="Evidence (.db) files, comma-separated or repeated."
)
@click.option("--learn", is_flag=True, help="Read as learnwts does (formulas may lack weights).")
@handle_errors
def check_command(program: str, evidence: tuple[str, ...], learn: bool) -> None:
    """Parse and type-check PROGRAM.mln; print types, predicates and clauses."""
    from hmlv.ground._summary import summary
    from hmlv.ground.compile import compile_program
    from hmlv.lang.api import load_db, load_mln

    parsed = load_mln(program)
    paths = [path for item in evidence for path in item.split(",") if path]
    databases = [load_db(path, parsed) for path in paths]
    result = compile_program(parsed, databases, mode="learn" if learn else "infer")
    click.echo(summary(result.model, result.warnings, result.evidence))


# --- grounding and inference commands (infer, ground) ----------------------

_ALCHEMY_ARGS = {"ignore_unknown_options": True, "allow_extra_args": True,
                 "help_option_names": ["--help"]}


def _progress_bar(quiet: bool):
    """A tqdm bar on stderr that appears only for runs over about a second."""
    if quiet:
        return None, None
    from tqdm import tqdm

    bar = tqdm(total=0, file=sys.stderr, delay=1.0, leave=False, unit="step")

    def progress(done: int, total: int) -> None:
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    return bar, progress


@main.command("infer", context_settings=_ALCHEMY_ARGS, add_help_option=True)
@click.pass_context
@handle_errors
def infer_command(ctx):
    """Alchemy's infer: -i PROG.mln -e EV.db -r OUT -q PREDS [-bp|-ms|-m|-a|-p|-exact] ...

    Every Alchemy flag of spec e.2 is accepted by its exact name.  Also: --damping X
    (BP), --no-prune (keep the whole network), --quiet (no progress bar).
    """
    from hmlv.infer.api import run_infer_command
    from hmlv.infer.options import parse_alchemy_args

    flags = parse_alchemy_args(list(ctx.args))
    bar, progress = _progress_bar(bool(flags.get("-quiet")))
    try:
        run = run_infer_command(flags, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    click.echo(f"hmlv infer: {run.summary()}", err=True)


@main.command("ground", context_settings=_ALCHEMY_ARGS)
@click.argument("program", type=click.Path())
@click.pass_context
@handle_errors
def ground_command(ctx, program):
    """Ground PROGRAM: -e EV.db -q PREDS [-cw/-ow/-queryEvidence] [--uai OUT.uai] [--no-prune]."""
    from hmlv.infer.api import run_ground_command
    from hmlv.infer.options import INFER_FLAGS, parse_alchemy_args

    table = dict(INFER_FLAGS, **{"-uai": "str"})
    network = run_ground_command(program, parse_alchemy_args(list(ctx.args), table))
    click.echo(f"hmlv ground: {network.n_vars} ground atoms, {network.n_clauses} ground "
               f"clauses, {network.n_blocks} blocks, {network.stats['seconds']:.3g} s", err=True)


# --- learning commands (learnwts) ------------------------------------------


@main.command("learnwts", context_settings=_ALCHEMY_ARGS, add_help_option=True)
@click.pass_context
@handle_errors
def learnwts_command(ctx):
    """Alchemy's learnwts: -i PROG.mln -o OUT.mln -t TRAIN.db[,..] [-g | -d -ne PREDS] ...

    Methods: -g (pseudo-likelihood, L-BFGS-B), -d with -dCG (default), -dNewton or
    -dVP.  Alchemy's flags of spec f.1 by their exact names (-dNumIter, -priorStdDev,
    -noPrior, -noAddUnitClauses, -multipleDatabases, -gMaxIter, -maxSteps, -seed, ...).
    Also: --exact (exact expectations instead of MC-SAT), --vp-mcsat (voted perceptron
    on MC-SAT counts, as Alchemy's -dVP, instead of MAP counts), --samplesat (-dCG /
    -dNewton with Alchemy's per-iteration SampleSAT-style MC-SAT instead of persistent
    chains), --last-iterate (-dCG / -dNewton return their last iterate, as Alchemy,
    not the mean of the second half), --quiet (no progress).
    """
    # learning makes many tiny matrix products: threaded BLAS only contends (before numpy loads)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    from hmlv.infer.options import parse_alchemy_args
    from hmlv.learn.api import LEARNWTS_FLAGS, run_learnwts_command

    flags = parse_alchemy_args(list(ctx.args), LEARNWTS_FLAGS)

    def progress(record) -> None:
        objective = "n/a" if record.objective != record.objective else f"{record.objective:.6g}"
        click.echo(f"iteration {record.iteration}: objective {objective}, "
                   f"gradient norm {record.grad_norm:.6g}", err=True)

    quiet = bool(flags.get("-quiet"))
    run = run_learnwts_command(flags, progress=None if quiet else progress)
    if not quiet:
        click.echo(f"hmlv learnwts: {run.summary()}", err=True)


# --- vision commands (extract, synth, render) ------------------------------


@main.command("extract")
@click.argument("image", type=click.Path())
@click.option("--preset", default="synthetic", show_default=True, help="synthetic, icub or real.")
@click.option("--relaxed", is_flag=True, help="Active-vision (relaxed) parameters.")
@click.option("--roi", default=None, help="Process only the region x,y,w,h (full-image pixels).")
@click.option("--set", "settings", multiple=True, help="Override a preset key: key=value.")
@click.option("-o", "output", required=True, type=click.Path(dir_okay=False),
              help="Evidence .db to write; the geometry goes to the same stem .json.")
@handle_errors
def extract_command(image, preset, relaxed, roi, settings, output):
    """Write the layer-0 evidence of IMAGE (lines, sectors, corners, textures)."""
    from hmlv.vision.api import extract
    from hmlv.vision.extract import parse_roi
    from hmlv.vision.presets import parse_overrides

    layer0 = extract(image, preset=preset, relaxed=relaxed, roi=parse_roi(roi),
                     overrides=parse_overrides(settings))
    db_path, json_path = layer0.write(output)
    counts = {kind: len(layer0.of_kind(kind)) for kind in ("line", "sector", "corner", "texture")}
    summary = ", ".join(f"{n} {kind}s" for kind, n in counts.items())
    click.echo(f"wrote {db_path} and {json_path}: {summary}")


@main.command("synth")
@click.argument("outdir", type=click.Path(file_okay=False))
@click.option("-n", "n_images", type=int, default=100, show_default=True, help="Images.")
@click.option("--seed", type=int, default=1, show_default=True, help="Random seed.")
@click.option(
    "--noise", default="none", show_default=True, help="none, sp-P, rgb-P, gauss-S, joined by '+'."
)
@click.option("--objects", "n_objects", type=int, default=2, show_default=True, help="Per image.")
@click.option(
    "--classes", default="square,triangle,cone,cylinder", show_default=True, help="Classes."
)
@click.option("--rotations", default="0,30,45,60,90", show_default=True, help="Degrees.")
@click.option("--hand-drawn", is_flag=True, help="Wobbly, broken boundaries.")
@click.option("--size", default="640x480", show_default=True, help="Image WIDTHxHEIGHT.")
@click.option("--append", is_flag=True, help="Add to an existing truth.json in OUTDIR.")
@handle_errors
def synth_command(
    outdir, n_images, seed, noise, n_objects, classes, rotations, hand_drawn, size, append
):
    """Generate synthetic line drawings (thesis §4.3) with OUTDIR/truth.json."""
    import numpy as np
    from tqdm import tqdm

    from hmlv.vision.datasets import synth
    from hmlv.vision.datasets.parsing import parse_names, parse_numbers, parse_size

    spec = synth.SyntheticSpec(
        size=parse_size(size),
        n_objects=n_objects,
        classes=parse_names(classes),
        rotations=parse_numbers(rotations),
        noise=noise,
        wobble=synth.HAND_DRAWN_WOBBLE if hand_drawn else 0.0,
        gap_rate=synth.HAND_DRAWN_GAP_RATE if hand_drawn else 0.0,
    )
    rng = np.random.default_rng(seed)
    with tqdm(total=n_images, desc="synth", unit="img", file=sys.stderr, leave=False) as bar:
        truth = synth.generate_synthetic_set(
            outdir, n_images, rng, spec, append=append, progress=bar.update
        )
    truth_path = os.path.join(outdir, "truth.json")
    click.echo(f"wrote {n_images} images and {truth_path} ({len(truth.images)} entries)")


@main.command("render")
@click.argument("outdir", type=click.Path(file_okay=False))
@click.option("--set", "dataset", default="icub", show_default=True, help="icub or kinect.")
@click.option("-n", "n_scenes", type=int, default=10, show_default=True, help="Scenes.")
@click.option("--seed", type=int, default=1, show_default=True, help="Random seed.")
@click.option("--size", default="640x480", show_default=True, help="Image WIDTHxHEIGHT.")
@click.option("--views", default=None, help="Only these views (e.g. front,left).")
@handle_errors
def render_command(outdir, dataset, n_scenes, seed, size, views):
    """Render POV-Ray scenes (iCub: 3 views; Kinect: 11 views) with OUTDIR/truth.json."""
    import numpy as np
    from tqdm import tqdm

    from hmlv.vision.datasets import render
    from hmlv.vision.datasets.parsing import parse_names, parse_size

    spec = render.RenderSpec(dataset=dataset, size=parse_size(size))
    chosen = parse_names(views) if views else None
    render.find_povray()
    total = n_scenes * len(chosen or render.view_names(dataset))
    rng = np.random.default_rng(seed)
    with tqdm(total=total, desc="render", unit="img", file=sys.stderr, leave=False) as bar:
        truth = render.generate_render_set(
            outdir, n_scenes, rng, spec, views=chosen, progress=bar.update
        )
    truth_path = os.path.join(outdir, "truth.json")
    click.echo(f"wrote {len(truth.images)} images and {truth_path}")


# --- hierarchy commands (detect) --------------------------------------------


def _jobs_option(func):
    """``-j N``: worker processes (default: the cores available)."""
    return click.option("-j", "--jobs", type=click.IntRange(min=1), default=None,
                        help="Worker processes on this machine [default: the cores "
                             "available].")(func)


def _scheduler_option(func):
    """``--scheduler ADDRESS``: run on a Dask cluster."""
    return click.option("--scheduler", default=None, metavar="ADDRESS",
                        help="Run on this Dask distributed scheduler (tcp://host:8786; "
                             "needs hmlv[dask]); the images must be readable by the "
                             "workers.")(func)


@main.command("detect")
@click.argument("images", nargs=-1, required=True)
@click.option("--model", default="auto", show_default=True,
              help="auto (per image: synthetic for line drawings, icub for plain rendered "
                   "or photographed objects, real for a textured object), a bundled "
                   "model's name, or a model directory (./NAME for a local folder).")
@click.option("--no-active-vision", is_flag=True, help="Skip the active-vision rounds.")
@click.option("--av-rounds", type=int, default=1, show_default=True,
              help="Largest number of active-vision rounds.")
@click.option("--looks", default="relaxed", show_default=True,
              help="Looks active vision takes at each region, in order, comma-separated: "
                   "relaxed, initial, sensitive, curves.")
@click.option("--roi-primitives", is_flag=True,
              help="Lone layer-0 primitives seed regions of interest too (as the noise and "
                   "incompleteness experiments do).")
@click.option("--max-rois", type=click.IntRange(min=1), default=6, show_default=True,
              help="Largest number of regions of interest per round.")
@click.option("--max-roi-area", type=click.FloatRange(0, 1, min_open=True), default=0.75,
              show_default=True, help="Largest share of the image the regions may cover.")
@click.option("--inference", type=click.Choice(["bp", "mcsat"]), default="bp",
              show_default=True, help="Inference algorithm of every layer.")
@click.option("--prior-class", multiple=True, help="A class to look for (repeatable).")
@click.option("--prior-quadrant", default="", help="Quadrant priors, e.g. tl=0.7,br=0.1.")
@click.option("--seed", type=int, default=1, show_default=True, help="Random seed (MC-SAT).")
@click.option("--json", "json_path", type=click.Path(dir_okay=False),
              help="Write the detections as JSON here (an existing file is kept when "
                   "images fail).")
@click.option("--jsonl", "jsonl_path", type=click.Path(dir_okay=False),
              help="Append one JSON line per image here as soon as it is done.")
@click.option("--resume", is_flag=True,
              help="With --jsonl: keep the images already in it, detect only the rest.")
@_jobs_option
@_scheduler_option
@click.option("--annotate", "annotate_dir", type=click.Path(file_okay=False),
              help="Write annotated PNGs into this directory.")
@click.option("--keep-layers", type=click.Path(file_okay=False),
              help="Write every layer's .mln and .db into this directory.")
@click.option("--profile", is_flag=True, help="Print seconds per stage and per layer.")
@click.option("--quiet", is_flag=True, help="No progress bar.")
@handle_errors
def detect_command(images, model, no_active_vision, av_rounds, looks, roi_primitives,
                   max_rois, max_roi_area, inference, prior_class, prior_quadrant, seed,
                   json_path, jsonl_path, resume, jobs, scheduler, annotate_dir, keep_layers,
                   profile, quiet):
    """Detect objects in IMAGES (files or directories) with a hierarchical MLN model."""
    import json as json_module
    from pathlib import Path

    from tqdm import tqdm

    from hmlv._io import LineLog, check_writable
    from hmlv.errors import ConfigError
    from hmlv.hierarchy.active import RoiOptions
    from hmlv.hierarchy.batch import (
        available_cores,
        collect_images,
        profile_text,
        run_batch,
        write_json,
    )
    from hmlv.hierarchy.choose import make_detector
    from hmlv.hierarchy.decision import Priors, parse_quadrant_prior
    from hmlv.hierarchy.manifest import shadowing_folder
    from hmlv.hierarchy.options import DetectOptions

    if resume and not jsonl_path:
        raise ConfigError("--resume needs --jsonl FILE (the log to resume)")
    if jsonl_path and not resume and Path(jsonl_path).is_file() and \
            Path(jsonl_path).stat().st_size:
        raise ConfigError(f"'{jsonl_path}' holds the log of an earlier run: give --resume to "
                          f"go on with it, or remove it to start again")
    shadow = shadowing_folder(model)
    if shadow is not None:
        click.echo(f"warning: the folder '{shadow}' has the name of a bundled model; "
                   f"using the bundled '{model}' (give ./{model} for the folder)", err=True)
    priors = Priors(classes=tuple(prior_class), quadrants=parse_quadrant_prior(prior_quadrant))
    options = DetectOptions(active_vision=not no_active_vision, av_rounds=av_rounds,
                            method=inference, seed=seed, priors=priors, keep_layers=keep_layers,
                            looks=tuple(v.strip() for v in looks.split(",") if v.strip()),
                            rois=RoiOptions(primitives=roi_primitives, max_rois=max_rois,
                                            max_area=max_roi_area))
    paths = collect_images(images)
    if json_path:
        Path(json_path).parent.mkdir(parents=True, exist_ok=True)
        check_writable(json_path, "JSON file")
    # the model is checked (and, in this process, loaded) once, before any image
    detector = make_detector(model, options)
    jobs = jobs or available_cores()
    bar = tqdm(total=len(paths), unit="image", disable=quiet or len(paths) < 2, file=sys.stderr)

    def report(record) -> None:
        if not record.ok:
            tqdm.write(f"{record.image}: {record.error.splitlines()[0]}", file=sys.stderr)
        bar.update()

    log = LineLog(jsonl_path, resume=resume, what="JSON-lines file") if jsonl_path else None
    try:
        batch = run_batch(paths, detector, annotate_dir=annotate_dir, jobs=jobs,
                          scheduler=scheduler, log=log, on_record=report)
    finally:
        bar.close()
        if log is not None:
            log.close()
    document = batch.to_json()
    if json_path:
        target = Path(json_path)
        if batch.failures and target.exists():
            partial = target.with_name(f"{target.stem}.partial{target.suffix or '.json'}")
            write_json(partial, document)
            click.echo(f"kept the existing {target}: {len(batch.failures)} image(s) failed; "
                       f"this run's detections are in {partial}", err=True)
        else:
            write_json(target, document)
    else:
        click.echo(json_module.dumps(document, indent=1))
    if profile:
        click.echo(profile_text(batch.records), err=True)
    if batch.failures:
        click.echo(f"{len(batch.failures)} of {len(paths)} image(s) failed", err=True)
        sys.exit(batch.exit_status)


# --- evaluation commands (evaluate, experiment) -----------------------------


@main.command("evaluate")
@click.option("--truth", "truth_path", required=True, type=click.Path(dir_okay=False),
              help="Ground truth (truth.json).")
@click.option("--detections", "detections_path", required=True,
              type=click.Path(dir_okay=False), help="Detections (hmlv detect --json).")
@click.option("--iou", "threshold", type=float, default=0.5, show_default=True,
              help="Smallest IoU that matches.")
@click.option("--json", "as_json", is_flag=True, help="Print JSON instead of a table.")
@handle_errors
def evaluate_command(truth_path, detections_path, threshold, as_json):
    """Precision and recall of detections against truth, per class, noise and view."""
    import json as json_module

    from hmlv.experiments import evaluate_files
    from hmlv.experiments.report import evaluation_table

    result = evaluate_files(truth_path, detections_path, threshold)
    if as_json:
        click.echo(json_module.dumps(result.to_json(), indent=1))
    else:
        click.echo(evaluation_table(result))


@main.command("experiment")
@click.argument("name")
@click.option("--out", "out_dir", required=True, type=click.Path(file_okay=False),
              help="Output folder (CSV, PNG, markdown; data sets under data/).")
@click.option("--quick", is_flag=True, help="The small CI size (a few images).")
@click.option("--seed", type=int, default=1, show_default=True, help="Random seed.")
@click.option("--results", "results_path", type=click.Path(dir_okay=False),
              default="docs/results.md", show_default=True,
              help="With NAME 'all': the markdown report to write.")
@click.option("--time-limit", type=float, default=None,
              help="Seconds an image may take before it is given up [default: 60, quick 15; "
                   "serial runs only].")
@click.option("-j", "--jobs", type=click.IntRange(min=1), default=1, show_default=True,
              help="Worker processes detecting each data set (as hmlv detect -j; the timing "
                   "experiment stays serial).")
@_scheduler_option
@click.option("--quiet", is_flag=True, help="No progress bar.")
@handle_errors
def experiment_command(name, out_dir, quick, seed, results_path, time_limit, jobs, scheduler,
                       quiet):
    """Reproduce a thesis experiment (noise, incompleteness, views, timing, texture,
    weights) or 'all' of them, beside the thesis's published numbers."""
    from tqdm import tqdm

    from hmlv.experiments.common import ExperimentOptions
    from hmlv.experiments.registry import run_all, run_experiment

    bar = tqdm(total=0, unit="image", file=sys.stderr, disable=quiet, leave=False)

    def progress(done: int, total: int) -> None:
        if bar.total != total:
            bar.reset(total)
        bar.n = done
        bar.refresh()

    options = ExperimentOptions(out_dir, quick=quick, seed=seed, progress=progress,
                                time_limit=time_limit, jobs=jobs, scheduler=scheduler)
    try:
        if name == "all":
            results, failures = run_all(options, results_path,
                                        on_start=lambda n: bar.set_description(n))
        else:
            results, failures = [run_experiment(name, options)], {}
    finally:
        bar.close()
    for result in results:
        click.echo(f"{result.name}: wrote {result.csv_path}, {result.png_path}, "
                   f"{result.md_path} ({result.seconds:.1f} s)")
    for failed, message in failures.items():
        click.echo(f"{failed}: not run: {message}", err=True)
    if name == "all":
        click.echo(f"wrote {results_path}")


if __name__ == "__main__":  # pragma: no cover
    main()
