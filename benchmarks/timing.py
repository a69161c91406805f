"""Wall-clock timing: the median of repeated calls."""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True)
class Timing:
    """Times of repeated calls [s], and the result of the last call."""

    times_s: tuple[float, ...]
    result: Any

    @property
    def median_s(self) -> float:
        return float(statistics.median(self.times_s))

    @property
    def min_s(self) -> float:
        return float(min(self.times_s))


def time_call(fn: Callable[[], Any]) -> tuple[float, Any]:
    """One call of ``fn``: (wall time [s], its result)."""
    start = time.perf_counter()
    result = fn()
    return time.perf_counter() - start, result


def repeat(fn: Callable[[], Any], repeats: int) -> Timing:
    """Call ``fn`` ``repeats`` times back to back."""
    times, result = [], None
    for _ in range(max(1, repeats)):
        dt, result = time_call(fn)
        times.append(dt)
    return Timing(tuple(times), result)
