"""Sweep tasks in flight on Dask, each loosely pinned to one worker, robust to lost workers.

A task runs a group of cells (:func:`~.target.run_group_task`); the target goes
with each task, so no data lives on a worker except the task's result. A task
may be pinned to a worker (``workers=[address], allow_other_workers=True``) so
that the worker that built a diagram gets the cells that share it.

When a worker dies, Dask keeps two kinds of task waiting forever: a task pinned
to the dead worker that became runnable while no worker was alive (it stays
``no-worker`` even after new workers join), and a finished task whose result
lived on the dead worker (Dask recomputes it, under the same pin). The pool
therefore

- never blocks on fetching a result: a fetch that takes longer than
  :data:`FETCH_TIMEOUT_S` is left and tried again later;
- re-submits, unpinned, every unfinished task whose worker is gone, each time
  it has waited :data:`POLL_S` without news (the task is not blamed: it had not
  run, or its result was lost).

:meth:`TaskPool.wait` returns the finished tasks, each with its outcomes or
the exception that lost it (e.g. ``KilledWorker``).
"""

from __future__ import annotations

import asyncio
from dataclasses import dataclass
from typing import Any, Hashable, Optional

from .cells import Cell
from .store import CellOutcome
from .target import SweepTarget, run_group_task

#: Longest wait for news of the tasks in flight before checking for lost pins [s].
POLL_S = 1.0
#: Longest wait to fetch one finished task's result before trying again later [s].
FETCH_TIMEOUT_S = 5.0
#: What Dask raises on a timeout (``asyncio.TimeoutError``; the built-in one from Python 3.11).
_TIMEOUTS = (TimeoutError, asyncio.TimeoutError)


@dataclass
class Task:
    """One task of the pool: its cells, its pin, and (once finished) what it gave."""

    structure: Hashable
    cells: list[Cell]
    address: Optional[str]
    outcomes: Optional[list[CellOutcome]] = None
    error: Optional[BaseException] = None


def worker_addresses(client: Any) -> list[str]:
    """Addresses of the workers the scheduler knows now, sorted."""
    return sorted(client.scheduler_info(n_workers=-1).get("workers", {}))


class TaskPool:
    """Tasks in flight on one client (see the module docstring).

    Parameters
    ----------
    client : distributed.Client
        The sweep's client.
    target : SweepTarget
        What a cell computes (sent with every task).
    use_batch : bool
        Passed on to :func:`~.target.run_group_task`.
    """

    def __init__(self, client: Any, target: SweepTarget, use_batch: bool) -> None:
        self.client = client
        self.target = target
        self.use_batch = use_batch
        self._tasks: dict[Any, Task] = {}

    def __len__(self) -> int:
        return len(self._tasks)

    def busy_workers(self) -> set[str]:
        """Workers that have a task of the pool pinned to them."""
        return {t.address for t in self._tasks.values() if t.address is not None}

    def submit(self, structure: Hashable, cells: list[Cell], address: Optional[str] = None) -> None:
        """Send one task of ``cells`` (sharing ``structure``), pinned to ``address`` if given."""
        self._send(Task(structure, list(cells), address))

    def wait(self) -> list[Task]:
        """Block until at least one task has finished; return the finished tasks.

        Each returned task has either ``outcomes`` (the task ran) or ``error``
        (the exception Dask raised for it: its worker died, or it was lost).
        """
        from distributed import wait

        while True:
            try:
                finished, _ = wait(list(self._tasks), timeout=POLL_S, return_when="FIRST_COMPLETED")
            except _TIMEOUTS:
                self._repin_lost()
                continue
            done = [task for task in (self._collect(f) for f in finished) if task is not None]
            if done:
                return done
            self._repin_lost()

    # ------------------------------------------------------------ helpers
    def _send(self, task: Task) -> None:
        extra: dict[str, Any] = {}
        if task.address is not None:
            extra = {"workers": [task.address], "allow_other_workers": True}
        future = self.client.submit(run_group_task, self.target, task.structure, task.cells, self.use_batch,
                                    pure=False, **extra)
        self._tasks[future] = task

    def _collect(self, future: Any) -> Optional[Task]:
        """The finished task of ``future`` (removed from the pool), or ``None`` if not ready after all."""
        task = self._tasks[future]
        if future.status == "cancelled":
            del self._tasks[future]
            self._send(Task(task.structure, task.cells, None))
            return None
        try:
            task.outcomes = future.result(timeout=FETCH_TIMEOUT_S)
        except _TIMEOUTS:
            return None  # its result is being recomputed (it lived on a lost worker): wait again
        except Exception as exc:  # noqa: BLE001 - the task was lost (KilledWorker, ...): the caller decides
            task.error = exc
        del self._tasks[future]
        future.release()
        return task

    def _repin_lost(self) -> None:
        """Send again, unpinned, the unfinished tasks whose worker is gone."""
        alive = set(worker_addresses(self.client))
        for future, task in list(self._tasks.items()):
            if task.address is not None and task.address not in alive and future.status not in ("error", "cancelled"):
                del self._tasks[future]
                future.cancel()
                self._send(Task(task.structure, task.cells, None))
