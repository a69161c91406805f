"""A Dask runner for ``blockrc paper``: ``runner(cells) -> rows`` on top of :func:`~blockrc.sweep.runner.run_sweep`.

:func:`blockrc.paper.sweep.run_cells` and :func:`blockrc.paper.reproduce`
take a *runner*, a callable mapping a list of paper cells
(``{"scheme", "gamma", "T", "seed"}``) to rows in the same order, each the cell
plus ``max_error``, ``via_error`` and ``via_error_per_cycle``. :func:`dask_runner`
makes one that runs the cells as a sweep (on a LocalCluster, a scheduler or
in-process) through a results store, so a killed ``blockrc paper`` resumes its
sweep from the store.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path
from typing import Any, Callable, Iterable, Optional, Sequence, Union

from ..simulation import SimulationOptions
from ..sweep.cells import cell_key, make_cell
from ..sweep.runner import DEFAULT_BATCH_SIZE, SweepError, SweepSummary, run_sweep
from ..sweep.store import ResultStore
from .case import PaperCase
from .sweep_target import PaperTarget

Rows = list[dict[str, Any]]


def dask_runner(
    store: Optional[Union[str, Path]] = None,
    *,
    case: Optional[PaperCase] = None,
    options: Optional[SimulationOptions] = None,
    workers: int = 2,
    scheduler: Optional[str] = None,
    client: Any = None,
    batch_size: int = DEFAULT_BATCH_SIZE,
    progress: bool = True,
    on_summary: Optional[Callable[[SweepSummary], None]] = None,
) -> Callable[[Sequence[dict[str, Any]]], Rows]:
    """A runner ``cells -> rows`` that runs paper cells as a sweep.

    Parameters
    ----------
    store : str or Path, optional
        Results store, reused across calls and runs (cells already in it are not
        run again). Default: a temporary file per call, deleted afterwards.
    case : PaperCase, optional
        The case (default: the case file).
    options : SimulationOptions, optional
        Default: those of :func:`blockrc.paper.runs.run_case`.
    workers, scheduler, client, batch_size, progress
        As for :func:`~blockrc.sweep.runner.run_sweep`.
    on_summary : callable, optional
        Called with the :class:`~blockrc.sweep.runner.SweepSummary` of each call.

    Raises
    ------
    SweepError
        Some cells failed; the error names the first one and its message.

    Examples
    --------
    >>> from blockrc.paper.sweep import fig9_cells, run_cells       # doctest: +SKIP
    >>> rows = run_cells(fig9_cells(case), runner=dask_runner("fig9.sqlite"))  # doctest: +SKIP
    """
    target = PaperTarget(case, options)

    def run(cells: Sequence[dict[str, Any]]) -> Rows:
        cells = [make_cell(c) for c in cells]
        folder = None if store is not None else tempfile.mkdtemp(prefix="blockrc_sweep_")
        path = Path(store) if store is not None else Path(folder) / "cells.sqlite"  # type: ignore[arg-type]
        try:
            summary = run_sweep(target, cells, path, workers=workers, scheduler=scheduler, client=client,
                                resume=True, batch_size=batch_size, progress=progress)
            if on_summary is not None:
                on_summary(summary)
            with ResultStore(path) as db:
                return _rows(db, cells)
        finally:
            if folder is not None:
                shutil.rmtree(folder, ignore_errors=True)

    return run


def _rows(db: ResultStore, cells: Iterable[dict[str, Any]]) -> Rows:
    rows = []
    for cell in cells:
        row = db.get(cell_key(cell))
        if row is None or row.status != "done" or row.metrics is None:
            raise SweepError(
                "a cell of the sweep has no result", found=cell,
                hint=row.error if row is not None and row.error else "see the results store",
            )
        rows.append({**cell, **row.metrics})
    return rows
