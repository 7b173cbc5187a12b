"""What the drawing-set generators share: balanced draws over a set, and the loop that
writes each image and the set's ``truth.json``."""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TypeVar

import numpy as np

from hmlv.errors import ConfigError

from .files import write_png
from .truth import TruthImage, TruthSet, write_truth

__all__ = ["balanced", "write_image_set"]

T = TypeVar("T")


def balanced(values: Sequence[T], total: int, rng: np.random.Generator) -> list[T]:
    """``total`` items cycling through ``values``, in an order shuffled by ``rng`` (each
    value as often as any other, give or take one).

    Parameters
    ----------
    values : sequence
        What to draw from (not empty when ``total > 0``).
    total : int
        How many items.
    rng : numpy.random.Generator
        The shuffle's randomness (untouched when ``total`` is not positive).

    Returns
    -------
    list
    """
    tiled = [values[i % len(values)] for i in range(total)]
    return [tiled[i] for i in rng.permutation(total)] if total > 0 else []


def write_image_set(outdir: str | os.PathLike, n_images: int,
                    draw: Callable[[int, str], tuple[np.ndarray, TruthImage]], *,
                    prefix: str, progress: Callable[[int], None] | None = None) -> TruthSet:
    """Draw ``n_images`` images into ``outdir`` (created if missing) and write their
    ``truth.json``.

    Parameters
    ----------
    outdir : path-like
        Output folder.
    n_images : int
        How many images (``ConfigError`` when negative).
    draw : callable
        ``draw(index, name)`` gives image ``index`` (RGB ``uint8``) and its truth under
        the file name ``name``, ``{prefix}{index:04d}.png``.
    prefix : str
        Start of the image names.
    progress : callable, optional
        Called with 1 after each image.

    Returns
    -------
    TruthSet
        What ``outdir/truth.json`` holds.
    """
    if n_images < 0:
        raise ConfigError("the number of images must be non-negative")
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    entries = []
    for i in range(n_images):
        name = f"{prefix}{i:04d}.png"
        image, entry = draw(i, name)
        write_png(outdir / name, image)
        entries.append(entry)
        if progress is not None:
            progress(1)
    truth = TruthSet(tuple(entries))
    write_truth(outdir / "truth.json", truth)
    return truth
