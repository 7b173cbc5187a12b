"""The interface function between two layers (thesis §3.3.2, eqs. 3.7-3.8).

Two pieces: the thresholding rule that picks which output atoms of layer *i* are
propagated to layer *i+1*, and the min-max normalisation that turns their
probabilities into the weights of soft evidence (weighted ground unit clauses).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError

__all__ = ["InterfaceRule", "threshold_value", "select", "region_labels",
           "probability_to_weight"]


@dataclass(frozen=True)
class InterfaceRule:
    """Parameters of the thresholding function (a manifest's ``interface`` entry).

    Parameters
    ----------
    factor : float
        The 0.75 of eq. 3.8: ``thresh = factor * (max p - mean p)``.
    min_probability : float
        The 0.5 of eq. 3.7.  Read as a floor on the atom's own probability
        (``p >= min_probability``), see ``mln_files/README.md``.
    scope : {"predicate", "layer"}
        Over which outputs max and mean are taken: each query predicate on its
        own (default) or all outputs of the layer together.
    max_parts : int or None
        hmlv's guard against combinatorial growth: at most this many atoms of one
        query predicate are propagated per layer (per region when :func:`select`
        is given regions), the best ranked first (see ``tie``; remaining ties in
        candidate order).  ``None``: no limit (the thesis's rule alone).
    tie : float
        How the cap ranks atoms when :func:`select` is given their quality (in
        [0, 1]): by ``p + tie * quality``, so a better supported part outranks a
        more probable one by less than ``tie``.  0: by probability alone.
    region_cell : float or None
        Side in pixels of the square image cells of the per-region cap (see
        ``max_parts_per_region``); the runner labels each atom by the cell of its
        box centre (:func:`region_labels`).  ``None``: no per-region cap.
    max_parts_per_region : int or None
        With ``region_cell``: besides the ``max_parts`` best atoms of the image, the
        ``max_parts_per_region`` best atoms of every region are propagated too, so a
        crowded part of the image cannot take the whole cap from an object elsewhere.
        At most ``max_parts + n_regions * max_parts_per_region`` atoms per query
        predicate are then kept.  ``None``: only ``max_parts``.
    region_min_quality : float
        The per-region cap adds only atoms whose quality (when :func:`select` is given
        it) is at least this: a cell's extra parts must be supported by the image.
        0: any quality.
    """

    factor: float = 0.75
    min_probability: float = 0.5
    scope: str = "predicate"
    max_parts: int | None = None
    tie: float = 0.0
    region_cell: float | None = None
    max_parts_per_region: int | None = None
    region_min_quality: float = 0.0

    def __post_init__(self) -> None:
        if self.scope not in ("predicate", "layer"):
            raise ConfigError(f"interface scope must be 'predicate' or 'layer', not '{self.scope}'")
        if not 0.0 <= self.min_probability <= 1.0:
            raise ConfigError(f"interface min_probability must lie in [0, 1], "
                              f"not {self.min_probability}")
        if self.max_parts is not None and self.max_parts < 1:
            raise ConfigError(f"interface max_parts must be >= 1, not {self.max_parts}")
        if self.factor < 0:
            raise ConfigError(f"interface factor must be >= 0, not {self.factor}")
        if self.tie < 0:
            raise ConfigError(f"interface tie must be >= 0, not {self.tie}")
        if self.region_cell is not None and not self.region_cell > 0:
            raise ConfigError(f"interface region_cell must be > 0, not {self.region_cell}")
        if self.max_parts_per_region is not None:
            if self.max_parts_per_region < 1:
                raise ConfigError(f"interface max_parts_per_region must be >= 1, "
                                  f"not {self.max_parts_per_region}")
            if self.region_cell is None:
                raise ConfigError("interface max_parts_per_region needs region_cell")
        if not 0.0 <= self.region_min_quality <= 1.0:
            raise ConfigError(f"interface region_min_quality must lie in [0, 1], "
                              f"not {self.region_min_quality}")

    @property
    def per_region(self) -> bool:
        """Whether the rule caps parts per image region too (``max_parts_per_region`` set)."""
        return self.max_parts_per_region is not None and self.max_parts is not None

    def rank(self, probabilities, quality=None) -> np.ndarray:
        """The cap's ranking score of each atom: ``p + tie * quality`` (``p`` without quality).

        Examples
        --------
        >>> InterfaceRule(tie=0.1).rank([0.6, 0.65], [1.0, 0.2]).round(3).tolist()
        [0.7, 0.67]
        """
        p = np.asarray(probabilities, dtype=np.float64)
        if quality is None or self.tie == 0:
            return p
        return p + self.tie * np.asarray(quality, dtype=np.float64)


def threshold_value(probabilities: np.ndarray, factor: float = 0.75) -> float:
    """``factor * (max p - mean p)`` (eq. 3.8); 0 for an empty array.

    Examples
    --------
    >>> threshold_value(np.array([0.9, 0.5, 0.1]))
    0.3
    """
    p = np.asarray(probabilities, dtype=np.float64)
    if p.size == 0:
        return 0.0
    return float(round(factor * (p.max() - p.mean()), 12))


def select(probabilities: np.ndarray, rule: InterfaceRule, groups: np.ndarray | None = None,
           regions: np.ndarray | None = None, quality: np.ndarray | None = None) -> np.ndarray:
    """Boolean mask of the outputs the interface function propagates (eq. 3.7).

    An output is kept when ``p >= thresh`` and ``p >= rule.min_probability``,
    ``thresh`` being computed over the output's group (``groups`` holds one
    label per output, e.g. its predicate; ``None`` or ``scope="layer"``: one
    group).

    ``regions`` (one integer label per output, e.g. from :func:`region_labels`)
    makes ``rule.max_parts`` a cap per region instead of per image: equally
    probable outputs (all corner pairs have one marginal) are otherwise cut in
    grounding order, so the objects grounded first take the whole cap and a later
    object loses its parts.  ``None``: one region.  When the rule sets
    ``max_parts_per_region``, the caps add up instead: an output is kept when it is
    among the ``max_parts`` best of its group in the whole image or among the
    ``max_parts_per_region`` best of its group in its region.

    ``quality`` (one score in [0, 1] per output, e.g. from
    :mod:`hmlv.vision.routines.quality`) orders the cap by :meth:`InterfaceRule.rank`
    instead of by probability alone: which equally probable parts are propagated is
    then decided by how well the image supports them, not by grounding order.  It
    never changes which outputs pass the threshold.
    """
    p = np.asarray(probabilities, dtype=np.float64)
    keep = np.zeros(p.shape, dtype=bool)
    if p.size == 0:
        return keep
    if groups is None or rule.scope == "layer":
        labels = np.zeros(p.shape, dtype=np.int64)
    else:
        _, labels = np.unique(np.asarray(groups), return_inverse=True)
    score = rule.rank(p, quality)
    for g in np.unique(labels):
        members = labels == g
        thresh = threshold_value(p[members], rule.factor)
        keep[members] = (p[members] >= thresh) & (p[members] >= rule.min_probability)
        if rule.max_parts is None:
            continue
        if regions is not None and rule.per_region:
            passed = keep & members
            best = _top(passed, score, rule.max_parts)
            cells = np.asarray(regions)
            extra = passed
            if quality is not None and rule.region_min_quality > 0:
                extra = passed & (np.asarray(quality) >= rule.region_min_quality)
            for cell in np.unique(cells[members]):
                best |= _top(extra & (cells == cell), score, rule.max_parts_per_region)
            keep[members] = best[members]
            continue
        cells = np.zeros(p.shape, dtype=np.int64) if regions is None else np.asarray(regions)
        for cell in np.unique(cells[members]):
            in_cell = keep & members & (cells == cell)
            keep[in_cell] = _top(in_cell, score, rule.max_parts)[in_cell]
    return keep


def _top(mask: np.ndarray, score: np.ndarray, n: int) -> np.ndarray:
    """Boolean mask of the ``n`` best scored entries of ``mask`` (ties in index order)."""
    kept = np.flatnonzero(mask)
    out = np.zeros(mask.shape, dtype=bool)
    order = kept[np.argsort(-score[kept], kind="stable")]
    out[order[:n]] = True
    return out


def region_labels(boxes, cell: float) -> np.ndarray:
    """One label per box ``(x, y, w, h)``: the ``cell``-pixel grid cell of its centre.

    Examples
    --------
    >>> region_labels([(0, 0, 10, 10), (60, 0, 10, 10), (5, 5, 2, 2)], 50).tolist()
    [0, 1, 0]
    """
    b = np.asarray(boxes, dtype=np.float64).reshape(-1, 4)
    if cell <= 0:
        raise ConfigError(f"region cell must be > 0, not {cell}")
    if not len(b):
        return np.zeros(0, dtype=np.int64)
    cx = np.floor((b[:, 0] + b[:, 2] / 2.0) / cell).astype(np.int64)
    cy = np.floor((b[:, 1] + b[:, 3] / 2.0) / cell).astype(np.int64)
    _, labels = np.unique(np.stack([cy, cx], axis=1), axis=0, return_inverse=True)
    return labels.reshape(-1).astype(np.int64)


def probability_to_weight(probabilities, bound: float = 16.0) -> np.ndarray:
    """Min-max normalisation of probabilities in [0, 1] to weights in [-bound, bound].

    ``w = -bound + 2 * bound * p``: probability 0 gives ``-bound``, 0.5 gives 0
    and 1 gives ``bound`` (the thesis's w = 16 stands for sure evidence).

    Examples
    --------
    >>> probability_to_weight([0.0, 0.5, 0.75, 1.0]).tolist()
    [-16.0, 0.0, 8.0, 16.0]
    """
    p = np.asarray(probabilities, dtype=np.float64)
    if np.any((p < 0) | (p > 1)) or np.any(np.isnan(p)):
        raise ConfigError("probabilities must lie in [0, 1] to be normalised to weights")
    return -bound + 2.0 * bound * p
