"""The ``hmlv`` command line: click only.

Each command parses its flags into option dataclasses, calls the library, and
turns :class:`hmlv.errors.HmlvError` into a message on stderr and an exit status
(2 for bad input).  Nothing else in hmlv prints or exits.

Alchemy's commands take single-dash long flags (``-bp``, ``-maxSteps``); those
commands accept them exactly as Alchemy spells them.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import sys

try:  # Ctrl-C while the command line itself loads: no traceback
    import click

    from hmlv.errors import HmlvError
except KeyboardInterrupt:  # pragma: no cover - timing-dependent
    sys.stderr.write("interrupted\n")
    raise SystemExit(130) from None

__all__ = ["main", "run_infer_command", "run_ground_command", "run_learnwts_command",
           "infer_flags_class", "ground_flags_class", "learnwts_flags_class"]

#: exit status of a run stopped by Ctrl-C (128 + SIGINT)
INTERRUPTED = 130


def _os_error_text(error: OSError) -> str:
    """``path: error: reason`` for a failed read or write outside the library's own checks."""
    reason = error.strerror or str(error)
    if error.filename is not None:
        return f"{error.filename}: error: {reason}"
    return f"error: {reason}"


def handle_errors(func):
    """Run a command body; report HmlvError as ``file:line:col: error: ...`` and exit.

    An :class:`OSError` (a file that cannot be read or written) is reported with
    its path and exit status 2; Ctrl-C prints ``interrupted`` and exits with 130;
    running out of memory or of recursion depth is exit status 2 with a message
    naming the limit to raise.  ``HMLV_DEBUG=1`` shows the traceback instead.
    """

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except HmlvError as error:
            if os.environ.get("HMLV_DEBUG"):
                raise
            click.echo(str(error), err=True)
            sys.exit(error.exit_status)
        except OSError as error:
            if os.environ.get("HMLV_DEBUG"):
                raise
            click.echo(_os_error_text(error), err=True)
            sys.exit(2)
        except MemoryError:
            if os.environ.get("HMLV_DEBUG"):
                raise
            click.echo("error: out of memory (the problem is larger than this machine allows; "
                       "see -memLimit)", err=True)
            sys.exit(2)
        except RecursionError:
            if os.environ.get("HMLV_DEBUG"):
                raise
            click.echo("error: the input nests too deeply to process", err=True)
            sys.exit(2)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(INTERRUPTED)

    return wrapper


class _Main(click.Group):
    """The ``hmlv`` group: Ctrl-C while a command line is parsed or dispatched is reported too."""

    def invoke(self, ctx):
        try:
            return super().invoke(ctx)
        except KeyboardInterrupt:
            click.echo("interrupted", err=True)
            sys.exit(INTERRUPTED)


@click.group(cls=_Main, context_settings={"help_option_names": ["-h", "--help"]})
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

_FLAG_TYPES = {"str": str, "int": int, "float": float, "tog": bool, "flag": bool}


def _field_name(flag: str) -> str:
    """Attribute of a flag on a flags object: Alchemy's spelling; ``-no-prune`` -> ``no_prune``."""
    return flag.lstrip("-").replace("-", "_")


class _Flags:
    """Base of the typed flags objects (one frozen dataclass per command, from its table)."""

    table: dict = {}

    @classmethod
    def parse(cls, args: list[str]):
        """Parse Alchemy-style ``args`` (exact names, one dash) into this flags object."""
        from hmlv.infer.options import parse_alchemy_args

        values = parse_alchemy_args(list(args), cls.table)
        return cls(**{_field_name(k): v for k, v in values.items()},
                   given=tuple(values))

    def as_flags(self) -> dict:
        """``{flag name: value}`` of the flags given, in Alchemy's spelling."""
        return {name: getattr(self, _field_name(name)) for name in self.given}

    def split(self, name: str) -> list[str]:
        """A comma-separated flag as a list (empty when not given)."""
        value = getattr(self, _field_name(name))
        return [part.strip() for part in (value or "").split(",") if part.strip()]

    def notes(self) -> list[str]:
        """A note per given flag that changes nothing in hmlv."""
        from hmlv.infer.options import unused_notes

        return unused_notes(self.as_flags(), self.table)


def _flags_class(name: str, table: dict) -> type:
    """A frozen dataclass with one typed field per flag of ``table`` (``None``: not given)."""
    fields = [(_field_name(flag), _FLAG_TYPES[row.kind] | None,
               dataclasses.field(default=None)) for flag, row in table.items()]
    fields.append(("given", tuple, dataclasses.field(default=())))
    cls = dataclasses.make_dataclass(name, fields, bases=(_Flags,), frozen=True)
    cls.table = table
    cls.__doc__ = "The flags of one command run: Alchemy's names, ``None`` when not given."
    return cls


