"""Detect shapes in the sample line drawings and compare with their ground truth.

Usage::

    python examples/detect_shapes.py [IMAGE_DIR]

``IMAGE_DIR`` defaults to ``examples/synthetic`` (beside this script) and must
hold PNG images and a ``truth.json``.  Runs :func:`hmlv.detect` with the bundled
``synthetic`` model on every image and prints, per image, the true labels and
each detection (label, box ``x,y,w,h``, probability)::

    synth_0000.png  truth: cylinder, triangle
        triangle   (494, 344, 124, 112)  p=0.742
        ...

Nothing is written.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import hmlv


def main(argv: list[str]) -> None:
    folder = Path(argv[0]) if argv else Path(__file__).resolve().parent / "synthetic"
    truth = json.loads((folder / "truth.json").read_text())
    for entry in truth["images"]:
        result = hmlv.detect(folder / entry["image"], model="synthetic")
        labels = ", ".join(sorted(o["label"] for o in entry["objects"]))
        print(f"{entry['image']}  truth: {labels}")
        for d in result.detections:
            box = tuple(int(round(v)) for v in d.bbox)
            print(f"    {d.label:<10} {box}  p={d.probability:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
