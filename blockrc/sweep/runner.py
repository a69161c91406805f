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
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Hashable, Iterable, Iterator, Optional, Union

from tqdm import tqdm

from ..errors import BlockrcError, ParameterError
from .cells import Cell, cell_key
from .cluster import ClusterInfo, connect
from .resume import grouped, open_for, pending_cells
from .store import CellOutcome, ResultStore
from .target import SweepTarget, run_group_task, worker_name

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
) -> SweepSummary:
    """Run every cell of ``cells`` not yet in ``store`` and store each result.

    Parameters
    ----------
    target : SweepTarget
        What each cell computes (:class:`~.paper_cells.PaperTarget`,
        :class:`~.model_target.ModelFileTarget`).
    cells : iterable of dict
        The cells (:class:`~.space.ParameterGrid`, :class:`~.space.ParameterSample`
        or any re-iterable of dicts); iterated twice (to count, then to run).
    store : str, Path or ResultStore
        The results store (SQLite file).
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

    Returns
    -------
    SweepSummary
    """
    if isinstance(batch_size, bool) or int(batch_size) < 1:
        raise ParameterError("batch_size must be a positive integer", parameter="batch_size", found=repr(batch_size))
    owns_store = not isinstance(store, ResultStore)
    db = ResultStore(store) if owns_store else store
    try:
        done = open_for(db, target, resume)
        n_cells = 0
        n_pending = 0
        first: Optional[Cell] = None
        for cell in cells:
            n_cells += 1
            if first is None:
                first = cell
            if cell_key(cell) not in done:
                n_pending += 1
        if first is not None:
            target.validate(first)  # names and types, before any worker starts
        groups = grouped(pending_cells(cells, done), target, int(batch_size))
        if client is not None:
            info = ClusterInfo(client.scheduler.address, len(client.scheduler_info(n_workers=-1)["workers"]), 0.0, False)
            counts, wall = _on_dask(client, info, target, groups, db, n_pending, window, progress, use_batch)
        elif scheduler is None and workers == 0:
            info = None
            counts, wall = _in_process(target, groups, db, n_pending, progress, use_batch)
        else:
            with connect(workers, scheduler) as (dask_client, info):
                counts, wall = _on_dask(dask_client, info, target, groups, db, n_pending, window, progress, use_batch)
        computed, failed, n_groups, worker_s = counts
        return SweepSummary(n_cells, n_cells - n_pending, computed, failed, n_groups, wall, info, str(db.path),
                            worker_s)
    finally:
        if owns_store:
            db.close()


def _progress_bar(total: int, enabled: bool) -> tqdm:
    return tqdm(total=total, unit="run", desc="sweep", disable=not enabled, file=sys.stderr, dynamic_ncols=True)


def _record(db: ResultStore, outcomes: list[CellOutcome], bar: tqdm, counts: list[float]) -> None:
    db.write(outcomes)
    failed = sum(1 for o in outcomes if not o.ok)
    counts[0] += len(outcomes)
    counts[1] += failed
    counts[2] += 1
    counts[3] += sum(o.elapsed_s for o in outcomes)
    bar.update(len(outcomes))
    if counts[1]:
        bar.set_postfix(failed=counts[1], refresh=False)


def _in_process(
    target: SweepTarget, groups: Iterator[tuple[Hashable, list[Cell]]], db: ResultStore, n_pending: int,
    progress: bool, use_batch: bool,
) -> tuple[tuple[int, int, int, float], float]:
    counts: list[float] = [0, 0, 0, 0.0]
    start = time.perf_counter()
    with _progress_bar(n_pending, progress) as bar:
        for structure, cells in groups:
            _record(db, target.run_group(structure, cells, use_batch), bar, counts)
    return (int(counts[0]), int(counts[1]), int(counts[2]), counts[3]), time.perf_counter() - start


def _interleaved(groups: Iterator[tuple[Hashable, list[Cell]]]) -> Iterator[tuple[Hashable, list[Cell]]]:
    """The groups, one structure after another in turn (A1 B1 C1 A2 B2 C2 ...)."""
    buckets: dict[Hashable, list[list[Cell]]] = {}
    for structure, cells in groups:
        buckets.setdefault(structure, []).append(cells)
    queues = [(structure, iter(lists)) for structure, lists in buckets.items()]
    while queues:
        still = []
        for structure, it in queues:
            cells = next(it, None)
            if cells is not None:
                yield structure, cells
                still.append((structure, it))
        queues = still


def _on_dask(
    client: Any, info: ClusterInfo, target: SweepTarget, groups: Iterator[tuple[Hashable, list[Cell]]],
    db: ResultStore, n_pending: int, window: Optional[int], progress: bool, use_batch: bool,
) -> tuple[tuple[int, int, int, float], float]:
    from distributed import as_completed

    window = int(window) if window else 2 * max(1, info.workers)
    counts: list[float] = [0, 0, 0, 0.0]
    start = time.perf_counter()
    shared_target = client.scatter(target, broadcast=True, hash=False)
    in_flight: dict[Any, list[Cell]] = {}
    # each structure (diagram) prefers one worker, so that it is built and compiled once
    # in the whole sweep, not once per worker; the structures are interleaved so that
    # every worker has work from the start (the scheduler may still move tasks)
    addresses = sorted(client.scheduler_info().get("workers", {}))
    home: dict[Hashable, str] = {}
    order = _interleaved(groups)

    def submit() -> Optional[Any]:
        try:
            structure, cells = next(order)
        except StopIteration:
            return None
        extra: dict[str, Any] = {}
        if addresses:
            if structure not in home:
                home[structure] = addresses[len(home) % len(addresses)]
            extra = {"workers": [home[structure]], "allow_other_workers": True}
        future = client.submit(run_group_task, shared_target, structure, cells, use_batch, pure=False, **extra)
        in_flight[future] = cells
        return future

    with _progress_bar(n_pending, progress) as bar:
        first = [f for f in (submit() for _ in range(window)) if f is not None]
        queue = as_completed(first)
        for future in queue:
            cells = in_flight.pop(future)
            try:
                outcomes = future.result()
            except Exception as exc:  # noqa: BLE001 - a lost worker or task: the cells are marked failed
                message = f"{type(exc).__name__}: {exc}"
                outcomes = [CellOutcome(cell_key(c), dict(c), None, message, 0.0, worker_name()) for c in cells]
            future.release()
            _record(db, outcomes, bar, counts)
            following = submit()
            if following is not None:
                queue.add(following)
    return (int(counts[0]), int(counts[1]), int(counts[2]), counts[3]), time.perf_counter() - start
