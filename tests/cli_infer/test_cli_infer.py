"""``hmlv infer`` / ``hmlv ground`` and ``hmlv.infer``: bad input, flags, output format,
determinism, UAI export against toulbar2."""

from __future__ import annotations

import math
import re
import shutil
import subprocess

import numpy as np
import pytest
from click.testing import CliRunner

import hmlv
from hmlv.cli import main
from hmlv.errors import ConfigError
from hmlv.infer.options import choose_method, parse_alchemy_args

PROG = """person = {Anna, Bob, Chris}
Smokes(person)
Cancer(person)
Friends(person, person)

1.5 Smokes(x) => Cancer(x)
0.8 Friends(x, y) ^ Smokes(x) => Smokes(y)
0.3 Smokes(x)
"""
EV = "Friends(Anna, Bob)\nFriends(Bob, Chris)\nSmokes(Anna)\n"


@pytest.fixture
def case(tmp_path, monkeypatch):
    (tmp_path / "prog.mln").write_text(PROG)
    (tmp_path / "ev.db").write_text(EV)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def infer(*args):
    return CliRunner().invoke(main, ["infer", "-i", "prog.mln", "-r", "out.result", *args])


def result_map(path="out.result"):
    out = {}
    for line in open(path).read().splitlines():
        head, _, tail = line.rpartition(" ")
        out.setdefault(head, []).append(float(tail))
    return out


def exact_marginals(*extra):
    res = infer("-e", "ev.db", "-q", "Smokes,Cancer", "-exact", *extra)
    assert res.exit_code == 0, res.output
    return {k: v[0] for k, v in result_map().items()}


# --- bad input: located error, exit status 2, no result file ---------------------------

@pytest.mark.parametrize("db, where, message", [
    ("Smoke(Anna)\n", "bad.db:1:1", "unknown predicate 'Smoke' (did you mean 'Smokes'?)"),
    ("Friends(Anna)\n", "bad.db:1:1", "argument"),
    ("Smokes(Anna)\nSmokes(Anna, Bob)\n", "bad.db:2:1", "argument"),
])
def test_bad_db_gives_located_error(case, db, where, message):
    (case / "bad.db").write_text(db)
    res = infer("-e", "bad.db", "-q", "Cancer", "-bp")
    assert res.exit_code == 2
    assert f"{where}: error:" in res.output and message in res.output
    assert "^" in res.output
    assert not (case / "out.result").exists()


def test_wrong_typed_constant_in_db(case):
    (case / "t.mln").write_text("num = {1, 2}\nVal(num)\n1 Val(n)\n")
    (case / "bad.db").write_text("\nVal(Anna)\n")
    res = CliRunner().invoke(main, ["infer", "-i", "t.mln", "-e", "bad.db", "-r", "out.result",
                                    "-q", "Val", "-bp"])
    assert res.exit_code == 2 and "bad.db:2:1: error:" in res.output


@pytest.mark.parametrize("query, column, message", [
    ("Cancr", 1, "unknown predicate 'Cancr' in query (did you mean 'Cancer'?)"),
    ("Cancer,Smokes(Zed)", 8, "unknown constant 'Zed'"),
    ("Cancer(Anna,Bob)", 1, "takes 1 argument(s)"),
    ("Cancer,,Smokes", 8, "empty query item"),
])
def test_bad_query_gives_located_error(case, query, column, message):
    res = infer("-e", "ev.db", "-q", query, "-bp")
    assert res.exit_code == 2
    assert f"-q:1:{column}: error: " in res.output and message in res.output
    assert not (case / "out.result").exists()


def test_empty_query_unknown_flag_and_cw_on_query(case):
    for args, message in ((["-e", "ev.db"], "empty query"),
                          (["-e", "ev.db", "-q", ""], "empty query"),
                          (["-e", "ev.db", "-q", "Cancer", "-mcsatSamples", "5"],
                           "unknown switch: -mcsatSamples"),
                          (["-e", "ev.db", "-q", "Cancer", "-cw", "Cancer"],
                           "query predicate 'Cancer' cannot be specified as closed world"),
                          (["-e", "ev.db", "-q", "Cancer", "-maxSteps", "ten"],
                           "needs an integer"),
                          (["-e", "prog.mln", "-q", "Cancer"], "must end in .db")):
        res = infer(*args)
        assert res.exit_code == 2, args
        assert message in res.output, res.output


def test_error_leaves_an_existing_result_file_untouched(case):
    (case / "out.result").write_text("old\n")
    res = infer("-e", "ev.db", "-q", "Cancr", "-bp")
    assert res.exit_code == 2
    assert (case / "out.result").read_text() == "old\n"


# --- flags --------------------------------------------------------------------------------

