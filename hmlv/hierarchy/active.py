"""Active vision (thesis §3.3.4): look harder at regions of interest.

Layer 0 is rerun with the preset's relaxed (active-vision) parameters on each
region the decision module chose, and the new primitives are merged into the
old evidence (:func:`hmlv.vision.evidence.merge_layer0` drops a new primitive
that duplicates an old one, so a segment keeps one constant).
"""

from __future__ import annotations

import numpy as np

__all__ = ["look_harder", "unexplained_parts", "reachable_labels"]


def look_harder(image: np.ndarray, layer0, preset: str, rois, tolerances):
    """Layer-0 evidence of ``image`` with every ROI re-extracted (relaxed) and merged.

    Parameters
    ----------
    image : ndarray
        The full image.
    layer0 : Layer0
        The evidence so far.
    preset : str
        Vision preset name (its relaxed column is used).
    rois : list of (x, y, w, h)
    tolerances : Tolerances
        Tolerances deciding which new primitives duplicate old ones.
    """
    from hmlv.vision.api import extract
    from hmlv.vision.evidence import merge_layer0

    merged = layer0
    for roi in rois:
        if roi[2] < 2 or roi[3] < 2:
            continue
        found = extract(image, preset=preset, relaxed=True, roi=tuple(int(v) for v in roi))
        merged = merge_layer0(merged, found, tolerances)
    return merged


def unexplained_parts(parts, detections) -> list:
    """Propagated parts whose layer-0 support no detection covers."""
    covered = [d.primitives for d in detections]
    return [p for p in parts if not any(p.primitives <= c for c in covered)]


def reachable_labels(manifest) -> dict[str, set[str]]:
    """For each kind, the object labels it can become higher up the hierarchy."""
    # edges: kind -> outputs of layers taking it -> (object label, cast kind)
    reach: dict[str, set[str]] = {k: set() for k in manifest.kinds}
    changed = True
    while changed:
        changed = False
        for layer in manifest.layers:
            gained: set[str] = set()
            for out in layer.outputs:
                obj = manifest.object_of(out.predicate)
                if obj is not None:
                    gained.add(obj.label)
                if out.cast:
                    gained |= reach[out.cast]
            for kind in layer.inputs:
                if not gained <= reach[kind]:
                    reach[kind] |= gained
                    changed = True
    return reach
