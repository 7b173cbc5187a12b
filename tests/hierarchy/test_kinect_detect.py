"""``hmlv detect --model real`` on Kinect-style renders (thesis Table A.3, §4.5).

The Rubik's-style cube is found from corner-pair L-structures on its texture region:
the bundled ``examples/kinect`` views and a fresh POV-Ray render (skipped without povray).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.hierarchy.api import detect
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.parts import iou

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples" / "kinect"


def _run(folder: Path):
    path = folder / "truth.json"
    if not path.is_file():
        pytest.skip(f"{path} is absent")
    model = load_model(REPO / "mln_files" / "real")
    entries = json.loads(path.read_text())["images"]
    return [(e, detect(str(folder / e["image"]), model)) for e in entries]


def _cube_hits(runs) -> list[tuple[str, int, int]]:
    """Per view: (image, detections with IoU >= 0.5 on the cube, other cube detections)."""
    out = []
    for entry, result in runs:
        (cube,) = entry["objects"]
        found = [d for d in result.detections if d.label == "cube"]
        hits = [d for d in found if iou(d.bbox, cube["bbox"]) >= 0.5]
        # the detecting atom is textureCube(cpls, tx): a corner L on a texture region
        assert all(d.parts[0].startswith("CPL") and d.parts[1].startswith("T") for d in found)
        out.append((entry["image"], len(hits), len(found) - len(hits)))
    return out


def _check(runs, *, precision: bool) -> None:
    for image, hits, others in _cube_hits(runs):
        assert hits == 1, (image, hits)
        if precision:
            assert others == 0, (image, others)


def test_bundled_kinect_views_find_the_cube():
    _check(_run(EXAMPLES), precision=False)


def test_bundled_kinect_views_invent_no_cube():
    """view-10 also fired on a sticker patch with a corner L on it, 3e-5 above the whole
    cube it lies in; the manifest's decision ``inside`` 0.9 and ``resolution`` 0.001 let
    the two compete and the better supported whole cube win."""
    _check(_run(EXAMPLES), precision=True)


def test_fresh_kinect_views_find_the_cube(tmp_path):
    if shutil.which("povray") is None:
        pytest.skip("povray is not installed: no fresh renders")
    out = tmp_path / "k"
    result = CliRunner().invoke(main, ["render", str(out), "--set", "kinect", "-n", "1",
                                       "--seed", "977", "--views", "view-01,view-04"])
    assert result.exit_code == 0, result.output
    _check(_run(out), precision=True)
