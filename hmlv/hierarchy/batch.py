"""Detection over many images: inputs, workers, per-image records, JSON and JSON lines.

:func:`run_batch` runs one detector over a list of images, in this process
(``jobs=1``), on a pool of worker processes on this machine (``jobs=N``), or on
a Dask cluster (``scheduler=ADDRESS``, :mod:`hmlv.hierarchy.dask_batch`).  Each
worker builds its detector once (model, priors check, presets) and keeps it for
every image it is given.  Every image gives an :class:`ImageRecord`, a failing
image one with its error, so one bad image never stops the others; records are
returned in input order whichever worker finished first.  With a
:class:`~hmlv._io.LineLog` (``--jsonl``) each record is appended as one JSON line
as soon as its image is done, and a resumed run takes the records already there.
"""

from __future__ import annotations

import json
import os
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from hmlv.errors import ConfigError, HmlvError, ImageReadError
from hmlv.hierarchy.annotate import annotate, write_png
from hmlv.hierarchy.options import DetectOptions

__all__ = ["IMAGE_SUFFIXES", "collect_images", "ImageRecord", "BatchResult", "run_batch",
           "write_json", "profile_text", "annotated_image", "detect_record",
           "available_cores", "read_records", "finished_records"]

#: file suffixes taken from a directory argument
IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".ppm", ".pgm")


def collect_images(paths: Iterable[str]) -> list[str]:
    """The images named on the command line; a directory gives its image files, sorted.

    Raises
    ------
    ImageReadError
        A path that does not exist, or a directory without images.
    """
    out: list[str] = []
    for given in paths:
        path = Path(given)
        if path.is_dir():
            found = sorted(str(p) for p in path.iterdir()
                           if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES)
            if not found:
                raise ImageReadError(f"directory '{given}' holds no images")
            out.extend(found)
        else:
            out.append(str(given))
    return out


