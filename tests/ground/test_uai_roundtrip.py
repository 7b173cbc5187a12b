"""``hmlv ground --uai`` read right by a real solver: every compat case of ``../shared/compat``
exported, solved by the toulbar2 program, gives ``-exact -m``'s cost; the names file
names every UAI variable; scopes are sorted and written once."""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest
from click.testing import CliRunner
from conftest import SHARED

from hmlv.cli import main
from hmlv.ground.network import GroundNetwork
from hmlv.ground.uai import uai_lines, write_uai
from hmlv.infer.api import infer_network, load_model
from hmlv.infer.exact import score_state
from hmlv.infer.options import parse_alchemy_args
from hmlv.infer.output import atom_names

COMPAT = SHARED / "compat"


def _cases() -> list[str]:
    if not COMPAT.exists():
        return []
    out = []
    for case in sorted(p.name for p in COMPAT.iterdir() if p.is_dir()):
        expect = (COMPAT / case / "EXPECT").read_text()
        if not re.search(r"^map:\s*reject", expect, re.M):
            out.append(case)
    return out


def _toulbar2_state(path, n_vars: int) -> np.ndarray:
    out = subprocess.run(["toulbar2", str(path), "-s"], capture_output=True, text=True,
                         timeout=120).stdout.splitlines()
    sol = [i for i, line in enumerate(out) if line.startswith("New solution")]
    assert sol, "\n".join(out)
    state = np.array(out[sol[-1] + 1].split(), dtype=np.int8)
    assert state.shape == (n_vars,)
    return state


def _parsed(lines: list[str]):
    """(n_vars, scopes, tables) from UAI MARKOV lines."""
    words = " ".join(lines).split()
    n = int(words[1])
    count = int(words[2 + n])
    pos = 3 + n
    scopes = []
    for _ in range(count):
        k = int(words[pos])
        scopes.append([int(w) for w in words[pos + 1:pos + 1 + k]])
        pos += 1 + k
    tables = []
    for _ in range(count):
        size = int(words[pos])
        tables.append([float(w) for w in words[pos + 1:pos + 1 + size]])
        pos += 1 + size
    return n, scopes, tables


@pytest.mark.parametrize("case", _cases() or ["none"])
def test_compat_case_solved_by_toulbar2_gives_exact_map_cost(case, tmp_path, monkeypatch):
    if case == "none":
        pytest.skip(f"{COMPAT} is absent (../shared is only in the developers' and CI's checkout)")
    if shutil.which("toulbar2") is None:
        pytest.skip("the toulbar2 program is not installed (apt-get install toulbar2)")
    folder = COMPAT / case
    monkeypatch.chdir(folder)
    flags = parse_alchemy_args((folder / "cmd.txt").read_text().split())
    model, evidence = load_model(["prog.mln"], ["ev.db"])
    cw = [c for c in (flags.get("cw") or "").split(",") if c]
    ow = [c for c in (flags.get("ow") or "").split(",") if c]
    net, exact = infer_network(model, evidence, flags["q"], "exact", closed_world=cw,
                               open_world=ow)
    written = write_uai(net, tmp_path / "net.uai", evidence=True)
    names = (tmp_path / "net.uai.names").read_text().splitlines()
    assert names == [f"{v} {a}" for v, a in enumerate(atom_names(net, net.var_atom))]
    assert (tmp_path / "net.uai.evid").read_text().split() == ["0"]
    assert len(written) == 3
    n, scopes, _ = _parsed((tmp_path / "net.uai").read_text().splitlines())
    assert n == net.n_vars
    assert all(s == sorted(set(s)) for s in scopes), case
    if net.n_vars == 0:
        assert exact.unsat_weight == pytest.approx(0.0)
        return
    state = _toulbar2_state(tmp_path / "net.uai", net.n_vars)
    cost, broken = score_state(net, state)
    assert broken == exact.hard_violated == 0
    assert cost == pytest.approx(exact.unsat_weight, abs=1e-5), case


def test_equivalence_clauses_get_one_scope_order():
    # the two clauses of A <=> B, written over (B, A) and (A, B); and a v a, a v !a
    net = GroundNetwork.from_clauses(3, [[-2, 1], [-1, 2], [3, 3], [3, -3]], [0.5, 0.5, 1.0, 2.0])
    n, scopes, tables = _parsed(uai_lines(net))
    assert scopes == [[0, 1], [0, 1], [2]]           # the tautology is left out
    e = np.exp(0.5)
    # !B v A fails at (A, B) = (0, 1); !A v B at (1, 0): last variable fastest
    np.testing.assert_allclose(tables[0], [e, 1.0, e, e])
    np.testing.assert_allclose(tables[1], [e, e, 1.0, e])
    np.testing.assert_allclose(tables[2], [1.0, np.exp(1.0)])


def test_ground_command_writes_names_and_evidence_beside_the_uai_file(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "p.mln").write_text("person = {Anna, Bob}\nSmokes(person)\nCancer(person)\n"
                                    "1.5 Smokes(x) => Cancer(x)\n0.5 Smokes(x) <=> Cancer(x)\n")
    (tmp_path / "e.db").write_text("Smokes(Anna)\n")
    res = CliRunner().invoke(main, ["ground", "p.mln", "-e", "e.db", "-q", "Smokes,Cancer",
                                    "--uai", "out.uai"])
    assert res.exit_code == 0, res.output
    names = (tmp_path / "out.uai.names").read_text().split("\n")
    assert sorted(line.split(" ", 1)[1] for line in names if line) == [
        "Cancer(Anna)", "Cancer(Bob)", "Smokes(Bob)"]
    assert (tmp_path / "out.uai.evid").read_text() == "0\n"
    res = CliRunner().invoke(main, ["ground", "p.mln", "-q", "Smokes", "--uai", "bare.uai"])
    assert res.exit_code == 0, res.output
    assert not (tmp_path / "bare.uai.evid").exists()
    assert (tmp_path / "bare.uai.names").exists()
