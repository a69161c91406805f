"""Running a sweep: groups of cells on Dask workers, each result stored as it arrives.

The driver (the process calling :func:`run_sweep`) walks the cells lazily,
skips those already done in the store (:mod:`.resume`), groups the rest by shared
diagram (:func:`~.resume.grouped`) and keeps at most ``window`` groups in flight
on the cluster. As each group finishes (``distributed.as_completed``) its
outcomes are written to the store in one transaction, the progress bar moves,
the future is dropped and the next group is submitted. Memory therefore stays
flat however many cells the sweep has: neither futures nor results accumulate.

With ``workers=0`` (and no scheduler) the groups run in the driver process, one
after the other, through the same code.

Faults: the target is sent with each task (never scattered), the cells of a task
lost with its worker are run again one by one at the end (:mod:`.lost_cells`), a
cell listed twice runs once, and the store's writer lock keeps a second sweep
out (:mod:`.lock`). See ``docs/sweep.md`` (What a sweep survives).
"""

from __future__ import annotations

import logging
import numbers
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Hashable, Iterable, Iterator, Optional, Union

from tqdm import tqdm

from ..errors import BlockrcError, ParameterError
from .cells import Cell, cell_key
from .cluster import ClusterInfo, connect
from .lost_cells import DEFAULT_WORKER_RETRIES, loss_text, run_alone
from .resume import grouped, open_for, pending_cells
from .store import CellOutcome, ResultStore
from .target import SweepTarget
from .tasks import TaskPool, worker_addresses

logger = logging.getLogger(__name__)


class SweepError(BlockrcError, RuntimeError):
    """A sweep could not deliver the results asked for (failed cells)."""


#: Cells per group sent to a worker as one task (one batch call when the engine has it).
DEFAULT_BATCH_SIZE = 5


@dataclass(frozen=True)
class SweepSummary:
    """What a sweep did.

    Attributes
    ----------
    cells : int
        Cells of the sweep.
    skipped : int
        Cells already done in the store (not run again).
    computed : int
        Cells run by this sweep (``done + failed``).
    failed : int
        Runs that raised an error (stored with status ``error``; a resume retries them).
    groups : int
        Tasks sent (groups of cells sharing a diagram).
    wall_s : float
        Wall time of the sweep [s], from the cluster being ready to the last
        result stored (without the cluster's start).
    cluster : ClusterInfo or None
        The Dask cluster (``None`` when the sweep ran in-process).
    store : str
        The results store.
    worker_s : float
        Sum over the computed runs of their time on the workers [s].
    repeated : int
        Cells listed more than once (each was run once; not counted in ``cells``).
    rerun : int
        Cells run again alone because their task was lost with a worker.
    worker_deaths : int
        Of the ``failed`` cells, those stored as failed because their worker died
        each time they ran alone.
    """

    cells: int
    skipped: int
    computed: int
    failed: int
    groups: int
    wall_s: float
    cluster: Optional[ClusterInfo]
    store: str
    worker_s: float = 0.0
    repeated: int = 0
    rerun: int = 0
    worker_deaths: int = 0

    @property
    def done(self) -> int:
        """Cells that have results now (skipped + computed without error)."""
        return self.skipped + self.computed - self.failed

    def format(self) -> str:
        """The summary printed by ``blockrc sweep``."""
        if self.cluster is None:
            where, start = "in-process (no Dask)", "-"
        else:
            kind = "LocalCluster" if self.cluster.local else "scheduler"
            where = f"{kind} {self.cluster.address}, {self.cluster.workers} worker(s) x 1 thread"
            start = f"{self.cluster.start_s:.2f} s"
        rate = f", {self.computed / self.wall_s:.1f} runs/s" if self.computed and self.wall_s > 0 else ""
        lines = [
            ("cells", f"{self.cells}"),
            ("done", f"{self.done} ({self.computed - self.failed} computed now, {self.skipped} skipped as already stored)"),
            ("failed", f"{self.failed}"),
            ("cluster", where),
            ("cluster start", start),
            ("wall time", f"{self.wall_s:.2f} s for {self.computed} runs in {self.groups} tasks{rate}"),
            ("worker time", f"{self.worker_s:.2f} s in total"
             + (f", {self.worker_s / self.computed:.3f} s per run" if self.computed else "")),
            ("store", self.store),
        ]
        if self.repeated:
            lines.insert(1, ("repeated", f"{self.repeated} cell(s) listed more than once, run once"))
        if self.rerun:
            lines.insert(-5, ("lost workers", f"{self.rerun} cell(s) run again alone after their worker died, "
                                              f"{self.worker_deaths} of them failed each time"))
        return "\n".join(f"{label:<14}{value}" for label, value in lines)


