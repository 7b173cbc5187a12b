"""``hmlv infer -m`` / ``-a`` follow Alchemy's MAP rules, pinned on small hand-made programs.

Each test names the rule and where Alchemy implements it (paths under Alchemy 2.0's
``src/``).  Every program here has one optimal state on the atoms asserted (worked out by
hand in the comments), so the printed lines do not depend on the random walk.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from hmlv.cli import run_infer_command


def _run(tmp_path: Path, mln: str, db: str, *flags: str, name: str = "prog"):
    (tmp_path / f"{name}.mln").write_text(mln)
    (tmp_path / f"{name}.db").write_text(db)
    out = tmp_path / f"{name}.result"
    args = ["-i", str(tmp_path / f"{name}.mln"), "-e", str(tmp_path / f"{name}.db"),
            "-r", str(out), *flags]
    run = run_infer_command(args)
    return run, out.read_text().splitlines()


SMOKERS = """\
person = {Anna, Bob, Chris}
Smokes(person)
Cancer(person)
Stress(person)
Tired(person)
3 Stress(x)
2 Stress(x) => Smokes(x)
4 Smokes(x) => Cancer(x)
-5 Cancer(x)
0 Tired(x) => Cancer(x)
5 Tired(x)
"""
# Anna, Bob: Stress true, Smokes false, Cancer false is the only state of cost 2 (Stress
# false costs 3, Smokes true costs 4 or 5).  Chris (Cancer(Chris) is evidence): Stress and
# Smokes true, cost 0.  Total 4.


def test_true_query_atoms_first_then_true_hidden_atoms(tmp_path):
    # Alchemy prints every true atom of its state (infer/sat.h:186-196), whose first atoms
    # are the query atoms in query order (infer/mrf.h:138-146); hidden atoms follow
    run, lines = _run(tmp_path, SMOKERS, "Cancer(Chris)\n", "-q", "Cancer,Smokes", "-m")
    assert lines[0] == "Smokes(Chris)"
    assert sorted(lines[1:]) == ["Stress(Anna)", "Stress(Bob)", "Stress(Chris)"]
    assert run.result.unsat_weight == pytest.approx(4.0)
    assert run.result.hard_violated == 0


def test_evidence_atoms_are_never_printed(tmp_path):
    # Cancer(Chris) is true evidence on a query predicate: fixed, not a state atom (U5)
    _, lines = _run(tmp_path, SMOKERS, "Cancer(Chris)\n", "-q", "Cancer,Smokes", "-m")
    assert "Cancer(Chris)" not in lines
    _, all_lines = _run(tmp_path, SMOKERS, "Cancer(Chris)\n", "-q", "Cancer,Smokes", "-a")
    assert all_lines == ["Cancer(Anna) 0", "Cancer(Bob) 0",
                         "Smokes(Anna) 0", "Smokes(Bob) 0", "Smokes(Chris) 1"]


def test_zero_weight_clauses_bring_no_atom_into_the_state(tmp_path):
    # Tired is reached from the query only through "0 Tired(x) => Cancer(x)": Alchemy skips
    # zero-weight clauses when it builds the network (infer/mrf.h:203-204), so Tired is no
    # state atom and is not printed although "5 Tired(x)" would make it true
    _, lines = _run(tmp_path, SMOKERS, "Cancer(Chris)\n", "-q", "Cancer", "-m")
    assert not [x for x in lines if x.startswith("Tired")]
    # the network grows from the query atoms through unknown atoms (infer/mrf.h:166-246):
    # Chris's atoms hang on the evidence Cancer(Chris) only, so they are not in it
    assert sorted(lines) == ["Stress(Anna)", "Stress(Bob)"]


def test_opposite_duplicates_merge_to_a_zero_weight_clause(tmp_path):
    # "1 A v H" and "-1 H v A" are one clause of weight 0 (U2), skipped as above: H, made
    # true by "3 H(x)", is printed only when another clause links it to the query
    mln = "thing = {K1, K2}\nA(thing)\nH(thing)\n1 A(x) v H(x)\n-1 H(y) v A(y)\n3 H(x)\n2 A(x)\n"
    _, lines = _run(tmp_path, mln, "", "-q", "A", "-m")
    assert lines == ["A(K1)", "A(K2)"]
    linked = mln + "0.5 A(x) ^ H(x)\n"
    _, lines = _run(tmp_path, linked, "", "-q", "A", "-m", name="linked")
    assert lines[:2] == ["A(K1)", "A(K2)"] and sorted(lines[2:]) == ["H(K1)", "H(K2)"]


def test_clauses_satisfied_by_evidence_bring_no_atom_into_the_state(tmp_path):
    # !Smokes(Bob) makes "Smokes(x) => Hidden(x)" true for Bob: the ground clause is
    # dropped (logic/clause.h:2150), so Hidden(Bob) is
    # not in the state; Hidden(Anna) is linked to the query through Cancer(Anna)
    mln = ("person = {Anna, Bob}\nSmokes(person)\nCancer(person)\nHidden(person)\n"
           "1 Smokes(x) ^ Hidden(x) => Cancer(x)\n2 Hidden(x)\n1 Cancer(x)\n")
    _, lines = _run(tmp_path, mln, "Smokes(Anna)\n!Smokes(Bob)\n", "-q", "Cancer", "-m")
    # Cancer true for both (unit 1; Anna's rule then holds), Hidden(Anna) true (unit 2)
    assert lines == ["Cancer(Anna)", "Cancer(Bob)", "Hidden(Anna)"]


BLOCKS = """\
shape = {Sq, Tri, Circ}
obj = {O1, O2}
Is(obj, shape!)
Big(obj)
2 Big(x) => Is(x, Sq)
1 Big(x)
"""


@pytest.mark.parametrize("db, true_is", [
    # O2's block is settled by evidence; Big(O1) and Is(O1,Sq) true (cost 0)
    ("Is(O2,Tri)\n", ["Is(O1,Sq)"]),
    # O1: two unknown members and no clause; O2: three unknown members and no clause
    ("!Big(O1)\n!Is(O1,Sq)\n", ["Is(O1,Tri)", "Is(O2,Sq)"]),
    # O1: one unknown member left, which must be the true one
    ("!Big(O1)\n!Is(O1,Sq)\n!Is(O1,Tri)\n", ["Is(O1,Circ)", "Is(O2,Sq)"]),
])
def test_every_block_has_exactly_one_true_member(tmp_path, db, true_is):
    # Alchemy's start state makes one member of every block true (or keeps the true
    # evidence member; logic/variablestate.h:440-500) and its flips inside a block swap
    # the true member (infer/maxwalksat.h:221-231), so a MAP state never leaves a block
    # empty, even one that no clause touches.  hmlv makes the first unknown member true.
    _, lines = _run(tmp_path, BLOCKS, db, "-q", "Is", "-m")
    assert [x for x in lines if x.startswith("Is(")] == true_is
    _, all_lines = _run(tmp_path, BLOCKS, db, "-q", "Is", "-a")
    values = dict(x.rsplit(" ", 1) for x in all_lines)
    for obj in ("O1", "O2"):
        members = [v for k, v in values.items() if k.startswith(f"Is({obj},")]
        evidence_true = f"Is({obj},Tri)" in db and not db.count(f"!Is({obj},Tri)")
        assert members.count("1") == (0 if evidence_true else 1), (obj, all_lines)


def test_atoms_in_no_clause_are_printed_false_under_every_seed(tmp_path):
    # Alchemy keeps such an atom at its random start value (random() % 2,
    # logic/variablestate.h:396), so its value is arbitrary; hmlv prints it false,
    # whatever the seed.  Cancer(Bob) sits in no clause once Smokes(Bob) is false.
    mln = ("person = {Anna, Bob}\nSmokes(person)\nCancer(person)\n"
           "2 Smokes(x) => Cancer(x)\n")
    for seed in ("1", "2", "3", "4"):
        run, lines = _run(tmp_path, mln, "Smokes(Anna)\n", "-q", "Cancer", "-m", "-seed", seed)
        assert lines == ["Cancer(Anna)"], seed
        assert run.network.n_vars == 1


def test_hard_clauses_win_over_heavy_soft_weights(tmp_path):
    # a hard clause costs more than all soft clauses together (Alchemy: the soft |w| times
    # their groundings, plus 10; logic/variablestate.h:3208-3228), and the walk keeps it:
    # Smokes => Cancer holds, so Smokes true costs 3 (Cancer's -3 unit) against 5 for false
    mln = ("person = {Anna, Bob}\nSmokes(person)\nCancer(person)\n"
           "Smokes(x) => Cancer(x).\n5 Smokes(x)\n-3 Cancer(x)\n")
    run, lines = _run(tmp_path, mln, "", "-q", "Smokes,Cancer", "-m")
    assert lines == ["Smokes(Anna)", "Smokes(Bob)", "Cancer(Anna)", "Cancer(Bob)"]
    assert run.result.unsat_weight == pytest.approx(6.0)
    assert run.result.hard_violated == 0


def test_map_state_weight_equals_exact_enumeration(tmp_path):
    # never a state of lower total weight: MaxWalkSAT reaches -exact's optimum on the
    # programs above
    for i, (mln, db, q) in enumerate([(SMOKERS, "Cancer(Chris)\n", "Cancer,Smokes"),
                                      (BLOCKS, "!Big(O1)\n", "Is,Big")]):
        walk, _ = _run(tmp_path, mln, db, "-q", q, "-m", name=f"w{i}")
        exact, _ = _run(tmp_path, mln, db, "-q", q, "-m", "-exact", name=f"e{i}")
        assert walk.result.unsat_weight == pytest.approx(exact.result.unsat_weight, abs=1e-9)


def test_untouched_blocks_keyed_by_their_other_arguments(tmp_path):
    # At(thing!, place, time): one thing per (place, time).  No clause touches At, so every
    # block lies outside the network; each gets exactly one true member, the first unknown
    mln = ("thing = {T1, T2, T3}\nplace = {P1, P2}\ntime = {N1, N2}\n"
           "At(thing!, place, time)\nOther(thing)\n1 Other(x)\n")
    db = "!At(T1,P2,N1)\n!At(T2,P2,N1)\nAt(T2,P1,N2)\n"
    _, lines = _run(tmp_path, mln, db, "-q", "At", "-m")
    assert lines == ["At(T1,P1,N1)", "At(T1,P2,N2)", "At(T3,P2,N1)"]
    _, all_lines = _run(tmp_path, mln, db, "-q", "At", "-a")
    values = dict(x.rsplit(" ", 1) for x in all_lines)
    assert len(values) == 12 - 3   # the evidence atoms are not printed
    assert [k for k, v in values.items() if v == "1"] == lines
    assert values["At(T1,P1,N2)"] == values["At(T3,P1,N2)"] == "0"   # At(T2,P1,N2) is true