def test_tog_flags_toggle_and_method_choice():
    assert parse_alchemy_args(["-ms", "-ms"])["ms"] is False
    assert parse_alchemy_args(["-lateSa"])["lateSa"] is False
    assert parse_alchemy_args(["-bp", "off"])["bp"] is False
    assert parse_alchemy_args(["-seed", "-5"])["seed"] == -5
    with pytest.raises(ConfigError, match="boolean argument needed"):
        parse_alchemy_args(["-bp", "maybe"])
    with pytest.raises(ConfigError, match="did you mean '-maxSteps'"):
        parse_alchemy_args(["-maxStep", "3"])
    assert choose_method({}) == ("mcsat", "marginal")
    assert choose_method({"bp": True, "m": True}) == ("bp", "bp")
    assert choose_method({"a": True}) == ("toulbar2", "map-all")
    assert choose_method({"a": True, "mws": True}) == ("maxwalksat", "map-all")
    assert choose_method({"p": True, "ms": True}) == ("mcsat", "marginal")
    assert choose_method({"exact": True, "m": True}) == ("exact", "map")


# --- output format ---------------------------------------------------------------------

def test_mcsat_output_order_smoothing_and_query_formula(case):
    res = infer("-e", "ev.db", "-q", "Cancer(Bob),Smokes", "-seed", "7", "-maxSteps", "4000")
    assert res.exit_code == 0, res.output
    lines = open("out.result").read().splitlines()
    # U10: the ground query item first, as a query formula (raw frequency), then the atoms
    assert [ln.rpartition(" ")[0] for ln in lines] == [
        "Cancer(Bob)", "Cancer(Bob)", "Smokes(Bob)", "Smokes(Chris)"]
    formula, atom = float(lines[0].split()[1]), float(lines[1].split()[1])
    assert atom == pytest.approx((10000 * formula + 0.5) / 10001, abs=1e-6)
    exact = exact_marginals()
    got = result_map()
    for name in ("Smokes(Bob)", "Smokes(Chris)", "Cancer(Bob)"):
        assert got[name][-1] == pytest.approx(exact[name], abs=0.04)
    # numbers are C++'s %g: at most 6 significant digits
    assert all(re.fullmatch(r"\S+ [0-9.e+-]+", ln) for ln in lines)
    assert all(len(ln.split()[1].replace(".", "").lstrip("0")) <= 6 for ln in lines)


def test_map_outputs(case):
    res = infer("-e", "ev.db", "-q", "Smokes,Cancer", "-m")
    assert res.exit_code == 0, res.output
    assert "total weight of unsatisfied clauses" in res.output
    true_atoms = open("out.result").read().split()
    # the MAP state: everybody smokes (0.8 chain + 0.3 prior) and has cancer
    assert true_atoms == ["Smokes(Bob)", "Smokes(Chris)", "Cancer(Anna)", "Cancer(Bob)",
                          "Cancer(Chris)"]
    res = infer("-e", "ev.db", "-q", "Smokes,Cancer", "-a")
    assert res.exit_code == 0
    assert open("out.result").read().splitlines() == [f"{a} 1" for a in true_atoms]


def test_bp_output_groups_by_predicate_and_prints_exact_values_off_network(case):
    (case / "ev2.db").write_text("Smokes(Anna)\n!Smokes(Bob)\nFriends(Anna, Chris)\n")
    res = infer("-e", "ev2.db", "-q", "Cancer,Smokes", "-bp")
    assert res.exit_code == 0, res.output
    names = [ln.rpartition(" ")[0] for ln in open("out.result").read().splitlines()]
    # declaration order: Smokes before Cancer, whatever the -q order
    assert names == ["Smokes(Chris)", "Cancer(Anna)", "Cancer(Chris)", "Cancer(Bob)"]
    got = result_map()
    # Cancer(Bob) is in no clause (Smokes(Bob) is false): 0.5, not Alchemy's 0 (U8)
    assert got["Cancer(Bob)"] == [0.5]
    assert got["Cancer(Anna)"][0] == pytest.approx(1 / (1 + math.exp(-1.5)), abs=1e-6)


# --- determinism ---------------------------------------------------------------------------

def test_determinism_under_seed(case):
    outputs = []
    for seed in ("11", "11", "12"):
        res = infer("-e", "ev.db", "-q", "Smokes,Cancer", "-ms", "-seed", seed)
        assert res.exit_code == 0
        outputs.append(open("out.result").read())
    assert outputs[0] == outputs[1]
    assert outputs[0] != outputs[2]


# --- Python API --------------------------------------------------------------------------

def test_python_api(case):
    res = hmlv.infer("prog.mln", ["ev.db"], "Smokes,Cancer", method="exact")
    m = res.marginal_map()
    assert list(m) == ["Smokes(Bob)", "Smokes(Chris)", "Cancer(Anna)", "Cancer(Bob)",
                       "Cancer(Chris)"]
    assert m["Cancer(Anna)"] == pytest.approx(1 / (1 + math.exp(-1.5)), abs=1e-12)
    assert {"ground", "infer", "total"} <= set(res.timings)
    bp = hmlv.infer("prog.mln", ["ev.db"], ["Smokes", "Cancer"], method="bp", max_steps=200)
    assert np.allclose(bp.query_marginals, res.query_marginals, atol=0.02)
    with pytest.raises(ConfigError, match="did you mean 'max_steps'"):
        hmlv.infer("prog.mln", ["ev.db"], "Cancer", method="bp", max_step=3)
    with pytest.raises(ConfigError, match="empty query"):
        hmlv.infer("prog.mln", ["ev.db"], None)


