"""Alchemy's infer flags reach the right option of each algorithm."""

import pytest

from hmlv.errors import ConfigError
from hmlv.infer import get_method
from hmlv.infer.options import options_from_flags


def opts(method, **flags):
    return options_from_flags(get_method(method), method, flags)


def test_mws_flags_set_mcsat_inner_maxwalksat_not_its_samples():
    o = opts("mcsat", mwsMaxSteps=5000, tries=3, heuristic=1, maxSteps=300)
    assert (o.max_steps, o.mws_max_steps, o.mws_tries, o.init_heuristic) == (300, 5000, 3, 1)


def test_maxsteps_is_not_maxwalksat_flips():
    o = opts("maxwalksat", mwsMaxSteps=5000, maxSteps=300, tries=2)
    assert (o.max_steps, o.tries) == (5000, 2)


def test_mws_flag_never_sets_bp_iterations():
    assert opts("bp", mwsMaxSteps=5000, maxSteps=300).max_steps == 300
    assert opts("bp", mwsMaxSteps=5000).max_steps == get_method("bp").Options().max_steps


def test_unknown_api_option_is_a_config_error_with_suggestion():
    from hmlv.infer.options import build_options

    with pytest.raises(ConfigError, match="did you mean 'max_steps'"):
        build_options(get_method("bp"), "bp", {"max_step": 3})


def test_exact_map_takes_its_time_limit_and_fallback_flips():
    o = opts("toulbar2", maxSeconds=5.0, mwsMaxSteps=7000, maxSteps=300, tries=2)
    assert (o.max_seconds, o.mws_max_steps, o.tries) == (5.0, 7000, 2)
