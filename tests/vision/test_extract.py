"""``hmlv.extract`` / ``hmlv extract``: layer-0 evidence, its files, ROI, merging, bad input."""

from __future__ import annotations

import json
import math

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

import hmlv
from hmlv.cli import main
from hmlv.errors import ConfigError
from hmlv.vision.evidence import Layer0, merge_layer0, read_layer0
from hmlv.vision.geometry import Corner, Line, Sector


def drawing():
    img = np.full((480, 640, 3), 245, np.uint8)
    cv2.rectangle(img, (60, 60), (220, 220), (20, 20, 20), 2)
    cv2.ellipse(img, (450, 150), (90, 40), 0, 0, 360, (20, 20, 20), 2)
    cv2.ellipse(img, (450, 360), (80, 30), 20, 0, 180, (20, 20, 20), 3)
    return img


SQUARE_EDGES = [
    ((60, 60), (220, 60)),
    ((220, 60), (220, 220)),
    ((220, 220), (60, 220)),
    ((60, 220), (60, 60)),
]


def near_segment(line: Line, p, q, tol=3.0):
    def gap(a, b):
        return max(math.dist(line.p1, a), math.dist(line.p2, b))

    return min(gap(p, q), gap(q, p)) <= tol


@pytest.fixture(scope="module")
def layer0():
    return hmlv.extract(drawing())


def test_extract_finds_the_drawn_primitives(layer0):
    lines = list(layer0.lines.values())
    assert len(lines) == 4
    for p, q in SQUARE_EDGES:
        assert any(near_segment(ln, p, q) for ln in lines), (p, q)
    sectors = sorted(layer0.sectors.values(), key=lambda s: s.center[1])
    assert len(sectors) == 2
    full, arc = sectors
    assert math.dist(full.center, (450, 150)) <= 2 and full.full
    assert full.axes == pytest.approx((90, 40), abs=2.5)
    assert math.dist(arc.center, (450, 360)) <= 4 and not arc.full
    assert list(layer0.constants)[:5] == ["L1", "L2", "L3", "L4", "S1"]
    assert layer0.size == (640, 480) and layer0.image == "<array>"


def test_roi_processes_a_region_in_full_image_coordinates(layer0):
    part = hmlv.extract(drawing(), roi=(30, 30, 230, 230))
    assert len(part.lines) == 4 and not part.sectors
    for p, q in SQUARE_EDGES:  # full-image coordinates
        assert any(near_segment(ln, p, q) for ln in part.lines.values()), (p, q)
    with pytest.raises(ConfigError, match="outside the 640x480 image"):
        hmlv.extract(drawing(), roi=(600, 0, 100, 10))
    with pytest.raises(ConfigError, match="empty"):
        hmlv.extract(drawing(), roi=(0, 0, 0, 10))


def test_zoom_keeps_coordinates(layer0):
    zoomed = hmlv.extract(drawing(), overrides={"zoom": 2})
    assert len(zoomed.lines) == 4
    for p, q in SQUARE_EDGES:
        assert any(near_segment(ln, p, q) for ln in zoomed.lines.values()), (p, q)


def test_db_and_json_sidecar(tmp_path, layer0):
    db, side = layer0.write(tmp_path / "layer0.db")
    assert side == tmp_path / "layer0.json"
    text = db.read_text().splitlines()
    assert text == [f"{'isLine' if n[0] == 'L' else 'isSector'}({n})" for n in layer0.constants]
    data = json.loads(side.read_text())
    assert data["size"] == [640, 480] and set(data) == {"image", "size", "constants"}
    s = next(v for v in data["constants"].values() if v["kind"] == "sector")
    assert set(s) == {"kind", "center", "axes", "angle", "start", "end", "full"}
    ln = data["constants"]["L1"]
    assert set(ln) == {"kind", "p1", "p2"} and len(ln["p1"]) == 2
    back = read_layer0(db)
    assert list(back.constants) == list(layer0.constants)
    assert back.constants["L1"].p1 == pytest.approx(layer0.constants["L1"].p1, abs=1e-3)
    assert not list(tmp_path.glob(".*tmp"))  # no temporary files left


def test_merge_drops_duplicates_and_numbers_new_constants():
    old = Layer0.from_primitives(
        "f.png",
        (640, 480),
        lines=[Line((0, 0), (100, 0))],
        sectors=[Sector((300, 300), (40, 20), 0, 0, 360, True)],
    )
    new = Layer0.from_primitives(
        "f.png",
        (640, 480),
        lines=[Line((20, 2), (80, 2)), Line((0, 50), (100, 50))],  # a piece of L1, and a new one
        sectors=[Sector((303, 301), (42, 21), 2, 0, 180, False)],
        corners=[Corner((5, 5))],
    )
    merged = merge_layer0(old, new)
    assert list(merged.constants) == ["L1", "S1", "L2", "C1"]
    assert merged.constants["L2"] == Line((0, 50), (100, 50))
    assert merge_layer0(merged, merged).constants == merged.constants


def test_corners_and_texture_operators_in_the_pipeline():
    img = np.full((240, 320), 235, np.uint8)
    cv2.rectangle(img, (60, 50), (200, 190), 40, -1)
    corners = hmlv.extract(img, preset="icub", relaxed=True)
    pts = [c.p for c in corners.corners.values()]
    for v in [(60, 50), (200, 50), (200, 190), (60, 190)]:
        assert min(math.dist(p, v) for p in pts) <= 3
    tex = hmlv.extract(img, preset="real", relaxed=True)
    assert len(tex.textures) >= 1
    t = max(tex.textures.values(), key=lambda t: t.area)
    assert t.area > 0.8 * 140 * 140
    assert set(t.features) == {"contrast", "homogeneity", "entropy", "energy", "correlation"}


def test_cli_writes_both_files(tmp_path):
    image = tmp_path / "f.png"
    cv2.imwrite(str(image), drawing())
    out = tmp_path / "l0.db"
    result = CliRunner().invoke(
        main,
        ["extract", str(image), "-o", str(out), "--set", "canny.low=10", "--roi", "0,0,640,480"],
    )
    assert result.exit_code == 0, result.output
    assert out.read_text().count("isLine(") == 4
    assert json.loads(out.with_suffix(".json").read_text())["image"] == str(image)


@pytest.mark.parametrize(
    "args, message",
    [
        (["missing.png"], "no such file"),
        (["EMPTY"], "the file is empty"),
        (["CORRUPT"], "not an image or corrupt"),
        (["DIR"], "is a directory"),
        (["GOOD", "--roi", "600,400,100,100"], "outside the 640x480 image"),
        (["GOOD", "--roi", "1,2,3"], "x,y,w,h"),
        (["GOOD", "--preset", "icube"], "unknown preset 'icube' (did you mean 'icub'?)"),
        (["GOOD", "--set", "canny.hi=3"], "did you mean 'canny.high'"),
    ],
)
def test_cli_bad_input_one_line_exit_2_no_output(tmp_path, args, message):
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\nnot really")
    cv2.imwrite(str(tmp_path / "good.png"), drawing())
    names = {"EMPTY": "empty.png", "CORRUPT": "corrupt.png", "DIR": ".", "GOOD": "good.png"}
    args = [str(tmp_path / names.get(a, a)) if i == 0 else a for i, a in enumerate(args)]
    out = tmp_path / "out" / "l0.db"
    out.parent.mkdir()
    result = CliRunner().invoke(main, ["extract", *args, "-o", str(out)])
    assert result.exit_code == 2
    assert message in result.output
    assert len(result.output.strip().splitlines()) == 1
    assert not list(out.parent.iterdir())
