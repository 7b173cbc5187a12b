"""Grey-level co-occurrence (GLCM) texture features (Haralick et al., 1973; thesis §4.5.1).

Computed with numpy over a region mask: for each offset, the pairs of pixels both
inside the mask are counted into a ``levels x levels`` matrix, made symmetric and
normalised; features are averaged over the four directions 0, 45, 90 and 135 degrees.
"""

from __future__ import annotations

import cv2
import numpy as np

__all__ = ["quantize", "glcm", "glcm_features", "texture_regions", "OFFSETS"]

#: (dy, dx) unit offsets of the directions 0, 45, 90, 135 degrees
OFFSETS = ((0, 1), (-1, 1), (-1, 0), (-1, -1))


def quantize(grey: np.ndarray, levels: int) -> np.ndarray:
    """Map ``uint8`` grey values to ``levels`` equal bins: ``q = g * levels // 256``."""
    return (grey.astype(np.int64) * levels) // 256


def glcm(
    q: np.ndarray, *, levels: int, offset: tuple[int, int], mask: np.ndarray | None = None
) -> np.ndarray:
    """Symmetric, normalised co-occurrence matrix of a quantised image for one offset.

    Parameters
    ----------
    q : ndarray
        ``int[h, w]`` with values in ``[0, levels)``.
    levels : int
        Number of grey levels.
    offset : (int, int)
        ``(dy, dx)``: pixel ``(y, x)`` is paired with ``(y + dy, x + dx)``.
    mask : ndarray, optional
        Only pairs with both pixels where ``mask`` is non-zero count.

    Returns
    -------
    ndarray
        ``float64[levels, levels]`` summing to 1 (all zeros when no pair counts).
    """
    dy, dx = offset
    h, w = q.shape
    y0, y1 = max(0, -dy), min(h, h - dy)
    x0, x1 = max(0, -dx), min(w, w - dx)
    a = q[y0:y1, x0:x1]
    b = q[y0 + dy : y1 + dy, x0 + dx : x1 + dx]
    if mask is not None:
        m = (mask[y0:y1, x0:x1] != 0) & (mask[y0 + dy : y1 + dy, x0 + dx : x1 + dx] != 0)
        a, b = a[m], b[m]
    counts = np.bincount((a * levels + b).ravel(), minlength=levels * levels)
    p = counts.reshape(levels, levels).astype(np.float64)
    p = p + p.T
    total = p.sum()
    return p / total if total > 0 else p


def glcm_features(p: np.ndarray) -> dict[str, float]:
    """Haralick features of a normalised co-occurrence matrix.

    ``contrast = sum (i-j)^2 p``, ``homogeneity = sum p / (1 + (i-j)^2)``,
    ``entropy = -sum p log2 p``, ``energy = sum p^2`` (angular second moment),
    ``correlation = sum (i - mu_i)(j - mu_j) p / (sigma_i sigma_j)`` (1 when a
    standard deviation is zero, as for a constant region).
    """
    n = p.shape[0]
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    diff2 = (i - j) ** 2
    mu_i = float((i * p).sum())
    mu_j = float((j * p).sum())
    sd_i = float(np.sqrt(((i - mu_i) ** 2 * p).sum()))
    sd_j = float(np.sqrt(((j - mu_j) ** 2 * p).sum()))
    nz = p[p > 0]
    if sd_i > 1e-12 and sd_j > 1e-12:
        corr = float(((i - mu_i) * (j - mu_j) * p).sum() / (sd_i * sd_j))
    else:
        corr = 1.0
    return {
        "contrast": float((diff2 * p).sum()),
        "homogeneity": float((p / (1.0 + diff2)).sum()),
        "entropy": float(-(nz * np.log2(nz)).sum()),
        "energy": float((p**2).sum()),
        "correlation": corr,
    }


def region_features(
    grey: np.ndarray, mask: np.ndarray, *, levels: int = 16, distance: int = 1
) -> dict[str, float]:
    """GLCM features of the masked region, averaged over the four directions."""
    q = quantize(grey, levels)
    feats = [
        glcm_features(glcm(q, levels=levels, offset=(dy * distance, dx * distance), mask=mask))
        for dy, dx in OFFSETS
    ]
    return {k: float(np.mean([f[k] for f in feats])) for k in feats[0]}


def texture_regions(
    grey: np.ndarray,
    edges: np.ndarray,
    *,
    min_area: float = 400.0,
    levels: int = 16,
    distance: int = 1,
    max_regions: int = 50,
) -> list[tuple[np.ndarray, dict[str, float]]]:
    """Texture features over the regions of the outer contours of an edge map.

    Parameters
    ----------
    grey : ndarray
        ``uint8[h, w]`` image the features are measured on.
    edges : ndarray
        Binary edge map whose outer contours (``RETR_EXTERNAL``) delimit regions.
    min_area : float
        Contours enclosing less area are skipped.
    levels, distance : int
        Grey levels of the GLCM and pixel distance of the offsets.
    max_regions : int
        At most this many regions, largest first.

    Returns
    -------
    list of (ndarray, dict)
        Simplified contour polygon ``float64[k, 2]`` and its features.
    """
    contours, _ = cv2.findContours(edges, mode=cv2.RETR_EXTERNAL, method=cv2.CHAIN_APPROX_SIMPLE)
    big = [c for c in contours if cv2.contourArea(c) >= min_area]
    big.sort(key=lambda c: -cv2.contourArea(c))
    out = []
    for contour in big[:max_regions]:
        x, y, w, h = cv2.boundingRect(contour)
        local = np.zeros((h, w), dtype=np.uint8)
        cv2.drawContours(local, [contour - [x, y]], contourIdx=-1, color=255, thickness=-1)
        feats = region_features(grey[y : y + h, x : x + w], local, levels=levels, distance=distance)
        poly = cv2.approxPolyDP(contour, epsilon=1.5, closed=True).reshape(-1, 2)
        out.append((poly.astype(np.float64), feats))
    return out
