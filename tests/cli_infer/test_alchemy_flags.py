"""Every flag of Alchemy's ``infer`` is accepted; the ones hmlv implements do what they say,
the others say on stderr why they change nothing; ``--help`` lists them all."""

from __future__ import annotations

import re

import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import infer_flags_class, main, run_infer_command
from hmlv.infer import get_method
from hmlv.infer.options import INFER_TABLE, options_from_flags
from hmlv.learn.options import LEARNWTS_TABLE

PROG = """person = {Anna, Bob, Chris}
Smokes(person)
Cancer(person)
Friends(person, person)

1.5 Smokes(x) => Cancer(x)
0.8 Friends(x, y) ^ Smokes(x) => Smokes(y)
Friends(x, y) => Friends(y, x).
0.3 Smokes(x)
"""
EV = "Friends(Anna, Bob)\nSmokes(Anna)\n"

#: the flags the issue lists as rejected before (Alchemy's infer)
ISSUE_FLAGS = ("efbp lifted useHC useCT decision simtp outputNetwork lazy lazyNoApprox "
               "lazyLowState minSteps delta epsilonError fracConverged walksatType "
               "testConvergence samplesPerTest counts hybrid SA subInterval numRuns "
               "numSwap").split()

#: a value of each kind that every flag of that kind accepts
VALUES = {"str": "Smokes", "int": "2", "float": "0.5"}


@pytest.fixture
def case(tmp_path, monkeypatch):
    (tmp_path / "prog.mln").write_text(PROG)
    (tmp_path / "ev.db").write_text(EV)
    monkeypatch.chdir(tmp_path)
    return tmp_path


def infer(*args):
    return CliRunner().invoke(main, ["infer", "-i", "prog.mln", "-e", "ev.db", "-r",
                                     "out.result", "-q", "Smokes,Cancer", *args])


def results(path="out.result") -> dict[str, float]:
    out = {}
    for line in open(path).read().splitlines():
        head, _, tail = line.rpartition(" ")
        out[head] = float(tail)
    return out


def _with_value(name):
    kind = INFER_TABLE[name].kind
    return [f"-{name}"] + ([VALUES[kind]] if kind in VALUES else [])


def test_every_flag_of_alchemys_usage_text_is_in_the_table():
    # the flags of Alchemy 2.0's infer usage text (bench/alchemy/infer-usage.txt)
    usage = ("i cw ow queryEvidence m a p ms bp efbp decision simtp outputNetwork counts seed "
             "lazy lazyNoApprox memLimit PrintSamplePerIteration SAInterval MaxSeconds "
             "SATempDownRatio SA hybrid propstdev contSamples mwsMaxSteps tries targetWt "
             "breakHardClauses heuristic tabuLength lazyLowState burnMinSteps burnMaxSteps "
             "minSteps maxSteps maxSeconds subInterval numRuns numSwap lifted useHC useCT "
             "convThresh convIterations explicitRep hcCreateType hcCreateNoise lncIter noHC "
             "numSolutions saRatio saTemperature lateSa numChains delta epsilonError "
             "fracConverged walksatType testConvergence samplesPerTest e r q f").split()
    assert [f for f in usage if f not in INFER_TABLE] == []
    assert set(ISSUE_FLAGS) <= set(INFER_TABLE)


@pytest.mark.parametrize("name", ISSUE_FLAGS)
def test_issue_flags_are_accepted(case, name):
    res = infer("-bp", *_with_value(name))
    assert res.exit_code == 0, res.output
    row = INFER_TABLE[name]
    if row.unused:
        assert f"-{name}: accepted, no effect: {row.unused}" in res.stderr


@pytest.mark.parametrize("command, table", [("infer", INFER_TABLE), ("learnwts", LEARNWTS_TABLE),
                                            ("ground", INFER_TABLE)])
def test_help_lists_every_flag_on_one_line(command, table):
    res = CliRunner().invoke(main, [command, "--help"], terminal_width=100)
    assert res.exit_code == 0
    lines = res.output.splitlines()
    for name, row in table.items():
        mine = [line for line in lines if re.match(rf"  -{re.escape(name)}( |$)", line)]
        assert len(mine) == 1, name
        assert row.help in mine[0]
    assert "spec" not in res.output and "shared" not in res.output
    if command == "ground":
        assert any(line.startswith("  --uai") for line in lines)


