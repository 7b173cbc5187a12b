"""Seeded rendered sets (POV-Ray), generated once per settings and reused."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hmlv.errors import ConfigError

from .report import write_text

__all__ = ["rendered_set"]


def rendered_set(folder: Path, dataset: str, n_scenes: int, seed: int,
                 views: tuple[str, ...] | None = None, progress=None):
    """Render (or reuse) ``n_scenes`` scenes of ``dataset`` (``icub`` or ``kinect``).

    Raises
    ------
    ConfigError
        POV-Ray is not installed (the rendered sets need it).
    """
    from hmlv.errors import HmlvError
    from hmlv.vision.datasets import render
    from hmlv.vision.datasets.truth import read_truth

    spec = render.RenderSpec(dataset=dataset)
    stamp = folder / ".spec"
    key = f"{n_scenes} {seed} {views} {spec!r}\n"
    if (folder / "truth.json").exists() and stamp.exists() and stamp.read_text() == key:
        return read_truth(folder / "truth.json")
    try:
        render.find_povray()
    except HmlvError as error:
        raise ConfigError(f"the {dataset} set needs POV-Ray: {error.message}") from None
    truth = render.generate_render_set(folder, n_scenes, np.random.default_rng(seed), spec,
                                       views=views, progress=progress)
    write_text(stamp, key)
    return truth
