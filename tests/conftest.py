"""Shared test fixtures: where ``../shared`` is, and skipping when it is absent."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import HealthCheck, settings

# hypothesis's wall-clock checks (a per-example deadline, "data generation too slow") depend
# on the machine's load, not on the code: off for every test (CI shares 2 cores)
# on CI (CI=true) the examples are drawn from a fixed seed, so a run is repeatable; locally
# they vary from run to run (benchmarks/fuzz_parsers.py explores further on demand)
settings.register_profile("load-independent", deadline=None,
                          suppress_health_check=[HealthCheck.too_slow],
                          derandomize=bool(os.environ.get("CI")))
settings.load_profile("load-independent")

REPO = Path(__file__).resolve().parents[1]
SHARED = (REPO.parent / "shared").resolve()


def shared_path(*parts: str) -> Path:
    """Path inside ``../shared``; skips the calling test when it is absent."""
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"{path} is absent (../shared is only present in the developers' "
                    "and CI's checkout)")
    return path


@pytest.fixture
def shared():
    """The ``shared_path`` helper as a fixture."""
    return shared_path
