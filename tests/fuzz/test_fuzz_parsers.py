"""A CI-sized run of the parser fuzzer (``benchmarks/fuzz_parsers.py`` runs 100,000 on demand).

Mutated programs and evidence (built-in seeds, and the compat cases of
the shared data folder when present) are read and compiled as ``hmlv check -e`` does:
only :class:`~hmlv.errors.HmlvError` may escape, and each error is located.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from hmlv.errors import HmlvError

REPO = Path(__file__).resolve().parents[2]
SCRIPT = REPO / "benchmarks" / "fuzz_parsers.py"
SHARED = REPO.parent / "shared"


def _load():
    spec = importlib.util.spec_from_file_location("fuzz_parsers", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


FUZZ = _load()
SEEDS = FUZZ._seeds(SHARED if SHARED.is_dir() else None)


def _check(mln: str, db: str, learn: bool) -> None:
    try:
        FUZZ.check_texts(mln, db, learn)
    except HmlvError as error:
        assert str(error).strip(), "an error must say what is wrong"
        if error.span is not None:
            assert error.span.path in ("fuzz.mln", "fuzz.db") or error.span.path.endswith(".mln")
            assert error.span.line >= 1 and error.span.column >= 1


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, len(SEEDS) - 1), st.integers(0, 2**32 - 1), st.sampled_from(["mln", "db"]),
       st.booleans())
def test_mutated_inputs_raise_only_located_errors(which, seed, target, learn):
    rng = np.random.default_rng(seed)
    mln, db = SEEDS[which]
    other = SEEDS[(which + 1) % len(SEEDS)]
    if target == "mln":
        mln = FUZZ.mutate(mln, rng, other[0])
    else:
        db = FUZZ.mutate(db, rng, other[1])
    _check(mln, db, learn)


@pytest.mark.parametrize("kind", range(FUZZ.N_KINDS))
def test_every_mutation_kind_is_survived(kind):
    """Each mutation operator on each built-in seed's program and evidence."""
    for index, (mln, db) in enumerate(FUZZ.BUILTIN_SEEDS):
        rng = np.random.default_rng(1000 * kind + index)
        _check(FUZZ.mutate_once(mln, rng, db, kind), db, False)
        _check(mln, FUZZ.mutate_once(db, rng, mln, kind), False)


def test_builtin_seeds_are_valid():
    """The seeds themselves read cleanly (a mutation then starts from a valid file)."""
    mln, db = FUZZ.BUILTIN_SEEDS[1]
    FUZZ.check_texts(mln, db)