def _infer_table() -> dict:
    from hmlv.infer.options import INFER_TABLE

    return INFER_TABLE


class _AlchemyCommand(click.Command):
    """A command with Alchemy-style flags: ``--help`` lists its flag table, one line each."""

    def __init__(self, *args, flag_table=None, **kwargs):
        super().__init__(*args, **kwargs)
        self.flag_table = flag_table

    def format_options(self, ctx, formatter) -> None:
        from hmlv.infer.options import flags_help

        formatter.write_paragraph()
        formatter.write_text("Flags (Alchemy's spelling, one dash; hmlv's own with two):")
        formatter.write(flags_help(self.flag_table()) + "\n")
        formatter.write_paragraph()
        formatter.write_text("--help  Show this message and exit.")


@functools.cache
def infer_flags_class() -> type:
    """The typed flags object of ``hmlv infer`` (built from its flag table)."""
    return _flags_class("InferFlags", _infer_table())


@functools.cache
def ground_flags_class() -> type:
    """The typed flags object of ``hmlv ground``: infer's flags and ``--uai``."""
    from hmlv.infer.options import Flag

    table = dict(_infer_table())
    table["-uai"] = Flag("-uai", "str", "hmlv: write the network in UAI format to this file")
    return _flags_class("GroundFlags", table)


def _ground_table() -> dict:
    return ground_flags_class().table


@dataclasses.dataclass(frozen=True)
class CommandRun:
    """What ``hmlv infer`` did: the network, the result, the lines written, notes."""

    network: object
    result: object
    lines: tuple[str, ...]
    style: str
    notes: tuple[str, ...] = ()

    def summary(self) -> str:
        """One line for stderr: ground atoms, ground clauses, seconds (and MAP cost)."""
        net, res = self.network, self.result
        if res is None:
            return (f"{net.n_vars} ground atoms, {net.n_clauses} ground clauses: wrote the "
                    "network (-outputNetwork)")
        text = (f"{net.n_vars} ground atoms, {net.n_clauses} ground clauses, "
                f"{res.timings.get('total', 0.0):.3g} s ({res.method}: {res.message})")
        if self.style in ("map", "map-all") and res.unsat_weight is not None:
            text += f"; total weight of unsatisfied clauses {res.unsat_weight:.6g}"
            if res.hard_violated:
                text += f", {res.hard_violated} hard clause(s) broken"
        return text


def _query_items(flags) -> list:
    from hmlv.errors import ConfigError
    from hmlv.infer.queries import parse_queries, parse_query_file

    items = list(parse_queries(flags.q)) if flags.q else []
    if flags.f:
        items.extend(parse_query_file(flags.f))
    if not items:
        raise ConfigError("empty query: give -q and/or -f")
    return items


def _ground_options(flags, prune: bool):
    from hmlv.infer.api import GroundOptions

    mem = flags.memLimit
    return GroundOptions(closed_world=tuple(flags.split("cw")),
                         open_world=tuple(flags.split("ow")), prune=prune,
                         query_evidence=bool(flags.queryEvidence),
                         mem_limit_kb=mem if mem is not None and mem > 0 else None)


def _method_options(flags, method: str):
    from hmlv.infer import get_method
    from hmlv.infer.options import FLAG_FIELDS, options_from_flags

    values = {name: getattr(flags, _field_name(name), None) for name in FLAG_FIELDS}
    return options_from_flags(get_method(method), method, values)