def available_cores() -> int:
    """The cores this process may run on (the default ``-j``)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


@dataclass(frozen=True)
class ImageRecord:
    """What became of one image of a batch.

    Attributes
    ----------
    index : int
        Its position in the input list.
    image : str
        The image as given.
    entry : dict, optional
        Its ``hmlv detect`` JSON entry (``None`` when it failed).
    error : str
        Why it failed (empty when it did not).
    exit_status : int
        0, or the exit status of its error (2 for bad input).
    timings : dict
        Seconds per stage (:attr:`~hmlv.hierarchy.api.ImageResult.timings`).
    """

    index: int
    image: str
    entry: dict | None
    error: str = ""
    exit_status: int = 0
    timings: dict = field(default_factory=dict, compare=False)

    @property
    def ok(self) -> bool:
        return self.entry is not None

    def to_line(self) -> str:
        """The record as one JSON line (``--jsonl``)."""
        data = {"index": self.index, "image": self.image}
        if self.ok:
            data["entry"] = self.entry
        else:
            data["error"] = self.error
            data["exit_status"] = self.exit_status
        data["timings"] = self.timings
        return json.dumps(data, separators=(",", ":"))

    @classmethod
    def from_line(cls, line: str) -> ImageRecord | None:
        """A record read back from a JSON line; ``None`` for a line that is not one."""
        try:
            data = json.loads(line)
            return cls(int(data["index"]), str(data["image"]), data.get("entry"),
                       str(data.get("error", "")), int(data.get("exit_status", 0)),
                       dict(data.get("timings", {})))
        except (ValueError, KeyError, TypeError):
            return None


@dataclass
class BatchResult:
    """Records of a batch, in input order."""

    records: list[ImageRecord] = field(default_factory=list)

    @property
    def failures(self) -> list[ImageRecord]:
        """The records of the images that failed."""
        return [r for r in self.records if not r.ok]

    @property
    def exit_status(self) -> int:
        """0, or the largest exit status of the failures (2 for bad input such as an
        unreadable image)."""
        return max((r.exit_status for r in self.failures), default=0)

    def to_json(self) -> dict:
        """``{"images": [...]}`` in the ``hmlv detect`` schema; failed images are listed
        under ``"failed"`` with their error (the key is absent when none failed)."""
        out: dict = {"images": [r.entry for r in self.records if r.ok]}
        failed = [{"image": r.image, "error": r.error} for r in self.failures]
        if failed:
            out["failed"] = failed
        return out


def annotated_image(result, pixels):
    """The annotated picture (BGR) of one result on its RGB or grey ``pixels``."""
    import cv2

    bgr = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR) if pixels.ndim == 3 else pixels
    return annotate(bgr, result.detections, result.parts_by_name(),
                    dict(result.layer0.constants))


def detect_record(detector, index: int, image: str,
                  annotate_dir: str | os.PathLike | None = None) -> ImageRecord:
    """Run ``detector`` on one image and record the outcome (never raises for the image's
    own failure: an unexpected exception becomes the record's error too)."""
    from hmlv.vision.io import load_image

    try:
        pixels = load_image(image)
        result = detector(image, pixels=pixels)
        if annotate_dir is not None:
            write_png(Path(annotate_dir) / f"{Path(image).stem}.png",
                      annotated_image(result, pixels))
        return ImageRecord(index, image, result.to_json(), timings=dict(result.timings))
    except HmlvError as error:
        return ImageRecord(index, image, None, str(error), error.exit_status)
    except Exception as error:  # noqa: BLE001 - isolate one image's failure
        return ImageRecord(index, image, None,
                           f"detection failed: {type(error).__name__}: {error}", 1)


# --- a pool of processes on this machine -----------------------------------

#: the detector of this worker process (set once, when the worker starts)
_WORKER: dict = {}


def _init_worker(detector) -> None:
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    _WORKER["detector"] = detector


def _pool_task(index: int, image: str, annotate_dir) -> ImageRecord:
    return detect_record(_WORKER["detector"], index, image, annotate_dir)


def _pool_records(todo: list[tuple[int, str]], detector, jobs: int, annotate_dir
                  ) -> Iterator[ImageRecord]:
    """Records of ``todo`` as the pool's workers finish them.  Each worker gets the
    detector once, when it starts (forked: inherited with this process's compiled
    kernels; spawned: unpickled once)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed

    methods = multiprocessing.get_all_start_methods()
    context = multiprocessing.get_context("fork" if "fork" in methods else "spawn")
    if hasattr(detector, "prepare"):
        detector.prepare()  # every model of an auto detector, before the workers start
    pool = ProcessPoolExecutor(max_workers=jobs, mp_context=context, initializer=_init_worker,
                               initargs=(detector,))
    try:
        futures = {pool.submit(_pool_task, i, image, annotate_dir): (i, image)
                   for i, image in todo}
        yield from finished_records(as_completed(futures), futures)
    finally:  # interrupted: the images not started are dropped, not waited for
        pool.shutdown(wait=True, cancel_futures=True)


def finished_records(done: Iterable, futures: dict) -> Iterator[ImageRecord]:
    """The record of each future of ``done`` as it comes (``futures`` maps each future to
    its ``(index, image)``); a future that raised (its worker died) gives a failed
    record.  A future with a ``release`` method (Dask) is released once read."""
    for future in done:
        i, image = futures[future]
        try:
            record = future.result()
        except Exception as error:  # noqa: BLE001 - a worker died on this image
            record = ImageRecord(i, image, None,
                                 f"detection failed: {type(error).__name__}: {error}", 1)
        yield record
        release = getattr(future, "release", None)
        if release is not None:
            release()


def read_records(lines: Iterable[str], images: list[str]) -> dict[int, ImageRecord]:
    """The successful records among ``lines`` that belong to this input list (same
    position and image); a line that is not a record, or a torn one, is ignored."""
    done: dict[int, ImageRecord] = {}
    for line in lines:
        record = ImageRecord.from_line(line)
        if (record is not None and record.ok and 0 <= record.index < len(images)
                and images[record.index] == record.image):
            done[record.index] = record
    return done


def run_batch(images: list[str], model, options: DetectOptions | None = None, *,
              annotate_dir: str | os.PathLike | None = None, jobs: int = 1,
              scheduler=None, log=None,
              on_record: Callable[[ImageRecord], None] | None = None) -> BatchResult:
    """Detect objects in every image; a failing image is recorded and the rest go on.

    Parameters
    ----------
    images : list of str
    model : str, path-like, LoadedModel, Detector or AutoDetector
        The model (``"auto"``: chosen per image, :mod:`hmlv.hierarchy.choose`), or a
        detector already made (then ``options`` is not used); the detector is made
        once and sent once to each worker.
    options : DetectOptions, optional
    annotate_dir : path, optional
        Write ``<stem>.png`` with the detections drawn for every image here.
    jobs : int
        Worker processes on this machine (1: in this process).
    scheduler : str or distributed.Client, optional
        Run on this Dask cluster instead (``jobs`` is then ignored).
    log : LineLog, optional
        Append each record as a JSON line when its image is done; the successful
        records already in it (a resumed run) are taken as they are.
    on_record : callable, optional
        Called with each record as soon as its image is done (or taken from ``log``).

    Returns
    -------
    BatchResult
        The records in input order.
    """
    from hmlv.hierarchy.choose import make_detector

    if jobs < 1:
        raise ConfigError(f"-j must be at least 1, not {jobs}")
    detector = make_detector(model, options or DetectOptions())
    done = read_records(log.lines, images) if log is not None else {}
    for record in done.values():
        if on_record is not None:
            on_record(record)
    todo = [(i, image) for i, image in enumerate(images) if i not in done]
    if scheduler is not None:
        from hmlv.hierarchy.dask_batch import dask_records

        stream = dask_records(todo, detector, scheduler, annotate_dir)
    elif jobs > 1 and len(todo) > 1:
        stream = _pool_records(todo, detector, min(jobs, len(todo)), annotate_dir)
    else:
        stream = (detect_record(detector, i, image, annotate_dir) for i, image in todo)
    for record in stream:
        done[record.index] = record
        if log is not None:
            log.append(record.to_line())
        if on_record is not None:
            on_record(record)
    return BatchResult([done[i] for i in range(len(images))])


def write_json(path: str | os.PathLike, data: dict) -> None:
    """Write JSON atomically (through :mod:`hmlv._io`)."""
    from hmlv._io import write_text

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    write_text(path, json.dumps(data, indent=1) + "\n", what="JSON file")


def profile_text(records) -> str:
    """Seconds per stage and per layer, summed over images, with the per-image mean."""
    totals: dict[str, float] = {}
    records = [r for r in records if r.timings]
    for r in records:
        for key, sec in r.timings.items():
            totals[key] = totals.get(key, 0.0) + sec
    n = max(1, len(records))
    order = ["layer0", "layers", "decision", "active_vision", "total"]
    keys = [k for k in order if k in totals] + sorted(k for k in totals if k not in order)
    lines = [f"{'stage':<24} {'total s':>10} {'per image ms':>14}"]
    lines += [f"{k:<24} {totals[k]:>10.4f} {1000 * totals[k] / n:>14.2f}" for k in keys]
    return "\n".join(lines)
