"""The tolerances of the soft spatial predicates (visual routines).

A routine's answer is boolean, but decided within a tolerance (thesis §3.2.3).
Every tolerance a routine reads is a field here; presets
(``hmlv/vision/presets/*.json``, section ``"tolerances"``) set them per dataset.
Distances are in pixels (``*_px``) or relative to a length named in the field's
comment (``*_rel``); angles are in degrees (``*_deg``).
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Tolerances"]


@dataclass(frozen=True)
class Tolerances:
    """Tolerances of all visual routines (see each routine's docstring for its use)."""

    #: isPerpendicular: largest deviation of the angle between two lines from 90 degrees
    perpendicular_deg: float = 10.0
    #: isParallelLines: largest angle between two parallel lines
    parallel_deg: float = 6.0
    #: angleGtThanFive: smallest angle between two lines
    min_angle_deg: float = 5.0
    #: meeting radius of two segments (intersectsOrdered, positiveIntersection, closing
    #: routines): ``meet_px + meet_rel * shorter length``
    meet_px: float = 8.0
    #: see ``meet_px``; relative to the shorter of the two segments
    meet_rel: float = 0.1
    #: isDiff / duplicate segments: largest angle between two copies of one segment
    duplicate_angle_deg: float = 4.0
    #: isDiff / duplicate segments: largest distance between matched endpoints
    duplicate_px: float = 6.0
    #: suitableSize (lines) and suitableLength: shortest acceptable segment
    min_line_px: float = 20.0
    #: suitableSize (lines): smallest ratio shorter/longer of the two arms of a square's L
    size_ratio_min: float = 0.5
    #: suitableLength: smallest ratio shorter/longer (looser, for oblique cube faces)
    length_ratio_min: float = 0.25
    #: similarLength: largest ``|len1 - len2| / max(len1, len2)``
    similar_length_rel: float = 0.25
    #: suitableDistBwLines: smallest distance between parallel side lines
    line_dist_min_px: float = 10.0
    #: suitableDistBwLines: largest distance, relative to the mean length of the lines
    line_dist_max_rel: float = 2.5
    #: suitableDistBwLines: smallest overlap of the projections, relative to the shorter line
    parallel_overlap_min: float = 0.5
    #: isParallelSectors: largest angle between the major axes
    sector_parallel_deg: float = 15.0
    #: isRound: smallest ratio minor/major semi-axis (also makes orientation irrelevant)
    round_ratio: float = 0.8
    #: isDifferentSectors: sectors closer than this (centres) ...
    same_center_px: float = 6.0
    #: ... and with semi-axes within this relative difference are the same sector
    same_axes_rel: float = 0.2
    #: suitableSize (sector): smallest major semi-axis
    sector_min_axis_px: float = 8.0
    #: suitableSize (sector): largest major semi-axis
    sector_max_axis_px: float = 400.0
    #: fullCurve: smallest arc extent
    full_curve_deg: float = 300.0
    #: suitableAsCylinderSectors: largest relative difference of the major semi-axes
    cyl_axes_rel: float = 0.3
    #: suitableDistBwSectors: smallest centre distance, relative to the mean major semi-axis
    cyl_sector_dist_min_rel: float = 0.5
    #: suitableDistBwSectors: largest centre distance, relative to the mean major semi-axis
    cyl_sector_dist_max_rel: float = 8.0
    #: suitableDistBwSectors: largest angle between the centre displacement and the minor axis
    cyl_sector_offaxis_deg: float = 20.0
    #: sufficientGap: smallest distance between two corners
    gap_min_px: float = 15.0
    #: sufficientGap: largest distance between two corners
    gap_max_px: float = 400.0
    #: closedObj (line): smallest apex height over the base, relative to the base length
    min_height_rel: float = 0.2
    #: isSquare: largest deviation of a side from the mean side, relative to the mean side
    square_side_rel: float = 0.2
    #: isSquare: largest deviation of a corner angle from 90 degrees
    square_angle_deg: float = 12.0
    #: abuts*: slack in pixels for touching faces and wheels
    abut_px: float = 10.0
    #: isTranslated: smallest shift, relative to the mean side of the square
    translate_min_rel: float = 0.1
    #: isTranslated: largest shift, relative to the longest side of the square
    translate_max_rel: float = 1.0
    #: isTexture: smallest region area (pixels squared)
    texture_min_area: float = 400.0
    #: isTexture: largest GLCM contrast of a face
    texture_contrast_max: float = 20.0
    #: isTexture: smallest GLCM homogeneity of a face
    texture_homogeneity_min: float = 0.3
    #: formsCube: smallest area of the L's parallelogram relative to the texture area
    cube_cover_min: float = 0.3
    #: part quality (edge support): largest distance of a supporting segment's ends from
    #: the supported edge's line
    support_px: float = 5.0
    #: part quality (edge support): largest angle between a supporting segment and the edge
    support_deg: float = 12.0
    #: part quality (box): smallest ratio shorter/longer of two opposite sides of the face
    box_face_ratio_min: float = 0.5
    #: part quality (box): largest deviation of an interior angle of the face from 90 degrees
    box_face_angle_deg: float = 45.0
    #: part quality (box): largest width/height (or height/width) of the reading's box.  A
    #: cube's orthographic silhouette is at most sqrt(2) times as wide as high (an extent
    #: is |a1| + |a2| + |a3| for a unit image axis a; both axes orthogonal, the ratio peaks
    #: at a = (1, 1, 0) / sqrt(2), b = (0, 0, 1)); 1.9 leaves a third for perspective
    box_aspect_max: float = 1.9
