"""Detection over many images: collecting inputs, per-image failures, JSON and pictures."""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path

from hmlv.errors import HmlvError, ImageReadError
from hmlv.hierarchy.annotate import annotate, write_png
from hmlv.hierarchy.api import DetectOptions, ImageResult, detect
from hmlv.hierarchy.layermodel import LoadedModel

__all__ = ["IMAGE_SUFFIXES", "collect_images", "BatchResult", "run_batch", "write_json",
           "profile_text", "annotated_image"]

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


@dataclass
class BatchResult:
    """Results of a batch: per image (in input order) and the failures with their errors."""

    results: list[ImageResult] = field(default_factory=list)
    failures: list[tuple[str, HmlvError]] = field(default_factory=list)

    @property
    def exit_status(self) -> int:
        """0, or the largest exit status of the failures (2 for bad input such as an
        unreadable image)."""
        return max((e.exit_status for _, e in self.failures), default=0)

    def to_json(self) -> dict:
        """``{"images": [...]}`` in the ``hmlv detect`` schema (failed images left out)."""
        return {"images": [r.to_json() for r in self.results]}


def annotated_image(result: ImageResult, pixels):
    """The annotated picture (BGR) of one result on its RGB or grey ``pixels``."""
    import cv2

    bgr = cv2.cvtColor(pixels, cv2.COLOR_RGB2BGR) if pixels.ndim == 3 else pixels
    return annotate(bgr, result.detections, result.parts_by_name(),
                    dict(result.layer0.constants))


def run_batch(images: list[str], model: LoadedModel, options: DetectOptions,
              annotate_dir: str | os.PathLike | None = None,
              on_error: Callable[[str, HmlvError], None] | None = None,
              progress: Callable[[], None] | None = None) -> BatchResult:
    """Detect objects in every image; a failing image is recorded and the rest go on.

    Parameters
    ----------
    images : list of str
    model : LoadedModel
    options : DetectOptions
    annotate_dir : path, optional
        Write ``<stem>.png`` with the detections drawn for every image here.
    on_error : callable, optional
        Called with the image and its error as soon as an image fails.
    progress : callable, optional
        Called once after each image.
    """
    from hmlv.vision.io import load_image

    batch = BatchResult()
    for image in images:
        try:
            result = detect(image, model, options)
            batch.results.append(result)
            if annotate_dir is not None:
                picture = annotated_image(result, load_image(image))
                write_png(Path(annotate_dir) / f"{Path(image).stem}.png", picture)
        except HmlvError as error:
            batch.failures.append((image, error))
            if on_error is not None:
                on_error(image, error)
        except Exception as error:  # noqa: BLE001 - isolate one image's failure
            # an unexpected failure on one image must not stop the batch either
            wrapped = HmlvError(f"detection failed: {type(error).__name__}: {error}")
            batch.failures.append((image, wrapped))
            if on_error is not None:
                on_error(image, wrapped)
        if progress is not None:
            progress()
    return batch


def write_json(path: str | os.PathLike, data: dict) -> None:
    """Write JSON atomically (temporary file in the same folder, then rename)."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            json.dump(data, handle, indent=1)
            handle.write("\n")
        os.replace(tmp, target)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def profile_text(results: list[ImageResult]) -> str:
    """Seconds per stage and per layer, summed over images, with the per-image mean."""
    totals: dict[str, float] = {}
    for r in results:
        for key, sec in r.timings.items():
            totals[key] = totals.get(key, 0.0) + sec
    n = max(1, len(results))
    order = ["layer0", "layers", "decision", "active_vision", "total"]
    keys = [k for k in order if k in totals] + sorted(k for k in totals if k not in order)
    lines = [f"{'stage':<24} {'total s':>10} {'per image ms':>14}"]
    lines += [f"{k:<24} {totals[k]:>10.4f} {1000 * totals[k] / n:>14.2f}" for k in keys]
    return "\n".join(lines)
