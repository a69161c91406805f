"""The paper's case: the two-link arm under inverse dynamics, PID or repetitive control.

:mod:`.case` reads the pinned numbers (the case file ``data/paper-arm.json``),
:mod:`.loops` builds the diagrams of Fig. 2 and Fig. 4 (:mod:`.controller`: Fig. 2
without its plant, to export as an FMU), :mod:`.metrics` measures the errors the
paper reports, :mod:`.runs` runs one case, :mod:`.sweep` the cells of the Fig. 9
sweep through a pluggable runner (:mod:`.sweep_target` and :mod:`.dask_runner`:
the same cells on Dask through :mod:`blockrc.sweep`), :mod:`.reproduce`
everything ``blockrc paper`` does, :mod:`.figures` and :mod:`.report` write the
PNG figures and report.md. :mod:`.arm_fmu` puts an arm FMU in place of the arm
block, and :mod:`.analysis` analyses the loop's stability.
"""

from .case import PaperCase, load_case
from .loops import arm_loop, initial_arm_state, pid_scheme, rc_scheme
from .metrics import CaseMetrics, measure
from .runs import PAPER_OPTIONS, build_scheme, run_case
from .sweep import SCHEMES, aggregate_sweep, fig9_cells, run_cell, run_cells
from .sweep_target import PaperTarget

__all__ = [
    "PaperCase", "load_case", "arm_loop", "initial_arm_state", "pid_scheme", "rc_scheme", "CaseMetrics", "measure",
    "PAPER_OPTIONS", "build_scheme", "run_case", "SCHEMES", "aggregate_sweep", "fig9_cells", "run_cell", "run_cells",
    "PaperTarget",
]
