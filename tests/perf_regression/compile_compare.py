"""One check shared by the fast-path tests: two compilations of one program agree."""

from __future__ import annotations

import numpy as np


def assert_same_compilation(fast, slow) -> None:
    """Assert equal domains and equal evidence arrays (dtype, shape and values)."""
    assert ({k: v.constants for k, v in fast.model.types.items()}
            == {k: v.constants for k, v in slow.model.types.items()})
    a, b = fast.evidence.by_predicate, slow.evidence.by_predicate
    assert list(a) == list(b)
    for name in a:
        for field in ("true", "false", "unknown"):
            got, want = getattr(a[name], field), getattr(b[name], field)
            assert got.dtype == want.dtype and got.shape == want.shape, (name, field)
            assert np.array_equal(got, want), (name, field)
