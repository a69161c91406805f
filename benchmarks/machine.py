"""The machine a benchmark ran on, and how busy it was (every result says so)."""

from __future__ import annotations

import os
import platform
from typing import Any


def processor_name() -> str:
    """The processor's model name (``/proc/cpuinfo``), else what ``platform`` knows."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages (``uptime``); empty where unknown."""
    try:
        return [round(v, 2) for v in os.getloadavg()]
    except OSError:  # pragma: no cover - Windows
        return []


def describe(load_before: list[float]) -> dict[str, Any]:
    """Python, platform, processor, core count, and the load average before and after."""
    return {
        "python": platform.python_version(), "platform": platform.platform(), "processor": processor_name(),
        "cores": os.cpu_count(), "load_average_before": load_before, "load_average_after": load_average(),
    }


def format_machine(machine: dict[str, Any]) -> str:
    """One line: processor, cores and load."""
    before = "/".join(f"{v:g}" for v in machine.get("load_average_before", []))
    after = "/".join(f"{v:g}" for v in machine.get("load_average_after", []))
    return (f"machine: {machine.get('processor')}, {machine.get('cores')} cores, Python {machine.get('python')}; "
            f"load average (1/5/15 min) {before or '?'} before, {after or '?'} after")