def test_python_api_compiled_model_and_soft_evidence(case):
    from hmlv.infer.api import load_model

    model, evidence = load_model("prog.mln", ["ev.db"])
    base = hmlv.infer(model, evidence, "Cancer(Bob)", method="exact").query_marginals[0]
    soft = hmlv.infer(model, evidence, "Cancer(Bob)", method="exact",
                      soft_evidence=[("Cancer", ("Bob",), 2.0)]).query_marginals[0]
    # a unit clause of weight 2 multiplies the odds by e^2
    odds = lambda p: p / (1 - p)  # noqa: E731
    assert odds(soft) == pytest.approx(odds(base) * math.exp(2.0), rel=1e-9)


# --- UAI export, solved by toulbar2 ------------------------------------------------------

def test_uai_export_solved_by_toulbar2_gives_hmlv_exact_map_weight(case):
    from hmlv.ground.grounder import ground
    from hmlv.ground.uai import uai_lines
    from hmlv.infer.api import load_model, query_items
    from hmlv.infer.exact import score_state

    (case / "blk.mln").write_text(PROG + "Wears(person, color!)\n"
                                  "color = {Red, Green}\n0.7 Wears(x, Red) => Smokes(x)\n"
                                  "Smokes(x) => Cancer(x).\n-0.4 Cancer(x)\n")
    res = CliRunner().invoke(main, ["ground", "blk.mln", "-e", "ev.db", "-q", "Smokes,Cancer",
                                    "--uai", "net.uai"])
    assert res.exit_code == 0, res.output
    text = (case / "net.uai").read_text().split()
    assert text[0] == "MARKOV"
    model, ev = load_model("blk.mln", ["ev.db"])
    net = ground(model, ev, queries=query_items("Smokes,Cancer"))
    assert "\n".join(uai_lines(net)).split() == text
    exact = hmlv.infer(model, ev, "Smokes,Cancer", method="exact")
    if shutil.which("toulbar2") is None:
        pytest.skip("toulbar2 is not installed (apt-get install toulbar2)")
    out = subprocess.run(["toulbar2", "net.uai", "-s"], capture_output=True, text=True,
                         timeout=60).stdout
    lines = out.splitlines()
    sol = [i for i, ln in enumerate(lines) if ln.startswith("New solution")][-1]
    state = np.array(lines[sol + 1].split(), dtype=np.int8)
    cost, broken = score_state(net, state)
    assert broken == 0
    assert cost == pytest.approx(exact.unsat_weight, abs=1e-6)
    # toulbar2's energy is minus the total weight of the satisfied soft clauses
    energy = float(re.search(r"energy: (-?[0-9.]+)", lines[sol]).group(1))
    w = net.weight[~net.hard]
    satisfied_total = float(np.sum(np.where(w > 0, w, 0.0))) - exact.unsat_weight
    assert -energy == pytest.approx(satisfied_total, abs=2e-3)


def test_memory_limit_flag_gives_located_error(case):
    (case / "big.mln").write_text("t = {" + ", ".join(f"C{i}" for i in range(60)) + "}\n"
                                  "R(t, t, t)\n\n0.5 R(x, y, z)\n")
    (case / "empty.db").write_text("\n")
    res = CliRunner().invoke(main, ["infer", "-i", "big.mln", "-e", "empty.db", "-r",
                                    "out.result", "-q", "R", "-bp", "-memLimit", "2000"])
    assert res.exit_code == 2
    assert "big.mln:4:1: error: grounding formula 'R(x,y,z)'" in res.output
    assert "2.16e+05 ground clauses" in res.output
    assert not (case / "out.result").exists()


def test_map_is_exact_by_default_and_mws_keeps_maxwalksat(case):
    from hmlv.infer._toulbar_solvers import binary_path, have_module

    if not have_module() and binary_path() is None:
        pytest.skip("neither pytoulbar2 nor the toulbar2 program is installed")

    def weight(output):
        return float(re.search(r"total weight of unsatisfied clauses ([0-9.e+-]+)",
                               output).group(1))

    res = infer("-e", "ev.db", "-q", "Smokes,Cancer", "-m")
    assert res.exit_code == 0, res.output
    assert "toulbar2" in res.output and "proven optimum" in res.output
    res_exact = infer("-e", "ev.db", "-q", "Smokes,Cancer", "-m", "-exact")
    assert res_exact.exit_code == 0, res_exact.output
    assert weight(res.output) == pytest.approx(weight(res_exact.output), abs=1e-9)
    res = infer("-e", "ev.db", "-q", "Smokes,Cancer", "-m", "-mws")
    assert res.exit_code == 0, res.output
    assert "MaxWalkSAT (tabu)" in res.output
