"""Evaluation and the thesis's chapter-4 experiments.

* :func:`hmlv.experiments.metrics.evaluate`: precision/recall of detections against truth.
* :func:`hmlv.experiments.registry.run_experiment`: one experiment (``noise``, ``views``, ...)
  into a folder as CSV, PNG and a markdown table beside the thesis's numbers.
"""

from __future__ import annotations

from .common import ExperimentOptions, ExperimentResult
from .detections import DetectionSet, read_detections
from .metrics import Counts, Evaluation, evaluate, iou, match_image
from .registry import EXPERIMENTS, run_all, run_experiment

__all__ = ["Counts", "DetectionSet", "Evaluation", "evaluate", "iou", "match_image",
           "read_detections", "evaluate_files", "EXPERIMENTS", "ExperimentOptions",
           "ExperimentResult", "run_experiment", "run_all"]


def evaluate_files(truth_path, detections_path, threshold: float = 0.5) -> Evaluation:
    """Read a truth file and a detection file and evaluate (see :func:`evaluate`)."""
    from hmlv.vision.datasets.truth import read_truth

    return evaluate(read_truth(truth_path), read_detections(detections_path), threshold)
