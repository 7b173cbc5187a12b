"""The texture-only baseline of thesis §4.5.2 (Table 4.8).

"The baseline detector uses a single level MLN to detect cubes based on the texture
value and the contour dimensions.  The texture evidence is obtained in the same way as
described previously, except that it is now extracted in the initial stage instead of
lines and sectors.  Thus the baseline detector does not run the active vision stage."

Here: the texture operator (GLCM over contour regions above an area threshold,
:mod:`hmlv.vision.operators.texture`) runs on the whole image with the dataset
preset's texture settings (its active-vision column's, where the hierarchy uses
texture; otherwise the operator's defaults with the preset's ``texture_min_area``);
the texture regions alone are the layer-0 evidence of the one-layer model
``mln_files/texture`` (``textureCube(tx)`` from ``isTexture(tx)`` and
``suitableTexture(tx)``), run by :func:`hmlv.detect` with ``layer0=`` and active vision
off.
"""

from __future__ import annotations

from hmlv.hierarchy.api import DetectOptions, ImageResult, detect
from hmlv.hierarchy.layermodel import LoadedModel, load_model

__all__ = ["BASELINE_MODEL", "texture_evidence", "detect_texture_baseline"]

#: the bundled one-layer model of the baseline
BASELINE_MODEL = "texture"


def texture_evidence(pixels, preset: str, image_name: str = "<array>"):
    """Layer-0 evidence of the baseline: the texture regions of the whole image only.

    Parameters
    ----------
    pixels : ndarray
        The image (RGB or grey ``uint8``).
    preset : str
        Vision preset of the dataset (``real``, ``icub``, ``synthetic``).
    image_name : str

    Returns
    -------
    Layer0
        Texture constants only (``T1``, ``T2``, ...).
    """
    from hmlv.vision.api import extract
    from hmlv.vision.evidence import Layer0
    from hmlv.vision.presets import load_preset

    active = load_preset(preset, relaxed=True)
    texture = active.params.texture
    overrides = {"texture.enabled": True, "corners.enabled": False}
    if texture.enabled:
        overrides.update({"texture.min_area": texture.min_area, "texture.levels": texture.levels,
                          "texture.distance": texture.distance,
                          "texture.chroma_gain": texture.chroma_gain,
                          "texture.lightness_gain": texture.lightness_gain})
    else:
        overrides["texture.min_area"] = active.tolerances.texture_min_area
    found = extract(pixels, preset=preset, relaxed=False, overrides=overrides)
    textures = [g for g in found.constants.values() if g.kind == "texture"]
    return Layer0.from_primitives(image_name, found.size, textures=textures)


def detect_texture_baseline(image, preset: str, model: LoadedModel | None = None,
                            seed: int = 1, method: str = "bp") -> ImageResult:
    """Run the texture-only baseline on one image.

    Parameters
    ----------
    image : str, path-like or ndarray
    preset : str
        Vision preset of the dataset (its tolerances decide ``suitableTexture``).
    model : LoadedModel, optional
        Default: the bundled ``texture`` model.
    seed : int
    method : {"bp", "mcsat"}

    Returns
    -------
    ImageResult
    """
    from hmlv.vision.io import load_image

    model = model or load_model(BASELINE_MODEL)
    pixels = load_image(image)
    layer0 = texture_evidence(pixels, preset, str(image))
    options = DetectOptions(active_vision=False, method=method, seed=seed, preset=preset)
    return detect(pixels, model, options, layer0=layer0)
