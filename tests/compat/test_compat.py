"""hmlv infer against Alchemy's outputs on every case of ``../shared/compat`` (issue 3's Done-when).

Per case and method, ``EXPECT`` says what hmlv must do:

* ``alchemy``: BP marginals within 0.01 of ``expected.bp.result`` (every atom Alchemy
  prints, hmlv prints); MC-SAT with ``-maxSteps 10000`` within 0.03 of
  ``expected.ms-long.result``; MAP never a state of lower total weight than Alchemy's,
  and in every case the same true atoms among those that all optimal states agree on
  (the others are ties that Alchemy settles with its random start state);
* ``skip Qn``/``skip Un``/``accept``: hmlv's own answer is checked against exact
  enumeration (``-exact``);
* ``reject``: a located error and exit status 2.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import SHARED

from hmlv.cli import main, run_infer_command
from hmlv.infer.api import infer_network, load_model
from hmlv.infer.options import parse_alchemy_args

COMPAT = SHARED / "compat"
CASES = sorted(p.name for p in COMPAT.iterdir() if p.is_dir()) if COMPAT.exists() else []
METHOD_FLAG = {"bp": "-bp", "ms": "-ms", "map": "-m"}


def expect(case: str) -> dict[str, str]:
    out = {}
    for line in (COMPAT / case / "EXPECT").read_text().splitlines():
        if line.startswith("#") or ":" not in line:
            continue
        method, what = line.split(":", 1)
        out[method.strip()] = what.strip()
    return out


def read_result(path: Path) -> dict[str, float | None]:
    out: dict[str, float | None] = {}
    for line in path.read_text().splitlines():
        if not line.strip():
            continue
        head, _, tail = line.rpartition(" ")
        try:
            out[head] = float(tail)
        except ValueError:
            out[line.strip()] = None
    return out


def run_case(case: str, method_flags: list[str], tmp_path: Path, monkeypatch):
    folder = COMPAT / case
    monkeypatch.chdir(folder)
    out = tmp_path / "out.result"
    args = ["-i", "prog.mln", "-e", "ev.db", "-r", str(out)]
    args += (folder / "cmd.txt").read_text().split() + method_flags
    run = run_infer_command(args)
    return run, read_result(out)


def cases_with(method: str, kind: str) -> list[str]:
    return [c for c in CASES if expect(c).get(method, "").split(" ")[0] == kind]


def _require_shared():
    if not CASES:
        pytest.skip(f"{COMPAT} is absent (../shared is only in the developers' and CI's checkout)")


def _exact_marginals(case: str, monkeypatch, hard_as_weight=None) -> dict[str, float]:
    folder = COMPAT / case
    monkeypatch.chdir(folder)
    flags = parse_alchemy_args((folder / "cmd.txt").read_text().split())
    model, evidence = load_model(["prog.mln"], ["ev.db"])
    cw = [c for c in (flags.get("cw") or "").split(",") if c]
    ow = [c for c in (flags.get("ow") or "").split(",") if c]
    _, res = infer_network(model, evidence, flags["q"], "exact", closed_world=cw, open_world=ow,
                           hard_as_weight=hard_as_weight)
    return dict(zip(res.query_atoms, res.query_marginals.tolist(), strict=True))


# --- Alchemy's answers ------------------------------------------------------------------

@pytest.mark.parametrize("case", cases_with("bp", "alchemy") or ["none"])
def test_bp_matches_alchemy(case, tmp_path, monkeypatch):
    _require_shared()
    _, got = run_case(case, ["-bp"], tmp_path, monkeypatch)
    want = read_result(COMPAT / case / "expected.bp.result")
    assert want, "Alchemy printed atoms here"
    for atom, value in want.items():
        assert atom in got, f"{atom} printed by Alchemy, not by hmlv"
        assert got[atom] == pytest.approx(value, abs=0.01), atom


@pytest.mark.parametrize("case", [c for c in cases_with("ms", "alchemy")
                                  if (COMPAT / c / "expected.ms-long.result").exists()] or ["none"])
def test_mcsat_long_matches_alchemy(case, tmp_path, monkeypatch):
    _require_shared()
    _, got = run_case(case, ["-ms", "-maxSteps", "10000"], tmp_path, monkeypatch)
    want = read_result(COMPAT / case / "expected.ms-long.result")
    for atom, value in want.items():
        assert atom in got, f"{atom} printed by Alchemy, not by hmlv"
        assert got[atom] == pytest.approx(value, abs=0.03), atom
    assert set(got) == set(want)


def _alchemy_map_cost(run, alchemy_true: set[str]) -> tuple[float, int]:
    from hmlv.infer.exact import score_state
    from hmlv.infer.output import atom_names

    net = run.network
    names = atom_names(net, net.var_atom)
    state = np.array([n in alchemy_true for n in names], dtype=np.int8)
    return score_state(net, state)


def test_map_matches_alchemy(tmp_path, monkeypatch, record_property):
    _require_shared()
    cases = cases_with("map", "alchemy")
    same = 0
    identical = []
    for case in cases:
        run, got = run_case(case, ["-m"], tmp_path, monkeypatch)
        want = read_result(COMPAT / case / "expected.map.result")
        cost, broken = _alchemy_map_cost(run, set(want))
        assert run.result.hard_violated == 0 or broken >= run.result.hard_violated, case
        assert run.result.unsat_weight <= cost + 1e-6, f"{case}: hmlv's MAP state is worse"
        # atoms on which optimal states disagree (ties, free atoms) are arbitrary in
        # Alchemy's MAP: it prints its random start state (random() % 2 per atom, seed
        # 2350877; logic/variablestate.h:396) after the few flips that reach cost 0.
        # Compare the atoms that every optimal state agrees on
        decided = _decided_atoms(run.network)
        same += set(got) & decided == set(want) & decided
        if set(got) == set(want):
            identical.append(case)
    record_property("map_same_decided_atoms", f"{same}/{len(cases)}")
    record_property("map_identical_lists", f"{len(identical)}/{len(cases)}")
    assert same == len(cases), (f"same decided true atoms in {same} of {len(cases)} cases "
                                f"(identical lists in {len(identical)})")


def _decided_atoms(net) -> set[str]:
    """Names of the variables with one value in every optimal (MAP) state (enumeration)."""
    from hmlv.infer.output import atom_names

    n = net.n_vars
    assert n <= 16, "compat networks are small"
    states = ((np.arange(1 << n)[:, None] >> np.arange(n)[None, :]) & 1).astype(np.int8)
    ok = np.ones(len(states), dtype=bool)
    for b in range(net.n_blocks):
        members = net.block_vars[net.block_ptr[b]:net.block_ptr[b + 1]]
        ok &= states[:, members].sum(axis=1) == 1
    lits = net.lits.astype(np.int64)
    true_lit = states[:, lits >> 1] != (lits & 1)
    sat = np.maximum.reduceat(true_lit, net.lit_ptr[:-1], axis=1).astype(bool) \
        if net.n_clauses else np.zeros((len(states), 0), dtype=bool)
    ok &= sat[:, net.hard].all(axis=1)
    w = net.weight
    cost = np.where(w > 0, w * ~sat, -w * sat)[:, ~net.hard].sum(axis=1)
    cost[~ok] = np.inf
    best = states[np.abs(cost - cost.min()) < 1e-9]
    names = atom_names(net, net.var_atom)
    return {names[v] for v in range(n) if best[:, v].min() == best[:, v].max()}


# --- where hmlv must be right instead ----------------------------------------------------

def _checked_cases(method: str) -> list[str]:
    return [c for c in CASES if expect(c).get(method, "").split(" ")[0] in ("skip", "accept")]


@pytest.mark.parametrize("case", _checked_cases("bp") or ["none"])
def test_bp_correct_where_alchemy_is_not(case, tmp_path, monkeypatch):
    _require_shared()
    run, got = run_case(case, ["-bp"], tmp_path, monkeypatch)
    exact = _exact_marginals(case, monkeypatch, hard_as_weight=10.0)
    assert exact
    for atom, value in exact.items():
        assert atom in got, f"query atom {atom} missing from hmlv's BP output"
        assert got[atom] == pytest.approx(value, abs=0.02), atom


@pytest.mark.parametrize("case", _checked_cases("ms") or ["none"])
def test_mcsat_correct_where_alchemy_is_not(case, tmp_path, monkeypatch):
    _require_shared()
    _, got = run_case(case, ["-ms", "-maxSteps", "10000"], tmp_path, monkeypatch)
    exact = _exact_marginals(case, monkeypatch)
    assert set(got) >= set(exact)
    for atom, value in exact.items():
        assert got[atom] == pytest.approx(value, abs=0.03), atom


@pytest.mark.parametrize("case", _checked_cases("map") or ["none"])
def test_map_correct_where_alchemy_is_not(case, tmp_path, monkeypatch):
    _require_shared()
    run, _ = run_case(case, ["-m"], tmp_path, monkeypatch)
    exact_run, _ = run_case(case, ["-exact", "-m"], tmp_path, monkeypatch)
    assert run.result.hard_violated == 0
    assert run.result.unsat_weight == pytest.approx(exact_run.result.unsat_weight, abs=1e-6)


@pytest.mark.parametrize("case", [c for c in CASES if "reject" in expect(c).values()] or ["none"])
def test_rejected_cases_give_located_error(case, tmp_path, monkeypatch):
    _require_shared()
    folder = COMPAT / case
    monkeypatch.chdir(folder)
    out = tmp_path / "out.result"
    for method, what in expect(case).items():
        if what != "reject":
            continue
        args = ["infer", "-i", "prog.mln", "-e", "ev.db", "-r", str(out)]
        args += (folder / "cmd.txt").read_text().split() + [METHOD_FLAG[method]]
        res = CliRunner().invoke(main, args)
        assert res.exit_code == 2, res.output
        assert re.search(r"prog\.mln:\d+:\d+: error: ", res.output), res.output
        assert not out.exists(), "no result file after an error"
