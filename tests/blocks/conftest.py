"""Shared helpers of the block tests: both simulation paths, sampling at hits."""

from __future__ import annotations

from typing import Callable, Iterable, Optional

import numpy as np
import pytest

from blockrc import simulate
from blockrc.framework.context import Context
from blockrc.framework.diagram import Diagram
from blockrc.framework.sample_time import to_fraction
from blockrc.simulation.result import SimulationResult

#: Tolerances for analytic comparisons.
TIGHT = dict(rtol=1e-12, atol=1e-14)

#: The two paths must agree to this on every multi-block test diagram.
PATH_TOLERANCE = 1e-9


def run_both_paths(
    diagram: Diagram,
    stop_time: float,
    names: Optional[Iterable[str]] = None,
    *,
    context: Optional[Context] = None,
    **options: float,
) -> SimulationResult:
    """Simulate ``diagram`` on the compiled and the interpreted path; assert they agree.

    Every signal (or those in ``names``) must agree to 1e-9 at every recorded
    sample, on the same time grid. Tolerances default to :data:`TIGHT`. Returns
    the compiled result.
    """
    opts = {**TIGHT, **options}
    compiled = simulate(diagram, stop_time, engine="compiled", context=context, **opts)
    interpreted = simulate(diagram, stop_time, engine="interpreted", context=context, **opts)
    assert compiled.engine == "compiled" and interpreted.engine == "interpreted"
    assert np.array_equal(compiled.time, interpreted.time), "the paths recorded different time grids"
    for name in names if names is not None else [s.name for s in diagram.flat.signals]:
        gap = np.max(np.abs(compiled[name] - interpreted[name]), initial=0.0)
        assert gap < PATH_TOLERANCE, f"{name}: compiled and interpreted differ by {gap:.3g}"
    return compiled


@pytest.fixture
def both_paths() -> Callable[..., SimulationResult]:
    """:func:`run_both_paths` as a fixture."""
    return run_both_paths


def hit_times(period_s: float, count: int, offset_s: float = 0.0) -> np.ndarray:
    """The instants ``offset + k period``, k < count, as the scheduler computes them (exact rationals)."""
    period, offset = to_fraction(period_s), to_fraction(offset_s)
    return np.array([float(offset + k * period) for k in range(count)])


def at_hits(result: SimulationResult, name: str, period_s: float, count: int, offset_s: float = 0.0) -> np.ndarray:
    """Values of signal ``name`` just after the hits ``offset + k period``, k < count: (count, width)."""
    return result.sample(name, hit_times(period_s, count, offset_s))