def test_efbp_runs_bp_and_simtp_runs_gibbs(case):
    assert infer("-bp").exit_code == 0
    bp = results()
    res = infer("-efbp")
    assert res.exit_code == 0 and "-efbp: hmlv runs full BP" in res.stderr
    assert results() == bp
    assert infer("-p", "-maxSteps", "200").exit_code == 0
    gibbs = results()
    res = infer("-simtp", "-maxSteps", "200")
    assert res.exit_code == 0 and "Gibbs sampling runs instead" in res.stderr
    assert results() == gibbs


def test_lifted_alone_is_lifted_bp_and_with_mcsat_a_note(case):
    assert infer("-bp").exit_code == 0
    bp = results()
    res = infer("-lifted")
    assert res.exit_code == 0 and "lifted BP (" in res.stderr
    assert results().keys() == bp.keys()
    assert max(abs(results()[k] - bp[k]) for k in bp) < 1e-6
    res = infer("-lifted", "-ms", "-maxSteps", "100")
    assert res.exit_code == 0 and "-lifted: hmlv lifts BP only" in res.stderr


def test_output_network_is_the_ground_network_as_ground_formulas(case):
    # the written clauses, read back as a program without evidence, give the exact
    # marginals of the original program with its evidence
    assert infer("-exact").exit_code == 0
    exact = results()
    res = infer("-outputNetwork")
    assert res.exit_code == 0 and "wrote the network" in res.stderr
    lines = open("out.result").read().splitlines()
    assert lines[0].startswith("// ground network:")
    declarations = "\n".join(PROG.splitlines()[:4])
    (case / "net.mln").write_text(declarations + "\n" + "\n".join(lines[1:]) + "\n")
    (case / "none.db").write_text("")
    res = CliRunner().invoke(main, ["infer", "-i", "net.mln", "-e", "none.db", "-r", "net.result",
                                    "-q", ",".join(exact), "-exact"])
    assert res.exit_code == 0, res.output
    again = results("net.result")
    assert again.keys() == exact.keys()
    assert max(abs(again[k] - exact[k]) for k in exact) < 1e-5


def test_flag_object_is_typed_and_frozen():
    flags = infer_flags_class().parse(["-i", "a.mln", "-bp", "-maxSteps", "7", "--damping", "0.5"])
    assert (flags.i, flags.bp, flags.maxSteps, flags.damping, flags.lifted) == \
        ("a.mln", True, 7, 0.5, None)
    assert flags.given == ("i", "bp", "maxSteps", "-damping")
    with pytest.raises(AttributeError):
        flags.bp = False


def test_gibbs_flags_reach_its_options():
    gibbs = get_method("gibbs")
    o = options_from_flags(gibbs, "gibbs", {"walksatType": 0, "testConvergence": True,
                                            "minSteps": 300, "delta": 0.1,
                                            "epsilonError": 0.2, "fracConverged": 0.9,
                                            "samplesPerTest": 50})
    assert (o.init, o.test_convergence, o.min_steps, o.delta, o.epsilon_error,
            o.frac_converged, o.samples_per_test) == ("walksat", True, 300, 0.1, 0.2, 0.9, 50)
    assert options_from_flags(gibbs, "gibbs", {"walksatType": 1}).init == "maxwalksat"
    lifted = get_method("lifted_bp")
    assert options_from_flags(lifted, "lifted_bp", {"lncIter": 2}).max_rounds == 2


def test_test_convergence_stops_chains_after_min_steps(case):
    args = ["-i", "prog.mln", "-e", "ev.db", "-r", "out.result", "-q", "Smokes,Cancer", "-p",
            "-maxSteps", "2000", "-samplesPerTest", "50", "--quiet"]
    full = run_infer_command(args)
    assert full.result.n_iter == 2000
    # a loose error bound converges at the first test point allowed by -minSteps
    loose = run_infer_command(args + ["-testConvergence", "-epsilonError", "0.9",
                                      "-minSteps", "300"])
    assert loose.result.extra["sweeps_per_chain"] == (300,) * 10
    # an impossible one never stops early
    tight = run_infer_command(args + ["-testConvergence", "-epsilonError", "1e-6"])
    assert tight.result.n_iter == 2000


def test_converged_fraction_is_the_confidence_interval_rule():
    from hmlv.infer.gibbs import converged_fraction

    # p = 0.5 after 100 samples: half-width 1.96 * 0.05 = 0.098, i.e. 0.196 of max(p, 1-p)
    counts = np.array([50.0, 0.0, 100.0, 50.0])
    assert converged_fraction(counts, 100, 0.05, 0.20) == 1.0
    assert converged_fraction(counts, 100, 0.05, 0.19) == 0.5
