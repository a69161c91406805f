"""The errors the paper reports, measured on a simulation result."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..simulation import SimulationResult
from ..splines import periodic_bspline
from .case import PaperCase


@dataclass(frozen=True)
class CaseMetrics:
    """Errors of one run (case-file definitions).

    Attributes
    ----------
    max_error : float
        max over the measured cycle and both joints of ``|q*(t) - q(t)|`` [rad],
        ``q*`` the exact interpolating spline, on a grid of 40 points per span.
    via_error : float
        max over the via-points of the measured cycle of ``|q*_k - q(t_k)|`` [rad].
    via_error_per_cycle : tuple of float
        The via-point error of every cycle.
    """

    max_error: float
    via_error: float
    via_error_per_cycle: tuple[float, ...]


def measure(result: SimulationResult, case: PaperCase, output: str = "q", points_per_span: int = 40) -> CaseMetrics:
    """Measure ``max_error``, ``via_error`` and the per-cycle via-point errors."""
    T, N, tau = case.knot_span_s, case.n_points, case.period_s
    ref = periodic_bspline(case.exact_control_points, case.degree, T)
    per_cycle = []
    for c in range(case.cycles):
        t_k = (c * N + np.arange(N)) * T
        q = result.sample(output, t_k)
        per_cycle.append(float(np.max(np.abs(case.via_points.T - q))))
    last = case.cycles - 1
    t = np.linspace(last * tau, (last + 1) * tau, N * points_per_span + 1)
    q = result.sample(output, t)
    max_error = float(np.max(np.abs(np.asarray(ref(t)).T - q)))
    return CaseMetrics(max_error, per_cycle[-1], tuple(per_cycle))
