"""Cells whose worker died: run again one by one, blamed only when they die alone.

A task runs a group of cells on one worker. When the worker process dies (a
segfault in an FMU, an ``os._exit`` in user code), Dask reports every task that
was on it as lost, without saying which cell killed it. The runner therefore
keeps the cells of lost tasks aside, and this module runs them again once the
main stream of tasks is done:

- each cell is a task of its own, pinned to an idle worker, at most one per
  worker, so that a death now has exactly one suspect;
- a cell whose worker dies is tried again, up to ``1 + worker_retries`` times in
  all; after that it is stored as failed with the reason
  (:func:`death_outcome`);
- a cell that finishes is stored once, like any other.

See ``docs/sweep.md`` (What a sweep survives).
"""

from __future__ import annotations

import time
from collections import deque
from typing import Any, Callable, Optional, Sequence

from .cells import Cell, cell_key
from .cluster import CONNECT_TIMEOUT_S, ClusterError
from .store import CellOutcome
from .target import SweepTarget
from .tasks import TaskPool, worker_addresses

#: Times a lost cell is run again alone after its task was lost (so at most 3 tries alone).
DEFAULT_WORKER_RETRIES = 2

Record = Callable[[list[CellOutcome]], None]


def loss_text(exc: BaseException) -> str:
    """What Dask said about a lost task, in one line."""
    name = type(exc).__name__
    if name == "KilledWorker":
        worker = getattr(getattr(exc, "last_worker", None), "address", None)
        return f"KilledWorker (the worker process died){f' on {worker}' if worker else ''}"
    return f"{name}: {exc}".strip()


def death_outcome(cell: Cell, exc: BaseException, tries: int, worker: str) -> CellOutcome:
    """The stored failure of a cell whose task was lost on each of its ``tries`` runs alone."""
    what = ("worker died while running this cell" if type(exc).__name__ == "KilledWorker"
            else "the task of this cell was lost on the cluster")
    message = f"{what} ({tries} {'try' if tries == 1 else 'tries'} alone; last: {loss_text(exc)})"
    return CellOutcome(cell_key(cell), dict(cell), None, message, 0.0, worker)


def run_alone(
    client: Any, target: SweepTarget, cells: Sequence[Cell], record: Record, use_batch: bool,
    worker_retries: int = DEFAULT_WORKER_RETRIES,
) -> int:
    """Run each of ``cells`` as its own task, one per idle worker; store every outcome.

    Parameters
    ----------
    client : distributed.Client
        The sweep's client.
    target : SweepTarget
        What a cell computes.
    cells : sequence of dict
        Cells of tasks that were lost with a worker.
    record : callable
        Stores a list of outcomes (and moves the progress bar).
    use_batch : bool
        Passed on to the task (a single cell never batches).
    worker_retries : int
        Further tries of a cell whose worker died while it ran alone.

    Returns
    -------
    int
        Cells stored as failed because their worker died each time.

    Raises
    ------
    ClusterError
        The cluster has had no worker for :data:`~.cluster.CONNECT_TIMEOUT_S`.
    """
    pool = TaskPool(client, target, use_batch)
    waiting = deque(cells)
    tries: dict[str, int] = {}
    deaths = 0
    while waiting or len(pool):
        busy = pool.busy_workers()
        idle = [a for a in worker_addresses(client) if a not in busy]
        while waiting and idle:
            cell = waiting.popleft()
            pool.submit(target.structure_key(cell), [cell], idle.pop(0))
        if not len(pool):
            _wait_for_a_worker(client)
            continue
        for task in pool.wait():
            if task.error is None:
                record(task.outcomes or [])
                continue
            (cell,) = task.cells
            key = cell_key(cell)
            tries[key] = tries.get(key, 0) + 1
            if tries[key] <= worker_retries:
                waiting.append(cell)
            else:
                record([death_outcome(cell, task.error, tries[key], task.address or "?")])
                deaths += 1
    return deaths


def _wait_for_a_worker(client: Any, timeout_s: Optional[float] = None) -> None:
    deadline = time.monotonic() + (CONNECT_TIMEOUT_S if timeout_s is None else timeout_s)
    while not worker_addresses(client):
        if time.monotonic() > deadline:
            raise ClusterError("the Dask cluster has lost all its workers", found=client.scheduler.address,
                               hint="the store keeps every finished cell; restart workers and --resume")
        time.sleep(0.1)
