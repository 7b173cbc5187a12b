"""Layer-0 visual operators: small pure functions on images, OpenCV parameters by keyword.

One module per operator family: :mod:`.filters` (Gaussian smoothing, dilation),
:mod:`.edges` (Canny), :mod:`.lines` (probabilistic Hough segments and their
merging), :mod:`.circles` (Hough circles), :mod:`.ellipses` (contours with ellipse
fitting into elliptical sectors), :mod:`.corners` (eigenvalue corners with the
thesis's contour scoring) and :mod:`.texture` (grey-level co-occurrence features).
"""

from hmlv.vision.operators.circles import hough_circles
from hmlv.vision.operators.corners import (
    ContourScore,
    eigen_corners,
    score_contours,
    select_corners,
)
from hmlv.vision.operators.edges import canny
from hmlv.vision.operators.ellipses import arc_extent, fit_sectors, merge_sectors
from hmlv.vision.operators.filters import dilate, gaussian_smooth
from hmlv.vision.operators.lines import hough_segments, merge_segments
from hmlv.vision.operators.texture import glcm, glcm_features, texture_regions

__all__ = [
    "gaussian_smooth",
    "dilate",
    "canny",
    "hough_segments",
    "merge_segments",
    "hough_circles",
    "fit_sectors",
    "merge_sectors",
    "arc_extent",
    "eigen_corners",
    "score_contours",
    "select_corners",
    "ContourScore",
    "glcm",
    "glcm_features",
    "texture_regions",
]
