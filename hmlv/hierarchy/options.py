"""The one settings object of detection, from the command line to the layer runner.

:class:`DetectOptions` is built once (by ``hmlv detect``, an experiment or a
caller of :func:`hmlv.detect`) and handed down unchanged: the detector, the
batch workers, each pass through the layers (:func:`~hmlv.hierarchy.runner.
run_hierarchy`) and active vision read their settings from it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from hmlv.errors import ConfigError
from hmlv.hierarchy.active import LOOKS, RoiOptions
from hmlv.hierarchy.decision import Priors

__all__ = ["DetectOptions", "METHODS"]

#: inference algorithms a layer can run
METHODS = ("bp", "mcsat")


@dataclass(frozen=True)
class DetectOptions:
    """Settings of :func:`hmlv.detect` and of ``hmlv detect``.

    Parameters
    ----------
    active_vision : bool
        Look harder at regions of interest after the first pass.
    av_rounds : int
        Largest number of active-vision rounds (thesis: 1).
    method : {"bp", "mcsat"}
        Inference algorithm of the layers.
    seed : int
        Random seed (MC-SAT); every pass starts its own generator from it.
    priors : Priors
        Prior on category and quadrant (uniform by default).
    keep_layers : str or Path, optional
        Directory to write every layer's ``.mln`` / ``.db`` to; the layers are then
        solved from that very text (without it, the evidence goes to the grounder as
        arrays).
    preset : str, optional
        Vision preset (default: the manifest's).
    rois : RoiOptions
        Bounds on the regions of interest of active vision
        (:func:`~hmlv.hierarchy.active.plan_rois`).
    looks : tuple of str
        The looks active vision takes at each region, in order
        (:func:`~hmlv.hierarchy.active.look_harder`): ``"relaxed"``, ``"initial"``,
        ``"sensitive"``, ``"curves"``.  Empty: the model's (its manifest's decision
        ``looks``, ``relaxed`` unless it says otherwise).
    """

    active_vision: bool = True
    av_rounds: int = 1
    method: str = "bp"
    seed: int = 1
    priors: Priors = field(default_factory=Priors)
    keep_layers: str | Path | None = None
    preset: str | None = None
    rois: RoiOptions = field(default_factory=RoiOptions)
    looks: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.av_rounds < 0:
            raise ConfigError(f"av_rounds must be >= 0, not {self.av_rounds}")
        if self.method not in METHODS:
            raise ConfigError(f"inference must be 'bp' or 'mcsat', not '{self.method}'")
        object.__setattr__(self, "looks", tuple(self.looks))
        bad = [look for look in self.looks if look not in LOOKS]
        if bad:
            raise ConfigError(f"looks must be some of {', '.join(LOOKS)}, not {self.looks}")
