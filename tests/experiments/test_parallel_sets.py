"""The experiments' ``detect_set`` on -j 2 and a two-worker LocalCluster: the serial detections."""

from __future__ import annotations

import pytest

from hmlv.experiments.common import detect_set, synthetic_set
from hmlv.hierarchy.api import detect
from hmlv.hierarchy.layermodel import load_model
from hmlv.hierarchy.options import DetectOptions


@pytest.fixture(scope="module")
def small_set(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sets") / "s"
    truth = synthetic_set(folder, 12, 4, noise="sp-0.01", size=(320, 240), n_objects=1)
    return folder, truth


def _summary(run):
    return [(im.image, [(d.label, d.bbox, d.probability) for d in im.detections])
            for im in run.detections.images], run.failures


def test_a_pool_and_a_local_cluster_give_the_serial_detections(small_set):
    folder, truth = small_set
    model = load_model("synthetic")
    options = DetectOptions(seed=3)
    serial = detect_set(folder, truth, model, options, time_limit=None)
    assert sum(len(im.detections) for im in serial.detections.images) >= 6
    pooled = detect_set(folder, truth, model, options, jobs=2)
    assert _summary(pooled) == _summary(serial)
    assert len(pooled.seconds) == len(truth.images) and all(s > 0 for s in pooled.seconds)
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        clustered = detect_set(folder, truth, model, options,
                               scheduler=cluster.scheduler_address)
    assert _summary(clustered) == _summary(serial)


def test_an_experiments_own_detect_one_runs_on_the_pool(small_set):
    folder, truth = small_set
    model = load_model("synthetic")

    def one(path, entry):  # an experiment's closure, e.g. evidence it prepared itself
        return detect(str(path), model, DetectOptions(active_vision=False))

    serial = detect_set(folder, truth, model, None, detect_one=one, time_limit=None)
    pooled = detect_set(folder, truth, model, None, detect_one=one, jobs=2)
    assert _summary(pooled) == _summary(serial)
