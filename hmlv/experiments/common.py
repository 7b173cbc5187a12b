"""What every experiment does: make a seeded data set, run detection on it, evaluate, write.

Each experiment writes three files into its output folder: ``<name>.csv`` (hmlv's
numbers, one row per configuration), ``<name>.png`` (the plot) and ``<name>.md``
(a markdown table with the thesis's published numbers beside hmlv's, and notes).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hmlv.errors import ConfigError, HmlvError

from .detections import DetectionImage, DetectionSet, detections_from_json
from .metrics import Evaluation, evaluate
from .report import csv_text, write_text

__all__ = ["ExperimentOptions", "ExperimentResult", "DetectRun", "synthetic_set",
           "detect_set", "finish"]


#: seconds one image may take before it is given up (the thesis took 12-40 s per image)
IMAGE_TIME_LIMIT = 60.0


@dataclass(frozen=True)
class ExperimentOptions:
    """Settings shared by every experiment.

    Parameters
    ----------
    out : Path
        Output folder (created); data sets go to ``out/data``.
    quick : bool
        The small CI size (a few images) instead of the default size.
    seed : int
        Seed of every generator and of MC-SAT.
    progress : callable, optional
        Called with ``(done, total)`` as images are processed.
    time_limit : float, optional
        Seconds one image may take before it is given up (counted as nothing detected
        and reported); default 60 s, 15 s at the quick size.  Serial runs only.
    jobs : int
        Worker processes detecting the images of a set (``-j``); 1: one at a time, in
        forked children under the time limit.
    scheduler : str, optional
        A Dask scheduler's address (``--scheduler``): the sets are detected there.
    """

    out: Path
    quick: bool = False
    seed: int = 1
    progress: Callable[[int, int], None] | None = field(default=None, compare=False)
    time_limit: float | None = None
    jobs: int = 1
    scheduler: str | None = None

    @property
    def image_time_limit(self) -> float:
        """The per-image time limit in effect."""
        if self.time_limit is not None:
            return self.time_limit
        return 15.0 if self.quick else IMAGE_TIME_LIMIT

    def __post_init__(self) -> None:
        object.__setattr__(self, "out", Path(self.out))
        if self.seed < 0:
            raise ConfigError(f"the seed must be non-negative, not {self.seed}")
        if self.time_limit is not None and self.time_limit <= 0:
            raise ConfigError(f"the time limit must be positive, not {self.time_limit}")
        if self.jobs < 1:
            raise ConfigError(f"-j must be at least 1, not {self.jobs}")


@dataclass
class ExperimentResult:
    """What an experiment wrote.

    Attributes
    ----------
    name, title : str
    header : list of str
        CSV columns.
    rows : list of list
        CSV rows (hmlv's numbers).
    markdown : str
        The markdown section (table with the thesis beside hmlv, notes).
    csv_path, png_path, md_path : Path
    seconds : float
        Wall time of the experiment.
    """

    name: str
    title: str
    header: list[str]
    rows: list[list]
    markdown: str
    csv_path: Path
    png_path: Path
    md_path: Path
    seconds: float = 0.0

    def column(self, name: str) -> list:
        """One CSV column by its header name."""
        index = self.header.index(name)
        return [row[index] for row in self.rows]


@dataclass
class DetectRun:
    """Detections of a set with per-image seconds and failures."""

    detections: DetectionSet
    seconds: list[float]
    failures: list[tuple[str, str]]

    def evaluate(self, truth, threshold: float = 0.5) -> Evaluation:
        """Evaluate against ``truth``."""
        return evaluate(truth, self.detections, threshold)


class Progress:
    """Counts processed images across an experiment and reports ``(done, total)``."""

    def __init__(self, total: int, callback: Callable[[int, int], None] | None) -> None:
        self.total = total
        self.done = 0
        self.callback = callback

    def step(self, count: int = 1) -> None:
        """Record ``count`` more images."""
        self.done += count
        if self.callback is not None:
            self.callback(self.done, self.total)


def synthetic_set(folder: Path, n_images: int, seed: int, noise: str = "none",
                  classes: Sequence[str] = ("square", "triangle", "cone", "cylinder"),
                  **spec_fields):
    """Generate (or reuse, when already generated with the same settings) a synthetic set.

    Returns
    -------
    TruthSet
    """
    from hmlv.vision.datasets.synth import SyntheticSpec, generate_synthetic_set
    from hmlv.vision.datasets.truth import read_truth

    spec = SyntheticSpec(noise=noise, classes=tuple(classes), **spec_fields)
    stamp = folder / ".spec"
    key = f"{n_images} {seed} {spec!r}\n"
    if (folder / "truth.json").exists() and stamp.exists() and stamp.read_text() == key:
        return read_truth(folder / "truth.json")
    truth = generate_synthetic_set(folder, n_images, np.random.default_rng(seed), spec)
    write_text(stamp, key)
    return truth


def _limited(work: Callable[[], dict], limit: float | None) -> dict:
    """``work()`` (returning the detection JSON of one image), in a forked child with a
    time limit; in-process when ``limit`` is None or fork is unavailable."""
    import multiprocessing

    if limit is None or "fork" not in multiprocessing.get_all_start_methods():
        return work()
    context = multiprocessing.get_context("fork")
    receive, send = context.Pipe(duplex=False)

    def child() -> None:
        try:
            send.send(("ok", work()))
        except HmlvError as error:
            send.send(("error", str(error).splitlines()[0]))
        except Exception as error:  # reported as a failure of this image
            send.send(("error", f"{type(error).__name__}: {error}"))
        finally:
            send.close()

    process = context.Process(target=child, daemon=True)
    process.start()
    send.close()
    try:
        if not receive.poll(limit):
            raise ImageTimeout(f"gave up after {limit:g} s")
        status, payload = receive.recv()
    except EOFError:
        status, payload = "error", "the detection process died"
    finally:
        if process.is_alive():
            process.kill()
        process.join()
        receive.close()
    if status != "ok":
        raise ImageTimeout(payload)
    return payload


class ImageTimeout(HmlvError):
    """One image's detection failed or took longer than the experiment's limit."""


def detect_set(folder: Path, truth, model, options, progress: Progress | None = None,
               detect_one: Callable | None = None,
               time_limit: float | None = IMAGE_TIME_LIMIT, jobs: int = 1,
               scheduler: str | None = None) -> DetectRun:
    """Run the hierarchy on every image of ``truth`` (files in ``folder``).

    Parameters
    ----------
    folder : Path
        Where the images are.
    truth : TruthSet
    model : LoadedModel
    options : DetectOptions
    progress : Progress, optional
    detect_one : callable, optional
        ``(path, entry) -> ImageResult`` replacing :func:`hmlv.detect` (for experiments
        that feed the hierarchy their own evidence).
    time_limit : float, optional
        Seconds an image may take (run in a forked process); a slower image is given up
        and counts as a failure.  None: no limit, in-process.  The first image always
        runs in-process without a limit (its compiled kernels are then shared).

    Returns
    -------
    DetectRun
        A failing image (an :class:`HmlvError`) gets no detections and is listed.
    """
    from hmlv.hierarchy.api import detect

    if jobs > 1 or scheduler is not None:
        return _detect_set_parallel(folder, truth, model, options, progress, detect_one, jobs,
                                    scheduler)
    images, seconds, failures = [], [], []
    for entry in truth.images:
        path = folder / entry.image
        start = time.perf_counter()
        try:
            def work(path=path, entry=entry) -> dict:
                result = (detect_one(path, entry) if detect_one is not None
                          else detect(str(path), model, options))
                return result.to_json()

            # the first image runs in this process, so that the kernels it compiles are
            # inherited by the forked children of the others instead of compiled in each
            limit = None if not images else time_limit
            found = detections_from_json({"images": [_limited(work, limit)]}).images[0]
            images.append(DetectionImage(entry.image, found.detections))
        except HmlvError as error:
            failures.append((entry.image, str(error).splitlines()[0]))
            images.append(DetectionImage(entry.image, ()))
        seconds.append(time.perf_counter() - start)
        if progress is not None:
            progress.step()
    return DetectRun(DetectionSet(tuple(images), str(folder)), seconds, failures)


class _EntryDetector:
    """An experiment's own ``detect_one(path, entry)`` as a batch detector."""

    def __init__(self, detect_one: Callable, entries: dict) -> None:
        self.detect_one = detect_one
        self.entries = entries

    def __call__(self, image, layer0=None, pixels=None):
        return self.detect_one(Path(image), self.entries[image])


def _detect_set_parallel(folder: Path, truth, model, options, progress, detect_one, jobs: int,
                         scheduler) -> DetectRun:
    """:func:`detect_set` on a process pool or a Dask cluster (one detector per worker)."""
    from hmlv.hierarchy.api import Detector
    from hmlv.hierarchy.batch import run_batch

    paths = [str(folder / entry.image) for entry in truth.images]
    if detect_one is not None:
        detector = _EntryDetector(detect_one, dict(zip(paths, truth.images, strict=True)))
    else:
        detector = Detector(model, options)
    batch = run_batch(paths, detector, jobs=jobs, scheduler=scheduler,
                      on_record=lambda _record: progress.step() if progress else None)
    images, seconds, failures = [], [], []
    for entry, record in zip(truth.images, batch.records, strict=True):
        if record.ok:
            found = detections_from_json({"images": [record.entry]}).images[0]
            images.append(DetectionImage(entry.image, found.detections))
        else:
            failures.append((entry.image, record.error.splitlines()[0]))
            images.append(DetectionImage(entry.image, ()))
        seconds.append(float(record.timings.get("total", 0.0)))
    return DetectRun(DetectionSet(tuple(images), str(folder)), seconds, failures)


def finish(name: str, title: str, options: ExperimentOptions, header: list[str],
           rows: list[list], markdown: str, figure, started: float) -> ExperimentResult:
    """Write ``<name>.csv``, ``<name>.png`` and ``<name>.md`` into ``options.out``."""
    from .plots import save_figure

    out = options.out
    out.mkdir(parents=True, exist_ok=True)
    csv_path = write_text(out / f"{name}.csv", csv_text(header, rows))
    png_path = save_figure(figure, out / f"{name}.png")
    md_path = write_text(out / f"{name}.md", markdown)
    return ExperimentResult(name, title, header, rows, markdown, csv_path, png_path, md_path,
                            time.perf_counter() - started)
