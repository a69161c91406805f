"""Wall time of a command, counted from the start of its process.

A command's own clock starts after Python and blockrc (with numpy, scipy and
CasADi) are imported. What the user waits for starts earlier: the operating
system records when the process was created, and :func:`process_elapsed_s`
counts from there, so the times a command prints add up to the wall time of
the whole command.
"""

from __future__ import annotations

import os
import time


def process_elapsed_s() -> float:
    """Seconds since this process was created (10 ms resolution on Linux).

    On Linux both the process's start and the present are read as times since
    boot (``/proc/self/stat``, ``/proc/uptime``); elsewhere from ``psutil``.
    """
    try:
        with open("/proc/self/stat") as fh:
            fields = fh.read().rsplit(")", 1)[1].split()
        with open("/proc/uptime") as fh:
            uptime_s = float(fh.read().split()[0])
        return max(0.0, uptime_s - int(fields[19]) / os.sysconf("SC_CLK_TCK"))
    except (OSError, ValueError, IndexError):
        import psutil

        return max(0.0, time.time() - psutil.Process().create_time())


def format_steps(steps: dict[str, float]) -> str:
    """``"import 1.2 s, build 0.3 s, ..."``."""
    return ", ".join(f"{name} {seconds:.2f} s" for name, seconds in steps.items())
