"""The paper's case: the two-link arm under inverse dynamics, PID or repetitive control.

:mod:`.case` reads the pinned numbers, :mod:`.loops` builds the diagrams of
Fig. 2 and Fig. 4, :mod:`.metrics` measures the errors the paper reports,
:mod:`.runs` runs one case, :mod:`.sweep` the cells of the Fig. 9 sweep through
a pluggable runner, :mod:`.reproduce` everything ``blockrc paper`` does,
:mod:`.figures` and :mod:`.report` write the PNG figures and report.md.
"""

from .case import PaperCase
from .loops import arm_loop, initial_arm_state, pid_scheme, rc_scheme
from .metrics import CaseMetrics, measure
from .runs import PAPER_OPTIONS, build_scheme, run_case
from .sweep import aggregate_sweep, fig9_cells, run_cell, run_cells

__all__ = [
    "PaperCase", "arm_loop", "initial_arm_state", "pid_scheme", "rc_scheme", "CaseMetrics", "measure",
    "PAPER_OPTIONS", "build_scheme", "run_case", "aggregate_sweep", "fig9_cells", "run_cell", "run_cells",
]
