"""The paper's case: the two-link arm under inverse dynamics, PID or repetitive control.

:mod:`.case` reads the pinned numbers, :mod:`.loops` builds the diagrams of
Fig. 2 and Fig. 4, :mod:`.metrics` measures the errors the paper reports,
:mod:`.runs` runs the cases and the Fig. 9 sweep, :mod:`.figures` and
:mod:`.report` write the results.
"""

from .case import PaperCase
from .loops import arm_loop, pid_scheme, rc_scheme
from .metrics import CaseMetrics, measure
from .runs import run_case

__all__ = ["PaperCase", "arm_loop", "pid_scheme", "rc_scheme", "CaseMetrics", "measure", "run_case"]
