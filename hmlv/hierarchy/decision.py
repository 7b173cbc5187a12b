"""Decision making (thesis §3.3.3) and the final decision over labels (§4.1.3).

* :class:`Priors` holds the prior knowledge on category and quadrant.
* :func:`final_map` turns the thresholded object atoms into detections: a
  candidate whose support is part of another candidate's support (or, with
  constants re-extracted by active vision, mostly part of it, or with the
  layer-0 geometry, of another label and mostly lying along its strokes, inside its
  box, or of another label, on one of its constants and mostly inside its box)
  is explained by that whole object and dropped; candidates whose boxes
  overlap (IoU at least ``region_iou``), or of one label built on a common part,
  compete for the same region and only the most probable survives (a MAP estimate
  over the labels of that region).
* :func:`plan_active_vision` decides where to look harder.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from hmlv.errors import ConfigError
from hmlv.hierarchy.parts import iou

__all__ = ["Detection", "DecisionRule", "Priors", "QUADRANTS", "parse_quadrant_prior", "final_map",
           "quadrant_box", "quadrant_of", "plan_active_vision", "expand_box", "merge_boxes"]

QUADRANTS = ("tl", "tr", "bl", "br")


@dataclass(frozen=True)
class DecisionRule:
    """A model's settings of the final decision (manifest ``decision`` entry).

    Parameters
    ----------
    tie : float
        Candidates are ranked by ``probability + tie * quality``: readings whose
        probabilities differ by less than ``tie`` are ordered by how well the image
        supports their parts.  0: by probability alone.
    inside : float or None
        Two candidates of one label also compete for one region when at least this
        fraction of the smaller box lies inside the larger one, whatever their IoU
        (two readings of one cube: a face and a box, or a box and its shadow).
        ``None``: boxes compete by IoU alone.
    min_quality : float
        Candidates whose quality is below this are no detections (0: all are).
    inside_any_label : bool
        ``inside`` also applies to candidates of different labels: one region holds one
        object, so a reading nested in a better one of another label (a cube read on a
        sphere's shading) loses to it.
    resolution : float
        Scores closer than this are equal: of two competing readings whose scores
        differ by less, the better supported one (more layer-0 constants, then the
        larger box) wins.  Where every reading's marginal saturates at nearly one
        value, the last digits say nothing.  0: the higher score always wins.
    """

    tie: float = 0.0
    inside: float | None = None
    min_quality: float = 0.0
    inside_any_label: bool = False
    resolution: float = 0.0

    def __post_init__(self) -> None:
        if self.tie < 0:
            raise ConfigError(f"decision tie must be >= 0, not {self.tie}")
        if self.inside is not None and not 0.0 < self.inside <= 1.0:
            raise ConfigError(f"decision inside must lie in (0, 1], not {self.inside}")
        if not 0.0 <= self.min_quality <= 1.0:
            raise ConfigError(f"decision min_quality must lie in [0, 1], not {self.min_quality}")
        if not 0.0 <= self.resolution < 1.0:
            raise ConfigError(f"decision resolution must lie in [0, 1), not {self.resolution}")


@dataclass(frozen=True)
class Detection:
    """One detected object: label, box ``(x, y, w, h)`` in full-image pixels, probability,
    the constants of the atom that detected it (``parts``) and the layer-0 constants under it."""

    label: str
    bbox: tuple[float, float, float, float]
    probability: float
    parts: tuple[str, ...]
    primitives: frozenset = field(default_factory=frozenset)
    atom: str = ""
    #: how well the image supports its parts, in [0, 1] (see
    #: :mod:`hmlv.vision.routines.quality`); 1 when the model grades no part
    quality: float = 1.0
    #: the decision settings of the model that produced it (``None``: the defaults)
    rule: DecisionRule | None = field(default=None, compare=False, repr=False)

    @property
    def score(self) -> float:
        """The final MAP's ordering score: ``probability + tie * quality`` with the
        :attr:`rule`'s ``tie`` (the probability when there is no rule or no tie)."""
        if self.rule is None or not self.rule.tie:
            return self.probability
        return self.probability + self.rule.tie * self.quality

    def to_json(self) -> dict:
        """The detection in the ``hmlv detect`` JSON schema."""
        return {"label": self.label,
                "bbox": [int(round(v)) for v in self.bbox],
                "probability": round(float(self.probability), 6),
                "parts": list(self.parts)}


@dataclass(frozen=True)
class Priors:
    """Prior knowledge (§3.3.3): categories to look for and quadrant probabilities.

    ``classes`` empty and ``quadrants`` empty mean the uniform prior.  Quadrant
    probabilities are given for ``tl``, ``tr``, ``bl``, ``br``; missing ones share
    what is left equally.
    """

    classes: tuple[str, ...] = ()
    quadrants: dict = field(default_factory=dict)

    @property
    def uniform(self) -> bool:
        return not self.classes and not self.quadrants

    def quadrant_probabilities(self) -> dict[str, float]:
        """All four quadrant probabilities (uniform 0.25 by default)."""
        if not self.quadrants:
            return {q: 0.25 for q in QUADRANTS}
        given = {q: float(p) for q, p in self.quadrants.items()}
        rest = [q for q in QUADRANTS if q not in given]
        left = max(0.0, 1.0 - sum(given.values()))
        for q in rest:
            given[q] = left / len(rest)
        return given

    def favoured_quadrants(self) -> list[str]:
        """Quadrants whose probability exceeds the uniform 0.25 (empty when uniform)."""
        if not self.quadrants:
            return []
        probs = self.quadrant_probabilities()
        return [q for q in QUADRANTS if probs[q] > 0.25 + 1e-12]


def parse_quadrant_prior(text: str) -> dict[str, float]:
    """Parse ``"tl=0.7,br=0.1"`` into ``{"tl": 0.7, "br": 0.1}``.

    Raises
    ------
    ConfigError
        Unknown quadrant, a value that is not a probability, or a sum above 1.
    """
    out: dict[str, float] = {}
    for item in filter(None, (s.strip() for s in text.split(","))):
        key, sep, value = item.partition("=")
        key = key.strip().lower()
        if not sep or key not in QUADRANTS:
            raise ConfigError(f"bad quadrant prior '{item}': expected q=p with q one of "
                              f"{', '.join(QUADRANTS)}")
        try:
            p = float(value)
        except ValueError:
            raise ConfigError(f"bad quadrant prior '{item}': '{value}' is not a number") from None
        if not 0.0 <= p <= 1.0:
            raise ConfigError(f"bad quadrant prior '{item}': {p} is not a probability")
        out[key] = p
    if sum(out.values()) > 1.0 + 1e-9:
        raise ConfigError(f"quadrant priors sum to {sum(out.values()):g} > 1")
    return out


def final_map(candidates: list[Detection], region_iou: float = 0.5,
              share: float | None = 0.5, parts=(), constants=None) -> list[Detection]:
    """The final decision: drop explained parts, then MAP over labels per region.

    Parameters
    ----------
    candidates : list of Detection
        Object atoms that passed the interface threshold.
    region_iou : float
        Boxes overlapping at least this much compete for the same region.
    share : float or None
        Candidates of one label built on a common part (the same square of corners,
        say) or sharing at least this fraction of the smaller one's layer-0
        constants also compete for the same region, whatever their IoU: a stroke
        belongs to one object.  ``None``: boxes alone decide.
    parts : iterable of Part
        The propagated parts of the pass.  A candidate whose layer-0 support lies
        strictly inside a part of a higher layer is a piece of that larger hypothesis
        (a square that the next layer read as a train's body), not an object of its
        own: it is explained, whether or not the whole was completed (active vision
        looks there for the rest).
    constants : mapping, optional
        The layer-0 geometry by constant name.  With it, a candidate of another
        label can also be explained by a larger one whose box holds it when its
        strokes *lie along* the whole's strokes, whatever their constants (a square
        read on a train's own strokes, one side a segment re-extracted or merged
        across two of them): see :func:`traced_fraction`.

    Returns
    -------
    list of Detection
        The winners, most probable first.
    """
    # a reading too poorly supported to be an object explains nothing either
    candidates = [c for c in candidates if c.quality >= (c.rule or DecisionRule()).min_quality]
    pieces = [p.primitives for p in parts if not _object_part(p, candidates)]
    wholes = []
    for cand in candidates:
        explained = (any(other is not cand
                             and _explains(other, cand, constants=constants,
                                           region_iou=region_iou)
                             for other in candidates)
                     or any(cand.primitives < whole for whole in pieces))
        if not explained:
            wholes.append(cand)
    order = sorted(wholes, key=lambda d: (-d.score, -d.probability, -d.quality,
                                          -len(d.primitives),
                                          -d.bbox[2] * d.bbox[3], d.label, d.parts))
    kept: list[Detection] = []
    for cand in order:
        rule = cand.rule or DecisionRule()
        rivals = [k for k in kept
                  if iou(cand.bbox, k.bbox) >= region_iou or _shares(k, cand, share)
                  or _nested(k, cand, rule.inside, rule.inside_any_label)]
        if not rivals:
            kept.append(cand)
        elif rule.resolution and all(k.score - cand.score < rule.resolution
                                     and _support(cand) > _support(k) for k in rivals):
            kept = [k for k in kept if not any(k is r for r in rivals)] + [cand]
    return sorted(kept, key=lambda d: (-d.probability, -d.score))


def _object_part(part, candidates: list[Detection]) -> bool:
    """Whether ``part`` is the cast of an object atom (the square a candidate is):
    only parts that grow into something else can explain a candidate."""
    return any(part.primitives == c.primitives for c in candidates)


def _support(d: Detection) -> tuple[int, float]:
    """How well a reading is supported: its layer-0 constants, then its box's area."""
    return len(d.primitives), d.bbox[2] * d.bbox[3]


def inside_fraction(a, b) -> float:
    """Fraction of box ``a``'s area that lies inside box ``b`` (0 for an empty ``a``).

    Examples
    --------
    >>> inside_fraction((0, 0, 10, 10), (5, 0, 20, 20))
    0.5
    """
    iw = max(0.0, min(a[0] + a[2], b[0] + b[2]) - max(a[0], b[0]))
    ih = max(0.0, min(a[1] + a[3], b[1] + b[3]) - max(a[1], b[1]))
    area = a[2] * a[3]
    return float(iw * ih / area) if area > 0 else 0.0


def _nested(a: Detection, b: Detection, fraction: float | None, any_label: bool = False
            ) -> bool:
    """Whether two candidates of one label (of any labels with ``any_label``) have the
    smaller box at least ``fraction`` inside the larger one (``None``: never)."""
    if fraction is None or (a.label != b.label and not any_label):
        return False
    small, large = (a, b) if a.bbox[2] * a.bbox[3] <= b.bbox[2] * b.bbox[3] else (b, a)
    return inside_fraction(small.bbox, large.bbox) >= fraction


def _shares(a: Detection, b: Detection, fraction: float | None) -> bool:
    """Whether two candidates of one label use a common part or at least ``fraction``
    of the smaller one's primitives."""
    if fraction is None or a.label != b.label:
        return False
    if set(a.parts) & set(b.parts):
        return True
    small = min(len(a.primitives), len(b.primitives))
    return small > 0 and len(a.primitives & b.primitives) >= fraction * small


def _explains(whole: Detection, part: Detection, inside_px: float = 4.0,
              min_shared: float = 0.3, constants=None, region_iou: float = 0.5) -> bool:
    """Whether ``part`` is a part of the larger object ``whole``.

    Its support is part of the whole's support; or its box lies inside the whole's
    box and it is built on at least ``min_shared`` of the whole's strokes (after
    active vision some strokes have several constants, so a part of the whole may use
    copies the whole does not).  A reading of the same label that is worse (lower
    score, then lower quality) is a rival, not a whole: the two compete for the region
    instead, and a well-graded reading does not yield to a worse one that merely adds
    a stroke.  With the layer-0 ``constants``, a candidate of another label inside
    the whole's box is also a part of it when more than :data:`_TRACED_MAJORITY` of
    its primitives lie along the whole's strokes (:func:`traced_fraction`): most of
    its strokes belong to the whole, and a stroke belongs to one object.  So is a
    candidate of another label with at least :data:`_NESTED_SHARED` of its box inside
    the whole's, though it reaches past it, that is built on ``min_shared`` of the
    whole's strokes (a cone on a train's wheel and two strokes across both wheels), or
    on one of them when the two compete for one region (IoU at least ``region_iou``:
    a square on a train's body closed by a line across its wheels), as a stroke
    belongs to one object."""
    if whole.label == part.label and (whole.score, whole.quality) < (part.score, part.quality):
        return False
    if part.primitives < whole.primitives:
        return True
    if len(whole.primitives) <= len(part.primitives) or not part.primitives:
        return False
    shared = len(part.primitives & whole.primitives)
    enough = shared >= min_shared * len(part.primitives)
    if enough and _holds(whole.bbox, part.bbox, inside_px):
        return True
    if whole.label == part.label:
        return False
    if (shared and (enough or iou(part.bbox, whole.bbox) >= region_iou)
            and inside_fraction(part.bbox, whole.bbox) >= _NESTED_SHARED):
        return True
    if constants is None:
        return False
    slack = max(inside_px, _TRACE_TOL * max(part.bbox[2], part.bbox[3]))
    return (_holds(whole.bbox, part.bbox, slack)
            and traced_fraction(part.primitives, whole.primitives, constants,
                                slack) > _TRACED_MAJORITY)


def _holds(outer, inner, slack: float) -> bool:
    """Whether box ``inner`` lies inside box ``outer`` give or take ``slack`` pixels."""
    (px, py, pw, ph), (wx, wy, ww, wh) = inner, outer
    return (px >= wx - slack and py >= wy - slack
            and px + pw <= wx + ww + slack and py + ph <= wy + wh + slack)


#: how far (as a fraction of the part's longer box side) a stroke may lie from the
#: whole's strokes and still be one of them, and its box outside the whole's
_TRACE_TOL = 0.05
#: a part of another label is explained by a whole when more than this fraction of its
#: primitives lie along the whole's strokes: three of a square's four sides, two of a
#: triangle's three (a sliver read between two of a train's strokes and a copy of a
#: third), a cone's two sides (its sector is traced only when it is the whole's own)
_TRACED_MAJORITY = 0.5
#: a part of another label on a whole's own constants is explained by it when at least
#: this fraction of its box lies inside the whole's, though its other strokes leave the
#: whole's (it reaches past it): a stroke belongs to one object
_NESTED_SHARED = 0.75


def traced_fraction(part: frozenset, whole: frozenset, constants, tolerance: float) -> float:
    """Fraction of the constants ``part`` that are in ``whole`` or, for line segments,
    lie along the line segments of ``whole``: five points spread over the segment,
    ends included, each within ``tolerance`` pixels of one of them.

    Examples
    --------
    >>> from hmlv.vision.geometry import Line
    >>> geometry = {"A": Line((0, 0), (100, 0)), "B": Line((0, 2), (60, 3)),
    ...             "C": Line((0, 0), (0, 50))}
    >>> traced_fraction(frozenset({"B", "C"}), frozenset({"A"}), geometry, 4.0)
    0.5
    """
    if not part:
        return 0.0
    segments = [(g.p1, g.p2) for g in (constants.get(n) for n in whole)
                if g is not None and g.kind == "line"]
    traced = 0
    for name in part:
        geom = constants.get(name)
        if name in whole:
            traced += 1
        elif geom is not None and geom.kind == "line" and segments:
            traced += all(min(_point_segment(_lerp(geom.p1, geom.p2, t), a, b)
                              for a, b in segments) <= tolerance
                          for t in (0.0, 0.25, 0.5, 0.75, 1.0))
    return traced / len(part)


def _lerp(a, b, t: float) -> tuple[float, float]:
    return (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))


