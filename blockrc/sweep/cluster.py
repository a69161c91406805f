"""Where a sweep runs: a Dask ``LocalCluster`` of worker processes, or an existing scheduler.

:func:`connect` starts (or connects to) the cluster, waits until its workers
are up and have imported blockrc, and measures how long that took: the
*cluster start time*, reported apart from the sweep's own wall time.
"""

from __future__ import annotations

import contextlib
import logging
import time
from dataclasses import dataclass
from typing import Any, Iterator, Optional, Sequence

from ..errors import BlockrcError, ParameterError

#: How long to wait for a scheduler and its first worker [s].
CONNECT_TIMEOUT_S = 60.0


class ClusterError(BlockrcError, RuntimeError):
    """The Dask cluster could not be started or reached, or has no workers."""


@dataclass(frozen=True)
class ClusterInfo:
    """The cluster a sweep ran on.

    Attributes
    ----------
    address : str
        The scheduler's address.
    workers : int
        Worker processes (each with one thread).
    start_s : float
        Wall time to start (or connect to) the cluster and warm up its workers [s].
    local : bool
        Whether the sweep started the cluster itself.
    """

    address: str
    workers: int
    start_s: float
    local: bool


#: Modules every worker imports at start-up (:func:`warm_up`).
WARM_UP_MODULES = ("blockrc.simulation", "blockrc.sweep.model_target")


def warm_up(modules: Sequence[str] = WARM_UP_MODULES) -> int:
    """Import what the runs need, on a worker (run once per worker at start-up); returns its process id.

    A module the worker cannot import is left for the first task to import (and to
    report, if it really is missing there).
    """
    import importlib
    import os

    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError:
            continue
    return os.getpid()


@contextlib.contextmanager
def connect(
    workers: Optional[int] = 2, scheduler: Optional[str] = None, warm_up_modules: Sequence[str] = (),
) -> Iterator[tuple[Any, ClusterInfo]]:
    """A Dask client: on a new ``LocalCluster``, or on the scheduler at ``scheduler``.

    Parameters
    ----------
    workers : int, optional
        Worker processes of the local cluster (``threads_per_worker=1``); ignored
        with ``scheduler``.
    scheduler : str, optional
        Address of a running scheduler, e.g. ``"tcp://127.0.0.1:8786"``.
    warm_up_modules : sequence of str, optional
        Modules the workers import at start-up besides :data:`WARM_UP_MODULES`
        (e.g. the module of the sweep target).

    Yields
    ------
    (distributed.Client, ClusterInfo)

    Raises
    ------
    ClusterError
        The scheduler cannot be reached or has no worker within
        :data:`CONNECT_TIMEOUT_S`.
    """
    import dask
    from distributed import Client, LocalCluster

    start = time.perf_counter()
    cluster = None
    try:
        if scheduler is None:
            if workers is None or isinstance(workers, bool) or int(workers) < 1:
                raise ParameterError("a local cluster needs at least one worker", parameter="workers",
                                     found=repr(workers))
            # no retries by Dask itself: the sweep sees each worker death at once and
            # reruns the lost cells one by one (blockrc.sweep.lost_cells)
            with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
                cluster = LocalCluster(
                    n_workers=int(workers), threads_per_worker=1, processes=True,
                    dashboard_address=":0", silence_logs=logging.ERROR,
                )
            client = Client(cluster)
        else:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT_S)
    except (OSError, TimeoutError) as exc:
        if cluster is not None:
            cluster.close()
        raise ClusterError("cannot reach the Dask scheduler", found=scheduler or "LocalCluster",
                           hint="start one with `dask scheduler` and `dask worker ADDRESS`") from exc
    try:
        try:
            client.wait_for_workers(1, timeout=CONNECT_TIMEOUT_S)
        except TimeoutError as exc:
            raise ClusterError("the Dask scheduler has no workers", found=client.scheduler.address,
                               hint="start one with `dask worker ADDRESS`") from exc
        client.run(warm_up, tuple(dict.fromkeys([*WARM_UP_MODULES, *warm_up_modules])))
        n_workers = len(client.scheduler_info(n_workers=-1)["workers"])
        info = ClusterInfo(client.scheduler.address, n_workers, time.perf_counter() - start, cluster is not None)
        yield client, info
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
