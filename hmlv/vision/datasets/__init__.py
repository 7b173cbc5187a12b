"""Dataset generators with ground truth: the synthetic line drawings (``hmlv synth``)
and POV-Ray scenes standing in for the iCub and Kinect sets (``hmlv render``).

The ground-truth schema (``truth.json``) is in :mod:`hmlv.vision.datasets.truth`.
"""

from __future__ import annotations

from .noise import NoiseTerm, apply_noise, format_noise, parse_noise
from .povray import PovrayNotFoundError
from .render import RENDER_SETS, RenderSpec, Scene, generate_render_set, make_scene
from .shapes import SYNTHETIC_LABELS, Arc, Segment, arc_points, segment_points
from .synth import (
    SyntheticImage,
    SyntheticObject,
    SyntheticSpec,
    draw_synthetic,
    generate_synthetic_set,
)
from .truth import LABELS, TruthImage, TruthObject, TruthSet, read_truth, write_truth

__all__ = [
    "LABELS",
    "RENDER_SETS",
    "PovrayNotFoundError",
    "RenderSpec",
    "Scene",
    "generate_render_set",
    "make_scene",
    "SYNTHETIC_LABELS",
    "Arc",
    "NoiseTerm",
    "Segment",
    "SyntheticImage",
    "SyntheticObject",
    "SyntheticSpec",
    "TruthImage",
    "TruthObject",
    "TruthSet",
    "apply_noise",
    "arc_points",
    "draw_synthetic",
    "format_noise",
    "generate_synthetic_set",
    "parse_noise",
    "read_truth",
    "segment_points",
    "write_truth",
]
