"""Inference algorithms behind one interface.

Every algorithm lives in its own module, which exposes

* ``Options``: a frozen dataclass of the algorithm's settings (Alchemy's
  defaults), and
* ``run(network, queries, options, rng) -> InferenceResult``, where
  ``network`` is a :class:`hmlv.ground.network.GroundNetwork`, ``queries`` an
  int array of network variables whose marginals are wanted (``None``: all),
  and ``rng`` a ``numpy.random.Generator`` (the only source of randomness).

:data:`METHODS` maps registry names to module paths; :func:`get_method` loads one.
"""

from __future__ import annotations

import importlib
import sys
from types import ModuleType

from hmlv.errors import ConfigError, did_you_mean
from hmlv.infer.result import InferenceResult

__all__ = ["METHODS", "get_method", "InferenceResult"]

#: registry name -> module implementing ``Options`` and ``run``
METHODS: dict[str, str] = {
    "bp": "hmlv.infer.bp",
    "lifted_bp": "hmlv.infer.lifted_bp",
    "mcsat": "hmlv.infer.mcsat",
    "maxwalksat": "hmlv.infer.maxwalksat",
    "toulbar2": "hmlv.infer.toulbar",
    "gibbs": "hmlv.infer.gibbs",
    "exact": "hmlv.infer.exact",
}


def get_method(name: str) -> ModuleType:
    """Return the module of the algorithm called ``name``.

    Raises
    ------
    ConfigError
        If ``name`` is not in :data:`METHODS`.
    """
    try:
        path = METHODS[name]
    except KeyError:
        raise ConfigError(
            f"unknown inference method '{name}'{did_you_mean(name, METHODS)}; "
            f"expected one of {', '.join(sorted(METHODS))}") from None
    return importlib.import_module(path)


class _CallableModule(ModuleType):
    """``hmlv.infer`` is both this package and the function :func:`hmlv.infer.api.infer`.

    Importing any ``hmlv.infer.*`` module binds the package to the name
    ``hmlv.infer``, so the package itself forwards calls to the function.
    """

    def __call__(self, *args, **kwargs):
        from hmlv.infer.api import infer

        return infer(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
