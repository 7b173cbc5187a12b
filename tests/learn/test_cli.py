"""``hmlv learnwts``: Alchemy's flags, output format, recovery through files, bad input."""

from __future__ import annotations

import re

import numpy as np
import pytest
from click.testing import CliRunner
from learn_data import db_text, ml_weights, mln_text, state_counts

from hmlv.cli import main

COUNTS = state_counts(600, 1.5, -0.5)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    folder = tmp_path_factory.mktemp("learnwts")
    (folder / "smokers.mln").write_text(mln_text())
    (folder / "train.db").write_text(db_text(COUNTS))
    return folder


def _run(args):
    return CliRunner().invoke(main, ["learnwts", *args], catch_exceptions=False)


def _formula_weights(text: str) -> dict[str, float]:
    out = {}
    for line in text.splitlines():
        m = re.match(r"^// (\S+)\s+(.*)$", line)
        if m and m.group(2) != "declarations":
            out[m.group(2)] = float(m.group(1))
    return out


@pytest.mark.parametrize("flags", [["-g"], ["-d", "-dNewton", "-ne", "Smokes,Cancer"],
                                   ["-ne", "Smokes,Cancer"]])
def test_learnwts_recovers_weights_and_writes_alchemy_format(files, flags, tmp_path):
    out = tmp_path / "out.mln"
    res = _run(["-i", str(files / "smokers.mln"), "-o", str(out), "-t", str(files / "train.db"),
                *flags])
    assert res.exit_code == 0, res.output
    text = out.read_text()
    lines = text.splitlines()
    assert lines[:4] == ["//predicate declarations", "Smokes(person)", "Cancer(person)", ""]
    weights = _formula_weights(text)
    assert list(weights) == ["Smokes(x) => Cancer(x)", "Cancer(x)", "Smokes(a1)"]
    assert weights["Smokes(x) => Cancer(x)"] == pytest.approx(1.5, abs=0.1)
    assert weights["Cancer(x)"] == pytest.approx(-0.5, abs=0.1)
    # each formula comment is followed by its clause with the same weight
    i = lines.index(next(line for line in lines if line.endswith("Smokes(x) => Cancer(x)")))
    clause = lines[i + 1]
    assert re.fullmatch(r"\S+ +!Smokes\(a1\) v Cancer\(a1\)", clause)
    assert float(clause.split()[0]) == pytest.approx(weights["Smokes(x) => Cancer(x)"], abs=1e-5)
    assert "iteration 1:" in res.stderr   # progress on stderr


def test_learned_mln_is_readable_by_infer(files, tmp_path):
    from hmlv.infer.api import infer

    out = tmp_path / "g.mln"
    assert _run(["-i", str(files / "smokers.mln"), "-o", str(out), "-t",
                 str(files / "train.db"), "-g", "--quiet"]).exit_code == 0
    ev = tmp_path / "ev.db"
    ev.write_text("Smokes(Anna)\n!Smokes(Bob)\n")
    result = infer(str(out), [str(ev)], "Cancer", method="exact")
    marg = result.marginal_map()
    w1, w2, _ = ml_weights(COUNTS)
    # P(Cancer | Smokes) = e^(w1+w2) / (e^(w1+w2) + 1); P(Cancer | !Smokes) = e^w2 / (1 + e^w2)
    assert marg["Cancer(Anna)"] == pytest.approx(1 / (1 + np.exp(-(w1 + w2))), abs=0.02)
    assert marg["Cancer(Bob)"] == pytest.approx(1 / (1 + np.exp(-w2)), abs=0.02)


def test_quiet_silences_progress(files, tmp_path):
    res = _run(["-i", str(files / "smokers.mln"), "-o", str(tmp_path / "q.mln"), "-t",
                str(files / "train.db"), "-g", "--quiet"])
    assert res.exit_code == 0
    assert res.stderr == ""
    assert (tmp_path / "q.mln").read_text().startswith("//predicate declarations\n")


def _assert_no_output(folder, name):
    assert not (folder / name).exists()
    assert not [p for p in folder.iterdir() if p.name.startswith(f".{name}")]


def test_unknown_ne_predicate(files, tmp_path):
    res = _run(["-i", str(files / "smokers.mln"), "-o", str(tmp_path / "x.mln"), "-t",
                str(files / "train.db"), "-ne", "Smoke,Cancer"])
    assert res.exit_code == 2
    assert "unknown predicate 'Smoke'" in res.stderr and "did you mean 'Smokes'" in res.stderr
    _assert_no_output(tmp_path, "x.mln")


def test_undeclared_predicate_in_training_db_is_located(files, tmp_path):
    bad = tmp_path / "bad.db"
    bad.write_text("Smokes(P1)\nDrinks(P1)\n")
    res = _run(["-i", str(files / "smokers.mln"), "-o", str(tmp_path / "x.mln"), "-t",
                str(bad), "-g"])
    assert res.exit_code == 2
    assert f"{bad}:2:1: error:" in res.stderr and "Drinks" in res.stderr
    _assert_no_output(tmp_path, "x.mln")


@pytest.mark.parametrize("args,message", [
    (["-g"], "no training database"),
    (["-t", "TRAIN", "-d"], "needs the non-evidence predicates"),
    (["-t", "TRAIN", "-g", "-dNumIterX", "3"], "unknown switch"),
    (["-t", "TRAIN", "-g", "-o", "/nonexistent-dir/y.mln"], "cannot write the output file"),
])
def test_bad_flags(files, tmp_path, args, message):
    args = [str(files / "train.db") if a == "TRAIN" else a for a in args]
    res = _run(["-i", str(files / "smokers.mln"), "-o", str(tmp_path / "x.mln"), *args])
    assert res.exit_code == 2
    assert message in res.stderr
    _assert_no_output(tmp_path, "x.mln")
