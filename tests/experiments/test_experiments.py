"""Each experiment at its quick size: files written, thesis column present, shape claims."""

from __future__ import annotations

import csv
import shutil

import numpy as np
import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.errors import ConfigError
from hmlv.experiments.common import ExperimentOptions
from hmlv.experiments.registry import results_markdown, run_experiment

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def out(tmp_path_factory):
    return tmp_path_factory.mktemp("experiments")


_CACHE: dict = {}
#: seconds an image may take here: the quick size's 15 s is wall time, which a loaded
#: machine can exceed (an image given up would change the numbers under test)
NO_GIVING_UP = 3600.0


def _run(name, out):
    if name not in _CACHE:
        _CACHE[name] = run_experiment(name, ExperimentOptions(out, quick=True, seed=1,
                                                              time_limit=NO_GIVING_UP))
    return _CACHE[name]


def _rows(result):
    with open(result.csv_path, newline="") as handle:
        return list(csv.DictReader(handle))


def _check_files(result, thesis_text):
    assert result.png_path.read_bytes()[:8] == PNG_MAGIC
    md = result.md_path.read_text()
    assert thesis_text in md
    assert f"]({result.name}.png)" in md
    rows = _rows(result)
    assert len(rows) == len(result.rows) > 0
    return rows


def _value(result, column, **where):
    found = [row[result.header.index(column)] for row in result.rows
             if all(row[result.header.index(k)] == v for k, v in where.items())]
    assert len(found) == 1, (column, where, found)
    return found[0]


def test_noise_quick_writes_every_configuration(out):
    result = _run("noise", out)
    rows = _check_files(result, "Figure 4.2")
    configs = {(r["method"], r["active_vision"], r["noise"]) for r in rows}
    assert configs == {(m, av, n) for m in ("bp", "mcsat") for av in ("True", "False")
                       for n in ("0", "0.02")}
    for row in result.rows:
        assert row[HEAD_OBJECTS(result)] == 4  # two images, two objects each


def HEAD_OBJECTS(result):
    return result.header.index("objects")


def test_noise_active_vision_keeps_recall_on_noisy_images(out):
    """At the quick size (two images at 2 %) the first look of today's front end often finds
    every object already, so AV can only keep what it found and add the rest; the rise
    itself is measured at the default size (docs/results.md)."""
    result = _run("noise", out)
    on = _value(result, "recall", method="bp", active_vision=True, noise=0.02)
    off = _value(result, "recall", method="bp", active_vision=False, noise=0.02)
    assert on >= off
    assert on >= 0.75


def test_incompleteness_recall_falls_and_active_vision_helps(out):
    result = _run("incompleteness", out)
    _check_files(result, "Figure 4.1")
    full = _value(result, "recall", method="bp", active_vision=False, removed=0.0)
    half = _value(result, "recall", method="bp", active_vision=False, removed=0.5)
    half_av = _value(result, "recall", method="bp", active_vision=True, removed=0.5)
    assert full > half
    assert half_av > half
    # issue 7's target (R >= 0.8 at 50 % removed, with AV) holds at the quick size too:
    # regions around lone primitives find objects that kept no part
    assert half_av >= 0.8
    kept_full = _value(result, "primitives_kept", method="bp", active_vision=False, removed=0.0)
    kept_half = _value(result, "primitives_kept", method="bp", active_vision=False, removed=0.5)
    assert abs(kept_half - kept_full / 2) <= 3  # round(n/2) per image, three images


def test_views_quick_per_object_and_thesis_columns(out):
    if shutil.which("povray") is None:
        pytest.skip("povray is not installed")
    result = _run("views", out)
    _check_files(result, "98.14 %")
    for row in result.rows:
        label = row[0]
        assert _value(result, "thesis_per_object", label=label) in (0.9814, 0.9259)
        # an object seen in every view: per-object accuracy >= per-view recall
        recall = _value(result, "recall", label=label)
        accuracy = _value(result, "per_object_accuracy", label=label)
        assert accuracy >= recall - 1e-12


def test_timing_quick_rows(out):
    if shutil.which("povray") is None:
        pytest.skip("povray is not installed")
    result = _run("timing", out)
    _check_files(result, "12-15 s")
    assert {(r[0], r[2]) for r in result.rows} == {
        ("synthetic", False), ("synthetic", True), ("icub", False), ("icub", True)}
    for row in result.rows:
        assert row[result.header.index("mean_seconds")] > 0
        assert row[result.header.index("thesis_low")] in (12.0, 30.0)


