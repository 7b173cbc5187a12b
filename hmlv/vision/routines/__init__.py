"""Visual routines: the spatial and shape predicates of Table 4.2 and Appendix A.

Each routine is a small pure function on geometry (:mod:`hmlv.vision.geometry`),
``func(*geoms, tol=Tolerances) -> bool``, soft in the thesis's sense: boolean but
decided within tolerances (:class:`Tolerances`).  :data:`ROUTINES` maps each name of
Table 4.2 to its :class:`Routine`; names with two signatures in Appendix A
(``suitableSize(sector)`` / ``suitableSize(line, line)``, ``closedObj(triangletwosides,
sector | line)``) are all in :data:`SIGNATURES`, keyed by ``(name, arg_kinds)``, and
:func:`get_routine` picks by the kinds of the arguments.

:func:`evaluate_pairs` evaluates a binary routine on all pairs of two lists; the
line, corner-pair, sector and corner routines do it with numpy broadcasting.

Graded scores of how well the image supports a part (which order equally probable
parts under a layer's cap and the readings of the final decision) live in
:mod:`hmlv.vision.routines.quality`.

Argument kinds are the ``kind`` attributes of the geometry types: ``line``,
``sector``, ``corner``, ``texture``, ``lstruct``, ``triangletwosides``, ``cyllines``,
``cylsectors``, ``cpair``, ``cpairlstruct``, ``square`` (cube face),
``squarecorners``, ``trainbody``, ``trainbodyfront``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from hmlv.errors import ConfigError, did_you_mean
from hmlv.vision.geometry import CornerPair, Geometry, Line, Sector
from hmlv.vision.routines import composites as C
from hmlv.vision.routines import composites_vec as V
from hmlv.vision.routines import pairwise as K
from hmlv.vision.routines.tolerances import Tolerances

__all__ = [
    "Routine",
    "Tolerances",
    "ROUTINES",
    "SIGNATURES",
    "get_routine",
    "evaluate",
    "evaluate_pairs",
    "evaluate_unary",
    "as_array",
]


@dataclass(frozen=True)
class Routine:
    """A visual routine.

    Attributes
    ----------
    name : str
        The predicate name as in the thesis (``cpairL-intersects`` is ``cpairLintersects``).
    arg_kinds : tuple of str
        Kinds of the arguments, e.g. ``("line", "line")``.
    func : callable
        ``func(*geoms, tol=Tolerances()) -> bool``.
    pairwise : callable, optional
        ``pairwise(array_a, array_b, tol) -> bool[na, nb]`` on :func:`as_array` arrays.
    """

    name: str
    arg_kinds: tuple[str, ...]
    func: Callable[..., bool]
    pairwise: Callable[..., np.ndarray] | None = None


# shapes whose rows are their ``points()`` flattened (L-shapes: 3 points, corner squares: 4)
_POINT_ROWS = ("lstruct", "cpairlstruct", "squarecorners")


def as_array(geoms: Sequence[Geometry]) -> np.ndarray:
    """Rows for the vectorised kernels: lines and corner pairs ``[x1, y1, x2, y2]``,
    sectors ``[cx, cy, a, b, angle, start, end]``, corners ``[x, y]``."""
    rows = []
    for g in geoms:
        if isinstance(g, Line):
            rows.append((*g.p1, *g.p2))
        elif isinstance(g, CornerPair):
            rows.append((*g.c1.p, *g.c2.p))
        elif isinstance(g, Sector):
            rows.append((*g.center, *g.axes, g.angle, g.start, g.end))
        elif g.kind == "corner":
            rows.append(tuple(g.p))
        elif g.kind in _POINT_ROWS:
            rows.append(tuple(np.asarray(g.points(), dtype=np.float64).ravel()))
        else:
            raise TypeError(f"no array form for {type(g).__name__}")
    return np.asarray(rows, dtype=np.float64)


def _scalar(kernel):
    def func(a, b, tol: Tolerances | None = None) -> bool:
        return bool(kernel(as_array([a]), as_array([b]), tol or Tolerances())[0, 0])

    func.__doc__ = kernel.__doc__
    return func


def _tol(f):
    def func(*geoms, tol: Tolerances | None = None) -> bool:
        return bool(f(*geoms, tol or Tolerances()))

    func.__doc__ = f.__doc__
    return func


def _is_round(s: Sector, tol: Tolerances) -> bool:
    """Minor / major semi-axis at least ``round_ratio``."""
    return s.axes[1] >= tol.round_ratio * s.axes[0]


def _full_curve(s: Sector, tol: Tolerances) -> bool:
    """Arc extent ``end - start`` at least ``full_curve_deg``."""
    return s.extent >= tol.full_curve_deg


def _suitable_size_sector(s: Sector, tol: Tolerances) -> bool:
    """``sector_min_axis_px <= a <= sector_max_axis_px`` (major semi-axis)."""
    return tol.sector_min_axis_px <= s.axes[0] <= tol.sector_max_axis_px


_LL = ("line", "line")
_CC = ("cpair", "cpair")
_SS = ("sector", "sector")

_PRIMARY: list[Routine] = []
_EXTRA: list[Routine] = []


def _pair(name, kinds, kernel, extra=False):
    (_EXTRA if extra else _PRIMARY).append(Routine(name, kinds, _scalar(kernel), kernel))


def _plain(name, kinds, f, extra=False):
    (_EXTRA if extra else _PRIMARY).append(Routine(name, kinds, _tol(f)))


# layer 1: lines
_pair("isPerpendicular", _LL, K.k_is_perpendicular)
_pair("intersectsOrdered", _LL, K.k_intersects_ordered)
_pair("isDiff", _LL, K.k_is_diff)
_pair("positiveIntersection", _LL, K.k_positive_intersection)
_pair("suitableLength", _LL, K.k_suitable_length)
_pair("angleGtThanFive", _LL, K.k_angle_gt_than_five)
_pair("isParallelLines", _LL, K.k_is_parallel_lines)
_pair("similarLength", _LL, K.k_similar_length)
_pair("suitableDistBwLines", _LL, K.k_suitable_dist_bw_lines)
_pair("suitableSize", _LL, K.k_suitable_size_lines, extra=True)
# layer 1: sectors and corners
_pair("isParallelSectors", _SS, K.k_is_parallel_sectors)
_pair("isDifferentSectors", _SS, K.k_is_different_sectors)
_plain("isRound", ("sector",), _is_round)
_plain("suitableSize", ("sector",), _suitable_size_sector)
_plain("fullCurve", ("sector",), _full_curve)
_pair("suitableAsCylinderSectors", _SS, K.k_suitable_as_cylinder_sectors)
_pair("suitableDistBwSectors", _SS, K.k_suitable_dist_bw_sectors)
_pair("sufficientGap", ("corner", "corner"), K.k_sufficient_gap)
# layer 2
_plain("intersects", ("lstruct", "lstruct"), C.intersects)
_plain("closedThreeSides", ("triangletwosides", "line"), C.closed_three_sides)
_plain("closedObj", ("triangletwosides", "sector"), C.closed_obj_sector)
_plain("closedObj", ("triangletwosides", "line"), C.closed_obj_line, extra=True)
_plain("formsCylinder", ("cyllines", "cylsectors"), C.forms_cylinder)
_pair("isDiffCpairs", _CC, K.k_is_diff)
_pair("isPerpendicularCpairs", _CC, K.k_is_perpendicular)
_pair("suitablelengthCpairs", _CC, K.k_suitable_length)
_pair("intersectsOrderedCpairs", _CC, K.k_intersects_ordered)
# layers 3-5
_PRIMARY.append(Routine("cpairLintersects", ("cpairlstruct", "cpairlstruct"),
                        _tol(C.cpair_l_intersects), V.k_two_l_square))
_plain("isSquare", ("square",), C.is_square)
_plain("isSquare", ("squarecorners",), C.is_square, extra=True)
_plain("abutsWheel", ("square", "cylsectors"), C.abuts_wheel)
_plain("abutsFront", ("trainbody", "square"), C.abuts_front)
_plain("abutsTop", ("trainbodyfront", "square"), C.abuts_top)
_PRIMARY.append(Routine("isTranslated", ("squarecorners", "lstruct"), _tol(C.is_translated),
                        V.k_is_translated))
_plain("isTranslated", ("square", "lstruct"), C.is_translated, extra=True)
_plain("formsCube", ("texture", "cpairlstruct"), lambda tx, cp, tol: C.forms_cube(cp, tx, tol))
_plain("formsCube", ("cpairlstruct", "texture"), C.forms_cube, extra=True)
_plain("isTexture", ("texture",), C.is_texture)

#: name -> the routine with the signature of Table 4.2
ROUTINES: dict[str, Routine] = {r.name: r for r in _PRIMARY}
#: (name, arg_kinds) -> routine, every signature (Table 4.2 and Appendix A)
SIGNATURES: dict[tuple[str, tuple[str, ...]], Routine] = {
    (r.name, r.arg_kinds): r for r in _PRIMARY + _EXTRA
}


def get_routine(name: str, arg_kinds: Sequence[str] | None = None) -> Routine:
    """The routine of a name (and argument kinds, for names with several signatures).

    Raises
    ------
    ConfigError
        Unknown name (with a did-you-mean) or no signature for these kinds.
    """
    if name not in ROUTINES:
        raise ConfigError(f"unknown visual routine '{name}'{did_you_mean(name, ROUTINES)}")
    if arg_kinds is None:
        return ROUTINES[name]
    key = (name, tuple(arg_kinds))
    if key not in SIGNATURES:
        known = ", ".join(f"{name}({', '.join(k)})" for n, k in SIGNATURES if n == name)
        raise ConfigError(
            f"visual routine '{name}' takes no arguments of kinds ({', '.join(arg_kinds)}); "
            f"known: {known}"
        )
    return SIGNATURES[key]


def evaluate(name: str, *geoms: Geometry, tol: Tolerances | None = None) -> bool:
    """Evaluate a routine by name on geometry (the signature follows the argument kinds)."""
    routine = get_routine(name, [g.kind for g in geoms])
    return routine.func(*geoms, tol=tol or Tolerances())


def evaluate_unary(
    name: str, geoms: Sequence[Geometry], tol: Tolerances | None = None
) -> np.ndarray:
    """A one-argument routine on each geometry: ``bool[n]``."""
    tol = tol or Tolerances()
    if not geoms:
        return np.zeros(0, dtype=bool)
    routine = get_routine(name, [geoms[0].kind])
    return np.fromiter((routine.func(g, tol=tol) for g in geoms), dtype=bool, count=len(geoms))


def evaluate_pairs(
    name: str,
    geoms_a: Sequence[Geometry],
    geoms_b: Sequence[Geometry],
    tol: Tolerances | None = None,
    *,
    rows: tuple[np.ndarray, np.ndarray] | None = None,
) -> np.ndarray:
    """A two-argument routine on every pair: ``out[i, j] = routine(geoms_a[i], geoms_b[j])``.

    Line, corner-pair, sector and corner routines are vectorised (tens of thousands of
    pairs in milliseconds); the others loop over the pairs.  ``rows``, when given, are
    ``as_array(geoms_a)`` and ``as_array(geoms_b)`` already at hand (used by the
    vectorised routines only).

    Returns
    -------
    ndarray
        ``bool[len(geoms_a), len(geoms_b)]``.
    """
    tol = tol or Tolerances()
    na, nb = len(geoms_a), len(geoms_b)
    if na == 0 or nb == 0:
        get_routine(name)
        return np.zeros((na, nb), dtype=bool)
    routine = get_routine(name, [geoms_a[0].kind, geoms_b[0].kind])
    if routine.pairwise is not None:
        rows_a, rows_b = rows if rows is not None else (as_array(geoms_a), as_array(geoms_b))
        return np.asarray(routine.pairwise(rows_a, rows_b, tol), dtype=bool)
    out = np.zeros((na, nb), dtype=bool)
    for i, a in enumerate(geoms_a):
        for j, b in enumerate(geoms_b):
            out[i, j] = routine.func(a, b, tol=tol)
    return out
