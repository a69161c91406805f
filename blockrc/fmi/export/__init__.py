"""Export of blockrc diagrams as FMUs (FMI 2.0 / 3.0, Model Exchange, Co-Simulation or both).

See ``docs/fmi-export.md``. The public entry point is :func:`export_fmu`.
"""

from .codegen import SolverSettings
from .exporter import ExportReport, export_fmu
from .validation import ValidationSpec

__all__ = ["export_fmu", "ExportReport", "SolverSettings", "ValidationSpec"]
