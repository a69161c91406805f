"""The fast path against the reference: the same cells, the metrics side by side.

``blockrc paper`` runs on the whole-run compiled path
(:data:`~blockrc.paper.runs.FAST_OPTIONS`: RK4, 4 ms step, C). The CVODES path
(:data:`~blockrc.paper.runs.PAPER_OPTIONS`) stays the reference; ``blockrc
paper --compare`` runs every case and sweep cell on both and
:func:`compare_rows` reports the largest difference of each metric. The two
must agree within :data:`AGREEMENT_RAD`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from ..errors import ParameterError
from .sweep import CELL_KEYS

#: The largest difference of any metric between the two paths [rad].
AGREEMENT_RAD = 1e-6
#: The metrics compared, in rad.
METRICS = ("max_error", "via_error", "via_error_per_cycle")


@dataclass(frozen=True)
class PathComparison:
    """The largest difference between two runs of the same cells.

    Attributes
    ----------
    cells : int
        Cells compared.
    max_difference : dict of str to float
        Per metric, the largest ``|fast - reference|`` over the cells [rad]
        (for ``via_error_per_cycle``, also over the cycles).
    worst : dict
        The cell with the largest difference of any metric.
    """

    cells: int
    max_difference: dict[str, float]
    worst: dict[str, Any]

    @property
    def largest(self) -> float:
        """The largest difference of any metric [rad]."""
        return max(self.max_difference.values(), default=0.0)

    @property
    def agree(self) -> bool:
        """Whether every difference is at most :data:`AGREEMENT_RAD`."""
        return self.largest <= AGREEMENT_RAD

    def to_json(self) -> dict[str, Any]:
        return {"cells": self.cells, "max_difference": self.max_difference, "worst": self.worst,
                "tolerance": AGREEMENT_RAD, "agree": self.agree}

    def format(self) -> str:
        """One line for the command's output."""
        parts = ", ".join(f"{k} {v:.1e}" for k, v in self.max_difference.items())
        verdict = "agree" if self.agree else "DIFFER"
        return (f"{self.cells} runs on both paths {verdict} within {AGREEMENT_RAD:g} rad: largest difference "
                f"{parts} rad")


def compare_rows(rows: Sequence[dict[str, Any]], reference: Sequence[dict[str, Any]]) -> PathComparison:
    """Compare the metrics of ``rows`` with those of ``reference`` (the same cells, any order).

    Raises
    ------
    ParameterError
        The two lists do not hold the same cells.
    """
    by_cell = {_key(r): r for r in reference}
    mine = {_key(r): r for r in rows}  # a cell run twice (a case that is also a sweep cell) counts once
    if set(mine) != set(by_cell):
        raise ParameterError("the runs to compare are not the same cells", expected=f"{len(mine)} cells",
                             found=f"{len(by_cell)} reference cells, {len(set(mine) ^ set(by_cell))} differing")
    largest = {m: 0.0 for m in METRICS}
    worst: dict[str, Any] = {}
    worst_value = -1.0
    for row in mine.values():
        ref = by_cell[_key(row)]
        for metric in METRICS:
            diff = float(np.max(np.abs(np.subtract(row[metric], ref[metric]))))
            largest[metric] = max(largest[metric], diff)
            if diff > worst_value:
                worst_value = diff
                worst = {**{k: row[k] for k in CELL_KEYS}, "metric": metric, "difference": diff}
    return PathComparison(len(mine), largest, worst)


def _key(row: dict[str, Any]) -> tuple[Any, ...]:
    return tuple(row[k] if k != "gamma" and k != "T" else float(row[k]) for k in CELL_KEYS)