def run_sweep(
    target: SweepTarget,
    cells: Iterable[Cell],
    store: Union[str, Path, ResultStore],
    *,
    workers: int = 2,
    scheduler: Optional[str] = None,
    client: Any = None,
    resume: bool = False,
    batch_size: int = DEFAULT_BATCH_SIZE,
    window: Optional[int] = None,
    progress: bool = True,
    use_batch: bool = True,
    worker_retries: int = DEFAULT_WORKER_RETRIES,
) -> SweepSummary:
    """Run every cell of ``cells`` not yet in ``store`` and store each result.

    Parameters
    ----------
    target : SweepTarget
        What each cell computes (:class:`blockrc.paper.PaperTarget`,
        :class:`~.model_target.ModelFileTarget`).
    cells : iterable of dict
        The cells (:class:`~.space.ParameterGrid`, :class:`~.space.ParameterSample`
        or any re-iterable of dicts); iterated twice (to count, then to run). A
        cell listed twice runs once.
    store : str, Path or ResultStore
        The results store (SQLite file). The sweep holds its writer lock while
        it runs.
    workers : int
        Worker processes of the local Dask cluster; 0 runs in this process.
    scheduler : str, optional
        Address of a running Dask scheduler to use instead of a local cluster.
    client : distributed.Client, optional
        An existing client to use (its cluster is not closed).
    resume : bool
        Keep the results already in the store and skip their cells.
    batch_size : int
        Cells per task (cells of one task share a diagram and run as one batch).
    window : int, optional
        Tasks in flight at once (default twice the number of workers).
    progress : bool
        Show a tqdm progress bar (with ETA) on stderr.
    use_batch : bool
        Use ``blockrc.simulation.simulate_batch`` when the engine has it.
    worker_retries : int
        Further tries of a cell whose worker dies while it runs alone, before it
        is stored as failed (:mod:`.lost_cells`).

    Returns
    -------
    SweepSummary

    Raises
    ------
    StoreError
        The store cannot be written, belongs to another target, already holds
        results without ``resume``, or another sweep is writing it.
    """
    if isinstance(batch_size, bool) or not isinstance(batch_size, numbers.Integral) or batch_size < 1:
        raise ParameterError("batch_size must be a positive integer", parameter="batch_size", found=repr(batch_size))
    if isinstance(worker_retries, bool) or not isinstance(worker_retries, numbers.Integral) or worker_retries < 0:
        raise ParameterError("worker_retries must be an integer >= 0", parameter="worker_retries",
                             found=repr(worker_retries))
    owns_store = not isinstance(store, ResultStore)
    db = ResultStore(store) if owns_store else store
    try:
        with db.writing():
            return _run_locked(target, cells, db, workers, scheduler, client, resume, int(batch_size), window,
                               progress, use_batch, int(worker_retries))
    finally:
        if owns_store:
            db.close()


def _run_locked(
    target: SweepTarget, cells: Iterable[Cell], db: ResultStore, workers: int, scheduler: Optional[str],
    client: Any, resume: bool, batch_size: int, window: Optional[int], progress: bool, use_batch: bool,
    worker_retries: int,
) -> SweepSummary:
    done = open_for(db, target, resume)
    n_cells = n_pending = repeated = 0
    seen: set[str] = set()
    first: Optional[Cell] = None
    for cell in cells:
        key = cell_key(cell)
        if key in seen:
            repeated += 1
            continue
        seen.add(key)
        n_cells += 1
        if first is None:
            first = cell
        if key not in done:
            n_pending += 1
    del seen
    if first is not None:
        target.validate(first)  # names and types, before any worker starts
    groups = grouped(pending_cells(cells, done), target, batch_size)
    tally = _Tally(db)
    with _progress_bar(n_pending, progress) as bar:
        tally.bar = bar
        if client is not None:
            info = ClusterInfo(client.scheduler.address, len(client.scheduler_info(n_workers=-1)["workers"]), 0.0,
                               False)
            _on_dask(client, info, target, groups, tally, window, use_batch, worker_retries)
        elif scheduler is None and workers == 0:
            info = None
            _in_process(target, groups, tally, use_batch)
        else:
            with connect(workers, scheduler, (type(target).__module__,)) as (dask_client, info):
                _on_dask(dask_client, info, target, groups, tally, window, use_batch, worker_retries)
    return SweepSummary(n_cells, n_cells - n_pending, tally.computed, tally.failed, tally.groups, tally.wall_s,
                        info, str(db.path), tally.worker_s, repeated, tally.rerun, tally.worker_deaths)


