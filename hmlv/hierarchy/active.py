"""Active vision (thesis §3.3.4): look harder at regions of interest.

Layer 0 is rerun with the preset's relaxed (active-vision) parameters on each
region the decision module chose, and the new primitives are merged into the
old evidence (:func:`hmlv.vision.evidence.merge_layer0` drops a new primitive
that duplicates an old one, so a segment keeps one constant).  A relaxed line
that duplicates an old one but reaches further along it (the closer look found
the rest of a stroke, e.g. up to a junction that the first look had cut off)
is added beside it, and so is a piece of an old line that the closer look cut at
a new junction (:func:`extend_lines`); old constants never change.
"""

from __future__ import annotations

import re

import numpy as np

from hmlv.vision.evidence import Layer0
from hmlv.vision.geometry import Line

__all__ = ["look_harder", "extend_lines", "unexplained_parts", "reachable_labels"]

_LINE_NAME = re.compile(r"^L(\d+)$")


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
        merged = merge_layer0(extend_lines(merged, found, tolerances), found, tolerances)
    return merged


def extend_lines(old: Layer0, new: Layer0, tolerances, piece_iou: float = 0.95) -> Layer0:
    """``old`` plus the new lines that extend an old line or cut it at a new junction.

    A new line duplicates an old one when their directions differ by at most
    ``duplicate_angle_deg``, both new endpoints lie within ``duplicate_px`` of the old
    line's support line, and they overlap for half the shorter length (the rule of
    :func:`hmlv.vision.evidence.merge_layer0`).  It extends the old line when it
    reaches more than ``duplicate_px`` beyond one of the old ends (only the longest
    such line per old line, and a new line extends only the old line it overlaps
    best, so a whole line does not extend an old piece of itself).  A new line that
    is a piece of the old line it overlaps best (shorter by more than
    ``duplicate_px``, overlap below ``piece_iou`` of the union) is added when each
    of its ends inside the old line meets an end of a new line in another
    direction: a junction.  Both would otherwise be dropped by ``merge_layer0`` as
    duplicates.  Added lines are numbered after the highest old ``L`` number.

    Parameters
    ----------
    old, new : Layer0
        Evidence so far, and a relaxed re-extraction.
    tolerances : Tolerances
        ``duplicate_angle_deg`` and ``duplicate_px``.
    piece_iou : float
        Largest overlap over union of a piece with its old line.

    Returns
    -------
    Layer0
        ``old`` itself when nothing was added, otherwise a copy with the added lines.
    """
    new_lines = [g for g in new.constants.values() if isinstance(g, Line) and g.length > 0]
    old_names = [k for k, g in old.constants.items() if isinstance(g, Line) and g.length > 0]
    if not new_lines or not old_names:
        return old
    ends = np.array([[*g.p1, *g.p2] for g in new_lines], dtype=np.float64).reshape(-1, 2, 2)
    lengths = np.array([g.length for g in new_lines])
    angles = np.array([g.angle for g in new_lines])
    # per (old, new): duplicate?, 1-D overlap over union along the old line, gain
    match = np.full((len(old_names), len(new_lines)), -1.0)
    gain = np.zeros_like(match)
    for i, name in enumerate(old_names):
        g = old.constants[name]
        diff = np.abs(angles - g.angle) % 180.0
        near_dir = np.minimum(diff, 180.0 - diff) <= tolerances.duplicate_angle_deg
        a = np.asarray(g.p1, dtype=np.float64)
        u = (np.asarray(g.p2, dtype=np.float64) - a) / g.length
        n = np.array([-u[1], u[0]])
        rel = ends - a
        off = np.abs(rel @ n).max(axis=1)
        t = rel @ u
        lo, hi = t.min(axis=1), t.max(axis=1)
        overlap = np.minimum(g.length, hi) - np.maximum(0.0, lo)
        union = np.maximum(g.length, hi) - np.minimum(0.0, lo)
        dup = (near_dir & (off <= tolerances.duplicate_px)
               & (overlap >= 0.5 * np.minimum(g.length, lengths)))
        match[i] = np.where(dup, overlap / np.maximum(union, 1e-9), -1.0)
        gain[i] = np.maximum(-lo, hi - g.length)
    constants = dict(old.constants)
    best_new: dict[int, int] = {}
    for k in range(len(new_lines)):
        i = int(np.argmax(match[:, k]))
        if match[i, k] < 0 or gain[i, k] <= tolerances.duplicate_px:
            continue
        if lengths[k] <= old.constants[old_names[i]].length:
            continue
        if i not in best_new or lengths[k] > lengths[best_new[i]]:
            best_new[i] = k
    top = max((int(m.group(1)) for m in map(_LINE_NAME.match, constants) if m), default=0)
    for k in sorted(best_new.values()):
        top += 1
        constants[f"L{top}"] = new_lines[k]
    changed = bool(best_new)
    # pieces of an old line cut at a junction the first look had not seen (a train's
    # front foot on the body's top): duplicates of the whole line, matched by none
    used = set(best_new.values())
    for k in range(len(new_lines)):
        col = match[:, k]
        i = int(np.argmax(col))
        if k in used or col[i] < 0 or col[i] >= piece_iou:
            continue
        whole = old.constants[old_names[i]]
        dup_px = tolerances.duplicate_px
        if lengths[k] >= whole.length - dup_px or gain[i, k] > dup_px:
            continue
        if not _cut_at_junctions(k, whole, ends, angles, tolerances):
            continue
        top += 1
        constants[f"L{top}"] = new_lines[k]
        changed = True
    return Layer0(old.image, old.size, constants) if changed else old


def _cut_at_junctions(k: int, whole: Line, ends: np.ndarray, angles: np.ndarray,
                      tolerances) -> bool:
    """Whether every end of new line ``k`` inside ``whole`` (more than ``duplicate_px``
    from both of its ends) meets an end of a new line in another direction."""
    a = np.asarray(whole.p1, dtype=np.float64)
    u = (np.asarray(whole.p2, dtype=np.float64) - a) / whole.length
    diff = np.abs(angles - angles[k]) % 180.0
    across = np.minimum(diff, 180.0 - diff) > tolerances.duplicate_angle_deg
    others = ends[across].reshape(-1, 2)
    for p in ends[k]:
        t = float((p - a) @ u)
        if t <= tolerances.duplicate_px or t >= whole.length - tolerances.duplicate_px:
            continue
        if not len(others) or np.hypot(*(others - p).T).min() > tolerances.duplicate_px:
            return False
    return True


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
