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

__all__ = ["dask_records", "DetectorPlugin", "keep_freed_memory"]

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
        """Nothing to build (the detector came with the plugin); let the worker's
        allocator keep the memory detection frees (:func:`keep_freed_memory`)."""
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        keep_freed_memory()


#: glibc ``mallopt`` parameters (``malloc.h``)
_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3
#: allocations below this come from the heap and are reused once freed
_MMAP_THRESHOLD_BYTES = 32 << 20
#: freed heap memory kept for reuse before it is returned to the system
_TRIM_THRESHOLD_BYTES = 256 << 20


def keep_freed_memory() -> bool:
    """Make glibc's allocator reuse freed image-sized buffers in this process.

    Dask's nanny starts each worker with ``MALLOC_TRIM_THRESHOLD_=65536``, which also
    fixes glibc's mmap threshold at 128 KiB: every image-sized temporary (a
    640x480 plane is 300 KiB) is then mapped fresh and returned at once, and the
    page faults make detection about 1.5-2 times slower per image than in a plain
    process.  Heap allocations up to 32 MiB, and up to 256 MiB of freed memory kept
    for reuse, restore the speed of a plain process at a bounded memory cost.

    Returns
    -------
    bool
        Whether the allocator could be tuned (glibc only; elsewhere nothing changes).
    """
    import ctypes
    import ctypes.util

    name = ctypes.util.find_library("c")
    try:
        mallopt = ctypes.CDLL(name).mallopt
    except (OSError, AttributeError, TypeError):
        return False
    return bool(mallopt(_M_MMAP_THRESHOLD, _MMAP_THRESHOLD_BYTES)
                and mallopt(_M_TRIM_THRESHOLD, _TRIM_THRESHOLD_BYTES))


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