def run_infer_command(flags, *, progress=None) -> CommandRun:
    """Run ``hmlv infer`` from its flags object: write ``-r`` atomically, return the run."""
    from hmlv._io import check_writable, write_lines
    from hmlv.errors import ConfigError
    from hmlv.infer.api import (
        ALCHEMY_DEFAULT_SEED,
        InferOptions,
        infer_network,
        load_model,
        query_map_state,
    )
    from hmlv.infer.options import choose_method, method_notes
    from hmlv.infer.output import bp_lines, map_all_lines, map_true_lines, marginal_lines

    if isinstance(flags, (list, tuple)):
        flags = infer_flags_class().parse(flags)
    for required in ("i", "r"):
        if not getattr(flags, required):
            raise ConfigError(f"flag -{required} is required")
    check_writable(flags.r, "result file")  # a folder or a missing folder: before any work
    items = _query_items(flags)
    method, style = choose_method(flags.as_flags())
    notes = tuple(flags.notes() + method_notes(flags.as_flags(), method))
    method_options = _method_options(flags, method)
    for path in flags.split("e"):
        if not path.endswith(".db"):
            raise ConfigError(f"evidence file '{path}' must end in .db (Alchemy reads any "
                              "other -e file as .mln text)")
    model, evidence = load_model(flags.split("i"), flags.split("e"))
    seed = flags.seed if flags.seed is not None and flags.seed >= 0 else ALCHEMY_DEFAULT_SEED
    # Alchemy's BP prints the hidden atoms of the whole network, so BP is not pruned
    prune = not flags.no_prune and style != "bp"
    settings = InferOptions(**dataclasses.asdict(_ground_options(flags, prune)), seed=seed,
                            method_options=method_options)
    if flags.outputNetwork:
        return _output_network(model, evidence, items, settings, flags.r, notes)
    network, result = infer_network(model, evidence, items, method, settings,
                                    progress=progress)
    if style == "bp":
        lines = bp_lines(network, result.marginals, result.query_marginals,
                         query_names=result.query_atoms)
    elif style in ("marginal", "exact"):
        lines = marginal_lines(network, result.query_marginals, smoothed=style == "marginal",
                               formula_probabilities=result.formula_probabilities)
    elif style == "map":
        lines = map_true_lines(network, result.state, query_map_state(network, result.state))
    else:
        lines = map_all_lines(network, query_map_state(network, result.state))
    write_lines(flags.r, lines, what="result file")
    return CommandRun(network, result, tuple(lines), style, notes)


def _output_network(model, evidence, items, settings, path: str, notes) -> CommandRun:
    """``-outputNetwork``: the ground network to ``path`` instead of running inference."""
    from hmlv._io import write_lines
    from hmlv.infer.api import ground
    from hmlv.infer.network_text import network_lines

    network = ground(model, evidence, items, settings)
    lines = network_lines(network)
    write_lines(path, lines, what="result file")
    return CommandRun(network, None, tuple(lines), "network", notes)


def run_ground_command(program: str, flags) -> object:
    """Run ``hmlv ground``: ground ``program`` with ``-e``/``-q``/``-cw``/``-ow`` flags and,
    with ``--uai``, write the network in UAI format; returns the network."""
    from hmlv.ground.uai import write_uai
    from hmlv.infer.api import ground, load_model

    if isinstance(flags, (list, tuple)):
        flags = ground_flags_class().parse(flags)
    items = _query_items(flags)
    model, evidence = load_model([program] + flags.split("i"), flags.split("e"))
    network = ground(model, evidence, items, _ground_options(flags, not flags.no_prune))
    if flags.uai:
        write_uai(network, flags.uai, evidence=bool(flags.split("e")))
    return network


def _progress_bar(quiet: bool):
    """A tqdm bar on stderr that appears only for runs over about a second."""
    if quiet:
        return None, None
    import time

    # tqdm (and its multiprocessing lock) is imported only once a run passes a second
    start = time.monotonic()
    holder = []

    class _Bar:
        def close(self) -> None:
            if holder:
                holder[0].close()

    def progress(done: int, total: int) -> None:
        if not holder:
            if time.monotonic() - start < 1.0:
                return
            from tqdm import tqdm

            holder.append(tqdm(total=total, file=sys.stderr, leave=False, unit="step"))
        bar = holder[0]
        if bar.total != total:
            bar.total = total
        bar.n = done
        bar.refresh()

    return _Bar(), progress


def _echo_notes(command: str, notes) -> None:
    for note in notes:
        click.echo(f"hmlv {command}: {note}", err=True)


@main.command("infer", cls=_AlchemyCommand, flag_table=_infer_table,
              context_settings=_ALCHEMY_ARGS)
@click.pass_context
@handle_errors
def infer_command(ctx):
    """Alchemy's infer: -i PROG.mln -e EV.db -r OUT -q PREDS [-bp|-lifted|-ms|-m|-a|-p|-exact].

    Every flag of Alchemy's infer is accepted by its exact name; those that change
    nothing in hmlv say so on stderr.  -memLimit KB: refuse, before grounding it, a
    network predicted to need more memory than this (default 4 GiB).
    """
    flags = infer_flags_class().parse(ctx.args)
    bar, progress = _progress_bar(bool(flags.quiet))
    try:
        run = run_infer_command(flags, progress=progress)
    finally:
        if bar is not None:
            bar.close()
    _echo_notes("infer", run.notes)
    click.echo(f"hmlv infer: {run.summary()}", err=True)


