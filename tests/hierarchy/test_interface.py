"""The interface function (eqs. 3.7-3.8) and min-max normalisation, on hand-computed numbers."""

from __future__ import annotations

import numpy as np
import pytest

from hmlv.errors import ConfigError
from hmlv.hierarchy.interface import (
    InterfaceRule,
    probability_to_weight,
    select,
    threshold_value,
)


def test_threshold_is_three_quarters_of_max_minus_mean():
    # mean 0.525, max 0.9: 0.75 * 0.375
    assert threshold_value(np.array([0.9, 0.8, 0.3, 0.1])) == pytest.approx(0.28125)
    assert threshold_value(np.array([])) == 0.0


def test_select_keeps_upper_quartile_above_one_half():
    rule = InterfaceRule()
    keep = select(np.array([0.9, 0.8, 0.3, 0.1]), rule)
    assert keep.tolist() == [True, True, False, False]   # 0.3 >= thresh but < 0.5


def test_select_threshold_above_one_half_drops_a_likely_atom():
    # mean 1.6/6, thresh = 0.75 * (0.99 - 0.26667) = 0.5425: 0.52 is likely but below it
    p = np.array([0.99, 0.52, 0.05, 0.02, 0.01, 0.01])
    assert threshold_value(p) == pytest.approx(0.5425)
    assert select(p, InterfaceRule()).tolist() == [True, False, False, False, False, False]


def test_all_confident_outputs_are_all_kept():
    # the literal reading (thresh >= 0.5) would drop both: thresh is 0 here
    p = np.array([0.737, 0.737])
    assert select(p, InterfaceRule()).tolist() == [True, True]


def test_scope_predicate_versus_layer():
    p = np.array([0.95, 0.9, 0.1, 0.62, 0.6])
    groups = np.array(["a", "a", "a", "b", "b"], dtype=object)
    # per predicate: a -> thresh 0.75*(0.95-0.65)=0.225; b -> 0.75*(0.62-0.61)=0.0075
    assert select(p, InterfaceRule(), groups).tolist() == [True, True, False, True, True]
    # whole layer: mean 0.634, thresh 0.75*(0.95-0.634)=0.237 -> same here; raise factor
    layer = InterfaceRule(factor=2.0, scope="layer")
    # thresh = 2*(0.95-0.634) = 0.632: 0.62 and 0.6 drop
    assert select(p, layer, groups).tolist() == [True, True, False, False, False]


def test_min_probability_is_a_parameter():
    p = np.array([0.45, 0.44])
    assert select(p, InterfaceRule()).tolist() == [False, False]
    assert select(p, InterfaceRule(min_probability=0.4)).tolist() == [True, True]


def test_min_max_normalisation_to_plus_minus_sixteen():
    w = probability_to_weight([0.0, 0.25, 0.5, 0.737, 1.0])
    assert w.tolist() == pytest.approx([-16.0, -8.0, 0.0, 7.584, 16.0])
    assert probability_to_weight([0.75], bound=4.0).tolist() == [2.0]
    with pytest.raises(ConfigError):
        probability_to_weight([1.2])


def test_bad_rule_parameters():
    with pytest.raises(ConfigError):
        InterfaceRule(scope="image")
    with pytest.raises(ConfigError):
        InterfaceRule(min_probability=1.5)


def test_max_parts_keeps_the_most_probable():
    p = np.array([0.7, 0.9, 0.8, 0.8, 0.2])
    rule = InterfaceRule(max_parts=2)
    # thresh = 0.75 * (0.9 - 0.68) = 0.165: four pass, the two most probable stay
    assert select(p, rule).tolist() == [False, True, True, False, False]
    with pytest.raises(ConfigError):
        InterfaceRule(max_parts=0)


def test_per_region_cap_adds_each_regions_best_to_the_global_cap():
    # ten outputs, all above thresh (0.75 * (0.95 - 0.815) = 0.10125) and 0.5
    p = np.array([0.95, 0.94, 0.93, 0.92, 0.91, 0.70, 0.69, 0.68, 0.67, 0.66])
    regions = np.array([0, 0, 0, 0, 0, 1, 1, 1, 2, 2])
    rule = InterfaceRule(max_parts=3, region_cell=100.0, max_parts_per_region=1)
    # global top 3 are all in region 0; region 1 adds its best (0.70), region 2 its best (0.67)
    assert select(p, rule, regions=regions).tolist() == [
        True, True, True, False, False, True, False, False, True, False]
    # two per region: region 0's two best are already in the global three
    two = InterfaceRule(max_parts=3, region_cell=100.0, max_parts_per_region=2)
    assert np.flatnonzero(select(p, two, regions=regions)).tolist() == [0, 1, 2, 5, 6, 8, 9]
    # quality ranks within a region too: 0.68 with quality 1 beats 0.70 with quality 0
    q = np.array([0, 0, 0, 0, 0, 0.0, 0.0, 1.0, 0, 0])
    ranked = InterfaceRule(max_parts=3, tie=0.05, region_cell=100.0, max_parts_per_region=1)
    assert np.flatnonzero(select(p, ranked, regions=regions, quality=q)).tolist() == [
        0, 1, 2, 7, 8]
    # without max_parts_per_region, regions make max_parts a per-region cap (as before)
    per = InterfaceRule(max_parts=1)
    assert np.flatnonzero(select(p, per, regions=regions)).tolist() == [0, 5, 8]
    # the per-region cap never lifts an output over the threshold
    low = np.array([0.9, 0.3, 0.2])
    assert select(low, InterfaceRule(max_parts=1, region_cell=10.0, max_parts_per_region=5),
                  regions=np.array([0, 1, 1])).tolist() == [True, False, False]


def test_per_region_cap_parameters_are_checked():
    with pytest.raises(ConfigError, match="needs region_cell"):
        InterfaceRule(max_parts=5, max_parts_per_region=2)
    with pytest.raises(ConfigError, match="max_parts_per_region must be >= 1"):
        InterfaceRule(max_parts=5, region_cell=50.0, max_parts_per_region=0)
    with pytest.raises(ConfigError, match="region_cell must be > 0"):
        InterfaceRule(region_cell=0.0)
    assert InterfaceRule(max_parts=5, region_cell=50.0, max_parts_per_region=2).per_region
    assert not InterfaceRule(region_cell=50.0, max_parts_per_region=2).per_region


def test_per_region_cap_adds_only_parts_of_the_minimum_quality():
    p = np.array([0.95, 0.94, 0.70, 0.69, 0.68])
    regions = np.array([0, 0, 1, 1, 1])
    q = np.array([0.0, 0.0, 0.2, 0.6, 0.4])
    rule = InterfaceRule(max_parts=2, region_cell=50.0, max_parts_per_region=1,
                         region_min_quality=0.5)
    # region 1's best by p is 0.70 (quality 0.2 < 0.5): its best supported one, 0.69, goes;
    # the global cap ignores the floor (0.95 and 0.94 have quality 0)
    assert np.flatnonzero(select(p, rule, regions=regions, quality=q)).tolist() == [0, 1, 3]
    # no part of region 1 reaches 0.7: only the global two
    strict = InterfaceRule(max_parts=2, region_cell=50.0, max_parts_per_region=1,
                           region_min_quality=0.7)
    assert np.flatnonzero(select(p, strict, regions=regions, quality=q)).tolist() == [0, 1]
    with pytest.raises(ConfigError, match="region_min_quality must lie in"):
        InterfaceRule(region_min_quality=1.5)
