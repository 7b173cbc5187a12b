"""The model for each image: ``hmlv detect --model auto`` (the default).

:func:`~hmlv.vision.style.estimate_style` tells from the pixels what kind of
picture an image is, and :data:`STYLE_MODELS` names the bundled model made for
that kind: line drawings go to ``synthetic`` (thesis Table A.1), rendered or
photographed plain objects to ``icub`` (Table A.2), a textured object such as a
Rubik's-style cube to ``real`` (Table A.3).  Each model's detector is made once,
when first needed, and reused for every later image of its kind.
"""

from __future__ import annotations

import os

from hmlv.errors import ConfigError
from hmlv.hierarchy.api import Detector, ImageResult
from hmlv.hierarchy.layermodel import LoadedModel, load_model
from hmlv.hierarchy.options import DetectOptions

__all__ = ["AUTO", "STYLE_MODELS", "AutoDetector", "make_detector"]

#: the model name that asks for a choice per image
AUTO = "auto"

#: the bundled model for each picture style of :mod:`hmlv.vision.style`
STYLE_MODELS = {"drawing": "synthetic", "render": "icub", "textured": "real"}


class AutoDetector:
    """A detector that picks, per image, the bundled model fitting the picture.

    Parameters
    ----------
    options : DetectOptions, optional
        Shared by every model.  With class priors, only models that have every prior
        class are chosen (a style whose model lacks one falls back to the first model
        that has them all).

    Raises
    ------
    ConfigError
        No bundled model has every prior class.
    """

    def __init__(self, options: DetectOptions | None = None) -> None:
        self.options = options or DetectOptions()
        self._detectors: dict[str, Detector] = {}
        wanted = set(self.options.priors.classes)
        self.allowed = [name for name in dict.fromkeys(STYLE_MODELS.values())
                        if wanted <= {o.label for o in load_model(name).manifest.objects}]
        if not self.allowed:
            raise ConfigError(f"no bundled model has all the prior classes "
                              f"{', '.join(sorted(wanted))}; give --model")

    def model_for(self, style: str) -> str:
        """The model used for a picture style."""
        name = STYLE_MODELS[style]
        return name if name in self.allowed else self.allowed[0]

    def detector(self, name: str) -> Detector:
        """The detector of one bundled model (made on first use)."""
        if name not in self._detectors:
            self._detectors[name] = Detector(name, self.options)
        return self._detectors[name]

    def prepare(self) -> None:
        """Make every model's detector now (before worker processes are forked)."""
        for name in self.allowed:
            self.detector(name)

    def __call__(self, image, layer0=None, pixels=None) -> ImageResult:
        """Detect the objects of one image with the model its style calls for."""
        from hmlv.vision.io import load_image
        from hmlv.vision.style import estimate_style

        if pixels is None:
            pixels = load_image(image)
        name = self.model_for(estimate_style(pixels).style)
        return self.detector(name)(image, layer0, pixels, model_name=name)


def make_detector(model: str | os.PathLike | LoadedModel | Detector | AutoDetector = AUTO,
                  options: DetectOptions | None = None) -> Detector | AutoDetector:
    """The detector for ``model``: ``"auto"``, a bundled name, a folder, a loaded model,
    or a detector already made (any callable ``(image, layer0, pixels) -> ImageResult``,
    returned as it is)."""
    if callable(model) and not isinstance(model, (str, os.PathLike)):
        return model
    if isinstance(model, str) and model == AUTO:
        return AutoDetector(options)
    return Detector(model, options)
