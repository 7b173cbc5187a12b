"""Layer files written by the runner re-run with ``hmlv infer`` give the runner's marginals."""

from __future__ import annotations

import math

import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.hierarchy.engine import solve
from hmlv.hierarchy.layerfiles import db_text, write_layer_files
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.parts import Part
from hmlv.hierarchy.problem import build_problem, placeholder_constant
from hmlv.infer.api import infer
from hmlv.vision.geometry import Line


def _lines(n):
    return [Part(f"L{i}", "line", Line((0, 0), (10, i)), 1.0, (), frozenset([f"L{i}"]))
            for i in range(1, n + 1)]


def _relations(table):
    """A stand-in for the visual routines: fixed truth tables by routine name."""
    def evaluate(routine, arg_parts):
        out = np.zeros(tuple(len(a) for a in arg_parts), dtype=bool)
        for idx in table.get(routine, ()):
            out[idx] = True
        return out
    return evaluate


@pytest.fixture(scope="module")
def synthetic():
    return load_model("synthetic")


def test_layer1_candidates_and_marginal(synthetic):
    layer = synthetic.layers[0]
    rel = {"isPerpendicular": {(0, 1), (2, 3), (1, 2)}, "intersectsOrdered": {(0, 1), (2, 3)},
           "suitableSize": {(0, 1), (2, 3), (1, 2)}}
    problem = build_problem(synthetic.manifest, layer.spec, layer.info, {"line": _lines(4)},
                            _relations(rel))
    # (L2, L3) lacks intersectsOrdered: not a candidate (false under -queryEvidence)
    assert problem.candidates["lstructure"] == [("L1", "L2"), ("L3", "L4")]
    text = db_text(problem)
    assert "?lstructure(L1, L2)" in text and "lstructure(L2, L3)" not in text
    # only facts a candidate's clauses mention are written: isPerpendicular(L2, L3) is not
    assert problem.true_facts["isPerpendicular"] == [("L1", "L2"), ("L3", "L4")]
    assert problem.constants["sector"] == (placeholder_constant("sector"),)
    assert "!isSector(NONE_SECTOR)" in text
    marginals = solve(layer, problem, "bp", np.random.default_rng(0))
    # every body atom true: only the forward rule's weight acts (BP is exact on one atom)
    expected = 1.0 / (1.0 + math.exp(-1.02881))
    assert marginals["lstructure(L1,L2)"] == pytest.approx(expected, abs=1e-6)


def _layer2_problem(synthetic):
    layer = synthetic.layers[1]
    probs = [0.74, 0.9, 0.6, 0.55]
    ls = [Part(f"LS{i}", "lstruct", Line((0, 0), (10, i)), p, (), frozenset([f"L{i}"]))
          for i, p in enumerate(probs, start=1)]
    ts = [Part("TS1", "triangletwosides", Line((0, 0), (5, 5)), 0.78, (), frozenset(["L9"]))]
    rel = {"intersects": {(0, 1), (1, 0), (2, 3), (0, 2)},
           "closedThreeSides": {(0, 2)}, "closedObj": {(0, 2)}}
    parts = {"lstruct": ls, "triangletwosides": ts, "line": _lines(3)}
    return layer, build_problem(synthetic.manifest, layer.spec, layer.info, parts,
                                _relations(rel))


def test_soft_evidence_weights_are_min_max_normalised(synthetic):
    _, problem = _layer2_problem(synthetic)
    weights = {args[0]: w for pred, args, w in problem.soft if pred == "lstruct"}
    assert weights == pytest.approx({"LS1": 7.68, "LS2": 12.8, "LS3": 3.2, "LS4": 1.6})
    assert [(p, a) for p, a, _ in problem.soft if p == "triangletwosides"] == [
        ("triangletwosides", ("TS1",))]


def test_kept_layer_files_reproduce_the_runner(tmp_path, synthetic):
    layer, problem = _layer2_problem(synthetic)
    assert problem.candidates["triangle"] == [("TS1", "L3")]
    marginals = solve(layer, problem, "bp", np.random.default_rng(0))
    mln, db = write_layer_files(tmp_path, "img-layer2", problem, layer.text, marginals)
    queries = ",".join(layer.spec.queries)
    # through the command line, as a user would
    out = tmp_path / "out.result"
    result = CliRunner().invoke(main, ["infer", "-i", str(mln), "-e", str(db), "-r", str(out),
                                       "-q", queries, "-queryEvidence", "-bp"])
    assert result.exit_code == 0, result.output
    printed = dict(line.rsplit(" ", 1) for line in out.read_text().splitlines())
    for atom, p in marginals.items():
        assert printed[atom] == f"{p:g}"
    # and through the Python API on the same files, to full precision
    again = infer(str(mln), [str(db)], queries, method="bp", query_evidence=True).marginal_map()
    for atom, p in marginals.items():
        assert again[atom] == pytest.approx(p, rel=0, abs=1e-12)
    # the squares saw their soft evidence: the more probable L's give the likelier square
    assert marginals["square(LS1,LS2)"] > marginals["square(LS3,LS4)"]


def test_train_chain_needs_the_layer_floor_of_0_4(synthetic):
    """With every evidence atom true, the printed L4/L5 weights (0.0416, 0.4668) leave
    trainBodyFront near 0.51 and train below 0.5; the manifest lowers the floor there."""
    from hmlv.hierarchy.interface import select

    def every(routine, arg_parts):
        return np.ones(tuple(len(a) for a in arg_parts), dtype=bool)

    line = Line((0, 0), (1, 1))

    def part(name, kind, p):
        return Part(name, kind, line, p, (), frozenset([name]))

    rng = np.random.default_rng(0)
    layers = synthetic.layers
    squares = [part(f"SQ{i}", "cubeface", 0.788) for i in (1, 2, 3)]
    p3 = solve(layers[2], build_problem(synthetic.manifest, layers[2].spec, layers[2].info,
                                        {"cubeface": squares[:1],
                                         "cylinderSectors": [part("CS1", "cylinderSectors",
                                                                  0.82)]}, every),
               "bp", rng)["trainBody(SQ1,CS1)"]
    p4 = solve(layers[3], build_problem(synthetic.manifest, layers[3].spec, layers[3].info,
                                        {"cubeface": squares[1:2],
                                         "tbody": [part("TB1", "tbody", p3)]}, every),
               "bp", rng)["trainBodyFront(TB1,SQ2)"]
    p5 = solve(layers[4], build_problem(synthetic.manifest, layers[4].spec, layers[4].info,
                                        {"cubeface": squares[2:],
                                         "tbfront": [part("TF1", "tbfront", p4)]}, every),
               "bp", rng)["train(TF1,SQ3)"]
    assert 0.7 < p3 < 0.8 and 0.5 < p4 < 0.52 and 0.4 < p5 < 0.5
    rule = layers[4].spec.interface
    assert rule is not None and rule.min_probability == 0.4
    assert select(np.array([p5]), rule).tolist() == [True]
    assert select(np.array([p5]), synthetic.manifest.interface).tolist() == [False]


def test_bundled_example_layer_reruns_to_its_runner_result():
    from pathlib import Path

    folder = Path(__file__).resolve().parents[2] / "db" / "synthetic-two-squares"
    expected = dict(line.rsplit(" ", 1)
                    for line in (folder / "layer2.runner.result").read_text().splitlines())
    got = infer(str(folder / "layer2.mln"), [str(folder / "layer2.db")],
                "square,triangle,cone,cylinder", method="bp", query_evidence=True).marginal_map()
    assert len(expected) == 8
    for atom, p in expected.items():
        assert got[atom] == pytest.approx(float(p), abs=1e-9)
