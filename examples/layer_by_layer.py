"""Follow one image through the layers of the hierarchy.

Usage::

    python examples/layer_by_layer.py [IMAGE]

``IMAGE`` defaults to ``examples/synthetic/synth_0002.png`` (two squares).
Prints the layer-0 primitives, then for every pass (the first, then one per
active-vision round) and every layer: how many constants and candidate query
atoms it had, and the atoms the interface function kept with their marginals;
last, the final detections::

    layer 0: 8 primitives (line 8)
    pass 0
      layer1: 8 constants, 40 candidates, kept 8
        lstructure(L1, L2)  0.7...
      ...
    detections: square (340, 172, 184, 188) p=0.788

Nothing is written.
"""

from __future__ import annotations

import sys
from collections import Counter
from pathlib import Path

import hmlv


def main(argv: list[str]) -> None:
    default = Path(__file__).resolve().parent / "synthetic" / "synth_0002.png"
    image = Path(argv[0]) if argv else default
    result = hmlv.detect(image, model="synthetic")
    kinds = Counter(g.kind for g in result.layer0.constants.values())
    listing = ", ".join(f"{k} {n}" for k, n in sorted(kinds.items()))
    print(f"layer 0: {len(result.layer0.constants)} primitives ({listing})")
    for index, hierarchy_pass in enumerate(result.passes):
        print(f"pass {index}")
        for report in hierarchy_pass.layers:
            print(f"  {report.layer}: {report.n_constants} constants, "
                  f"{report.n_candidates} candidates, kept {len(report.kept)}")
            for atom in report.kept:
                print(f"    {atom}  {report.marginals[atom]:.4f}")
    for rois in result.rois:
        print(f"active vision looked at {len(rois)} region(s): {rois}")
    for d in result.detections:
        box = tuple(int(round(v)) for v in d.bbox)
        print(f"detections: {d.label} {box} p={d.probability:.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
