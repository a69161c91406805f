"""Wall-clock timing: the median of repeated calls (and the CPU time of the calling thread)."""

from __future__ import annotations

import statistics
import time
from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True)
class Timing:
    """Times of repeated calls [s], and the result of the last call.

    ``cpu_times_s`` is the CPU time of the calling thread per call: on a busy
    machine a run may wait for a core, which counts in the wall time but not
    here. Work done on other threads (a multi-threaded BLAS) is not counted.
    """

    times_s: tuple[float, ...]
    result: Any
    cpu_times_s: tuple[float, ...] = ()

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
    times, cpu, result = [], [], None
    for _ in range(max(1, repeats)):
        start_cpu = time.thread_time()
        dt, result = time_call(fn)
        cpu.append(time.thread_time() - start_cpu)
        times.append(dt)
    return Timing(tuple(times), result, tuple(cpu))