def _progress_bar(total: int, enabled: bool) -> tqdm:
    return tqdm(total=total, unit="run", desc="sweep", disable=not enabled, file=sys.stderr, dynamic_ncols=True)


class _Tally:
    """Stores outcomes as they arrive and counts them (and moves the progress bar)."""

    def __init__(self, db: ResultStore) -> None:
        self.db = db
        self.bar: Any = None
        self.computed = self.failed = self.groups = self.rerun = self.worker_deaths = 0
        self.worker_s = 0.0
        self._start = time.perf_counter()
        self.wall_s = 0.0

    def start(self) -> None:
        """Start the wall clock (once the cluster is ready)."""
        self._start = time.perf_counter()

    def stop(self) -> None:
        """Stop the wall clock (after the last result is stored)."""
        self.wall_s = time.perf_counter() - self._start

    def record(self, outcomes: list[CellOutcome]) -> None:
        self.db.write(outcomes)
        self.computed += len(outcomes)
        self.failed += sum(1 for o in outcomes if not o.ok)
        self.groups += 1
        self.worker_s += sum(o.elapsed_s for o in outcomes)
        self.bar.update(len(outcomes))
        if self.failed:
            self.bar.set_postfix(failed=self.failed, refresh=False)


def _in_process(
    target: SweepTarget, groups: Iterator[tuple[Hashable, list[Cell]]], tally: _Tally, use_batch: bool,
) -> None:
    tally.start()
    for structure, cells in groups:
        tally.record(target.run_group(structure, cells, use_batch))
    tally.stop()


def _interleaved(groups: Iterator[tuple[Hashable, list[Cell]]]) -> Iterator[tuple[Hashable, list[Cell]]]:
    """The groups, one structure after another in turn (A1 B1 C1 A2 B2 C2 ...)."""
    buckets: dict[Hashable, list[list[Cell]]] = {}
    for structure, cells in groups:
        buckets.setdefault(structure, []).append(cells)
    queues = [(structure, iter(lists)) for structure, lists in buckets.items()]
    while queues:
        still = []
        for structure, it in queues:
            batch = next(it, None)
            if batch is not None:
                yield structure, batch
                still.append((structure, it))
        queues = still


def _on_dask(
    client: Any, info: ClusterInfo, target: SweepTarget, groups: Iterator[tuple[Hashable, list[Cell]]],
    tally: _Tally, window: Optional[int], use_batch: bool, worker_retries: int,
) -> None:
    window = int(window) if window else 2 * max(1, info.workers)
    tally.start()
    pool = TaskPool(client, target, use_batch)
    lost: list[Cell] = []  # cells of tasks lost with a worker: run again alone at the end
    # each structure (diagram) prefers one worker, so that it is built and compiled once
    # in the whole sweep, not once per worker; the structures are interleaved so that
    # every worker has work from the start (the scheduler may still move tasks)
    addresses = worker_addresses(client)
    home: dict[Hashable, str] = {}
    order = _interleaved(groups)

    def fill() -> None:
        if len(addresses) < info.workers:  # a lost worker may have been restarted
            addresses[:] = worker_addresses(client)
        while len(pool) < window:
            try:
                structure, cells = next(order)
            except StopIteration:
                return
            if addresses and structure not in home:
                home[structure] = addresses[len(home) % len(addresses)]
            pool.submit(structure, cells, home.get(structure))

    fill()
    while len(pool):
        for task in pool.wait():
            if task.error is None:
                tally.record(task.outcomes or [])
                continue
            logger.info("a task of %d cell(s) was lost (%s); they run again alone", len(task.cells),
                        loss_text(task.error))
            lost.extend(task.cells)
            addresses[:] = worker_addresses(client)
            for structure in [s for s, a in home.items() if a not in addresses]:
                del home[structure]
        fill()
    if lost:
        tally.rerun = len(lost)
        tally.worker_deaths = run_alone(client, target, lost, tally.record, use_batch, worker_retries)
    tally.stop()
