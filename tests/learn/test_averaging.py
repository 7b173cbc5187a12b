"""Which discriminative runs return the mean of their late iterates.

The effect on real sampled learning is measured in ``test_univ.py`` (the exact
training objective of the averaged weights against Alchemy's).
"""

from __future__ import annotations

from hmlv.learn.api import options_from_flags
from hmlv.learn.options import LearnOptions


def test_which_runs_average():
    assert LearnOptions().averages_iterates                         # persistent MC-SAT: yes
    assert not LearnOptions(sampler="samplesat").averages_iterates  # Alchemy's semantics
    assert not LearnOptions(inference="exact").averages_iterates    # no noise to cancel
    assert not options_from_flags({"-last-iterate": True}).averages_iterates
    assert options_from_flags({}).averages_iterates
    assert LearnOptions(inference="exact", average_iterates=True).averages_iterates
