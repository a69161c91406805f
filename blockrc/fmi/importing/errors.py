"""Errors of FMU import: load-time problems and failures during a run.

A load-time problem (not a zip, no binary, unsupported FMI version, a path that
escapes the FMU's folder, a bad model description) is an
:class:`~blockrc.errors.FmuError`. A failure during a run -- an FMI function that
returns error, discard or fatal, or a NaN from the FMU -- is an
:class:`FmuRunError`, which is both an ``FmuError`` and a
:class:`~blockrc.errors.SimulationError`, so the scheduler attaches the results
up to the failure as ``partial_result``.
"""

from __future__ import annotations

from ...errors import FmuError, SimulationError

#: FMI status codes (FMI 2 and FMI 3 use the same numbers).
STATUS_NAMES = ("OK", "Warning", "Discard", "Error", "Fatal", "Pending")


class FmuRunError(FmuError, SimulationError):
    """An FMU failed during a run (FMI error status or a non-finite value).

    Context: ``block``, ``fmu`` (file), ``function`` (the FMI function),
    ``status``, ``time`` [s]. ``partial_result`` holds the results up to the
    failure once the scheduler has seen the error.
    """


def status_name(fmi_major: int, status: int) -> str:
    """The standard's name of a status code, e.g. ``fmi2Error (3)``."""
    label = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else "IllegalStatus"
    return f"fmi{fmi_major}{label} ({status})"


__all__ = ["FmuError", "FmuRunError", "status_name"]
