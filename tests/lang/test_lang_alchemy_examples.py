"""The example files shipped with Alchemy: accepted or rejected as INDEX.md says."""

from __future__ import annotations

import pytest
from lang_helpers import run_cli, shared_path

ACCEPTED = [
    ("a1-univ-empty.mln", "a1-univ-train.db"),
    ("a1-smoking.mln", "a1-smoking-train.db"),
    ("a1-univ-train.mln", None),
    ("a1-univ-test.mln", None),
    *[
        (f"a2-{name}.mln", None)
        for name in [
            "asthma1",
            "isaproperty",
            "protein",
            "smoker",
            "webkb",
            *[f"testmln{i}" for i in range(1, 8)],
        ]
    ],
]
# (file, line Alchemy names, our column: Alchemy's columns count from 0, ours from 1)
REJECTED = [
    ("a2-testmln8.mln", 24, 17, "unexpected character '|'"),
    ("a2-univ.mln", 27, 8, "unknown predicate 'publication'"),
]


@pytest.mark.parametrize(("mln", "db"), ACCEPTED)
def test_accepted(mln, db, monkeypatch):
    monkeypatch.chdir(shared_path("alchemy-examples"))
    args = ["check", mln] + (["-e", db] if db else [])
    result = run_cli(args)
    assert result.exit_code == 0, result.stderr
    assert result.stdout.startswith("types:")


@pytest.mark.parametrize(("mln", "line", "column", "message"), REJECTED)
def test_rejected_at_alchemys_line(mln, line, column, message, monkeypatch):
    monkeypatch.chdir(shared_path("alchemy-examples"))
    result = run_cli(["check", mln])
    assert result.exit_code == 2
    head = result.stderr.splitlines()[0]
    assert head.startswith(f"{mln}:{line}:{column}: error: ")
    assert message in head


def test_univ_needs_weights_for_infer_but_not_for_learning(monkeypatch):
    monkeypatch.chdir(shared_path("alchemy-examples"))
    rejected = run_cli(["check", "a1-univ.mln", "-e", "a1-univ-train.db"])
    assert rejected.exit_code == 2
    assert rejected.stderr.startswith("a1-univ.mln:10:1: error: a weight or full stop")
    learned = run_cli(["check", "a1-univ.mln", "-e", "a1-univ-train.db", "--learn"])
    assert learned.exit_code == 0
    # `inPhase(s, +ph)` is one formula per phase; `*` on two atoms gives four formulas
    assert "inPhase(s,Pre_Quals) => student(s)" in learned.stdout
    assert "inPhase(s,Post_Quals) => student(s)" in learned.stdout
    assert "!inPhase(s,Pre_Quals) v !inPhase(s,Post_Quals)" in learned.stdout
    assert "inPhase(s,Pre_Quals) v inPhase(s,Post_Quals)" in learned.stdout
