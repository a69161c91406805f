"""Parameter sweeps on Dask: grids and samples of runs, a resumable results store.

:mod:`.space` specifies the cells (a grid or a random sample), :mod:`.cells`
gives each cell a stable key, :mod:`.target` says what a cell computes (a model
file in :mod:`.model_target`; the paper's Fig. 9 cells in
:mod:`blockrc.paper.sweep_target`), :mod:`.runner` runs the cells on a Dask
cluster (:mod:`.cluster`), writing each result at once to the SQLite store
(:mod:`.store`), so that :mod:`.resume` can skip finished cells after a crash.
:mod:`.table` aggregates and exports the results. The command is
``blockrc sweep`` (``docs/sweep.md``).

Examples
--------
>>> from blockrc.paper import PaperTarget, fig9_cells
>>> from blockrc.sweep import run_sweep
>>> summary = run_sweep(PaperTarget(), fig9_cells(), "fig9.sqlite", workers=2)   # doctest: +SKIP
>>> print(summary.format())                                                       # doctest: +SKIP
"""

from typing import Any

from ..deprecation import moved_attribute
from .cells import cell_key, make_cell
from .cluster import ClusterError, ClusterInfo, connect
from .model_target import Metric, ModelFileTarget
from .runner import SweepError, SweepSummary, run_sweep
from .space import ParameterGrid, ParameterSample, UniformRange
from .store import CellOutcome, ResultStore, StoreError
from .table import aggregate, export_table, result_rows
from .target import SweepTarget

__all__ = [
    "cell_key", "make_cell", "ClusterError", "ClusterInfo", "connect", "Metric", "ModelFileTarget",
    "SweepError", "SweepSummary", "run_sweep", "ParameterGrid", "ParameterSample", "UniformRange", "CellOutcome",
    "ResultStore", "StoreError", "aggregate", "export_table", "result_rows", "SweepTarget",
]

#: Names that moved to the paper's package (kept one release, with a warning).
_MOVED = {
    "PaperTarget": "blockrc.paper.sweep_target:PaperTarget",
    "fig9_cells": "blockrc.paper.sweep:fig9_cells",
    "run_paper_cell": "blockrc.paper.sweep:run_cell",
    "dask_runner": "blockrc.paper.dask_runner:dask_runner",
}


def __getattr__(name: str) -> Any:
    return moved_attribute(__name__, name, _MOVED)