@main.command("ground", cls=_AlchemyCommand, flag_table=_ground_table,
              context_settings=_ALCHEMY_ARGS)
@click.argument("program", type=click.Path())
@click.pass_context
@handle_errors
def ground_command(ctx, program):
    """Ground PROGRAM: -e EV.db -q PREDS [-cw/-ow/-queryEvidence] [--uai OUT.uai] [--no-prune].

    Takes infer's flags; those that only steer inference are read and ignored.
    """
    network = run_ground_command(program, ground_flags_class().parse(ctx.args))
    click.echo(f"hmlv ground: {network.n_vars} ground atoms, {network.n_clauses} ground "
               f"clauses, {network.n_blocks} blocks, {network.stats['seconds']:.3g} s", err=True)


# --- learning commands (learnwts) ------------------------------------------


def _learnwts_table() -> dict:
    from hmlv.learn.options import LEARNWTS_TABLE

    return LEARNWTS_TABLE


@functools.cache
def learnwts_flags_class() -> type:
    """The typed flags object of ``hmlv learnwts`` (built from its flag table)."""
    return _flags_class("LearnwtsFlags", _learnwts_table())


@dataclasses.dataclass(frozen=True)
class LearnwtsRun:
    """What one ``learnwts`` run did (for the command's closing line)."""

    output: str
    result: object
    notes: tuple[str, ...] = ()

    def summary(self) -> str:
        """One line for stderr: method, weights, iterations, output file, seconds."""
        r = self.result
        seconds = sum(r.timings.values())
        return (f"{r.method}: {len(r.weights)} weights, {r.n_iter} iterations, {r.message}; "
                f"wrote {self.output} in {seconds:.3g} s")


def run_learnwts_command(flags, progress=None) -> LearnwtsRun:
    """Run ``learnwts`` from its flags object: learn, then write ``-o`` atomically."""
    from hmlv.errors import ConfigError
    from hmlv.lang.api import load_mln
    from hmlv.learn.api import learn, training_files, write_learned_mln
    from hmlv.learn.options import infer_notes, learning_seed, options_from_flags

    if isinstance(flags, (list, tuple)):
        flags = learnwts_flags_class().parse(flags)
    if not flags.i:
        raise ConfigError("learnwts needs an input .mln (-i)")
    if not flags.o:
        raise ConfigError("learnwts needs an output .mln (-o)")
    trains = training_files(flags.split("t"), flags.l)
    if not trains:
        raise ConfigError("no training database given (-t or -l)")
    given = flags.as_flags()
    options = options_from_flags(given)
    if options.discriminative and not options.non_evidence:
        raise ConfigError("discriminative learning (-d) needs the non-evidence predicates (-ne)")
    program = load_mln(flags.split("i")[0])
    result = learn(program, trains, options.method, options, seed=learning_seed(given),
                   callback=progress)
    write_learned_mln(flags.o, result.models[0], result)
    return LearnwtsRun(flags.o, result, tuple(flags.notes() + infer_notes(given)))


@main.command("learnwts", cls=_AlchemyCommand, flag_table=_learnwts_table,
              context_settings=_ALCHEMY_ARGS)
@click.pass_context
@handle_errors
def learnwts_command(ctx):
    """Alchemy's learnwts: -i PROG.mln -o OUT.mln -t TRAIN.db[,..] [-g | -d -ne PREDS] ...

    Methods: -g (pseudo-likelihood, L-BFGS-B), -d with -dCG (default), -dNewton or
    -dVP.  Every flag of Alchemy's learnwts is accepted by its exact name; those that
    change nothing in hmlv say so on stderr.
    """
    # learning makes many tiny matrix products: threaded BLAS only contends (before numpy loads)
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    flags = learnwts_flags_class().parse(ctx.args)

    def progress(record) -> None:
        objective = "n/a" if record.objective != record.objective else f"{record.objective:.6g}"
        click.echo(f"iteration {record.iteration}: objective {objective}, "
                   f"gradient norm {record.grad_norm:.6g}", err=True)

    quiet = bool(flags.quiet)
    run = run_learnwts_command(flags, progress=None if quiet else progress)
    _echo_notes("learnwts", run.notes)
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
    "--noise", default="none", show_default=True,
    help="none, sp-P, rgb-P, gauss-S, jpeg-Q, joined by '+'."
)
@click.option("--objects", "n_objects", type=int, default=2, show_default=True, help="Per image.")
@click.option(
    "--classes", default="square,triangle,cone,cylinder", show_default=True, help="Classes."
)
@click.option("--rotations", default="0,30,45,60,90", show_default=True, help="Degrees.")
@click.option("--hand-drawn", is_flag=True, help="Wobbly, broken boundaries.")
@click.option("--size", default="640x480", show_default=True, help="Image WIDTHxHEIGHT.")
@click.option("--append", is_flag=True, help="Add to an existing truth.json in OUTDIR.")
@click.option("--style", default=None,
              help="A drawing style family (see docs/detection-protocol.md): thin-aa, thick, "
                   "coloured-ink, filled, hand-drawn, small, front-bases, salt-pepper, "
                   "gaussian, mpl-lines, rough-sketch, rgb, jpeg, mixed, mpl-filled, mpl-hand, "
                   "mpl-noisy. "
                   "Only -n, --seed and --size combine with it.")
