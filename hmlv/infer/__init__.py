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
from types import ModuleType

from hmlv.errors import ConfigError, did_you_mean
from hmlv.infer.result import InferenceResult

__all__ = ["METHODS", "get_method", "InferenceResult"]

#: registry name -> module implementing ``Options`` and ``run``
METHODS: dict[str, str] = {
    "bp": "hmlv.infer.bp",
    "mcsat": "hmlv.infer.mcsat",
    "maxwalksat": "hmlv.infer.maxwalksat",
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
