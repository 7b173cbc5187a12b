"""``hmlv learnwts`` accepts every flag of Alchemy's learnwts; -l, -infer, -periodic,
-dInitWithLogOdds, -dMwsMaxSubsequentSteps and -withEM do what they say."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner
from learn_data import compiled, db_text, mln_text, state_counts
from test_cli import _formula_weights as _weights

import hmlv
from hmlv.cli import main
from hmlv.learn.learner import _map_counts, log_odds_start, missing_atoms, periodic_iteration
from hmlv.learn.options import LEARNWTS_TABLE, infer_notes, learning_seed, options_from_flags
from hmlv.learn.templates import ground_templates
from hmlv.learn.weights import weight_map_of

COUNTS = state_counts(200, 1.5, -0.5)

#: the flags the issue lists as rejected before (Alchemy's learnwts)
ISSUE_FLAGS = ("withEM infer l cw ow queryEvidence dInitWithLogOdds periodic hard "
               "dMwsMaxSubsequentSteps burnMaxSteps tries memLimit").split()


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("learnwts_flags")
    (folder / "smokers.mln").write_text(mln_text())
    (folder / "train.db").write_text(db_text(COUNTS))
    (folder / "list.txt").write_text("// training data\ntrain.db\n\n")
    return folder


def _run(files, out, *args):
    return CliRunner().invoke(main, ["learnwts", "-i", str(files / "smokers.mln"), "-o",
                                     str(out), *args], catch_exceptions=False)


def test_every_flag_of_alchemys_usage_text_is_in_the_table():
    usage = ("i cw ow m a p ms simtp seed lazy lazyNoApprox memLimit mwsMaxSteps tries targetWt "
             "hard heuristic tabuLength lazyLowState burnMinSteps burnMaxSteps minSteps maxSteps "
             "maxSeconds subInterval numRuns numSwap numSolutions saRatio saTemperature lateSa "
             "numChains delta epsilonError fracConverged walksatType samplesPerTest periodic "
             "infer d g o t l ne noAddUnitClauses multipleDatabases withEM dNumIter dMaxSec "
             "dMaxMin dMaxHour dLearningRate dMomentum dNoPW dVP dNewton dCG cgLambda "
             "cgMaxLambda cgMinLLChange cgNoPrecond queryEvidence dInitWithLogOdds "
             "dMwsMaxSubsequentSteps gMaxIter gConvThresh gNoEqualPredWt noPrior priorMean "
             "priorStdDev lvg ic").split()
    assert [f for f in usage if f not in LEARNWTS_TABLE] == []


@pytest.mark.parametrize("name", ISSUE_FLAGS)
def test_issue_flags_are_accepted(files, tmp_path, name):
    kind = LEARNWTS_TABLE[name].kind
    special = {"infer": ["-ms -maxSteps 20"], "l": [str(files / "list.txt")],
               "cw": ["Cancer"], "ow": ["Cancer"], "memLimit": ["8000000"]}
    value = special.get(name, {"int": ["5"], "float": ["0.5"], "str": ["x"]}.get(kind, []))
    res = _run(files, tmp_path / "out.mln", "-t", str(files / "train.db"), "-g", "--quiet",
               f"-{name}", *value)
    assert res.exit_code == 0, res.output
    row = LEARNWTS_TABLE[name]
    if row.unused:
        assert f"-{name}: accepted, no effect: {row.unused}" in res.stderr
    assert (tmp_path / "out.mln").exists()


def test_list_file_gives_the_training_databases(files, tmp_path):
    by_t = _run(files, tmp_path / "t.mln", "-t", str(files / "train.db"), "-g", "--quiet")
    by_l = _run(files, tmp_path / "l.mln", "-l", str(files / "list.txt"), "-g", "--quiet")
    assert by_t.exit_code == by_l.exit_code == 0
    assert _weights((tmp_path / "t.mln").read_text()) == _weights((tmp_path / "l.mln").read_text())
    missing = _run(files, tmp_path / "m.mln", "-l", str(files / "nope.txt"), "-g")
    assert missing.exit_code == 2 and "nope.txt" in missing.output


def test_periodic_writes_after_iterations_1_2_5_10(files, tmp_path):
    out = tmp_path / "out.mln"
    res = _run(files, out, "-t", str(files / "train.db"), "-ne", "Smokes,Cancer", "-dVP",
               "-dNumIter", "12", "-periodic", "--exact", "--quiet")
    assert res.exit_code == 0, res.output
    written = sorted(int(p.name.rsplit(".", 1)[1]) for p in tmp_path.glob("out.mln.*"))
    assert written == [1, 2, 5, 10]
    first = _weights((tmp_path / "out.mln.1").read_text())
    tenth = _weights((tmp_path / "out.mln.10").read_text())
    assert first.keys() == tenth.keys() and first != tenth
    assert [i for i in range(1, 1001) if periodic_iteration(i)] == \
        [1, 2, 5, 10, 20, 50, 100, 200, 500, 1000]


def test_infer_flag_sets_learning_inference():
    flags = {"dVP": True, "ne": "Cancer", "infer": "-ms -maxSteps 20 -mwsMaxSteps 7 -seed 4 "
                                                    "-numChains 3"}
    o = options_from_flags(flags)
    assert (o.max_steps, o.mws_max_steps, o.vp_inference) == (20, 7, "mcsat")
    assert learning_seed(flags) == 4 and learning_seed({**flags, "seed": 9}) == 9
    assert infer_notes(flags) == ["-infer: -numChains: not used by hmlv's learning"]
    # a flag given directly wins over the one inside -infer
    assert options_from_flags({**flags, "maxSteps": 50}).max_steps == 50
    assert options_from_flags({"dVP": True, "infer": "-m"}).vp_inference == "map"


def test_init_with_log_odds_starts_at_the_clauses_log_odds():
    model, evidence = compiled(COUNTS)
    world = ground_templates(model, evidence)
    w0 = log_odds_start([world], [weight_map_of(model)])
    n = sum(COUNTS.values())
    n10 = COUNTS[(1, 0)]
    cancer = COUNTS[(0, 1)] + COUNTS[(1, 1)]
    smokers = COUNTS[(1, 0)] + COUNTS[(1, 1)]
    expected = [np.log((n - n10 + 1) / (n10 + 1)), np.log((cancer + 1) / (n - cancer + 1)),
                np.log((smokers + 1) / (n - smokers + 1))]
    np.testing.assert_allclose(w0, expected)
    records = []
    hmlv.learn(model_program(), [db_path_of(COUNTS)], method="vp", init_log_odds=True,
               non_evidence=["Smokes", "Cancer"], n_iter=1, inference="exact",
               callback=records.append)
    np.testing.assert_allclose(records[0].weights, expected)


def model_program():
    from hmlv.lang.api import parse_mln

    return parse_mln(mln_text(), "smokers.mln")


def db_path_of(counts):
    from hmlv.lang.api import parse_db

    return parse_db(db_text(counts), "train.db")


def test_subsequent_mws_steps_apply_from_the_second_iteration():
    class Part:
        max_steps = 100

    class Engine:
        engines = [Part(), Part()]
        seen: list[int] = []

        def map_counts(self, w):
            self.seen.append(self.engines[0].max_steps)
            return w

    engine = Engine()
    counts = _map_counts(engine, 7)
    for _ in range(3):
        counts(np.zeros(2))
    assert engine.seen == [100, 7, 7]
    assert options_from_flags({"dMwsMaxSubsequentSteps": 7}).mws_subsequent_steps == 7


def _em_db(tmp_path):
    # 100 smokers: 60 with cancer, 10 without, 30 not listed; 100 non-smokers, 20 with cancer
    lines = []
    for i in range(100):
        lines.append(f"Smokes(S{i})")
        if i < 60:
            lines.append(f"Cancer(S{i})")
        elif i < 70:
            lines.append(f"!Cancer(S{i})")
    for i in range(100):
        lines.append(f"!Smokes(N{i})")
        lines.append(f"{'' if i < 20 else '!'}Cancer(N{i})")
    path = tmp_path / "em.db"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_with_em_fills_the_unlisted_atoms_and_learns_from_them(files, tmp_path):
    db = _em_db(tmp_path)
    plain = _run(files, tmp_path / "plain.mln", "-t", str(db), "-g", "-ne", "Cancer", "--quiet")
    em = _run(files, tmp_path / "em.mln", "-t", str(db), "-g", "-ne", "Cancer", "-withEM")
    assert plain.exit_code == em.exit_code == 0, em.output
    assert "EM settled after" in em.stderr
    w_plain = _weights((tmp_path / "plain.mln").read_text())["Smokes(x) => Cancer(x)"]
    w_em = _weights((tmp_path / "em.mln").read_text())["Smokes(x) => Cancer(x)"]
    # the missing 30 smokers are filled with cancer (60 of 70 listed have it): the rule
    # now holds for 90 of 100 smokers instead of 60
    assert w_em > w_plain + 1.0
    # -cw Cancer keeps the unlisted atoms false: no EM round changes anything
    cw = _run(files, tmp_path / "cw.mln", "-t", str(db), "-g", "-ne", "Cancer", "-withEM",
              "-cw", "Cancer", "--quiet")
    assert _weights((tmp_path / "cw.mln").read_text())["Smokes(x) => Cancer(x)"] == \
        pytest.approx(w_plain, abs=1e-6)
    assert cw.exit_code == 0
    # so does -queryEvidence for the -ne predicates, unless -ow names them again
    qe = _run(files, tmp_path / "qe.mln", "-t", str(db), "-g", "-ne", "Cancer", "-withEM",
              "-queryEvidence", "--quiet")
    assert _weights((tmp_path / "qe.mln").read_text())["Smokes(x) => Cancer(x)"] == \
        pytest.approx(w_plain, abs=1e-6)
    ow = _run(files, tmp_path / "ow.mln", "-t", str(db), "-g", "-ne", "Cancer", "-withEM",
              "-queryEvidence", "-ow", "Cancer", "--quiet")
    assert qe.exit_code == ow.exit_code == 0
    assert _weights((tmp_path / "ow.mln").read_text())["Smokes(x) => Cancer(x)"] == \
        pytest.approx(w_em, abs=1e-6)


def test_missing_atoms_are_the_unlisted_ones_of_the_chosen_predicates(tmp_path):
    from hmlv.ground.compile import compile_program
    from hmlv.lang.api import load_db

    db = _em_db(tmp_path)
    program = model_program()
    result = compile_program(program, [load_db(str(db), program)], mode="learn")
    world = ground_templates(result.model, result.evidence)
    assert missing_atoms(world, result.evidence, ["Cancer"]).sum() == 30
    assert missing_atoms(world, result.evidence, ["Smokes"]).sum() == 0
    assert missing_atoms(world, result.evidence, []).sum() == 0


def test_mem_limit_refuses_a_model_too_big_to_ground(files, tmp_path):
    res = _run(files, tmp_path / "out.mln", "-t", str(files / "train.db"), "-g",
               "-memLimit", "1")
    assert res.exit_code == 2 and "memory limit of 1 KB" in res.output
    assert not (tmp_path / "out.mln").exists()
    assert options_from_flags({"memLimit": 2048}).mem_limit_kb == 2048
    assert options_from_flags({"memLimit": -1}).mem_limit_kb is None


def test_tries_keep_the_best_of_several_maxwalksat_runs():
    from learn_data import evidence_of, friends_model

    from hmlv.learn.expect import MapEngine
    from hmlv.learn.learner import build_networks

    # 40 people in one component (Friends chains them), too big for exact MAP; one flip per
    # run leaves each run near its random start, so more runs can only find a better state
    model, true = friends_model(1, 40, np.random.default_rng(0))
    world = ground_templates(model, evidence_of(true, {"Friends": 2, "Smokes": 1,
                                                       "Cancer": 1}))
    wmap = weight_map_of(model)
    (lnet,) = build_networks([world], [wmap], {"Smokes", "Cancer"})
    w = np.array([1.0, 0.5, -0.3, 0.8])
    one = MapEngine(lnet, np.random.default_rng(5), max_steps=1, tries=1)
    many = MapEngine(lnet, np.random.default_rng(5), max_steps=1, tries=30)
    assert one._exact is None
    # no fixed clauses: the satisfied weight of a state is w . counts
    assert w @ many.map_counts(w) > w @ one.map_counts(w)
    assert options_from_flags({"tries": 4}).mws_tries == 4