@click.pass_context
@handle_errors
def synth_command(
    ctx, outdir, n_images, seed, noise, n_objects, classes, rotations, hand_drawn, size, append,
    style
):
    """Generate synthetic line drawings (thesis §4.3) with OUTDIR/truth.json."""
    import numpy as np
    from tqdm import tqdm

    from hmlv.vision.datasets import synth
    from hmlv.vision.datasets.parsing import parse_names, parse_numbers, parse_size

    if style is not None:
        _styled(ctx, "drawing", style, outdir, n_images, seed, size,
                {"noise": "--noise", "n_objects": "--objects", "classes": "--classes",
                 "rotations": "--rotations", "hand_drawn": "--hand-drawn", "append": "--append"})
        return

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
@click.option("--style", default=None,
              help="A render style family (see docs/detection-protocol.md): plain, granite, "
                   "soft-shadow, wood, all-colours, single-large, mpl-solids (-n scenes of "
                   "3 views; mpl-solids: -n images).  Only -n, --seed and --size combine "
                   "with it.")
@click.pass_context
@handle_errors
def render_command(ctx, outdir, dataset, n_scenes, seed, size, views, style):
    """Render POV-Ray scenes (iCub: 3 views; Kinect: 11 views) with OUTDIR/truth.json."""
    import numpy as np
    from tqdm import tqdm

    from hmlv.vision.datasets import render
    from hmlv.vision.datasets.parsing import parse_names, parse_size

    if style is not None:
        _styled(ctx, "render", style, outdir, n_scenes, seed, size,
                {"dataset": "--set", "views": "--views"})
        return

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


def _styled(ctx, kind, style, outdir, count, seed, size, exclusive):
    """Generate a style family's images for ``hmlv synth`` / ``hmlv render --style``."""
    import numpy as np
    from click.core import ParameterSource
    from tqdm import tqdm

    from hmlv.errors import ConfigError
    from hmlv.vision.datasets import styles
    from hmlv.vision.datasets.parsing import parse_size

    given = [flag for name, flag in exclusive.items()
             if ctx.get_parameter_source(name) is not ParameterSource.DEFAULT]
    if given:
        flags = ", ".join(given)
        raise ConfigError(f"--style fixes what it varies; it does not combine with {flags}")
    chosen = styles.family(style)
    if chosen.kind != kind:
        other = "hmlv render" if chosen.kind == "render" else "hmlv synth"
        raise ConfigError(f"style '{style}' is a {chosen.kind} family: use {other} --style")
    if chosen.generator == "povray":
        from hmlv.vision.datasets.render import find_povray

        find_povray()
    if count < 0:
        raise ConfigError("the number of images must be non-negative")
    total = count * (3 if chosen.generator == "povray" else 1)
    rng = np.random.default_rng(seed)
    with tqdm(total=total, desc=style, unit="img", file=sys.stderr, leave=False) as bar:
        truth = styles.generate_family(style, outdir, count, rng, size=parse_size(size),
                                       progress=bar.update)
    truth_path = os.path.join(outdir, "truth.json")
    click.echo(f"wrote {len(truth.images)} images ({style}, {chosen.split} family) "
               f"and {truth_path}")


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
@click.option("--looks", default="",
              help="Looks active vision takes at each region, in order, comma-separated: "
                   "relaxed, initial, sensitive, curves, closer [the model's; relaxed unless its "
                   "manifest names others].")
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
    if result.images_ignored:
        ignored = result.images_ignored
        shown = ", ".join(ignored[:5])
        more = f" and {len(ignored) - 5} more" if len(ignored) > 5 else ""
        click.echo(f"warning: {detections_path}: ignored detections of "
                   f"{len(result.images_ignored)} image(s) not in {truth_path} "
                   f"(or ambiguous there): {shown}{more}", err=True)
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