def test_results_markdown_embeds_plots_and_failures(out):
    result = _run("incompleteness", out)
    text = results_markdown([result], {"weights": "no learner"}, "results", True, 1)
    assert "](results/incompleteness.png)" in text
    assert "`weights`: no learner" in text
    assert "all --out DIR --quick --seed 1" in text


def test_unknown_experiment_is_a_config_error(tmp_path):
    with pytest.raises(ConfigError, match="did you mean 'noise'"):
        run_experiment("nosie", ExperimentOptions(tmp_path))
    bad = CliRunner().invoke(main, ["experiment", "nosie", "--out", str(tmp_path), "--quiet"])
    assert bad.exit_code == 2
    assert "unknown experiment 'nosie'" in bad.output


def test_sector_conversion_traces_the_same_arc():
    from hmlv.experiments.incompleteness import _sector
    from hmlv.vision.datasets.shapes import Arc, arc_points

    for arc in (Arc((100.0, 80.0), (20.0, 35.0), 250.0, 10.0, 190.0),
                Arc((50.0, 60.0), (30.0, 10.0), 200.0, 0.0, 360.0),
                Arc((10.0, 20.0), (8.0, 12.0), 45.0, 300.0, 420.0)):
        sector = _sector(arc)
        assert sector.axes[0] >= sector.axes[1]
        assert 0 <= sector.angle < 180 and 0 <= sector.start < 360
        ours = sector.arc_points(50)
        theirs = arc_points(arc, 0.5)
        # every converted point lies on the generator's arc and the ends coincide
        gaps = np.min(np.linalg.norm(ours[:, None, :] - theirs[None, :, :], axis=2), axis=1)
        assert gaps.max() < 0.5
        assert np.linalg.norm(ours[0] - theirs[0]) < 1e-6
        assert np.linalg.norm(ours[-1] - theirs[-1]) < 1e-6


def test_remove_evidence_drops_the_rounded_fraction_reproducibly():
    from hmlv.experiments.incompleteness import remove_evidence
    from hmlv.vision.evidence import Layer0
    from hmlv.vision.geometry import Line

    lines = [Line((0.0, float(i)), (50.0, float(i))) for i in range(7)]
    l0 = Layer0.from_primitives("x.png", (64, 64), lines=lines)
    a = remove_evidence(l0, 0.3, np.random.default_rng(4))
    b = remove_evidence(l0, 0.3, np.random.default_rng(4))
    assert len(a.constants) == 7 - 2  # round(2.1)
    assert list(a.constants.values()) == list(b.constants.values())
    assert len(remove_evidence(l0, 1.0, np.random.default_rng(0)).constants) == 0


def test_weights_quick_learned_at_least_as_good_as_hand_coded(out):
    result = _run("weights", out)
    rows = _check_files(result, "Table 4.3")
    assert {r["weights"] for r in rows} == {"hand", "SCG", "DN", "VP"}
    for model_dir in ("SCG", "DN", "VP", "hand"):
        assert (out / "models" / model_dir / "layer1.mln").is_file()
    for table in ("4.3", "4.4"):
        for av in (False, True):
            hand = _value(result, "recall", table=table, weights="hand", active_vision=av)
            for learned in ("SCG", "DN"):
                assert _value(result, "recall", table=table, weights=learned,
                              active_vision=av) >= hand


def test_texture_quick_runs_the_available_rows(out):
    if shutil.which("povray") is None:
        pytest.skip("povray is not installed")
    result = _run("texture", out)
    _check_files(result, "not reproduced")
    assert {(r[0], r[1]) for r in result.rows} == {
        ("synthetic", "hierarchy, shape only"), ("icub", "hierarchy, shape only"),
        ("real", "hierarchy, texture + shape"), ("icub", "baseline, texture only"),
        ("real", "baseline, texture only")}
    assert _value(result, "thesis_precision", dataset="real",
                  system="hierarchy, texture + shape") == 0.85
    assert _value(result, "model", dataset="icub", system="baseline, texture only") == "texture"


def test_texture_baseline_is_less_precise_than_the_hierarchy(out):
    """Table 4.8's shape: texture alone takes textured regions that are not cubes."""
    if shutil.which("povray") is None:
        pytest.skip("povray is not installed")
    result = _run("texture", out)
    base = _value(result, "precision", dataset="icub", system="baseline, texture only")
    hier = _value(result, "precision", dataset="icub", system="hierarchy, shape only")
    assert base < hier
    # the iCub rows count cubes only: the one cube of the scene in each of its 3 views
    assert _value(result, "objects", dataset="icub", system="baseline, texture only") == 3
