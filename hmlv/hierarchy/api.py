"""``hmlv.detect``: the whole system on one image (thesis Fig. 3.1).

Image -> layer 0 (strict preset, or evidence given) -> layers 1..N -> decision ->
active vision (regions of interest from every partial hypothesis,
:func:`~hmlv.hierarchy.active.plan_rois`; relaxed preset there, merged evidence,
layers 1..N again, at most ``av_rounds`` times) -> final MAP over labels -> detections.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hmlv.errors import ConfigError, did_you_mean
from hmlv.hierarchy.active import LookPresets, look_harder, plan_rois, reachable_labels
from hmlv.hierarchy.decision import Detection, Priors, final_map
from hmlv.hierarchy.layermodel import LoadedModel, load_model
from hmlv.hierarchy.options import DetectOptions
from hmlv.hierarchy.runner import HierarchyResult, primitive_parts, run_hierarchy

__all__ = ["DetectOptions", "ImageResult", "Detector", "detect", "check_priors",
           "DEFAULT_MODEL"]

#: the bundled model used when none is given
DEFAULT_MODEL = "synthetic"


@dataclass(frozen=True)
class ImageResult:
    """Detections of one image, with what led to them.

    Attributes
    ----------
    image : str
        The image's name as given.
    size : (int, int)
        Width and height.
    detections : list of Detection
    passes : list of HierarchyResult
        One per pass through the layers (the first, then one per active-vision round).
    rois : list of list of (x, y, w, h)
        The regions looked at in each active-vision round.
    layer0 : Layer0
        The final (merged) layer-0 evidence.
    timings : dict
        Seconds per stage: ``layer0``, ``layers``, ``decision``, ``active_vision``, and
        per layer ``layerN.routines`` / ``layerN.inference`` / ``layerN.interface``.
    model : str
        The model's name when it was chosen for this image (``--model auto``), else
        empty.
    """

    image: str
    size: tuple[int, int]
    detections: list[Detection]
    passes: list[HierarchyResult]
    rois: list[list[tuple[int, int, int, int]]]
    layer0: object
    timings: dict
    model: str = ""

    def to_json(self) -> dict:
        """``{"image": ..., "detections": [...]}`` as in the ``hmlv detect`` schema, with
        ``"model"`` when the model was chosen per image."""
        out = {"image": self.image}
        if self.model:
            out["model"] = self.model
        out["detections"] = [d.to_json() for d in self.detections]
        return out

    def parts_by_name(self) -> dict:
        """Every part of the last pass and every layer-0 primitive, by constant name."""
        out = {}
        if self.passes:
            out.update({p.name: p for p in self.passes[-1].parts})
        return out


def _add(timings: dict, key: str, value: float) -> None:
    timings[key] = timings.get(key, 0.0) + value


def _record(timings: dict, result: HierarchyResult) -> None:
    for report in result.layers:
        for stage, sec in report.timings.items():
            _add(timings, f"{report.layer}.{stage}", sec)
            _add(timings, "layers", sec)


def check_priors(manifest, priors: Priors) -> None:
    """Raise :class:`ConfigError` for a prior class the model does not have."""
    labels = [o.label for o in manifest.objects]
    for label in priors.classes:
        if label not in labels:
            raise ConfigError(f"prior class '{label}' is not a class of model '{manifest.name}'"
                              f"{did_you_mean(label, labels)}; its classes: {', '.join(labels)}")


class Detector:
    """A model, its vision presets and the detection settings, resolved once.

    Everything that does not depend on the image is done here, once per batch (or
    per batch worker): the model is parsed and checked, the priors are checked
    against its classes, and the presets of layer 0 and of the active-vision looks
    are loaded when first needed and then kept.  Calling the detector runs the
    whole system on one image.

    Parameters
    ----------
    model : str, path-like or LoadedModel
        A model directory or a bundled model's name, or a loaded model.
    options : DetectOptions, optional

    Raises
    ------
    ModelError
        The model directory, its manifest or a layer file is malformed.
    ConfigError
        A prior class that the model does not have, or an unknown preset.
    """

    def __init__(self, model: str | os.PathLike | LoadedModel = DEFAULT_MODEL,
                 options: DetectOptions | None = None) -> None:
        from hmlv.vision.presets import load_preset

        self.options = options or DetectOptions()
        self.model = model if isinstance(model, LoadedModel) else load_model(model)
        manifest = self.model.manifest
        check_priors(manifest, self.options.priors)
        name = self.options.preset or manifest.preset
        self.presets = LookPresets(name, initial=load_preset(name, relaxed=False))
        self.reach = reachable_labels(manifest)

    @property
    def preset(self):
        """The initial-column preset (layer 0 and the routines' tolerances)."""
        return self.presets.get("initial")

    def __call__(self, image, layer0=None, pixels=None, model_name: str = "") -> ImageResult:
        """Detect the objects of one image (see :func:`detect`).

        Parameters
        ----------
        image : str, path-like or ndarray
        layer0 : Layer0, optional
            Layer-0 evidence to start from instead of extracting it.
        pixels : ndarray, optional
            The image already read (``image`` then only names it).
        model_name : str
            Recorded in the result as the model chosen for this image.
        """
        from hmlv.vision.io import load_image

        options, loaded = self.options, self.model
        manifest = loaded.manifest
        preset = self.preset
        timings: dict[str, float] = {}
        t0 = time.perf_counter()
        if pixels is None:
            pixels = load_image(image)
        name = "<array>" if isinstance(image, np.ndarray) else os.fspath(image)
        if layer0 is None:
            from hmlv.vision.extract import extract_layer0

            layer0 = extract_layer0(pixels, preset, image_name=name)
        elif tuple(int(v) for v in layer0.size) != (pixels.shape[1], pixels.shape[0]):
            raise ConfigError(f"layer-0 evidence of size {tuple(layer0.size)} given for an "
                              f"image of size {(pixels.shape[1], pixels.shape[0])}")
        size = tuple(int(v) for v in layer0.size)
        _add(timings, "layer0", time.perf_counter() - t0)
        stem = Path(name).stem + "-" if name != "<array>" else ""

        def one_pass(evidence, index: int) -> HierarchyResult:
            result = run_hierarchy(loaded, evidence, preset.tolerances, options,
                                   stem=f"{stem}pass{index}-")
            _record(timings, result)
            return result

        passes = [one_pass(layer0, 0)]
        t1 = time.perf_counter()
        detections = final_map(passes[-1].candidates, manifest.region_iou,
                               parts=passes[-1].parts, constants=layer0.constants)
        _add(timings, "decision", time.perf_counter() - t1)
        rounds: list[list[tuple[int, int, int, int]]] = []
        for _ in range(options.av_rounds if options.active_vision else 0):
            t2 = time.perf_counter()
            lone = [p for ps in primitive_parts(loaded, layer0).values() for p in ps]
            rois = plan_rois(passes[-1].parts, lone, detections, options.priors, size,
                             manifest, self.reach, options.rois)
            _add(timings, "decision", time.perf_counter() - t2)
            if not rois:
                break
            t3 = time.perf_counter()
            merged = look_harder(pixels, layer0, self.presets, rois, preset.tolerances,
                                 options.looks or manifest.looks)
            _add(timings, "active_vision", time.perf_counter() - t3)
            rounds.append(rois)
            if len(merged.constants) == len(layer0.constants):
                break
            layer0 = merged
            passes.append(one_pass(layer0, len(passes)))
            t4 = time.perf_counter()
            detections = final_map(passes[-1].candidates, manifest.region_iou,
                                   parts=passes[-1].parts, constants=layer0.constants)
            _add(timings, "decision", time.perf_counter() - t4)
        timings["total"] = time.perf_counter() - t0
        return ImageResult(name, size, detections, passes, rounds, layer0, timings, model_name)


def detect(image, model: str | os.PathLike | LoadedModel | Detector = "auto",
           options: DetectOptions | None = None, layer0=None, **kwargs) -> ImageResult:
    """Detect the objects of one image with a hierarchical MLN model.

    Parameters
    ----------
    image : str, path-like or ndarray
        An image file, or a ``uint8`` array.
    model : str, path-like, LoadedModel or Detector
        ``"auto"`` (the default, as for ``hmlv detect``: the bundled model that
        fits the picture, :mod:`hmlv.hierarchy.choose`), a bundled model's name, a
        model directory (``mln_files/synthetic``), or a :class:`Detector` made once
        for many images (its options are used).
    options : DetectOptions, optional
        Settings; or give its fields as keywords (``active_vision=False``).
    layer0 : Layer0, optional
        Layer-0 evidence to start from instead of extracting it from the image (the
        image is still read: active vision re-extracts its regions of interest).  Its
        size must be the image's.

    Returns
    -------
    ImageResult

    Raises
    ------
    ImageReadError
        The image cannot be read.
    ModelError
        The model directory, its manifest or a layer file is malformed.
    ConfigError
        ``layer0`` is not the size of the image.

    Examples
    --------
    >>> result = hmlv.detect("examples/synthetic/square.png")  # doctest: +SKIP
    >>> [(d.label, d.bbox) for d in result.detections]  # doctest: +SKIP
    [('square', (100.0, 100.0, 200.0, 200.0))]
    """
    if options is not None and kwargs:
        raise ConfigError("give either options=DetectOptions(...) or keywords, not both")
    if isinstance(model, Detector):
        if options is not None or kwargs:
            raise ConfigError("a Detector brings its own options")
        return model(image, layer0)
    if isinstance(model, str) and model == "auto":
        from hmlv.hierarchy.choose import AutoDetector

        return AutoDetector(options or DetectOptions(**kwargs))(image, layer0)
    return Detector(model, options or DetectOptions(**kwargs))(image, layer0)
