"""The bridge from the manifest's routine names to the visual routines of :mod:`hmlv.vision`.

A layer's spatial predicates are computed by the routines registered in
:data:`hmlv.vision.routines.ROUTINES` under the name the manifest gives; the
signature is picked by the geometry kinds of the arguments.  Binary routines run
on all pairs at once (:func:`hmlv.vision.routines.evaluate_pairs`, vectorised for
lines, sectors, corners and corner pairs); results are memoised per routine and
argument lists, since later layers see the same parts again.
"""

from __future__ import annotations

import itertools

import numpy as np

from hmlv.errors import ConfigError, ModelError
from hmlv.vision import routines as vision_routines

__all__ = ["RoutineEvaluator", "check_routine"]


def check_routine(name: str) -> None:
    """Raise :class:`ModelError` when no visual routine is called ``name``."""
    try:
        vision_routines.get_routine(name)
    except ConfigError as error:
        raise ModelError(f"manifest names an {error.message}") from None


class RoutineEvaluator:
    """Callable ``(routine, arg_parts) -> bool array`` of where the routine holds.

    The array has one axis per argument (``out[i, j]`` for ``arg_parts[0][i]`` and
    ``arg_parts[1][j]``); a part is never paired with itself.

    Parameters
    ----------
    tolerances : Tolerances
        The preset's tolerances, passed to every routine.
    """

    def __init__(self, tolerances) -> None:
        self._tol = tolerances
        self._memo: dict[tuple, np.ndarray] = {}

    def __call__(self, routine: str, arg_parts: list[list]) -> np.ndarray:
        key = (routine,) + tuple(tuple(p.name for p in a) for a in arg_parts)
        found = self._memo.get(key)
        if found is None:
            try:
                found = self._evaluate(routine, arg_parts)
            except ConfigError as error:
                raise ModelError(f"cannot compute '{routine}': {error.message}") from None
            self._memo[key] = found
        return found

    def _evaluate(self, routine: str, arg_parts: list[list]) -> np.ndarray:
        geoms = [[p.geometry for p in a] for a in arg_parts]
        if len(arg_parts) == 1:
            return np.asarray(vision_routines.evaluate_unary(routine, geoms[0], self._tol),
                              dtype=bool)
        if len(arg_parts) == 2:
            a, b = arg_parts
            matrix = np.array(vision_routines.evaluate_pairs(routine, geoms[0], geoms[1],
                                                             self._tol), dtype=bool)
            if a is b or (a and b and a[0].kind == b[0].kind):
                position = {id(p): j for j, p in enumerate(b)}
                for i, p in enumerate(a):
                    j = position.get(id(p))
                    if j is not None:
                        matrix[i, j] = False
            return matrix
        out = np.zeros(tuple(len(a) for a in arg_parts), dtype=bool)
        for idx in itertools.product(*(range(len(a)) for a in arg_parts)):
            out[idx] = vision_routines.evaluate(
                routine, *(g[i] for g, i in zip(geoms, idx, strict=True)), tol=self._tol)
        return out
