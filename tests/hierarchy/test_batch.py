"""``hmlv detect`` over many images: -j, --scheduler (a two-worker LocalCluster), --jsonl and
--resume, failed images, and the hierarchy kept in memory (no .db text without --keep-layers)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from hmlv.cli import main
from hmlv.hierarchy.api import Detector, detect
from hmlv.hierarchy.batch import ImageRecord, collect_images, run_batch
from hmlv.hierarchy.options import DetectOptions

REPO = Path(__file__).resolve().parents[2]
EXAMPLES = REPO / "examples"
BUNDLED = [EXAMPLES / name for name in ("synthetic", "icub", "kinect")]


def _bundled() -> list[str]:
    if not all((folder / "truth.json").is_file() for folder in BUNDLED):
        pytest.skip("the bundled examples are absent")
    return [str(folder) for folder in BUNDLED]


def _detect(args: list[str]) -> tuple[int, str]:
    result = CliRunner().invoke(main, ["detect", *args, "--quiet"])
    return result.exit_code, result.output


@pytest.fixture(scope="module")
def generated(tmp_path_factory) -> Path:
    """100 small generated line drawings (one object each, some noisy)."""
    folder = tmp_path_factory.mktemp("gen") / "set"
    result = CliRunner().invoke(main, ["synth", str(folder), "-n", "100", "--seed", "21",
                                       "--objects", "1", "--size", "320x240",
                                       "--noise", "sp-0.01"])
    assert result.exit_code == 0, result.output
    return folder


@pytest.fixture(scope="module")
def serial_bundled(tmp_path_factory) -> str:
    out = tmp_path_factory.mktemp("serial") / "serial.json"
    code, output = _detect([*_bundled(), "-j", "1", "--json", str(out)])
    assert code == 0, output
    return out.read_text()


@pytest.fixture(scope="module")
def serial_generated(generated, tmp_path_factory) -> str:
    out = tmp_path_factory.mktemp("serial") / "gen.json"
    code, output = _detect([str(generated), "-j", "1", "--json", str(out)])
    assert code == 0, output
    return out.read_text()


def test_two_processes_give_the_serial_json_on_the_bundled_examples(serial_bundled, tmp_path):
    out = tmp_path / "j2.json"
    code, output = _detect([*_bundled(), "-j", "2", "--json", str(out)])
    assert code == 0, output
    assert out.read_text() == serial_bundled
    images = [e["image"] for e in json.loads(serial_bundled)["images"]]
    assert images == collect_images(_bundled())       # input order, whoever finished first
    assert sum(len(e["detections"]) for e in json.loads(serial_bundled)["images"]) >= 20


def test_two_processes_give_the_serial_json_on_generated_images(generated, serial_generated,
                                                                 tmp_path):
    out = tmp_path / "j2.json"
    code, output = _detect([str(generated), "-j", "2", "--json", str(out)])
    assert code == 0, output
    assert out.read_text() == serial_generated
    data = json.loads(serial_generated)
    assert len(data["images"]) == 100 and sum(bool(e["detections"]) for e in data["images"]) > 50


def test_a_two_worker_local_cluster_gives_the_serial_json(generated, serial_bundled,
                                                          serial_generated, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        for args, serial in (([*_bundled()], serial_bundled),
                             ([str(generated)], serial_generated)):
            out = tmp_path / "dask.json"
            code, output = _detect([*args, "--scheduler", cluster.scheduler_address,
                                    "--json", str(out)])
            assert code == 0, output
            assert out.read_text() == serial
        with distributed.Client(cluster) as client:
            assert len(client.scheduler_info()["workers"]) == 2


def test_one_failing_image_does_not_stop_the_pool_and_is_listed(tmp_path):
    images = [str(p) for p in sorted((EXAMPLES / "synthetic").glob("*.png"))[:3]]
    if len(images) < 3:
        pytest.skip("the bundled examples are absent")
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"not a png")
    given = [images[0], str(broken), images[1], images[2]]
    batch = run_batch(given, "synthetic", DetectOptions(), jobs=2)
    assert [r.image for r in batch.records] == given
    assert [r.ok for r in batch.records] == [True, False, True, True]
    assert batch.exit_status == 2 and "cannot read" in batch.records[1].error
    document = batch.to_json()
    assert [e["image"] for e in document["images"]] == [images[0], images[1], images[2]]
    assert document["failed"] == [{"image": str(broken), "error": batch.records[1].error}]


def test_failed_images_never_replace_an_existing_json(tmp_path):
    broken = tmp_path / "broken.png"
    broken.write_bytes(b"not a png")
    out = tmp_path / "p.json"
    out.write_text('{"images": ["the old run"]}\n')
    code, output = _detect([str(broken), "--json", str(out)])
    assert code == 2
    assert out.read_text() == '{"images": ["the old run"]}\n'
    partial = json.loads((tmp_path / "p.partial.json").read_text())
    assert partial["images"] == [] and partial["failed"][0]["image"] == str(broken)
    assert "kept the existing" in output


def test_jsonl_resume_after_a_simulated_interruption_gives_the_same_json(generated, tmp_path):
    images = collect_images([str(generated)])[:30]
    options = DetectOptions()
    detector = Detector("synthetic", options)
    calls: list[str] = []

    def counting(image, layer0=None, pixels=None):
        calls.append(image)
        return detector(image, layer0, pixels)

    from hmlv._io import LineLog

    whole = run_batch(images, detector).to_json()
    log_path = tmp_path / "run.jsonl"
    with LineLog(log_path) as log:
        run_batch(images[:12], counting, log=log)
    # the run died while writing the 13th line: a torn line without its newline
    with open(log_path, "ab") as handle:
        handle.write(b'{"index":12,"image":"' + images[12].encode() + b'","entry":{"ima')
    calls.clear()
    with LineLog(log_path, resume=True) as log:
        resumed = run_batch(images, counting, log=log)
    assert calls == images[12:]                        # only the rest was detected
    assert resumed.to_json() == whole
    lines = log_path.read_text().splitlines()
    assert len(lines) == 30 and all(ImageRecord.from_line(line) for line in lines)
    assert sorted(ImageRecord.from_line(line).index for line in lines) == list(range(30))


def test_killed_run_resumes_to_the_json_of_an_uninterrupted_one(generated, serial_generated,
                                                                 tmp_path):
    log = tmp_path / "run.jsonl"
    command = [sys.executable, "-m", "hmlv.cli", "detect", str(generated), "-j", "1",
               "--jsonl", str(log), "--quiet"]
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               cwd=REPO, start_new_session=True)
    try:
        # wait (without a time bound on the outcome) until half the images are done, then kill
        while process.poll() is None:
            if log.is_file() and log.read_bytes().count(b"\n") >= 50:
                break
            time.sleep(0.05)
        if process.poll() is None:
            os.killpg(process.pid, signal.SIGKILL)
    finally:
        process.wait()
    before = log.read_bytes()
    done = before.count(b"\n")
    assert done >= 50
    out = tmp_path / "resumed.json"
    code, output = _detect([str(generated), "-j", "2", "--jsonl", str(log), "--resume",
                            "--json", str(out)])
    assert code == 0, output
    assert out.read_text() == serial_generated
    after = log.read_bytes()
    whole = before[: before.rfind(b"\n") + 1]
    assert after.startswith(whole)                     # the finished lines were kept
    indices = [ImageRecord.from_line(line).index for line in after.decode().splitlines()]
    assert sorted(indices) == list(range(100))         # each image once: only the rest ran


def test_resume_needs_a_log_and_a_log_is_not_overwritten_without_it(tmp_path):
    code, output = _detect(["x.png", "--resume"])
    assert code == 2 and "--resume needs --jsonl" in output
    log = tmp_path / "run.jsonl"
    log.write_text('{"index":0,"image":"x.png"}\n')
    code, output = _detect(["x.png", "--jsonl", str(log)])
    assert code == 2 and "give --resume" in output
    assert log.read_text() == '{"index":0,"image":"x.png"}\n'


def test_no_db_text_is_parsed_without_keep_layers_and_the_preset_loads_once(monkeypatch,
                                                                             tmp_path):
    import hmlv.lang.database as database
    import hmlv.vision.presets as presets

    images = [str(p) for p in sorted((EXAMPLES / "synthetic").glob("*.png"))]
    if not images:
        pytest.skip("the bundled examples are absent")
    counts = {"parse_db": 0, "load_preset": 0}
    real_parse, real_load = database.parse_db, presets.load_preset

    def parse_db(*args, **kwargs):
        counts["parse_db"] += 1
        return real_parse(*args, **kwargs)

    def load_preset(*args, **kwargs):
        counts["load_preset"] += 1
        return real_load(*args, **kwargs)

    monkeypatch.setattr(database, "parse_db", parse_db)
    monkeypatch.setattr(presets, "load_preset", load_preset)
    batch = run_batch(images, "synthetic", DetectOptions(), jobs=1)
    assert all(r.ok for r in batch.records)
    assert counts["parse_db"] == 0
    # one batch: the initial column, and the relaxed one if active vision looked, once each
    assert any(r.timings.get("active_vision") for r in batch.records)
    assert counts["load_preset"] == 2
    detect(images[2], "synthetic", keep_layers=tmp_path / "kept")
    assert 0 < counts["parse_db"] <= len(list((tmp_path / "kept").glob("*.db")))


def test_array_and_text_evidence_give_the_same_marginals(tmp_path):
    images = [EXAMPLES / "synthetic" / "synth_0001.png", EXAMPLES / "icub" / "icub_0000_front.png"]
    if not all(p.is_file() for p in images):
        pytest.skip("the bundled examples are absent")
    for image, model in zip(images, ("synthetic", "icub"), strict=True):
        arrays = detect(str(image), model)
        text = detect(str(image), model, keep_layers=tmp_path / model)
        assert len(arrays.passes) == len(text.passes)
        compared = 0
        for a, b in zip(arrays.passes, text.passes, strict=True):
            for la, lb in zip(a.layers, b.layers, strict=True):
                assert la.marginals.keys() == lb.marginals.keys()
                for atom, p in la.marginals.items():
                    assert lb.marginals[atom] == pytest.approx(p, abs=1e-12)
                    compared += 1
        assert compared >= 10
        assert arrays.to_json() == text.to_json()
