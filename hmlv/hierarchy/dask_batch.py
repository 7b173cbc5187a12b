"""A batch on a Dask distributed cluster (``hmlv detect --scheduler ADDRESS``).

The detector (model, presets and options, made once) goes to every worker once,
as a worker plugin; each task then names one
image, which the worker reads itself (so the images must be where the workers
can read them).  Records come back as the cluster's futures finish.  Needs the
optional extra ``hmlv[dask]`` (``dask[distributed]``).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

from hmlv.errors import ConfigError
from hmlv.hierarchy.batch import ImageRecord, detect_record, finished_records

__all__ = ["dask_records", "DetectorPlugin"]

try:
    from distributed import WorkerPlugin
except ImportError:  # pragma: no cover - the optional extra is absent
    WorkerPlugin = object


class DetectorPlugin(WorkerPlugin):
    """Carries one detector to each Dask worker (pickled once per worker).

    Parameters
    ----------
    detector : Detector or AutoDetector
    """

    def __init__(self, detector) -> None:
        if hasattr(detector, "prepare"):
            detector.prepare()
        self.detector = detector

    def setup(self, worker) -> None:
        """Nothing to build: the detector came with the plugin."""
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _task(plugin_name: str, index: int, image: str, annotate_dir) -> ImageRecord:
    from distributed import get_worker

    plugin = get_worker().plugins[plugin_name]
    return detect_record(plugin.detector, index, image, annotate_dir)


def dask_records(todo: list[tuple[int, str]], detector, scheduler, annotate_dir=None
                 ) -> Iterator[ImageRecord]:
    """Records of ``todo`` (``(index, image)`` pairs) computed on the cluster at
    ``scheduler`` (an address, or a ``distributed.Client``), as they finish.

    Raises
    ------
    ConfigError
        ``dask.distributed`` is not installed, or the scheduler cannot be reached.
    """
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError("--scheduler needs dask.distributed: pip install 'hmlv[dask]'"
                          ) from None
    import uuid

    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler, timeout=30) if own else scheduler
    except OSError as error:
        raise ConfigError(f"cannot reach the Dask scheduler at '{scheduler}': {error}"
                          ) from None
    try:
        name = f"hmlv-detector-{uuid.uuid4().hex}"
        client.register_plugin(DetectorPlugin(detector), name=name)
        futures = {client.submit(_task, name, i, image, annotate_dir, pure=False): (i, image)
                   for i, image in todo}
        yield from finished_records(as_completed(futures), futures)
    finally:
        if own:
            client.close()
        else:
            with contextlib.suppress(Exception):  # the plugin may not have been registered
                client.unregister_worker_plugin(name)
