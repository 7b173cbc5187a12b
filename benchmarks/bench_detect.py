"""Detection on line-drawing style families: precision / recall per family and class.

The development protocol of ``docs/detection-protocol.md``: each chosen family is
generated fresh (``hmlv synth --style NAME``; never the bundled examples) into its
own folder with one seed, ``hmlv detect`` runs on every image, and hmlv's
evaluator scores it (IoU >= 0.5, same label, most probable detection first).
Prints per family and over all: P / R overall and per class (square, triangle,
cone, cylinder, train), and seconds per 640x480 image (median, max; wall clock,
and CPU in brackets, which machine load disturbs less).

* ``--split dev`` (default): the tuning families, seed 7001 unless ``--seed``.
* ``--split report``: the held-out families; ``--seed`` is required, chosen after
  the last tuning decision.
* ``--families a,b`` runs exactly those; ``--holdout c`` leaves ``c`` out
  (leave-one-style-out); ``--model cli`` runs ``hmlv detect DIR --json`` as a
  user would, with its default model (time per image is then the run's total,
  start-up included, divided by the images).

Usage::

    python benchmarks/bench_detect.py [--split dev|report|all] [--families LIST]
        [--holdout LIST] [--n 20] [--seed S] [--model synthetic|cli|DIR]
        [--no-active-vision] [--keep DIR] [--json OUT]
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from detect_protocol import main  # noqa: E402

from hmlv.vision.datasets.styles import DRAWING  # noqa: E402

LABELS = ("square", "triangle", "cone", "cylinder", "train")

if __name__ == "__main__":
    sys.exit(main(DRAWING, LABELS, 20, "auto", __doc__))