def _point_segment(p, a, b) -> float:
    """Distance from point ``p`` to the segment ``a``-``b``."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    norm = dx * dx + dy * dy
    t = 0.0 if norm == 0 else max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / norm))
    return math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy)


def quadrant_box(quadrant: str, size: tuple[int, int]) -> tuple[int, int, int, int]:
    """The ``(x, y, w, h)`` box of a quadrant of an image of ``size = (w, h)``."""
    w, h = size
    hw, hh = w // 2, h // 2
    x = 0 if quadrant[1] == "l" else hw
    y = 0 if quadrant[0] == "t" else hh
    return (x, y, (hw if x == 0 else w - hw), (hh if y == 0 else h - hh))


def quadrant_of(bbox, size: tuple[int, int]) -> str:
    """The quadrant holding the centre of ``bbox``."""
    cx = bbox[0] + bbox[2] / 2.0
    cy = bbox[1] + bbox[3] / 2.0
    return ("t" if cy < size[1] / 2.0 else "b") + ("l" if cx < size[0] / 2.0 else "r")


def expand_box(bbox, margin: float, minimum: float, size: tuple[int, int]
               ) -> tuple[int, int, int, int]:
    """Grow a box by ``margin`` times its larger side on every side, to at least
    ``minimum`` pixels a side, clipped to the image."""
    x, y, w, h = bbox
    grow = margin * max(w, h)
    cx, cy = x + w / 2.0, y + h / 2.0
    half_w = max(w / 2.0 + grow, minimum / 2.0)
    half_h = max(h / 2.0 + grow, minimum / 2.0)
    x0 = max(0, int(cx - half_w))
    y0 = max(0, int(cy - half_h))
    x1 = min(size[0], int(cx + half_w + 0.999))
    y1 = min(size[1], int(cy + half_h + 0.999))
    return (x0, y0, max(0, x1 - x0), max(0, y1 - y0))


def merge_boxes(boxes: list[tuple[int, int, int, int]]) -> list[tuple[int, int, int, int]]:
    """Replace two overlapping boxes by their union while the union is no larger than the
    two areas together (so merging never makes layer 0 look at more pixels)."""
    out = [tuple(b) for b in boxes if b[2] > 0 and b[3] > 0]
    changed = True
    while changed:
        changed = False
        for i in range(len(out)):
            for j in range(i + 1, len(out)):
                a, b = out[i], out[j]
                if (a[0] < b[0] + b[2] and b[0] < a[0] + a[2]
                        and a[1] < b[1] + b[3] and b[1] < a[1] + a[3]):
                    x0, y0 = min(a[0], b[0]), min(a[1], b[1])
                    x1 = max(a[0] + a[2], b[0] + b[2])
                    y1 = max(a[1] + a[3], b[1] + b[3])
                    if (x1 - x0) * (y1 - y0) > a[2] * a[3] + b[2] * b[3]:
                        continue
                    out[j] = (x0, y0, x1 - x0, y1 - y0)
                    del out[i]
                    changed = True
                    break
            if changed:
                break
    return sorted(out)


def plan_active_vision(unexplained: list, detections: list[Detection], priors: Priors,
                       size: tuple[int, int], margin: float, minimum: float,
                       leads_to=None) -> list[tuple[int, int, int, int]]:
    """Regions of interest to look harder at (the two cases of §3.3.3).

    Case 1, parts not explained by a whole object: a box around each part, when
    the prior allows it (its quadrant is favoured, or no quadrant is; its kind can
    lead to a prior class, or no class is given).  With the uniform prior every
    unexplained part is looked at: the uniform prior is read as "any object may be
    anywhere", which is prior knowledge that objects exist.
    Case 2, a prior class not yet detected: the favoured quadrants, or the whole
    image when no quadrant is favoured.

    Parameters
    ----------
    unexplained : list of Part
        Parts propagated by some layer that no detection covers.
    detections : list of Detection
        The current final detections.
    leads_to : callable, optional
        ``leads_to(part) -> set of labels`` the part's kind can become.
    """
    favoured = priors.favoured_quadrants()
    boxes = []
    for part in unexplained:
        box = part.bbox()
        if favoured and quadrant_of(box, size) not in favoured:
            continue
        if priors.classes and leads_to is not None and not (set(priors.classes)
                                                              & leads_to(part)):
            continue
        boxes.append(expand_box(box, margin, minimum, size))
    found = {d.label for d in detections}
    if priors.classes and not set(priors.classes) <= found:
        if favoured:
            boxes.extend(quadrant_box(q, size) for q in favoured)
        else:
            boxes.append((0, 0, size[0], size[1]))
    elif favoured and not any(quadrant_of(d.bbox, size) in favoured for d in detections):
        boxes.extend(quadrant_box(q, size) for q in favoured)
    return merge_boxes(boxes)
