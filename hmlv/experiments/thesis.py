"""The thesis's published chapter-4 numbers (``None`` where the thesis prints "–").

Tables 4.3-4.6 and 4.8 and the §4.2 timing; Figures 4.1 and 4.2 print no numbers,
so only their qualitative claims are recorded.
"""

from __future__ import annotations

__all__ = ["TABLE_4_3", "TABLE_4_4", "TABLE_4_5", "TABLE_4_6", "TABLE_4_8", "TIMING",
           "FIGURE_4_1_CLAIMS", "FIGURE_4_2_CLAIMS", "WEIGHT_METHODS"]

#: weight sources of Tables 4.3 / 4.4, in the thesis's column order
WEIGHT_METHODS = ("hand", "SCG", "DN", "VP")

#: Table 4.3, 1 % salt-and-pepper: {active vision: {method: (precision, recall)}}
TABLE_4_3 = {
    False: {"hand": (1.0, 0.26), "SCG": (1.0, 0.26), "DN": (1.0, 0.13), "VP": (None, 0.0)},
    True: {"hand": (1.0, 0.39), "SCG": (1.0, 0.42), "DN": (1.0, 0.28), "VP": (None, 0.0)},
}

#: Table 4.4, 0.8 % RGB noise: {active vision: {method: (precision, recall)}}
TABLE_4_4 = {
    False: {"hand": (0.98, 0.34), "SCG": (0.99, 0.35), "DN": (0.98, 0.22), "VP": (None, 0.0)},
    True: {"hand": (0.96, 0.47), "SCG": (0.97, 0.47), "DN": (0.93, 0.33), "VP": (0.94, 0.09)},
}

#: Table 4.5, iCub (108 objects per class, three views each): label -> (precision, recall)
TABLE_4_5 = {"cube": (0.98, 0.81), "sphere": (0.95, 0.74)}

#: Table 4.6: label -> (detection per view, detection per object), fractions
TABLE_4_6 = {"cube": (0.8055, 0.9814), "sphere": (0.7438, 0.9259)}

#: Table 4.8: (dataset, system) -> (precision, recall)
TABLE_4_8 = {
    ("synthetic", "hierarchy, shape only"): (1.0, 0.42),
    ("synthetic", "hierarchy, texture + shape"): (0.71, 0.51),
    ("synthetic", "baseline, texture only"): (0.43, 0.52),
    ("icub", "hierarchy, shape only"): (0.98, 0.81),
    ("icub", "hierarchy, texture + shape"): (0.93, 0.87),
    ("icub", "baseline, texture only"): (1.0, 0.19),
    ("real", "hierarchy, texture + shape"): (0.85, 0.62),
    ("real", "baseline, texture only"): (0.59, 0.24),
}

#: §4.2: seconds per image, (low, high)
TIMING = {"synthetic": (12.0, 15.0), "icub": (30.0, 40.0), "real": (30.0, 40.0)}

FIGURE_4_1_CLAIMS = (
    "190 objects without noise or rotation; image processing bypassed: all layer-0 "
    "evidence available, then a percentage removed at random.",
    "Active vision significantly improves recall for both BP and MC-SAT.",
    "BP has a consistently higher recall than MC-SAT, with and without active vision.",
    "Fair detection remains possible with a high percentage of evidence missing (with "
    "active vision).",
)

FIGURE_4_2_CLAIMS = (
    "190 objects in five rotations, salt-and-pepper noise, evidence from real image "
    "processing.",
    "Precision is lower with active vision than without (relaxed processing of noisy "
    "regions adds false evidence).",
    "Recall decreases gradually as the noise level rises.",
    "Recall improves at the first few noise levels compared with zero noise (false "
    "evidence near true edges draws active vision to the objects).",
    "BP outperforms MC-SAT in precision and recall; MC-SAT at 7 % was not run (too slow).",
)
