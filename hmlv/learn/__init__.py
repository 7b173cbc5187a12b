"""Weight learning: generative (pseudo-likelihood) and discriminative (VP, DN, CG).

Objectives (:mod:`~hmlv.learn.pll`, the conditional log-likelihood through
:mod:`~hmlv.learn.expect`) are kept apart from the optimisers
(:mod:`~hmlv.learn.optimize`); :func:`hmlv.learn.api.learn` ties them to the
language layer and :func:`~hmlv.learn.writer.write_learned_mln` writes the
result as Alchemy's ``learnwts`` does.

The package itself is callable, so ``hmlv.learn(mln, databases, ...)`` works
whether or not a submodule was imported first.
"""

from __future__ import annotations

import sys
import types

__all__ = ["learn", "write_learned_mln"]


def learn(*args, **kwargs):
    """Learn weights; see :func:`hmlv.learn.api.learn`."""
    from hmlv.learn.api import learn as _learn

    return _learn(*args, **kwargs)


def write_learned_mln(*args, **kwargs):
    """Write a learned model; see :func:`hmlv.learn.writer.write_learned_mln`."""
    from hmlv.learn.writer import write_learned_mln as _write

    return _write(*args, **kwargs)


class _CallableModule(types.ModuleType):
    def __call__(self, *args, **kwargs):
        return learn(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
