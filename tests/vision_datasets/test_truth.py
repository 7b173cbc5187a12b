"""The ground-truth JSON: round trip and errors that point at the offending line."""

from __future__ import annotations

import json

import pytest

from hmlv.errors import InputError
from hmlv.vision.datasets import TruthImage, TruthObject, TruthSet, read_truth, write_truth

GOOD = TruthSet(
    (
        TruthImage("a.png", (TruthObject("square", (1, 2, 30, 40)),), "sp-0.03", "front"),
        TruthImage(
            "b.png",
            (TruthObject("cube", (10.25, 2, 3.5, 4)), TruthObject("sphere", (0, 0, 5, 5))),
            "none",
            "view-05",
        ),
        TruthImage("c.png", (), "sp-0.01+rgb-0.008", "left"),
    )
)


def test_round_trip_and_schema_layout(tmp_path):
    path = write_truth(tmp_path / "truth.json", GOOD)
    assert read_truth(path) == GOOD
    data = json.loads(path.read_text())
    assert data["images"][0] == {
        "image": "a.png",
        "noise": "sp-0.03",
        "view": "front",
        "objects": [{"label": "square", "bbox": [1, 2, 30, 40]}],
    }
    assert data["images"][1]["objects"][0]["bbox"] == [10.25, 2, 3.5, 4]
    assert not list(tmp_path.glob(".*tmp"))  # no temp file left


def _write(tmp_path, text):
    path = tmp_path / "truth.json"
    path.write_text(text)
    return path


def _error(path):
    with pytest.raises(InputError) as info:
        read_truth(path)
    return info.value


def test_unknown_label_points_at_its_line(tmp_path):
    text = (
        '{"images": [\n'
        '  {"image": "a.png", "objects": [{"label": "square", "bbox": [1, 2, 3, 4]}]},\n'
        '  {"image": "b.png", "objects": [\n'
        '    {"label": "sqare", "bbox": [1, 2, 3, 4]}]}\n'
        "]}\n"
    )
    error = _error(_write(tmp_path, text))
    assert error.exit_status == 2
    assert "images[1].objects[0]: unknown label 'sqare' (did you mean 'square'?)" in str(error)
    assert (error.span.line, error.span.column) == (4, 15)


def test_bad_json_reports_line_and_column(tmp_path):
    error = _error(_write(tmp_path, '{"images": [\n  {"image": "a.png",, }\n]}'))
    assert error.span.line == 2 and error.span.column == 21
    assert str(error).startswith(f"{tmp_path / 'truth.json'}:2:21: error: not valid JSON")


@pytest.mark.parametrize(
    ("text", "message", "line"),
    [
        ('{"images": [\n {"image": "a.png"}\n]}', 'images[0] has no "objects"', 2),
        ('{"images": [\n {"image": "a.png", "object": []}\n]}', "did you mean 'objects'", 2),
        (
            '{"images": [\n {"image": "a.png",\n "objects": '
            '[{"label": "cube", "bbox": [1, 2, 3]}]}]}',
            "must be a list of 4 numbers",
            3,
        ),
        (
            '{"images": [\n {"image": "a.png",\n "objects": '
            '[{"label": "cube", "bbox": [1, 2, 0, 3]}]}]}',
            "w, h > 0",
            3,
        ),
        (
            '{"images": [\n {"image": "a.png", "objects": [],\n "view": "top"}]}',
            "bad view 'top'",
            3,
        ),
        ('{"images": [\n {"image": "a.png", "objects": [], "noise": "sp-x"}]}', "bad noise", 2),
        ('{"pictures": []}', 'expected an object with an "images" list', 1),
    ],
)
def test_schema_errors(tmp_path, text, message, line):
    error = _error(_write(tmp_path, text))
    assert message in str(error)
    assert error.span.line == line


def test_missing_file_is_an_input_error(tmp_path):
    error = _error(tmp_path / "nope.json")
    assert "cannot read truth file" in str(error)
